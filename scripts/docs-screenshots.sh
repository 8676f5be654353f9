#!/usr/bin/env bash
# Remakes the screenshots in docs/img/ from fresh recordings, with the real Rerun
# viewer (../shared/tools/rrd-screenshot: software rendering, no display needed):
# the grid (grid.toml), the maze with a diagonal and a wall-following policy side by
# side (the authors' setup, seed 0: PG diagonal, AMR-PG along the wall, opened on the
# testing tab), vision-quick (trains it if its checkpoints are missing: minutes) and
# vision.toml's shipped seed-0 policies, and the camera row with and without its ground
# plane side by side (`amr compare`).
#
#   scripts/docs-screenshots.sh [path/to/rrd-screenshot]
set -euo pipefail
cd "$(dirname "$0")/.."
shot=${1:-../shared/tools/rrd-screenshot}
amr=target/release/amr
cargo build --release --quiet
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
small() { python3 -c "from PIL import Image; im = Image.open('$1'); im.resize((im.width // 2, im.height // 2), Image.LANCZOS).save('$2', optimize=True)"; }

"$amr" run scenarios/grid.toml --quiet --out "$tmp/grid.rrd" > /dev/null
"$shot" "$tmp/grid.rrd" "$tmp/grid.png" 1400x900 > /dev/null
small "$tmp/grid.png" docs/img/grid.png

# One seed keeps the file small enough for the viewer to have read it, blueprint
# included, when the screenshot is taken.
cat > "$tmp/maze.toml" <<TOML
base = "$(pwd)/scenarios/authors/maze-authors.toml"
[maze]
first_tab = "testing"
TOML
"$amr" run "$tmp/maze.toml" --seeds 1 --no-train --quiet --out "$tmp/maze.rrd" > /dev/null
"$shot" "$tmp/maze.rrd" "$tmp/maze.png" 1400x900 > /dev/null
small "$tmp/maze.png" docs/img/maze-wall-vs-diagonal.png

"$amr" run scenarios/vision-quick.toml --quiet --out "$tmp/vision.rrd" > /dev/null
"$shot" "$tmp/vision.rrd" "$tmp/vision.png" 1400x900 > /dev/null
small "$tmp/vision.png" docs/img/vision-quick.png

# The shipped paper-config policies of seed 0, PG and AMR-PG, evaluated (seconds).
"$amr" run scenarios/vision.toml --seeds 1 --partial --quiet --out "$tmp/vision-paper.rrd" > /dev/null
"$shot" "$tmp/vision-paper.rrd" "$tmp/vision-paper.png" 1400x900 > /dev/null
small "$tmp/vision-paper.png" docs/img/vision-paper.png
# The camera row's decisive pair (shipped): seed 0 with and without the ground plane.
"$amr" sweep scenarios/sweeps/maze-sensor.toml --job 5 --out "$tmp/sensor" --quiet > /dev/null
"$amr" sweep scenarios/sweeps/maze-camera-parts.toml --job 12 --out "$tmp/parts" --quiet > /dev/null
"$amr" compare "$tmp"/sensor/jobs/0005-*.rrd "$tmp"/parts/jobs/0012-*.rrd \
    --label "camera row" --label "camera row without the ground" --out "$tmp/camera-ground.rrd" > /dev/null
"$shot" "$tmp/camera-ground.rrd" "$tmp/camera-ground.png" 1400x900 > /dev/null
small "$tmp/camera-ground.png" docs/img/camera-ground.png
ls -l docs/img
