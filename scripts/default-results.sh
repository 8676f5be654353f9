#!/usr/bin/env bash
# Writes what the default scenarios print and record, so that two builds can be
# compared value by value: the grid, maze-quick and vision-quick (retrained) tables,
# with the timing lines removed, and every per-seed `results/*` value of their
# recordings; with --shipped also every shipped policy evaluated (maze.toml,
# authors/maze-authors.toml, vision.toml and the evaluation-only suites, trained
# nothing: --no-train).
#
#   scripts/default-results.sh target/release/amr /tmp/after [--shipped]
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
"$bin" run scenarios/vision-quick.toml --retrain --checkpoints "$out/checkpoints" \
    --out "$out/vision-quick.rrd" | strip > "$out/vision-quick.txt"
"$bin" results "$out/vision-quick.rrd" --format csv > "$out/vision-quick-results.csv"
if [ "${3:-}" = "--shipped" ]; then
    for f in maze authors/maze-authors maze-swapped-colours maze-new-colours maze-widened-starts \
        vision vision-widened-starts paper/vision-amr-pruned paper/vision-amr-pruned-3x; do
        s=$(basename "$f")
        "$bin" run "scenarios/$f.toml" --no-train --quiet --out "$out/$s.rrd" | strip > "$out/$s.txt"
        "$bin" results "$out/$s.rrd" --format csv > "$out/$s-results.csv"
    done
fi
rm -f "$out"/*.rrd
rm -rf "$out/checkpoints"
