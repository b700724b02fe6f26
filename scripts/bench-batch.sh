#!/usr/bin/env bash
# Batch throughput benchmark (a benchmark, not a test): N generated 512x512
# images (default 300) resized to 256 wide by `nyquist batch` on the GPU and
# on the CPU reference, and by `nyquist resize` once per file in a loop.
# Usage: scripts/bench-batch.sh [N]
set -euo pipefail
n=${1:-300}
# shellcheck source=nyquist-bin.sh
source "$(dirname "$0")/nyquist-bin.sh"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir/in"
# Eight different zone plates, copied to N files.
for s in 0 1 2 3 4 5 6 7; do
  "$bin" zoneplate -o "$dir/seed$s.png" --size 512x512 --k "0.00$((s + 2))" --seed "$s" --no-error -q
done
for i in $(seq 1 "$n"); do cp "$dir/seed$((i % 8)).png" "$dir/in/img$i.png"; done
mpix=$(python3 -c "print($n * 512 * 512 / 1e6)")
row() { # name seconds
  python3 -c "import sys; n=$n; t=float(sys.argv[2]); print(f'| {sys.argv[1]} | {t:.2f} | {n/t:.1f} | {$mpix/t:.1f} |')" "$1" "$2"
}
time_of() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1 || { echo "error: $* failed" >&2; exit 1; }; t1=$(date +%s.%N); python3 -c "print($t1 - $t0)"; }
echo "| method ($n files, 512x512 -> 256 wide, mitchell) | seconds | files/s | Mpix/s (input) |"
echo "|---|---|---|---|"
row "nyquist batch --backend gpu" "$(time_of "$bin" batch "$dir/in" -o "$dir/gpu" --width 256)"
row "nyquist batch --backend cpu" "$(time_of "$bin" batch "$dir/in" -o "$dir/cpu" --width 256 --backend cpu)"
loop() { for f in "$dir"/in/*.png; do "$bin" resize "$f" -o "$dir/loop/$(basename "$f")" --width 256 -q; done; }
mkdir -p "$dir/loop"
row "nyquist resize in a loop (gpu)" "$(time_of loop)"
