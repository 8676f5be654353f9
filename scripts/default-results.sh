#!/usr/bin/env bash
# Writes what the default scenarios print and record, so that two builds can be
# compared value by value: the grid and maze-quick (retrained) tables, with the
# timing lines removed, and every per-seed `results/*` value of both recordings.
#
#   scripts/default-results.sh target/release/amr /tmp/after
#   diff -r /tmp/before /tmp/after && echo identical
set -euo pipefail
bin=$(realpath "$1")
out=$2
mkdir -p "$out"
cd "$(dirname "$0")/.."
strip() { grep -v -E '^(elapsed|recording):'; }
"$bin" run scenarios/grid.toml --out "$out/grid.rrd" | strip > "$out/grid.txt"
"$bin" results "$out/grid.rrd" --format csv > "$out/grid-results.csv"
"$bin" run scenarios/maze-quick.toml --retrain --checkpoints "$out/checkpoints" \
    --out "$out/maze-quick.rrd" | strip > "$out/maze-quick.txt"
"$bin" results "$out/maze-quick.rrd" --format csv > "$out/maze-quick-results.csv"
rm -f "$out"/*.rrd
rm -rf "$out/checkpoints"
