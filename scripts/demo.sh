#!/usr/bin/env bash
# Resizes the bundled photos with several filters into out/ and says what
# it wrote and how long each took (nyquist prints one line per job).
set -euo pipefail
# Run from the repository root (assets/ in, out/ out), wherever it is called from.
cd "$(dirname "$0")/.."
# shellcheck source=nyquist-bin.sh
source scripts/nyquist-bin.sh
mkdir -p out
"$bin" info | head -3
echo
run() { "$bin" resize "$@"; }
for f in mitchell lanczos3 catmull-rom box; do
  run assets/astronaut.png -o "out/astronaut-$f-256.png" --width 256 --filter "$f"
done
run assets/coffee.png -o out/coffee-robidoux-300.png --width 300 --filter robidoux
run assets/coffee.png -o out/coffee-lanczos3-300-srgb.png --width 300 --filter lanczos3 --light srgb
run assets/camera.png -o out/camera-mitchell-1024.png --scale 2 --filter mitchell
run assets/horse.png -o out/horse-lanczos3-200.png --width 200 --filter lanczos3
run assets/chelsea.png -o out/chelsea-kaiser-crop.png --crop 100,50,200,150 --scale 2 --filter kaiser
run assets/retina.jpg -o out/retina-mitchell-512.jpg --width 512
run assets/astronaut.png -o out/astronaut-mitchell-256.exr --width 256
run assets/astronaut.png -o out/astronaut-mitchell-256-cpu.png --width 256 --backend cpu
"$bin" batch 'assets/*.png' 'assets/*.jpg' -o out/batch-thumbs --width 128 --format png --log out/batch-thumbs.jsonl
"$bin" zoneplate -o out/zoneplate-box-16spp.png
"$bin" zoneplate -o out/zoneplate-exact-box.png --exact
echo
echo "wrote $(find out -type f -not -name '.*' | wc -l) files under out/:"
find out -type f -not -name '.*' -printf '  %-48p %10s bytes\n' | sort
