#!/usr/bin/env bash
# The whole check on a machine with an NVIDIA card, in one go and inside ten
# minutes: adapters, the GPU tests on the discrete adapter, the in-memory
# and whole-file benchmarks, with each device-resident figure as a share of
# the card's memory bandwidth. Writes its figures under ${OUT:-out/gpu-check}.
#
#   scripts/gpu-check.sh            # after `make build` (or it builds)
#   NYQUIST_GPU_BW_GBS=3350 scripts/gpu-check.sh   # bandwidth, if unlisted
#
# Part of nyquist. MIT OR Apache-2.0.
set -u
cd "$(dirname "$0")/.."
OUT=${OUT:-out/gpu-check}
mkdir -p "$OUT"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp/nyquist-xdg-$(id -u)}
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
start=$(date +%s)
left() { echo $((600 - ($(date +%s) - start))); }
say() { echo "== $*" | tee -a "$OUT/summary.txt"; }
: >"$OUT/summary.txt"

if ! command -v nvidia-smi >/dev/null 2>&1; then
    say "no nvidia-smi: this machine shows no NVIDIA card; nothing to check"
    exit 1
fi
card=$(nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | head -1)
say "card: $card"

BIN=target/debug/nyquist
if [ ! -x "$BIN" ]; then
    say "building nyquist (cargo build)"
    cargo build --quiet 2>&1 | tail -5 || { say "build failed"; exit 1; }
fi

# Adapters: asking for one that does not exist makes nyquist list them all.
adapters=$(WGPU_ADAPTER_NAME=no-such-adapter "$BIN" info 2>&1 | sed -n 's/.*available: //p')
say "adapters: ${adapters:-none found}"
case "$adapters" in
*NVIDIA*"(Vulkan)"*) ;;
*)
    say "no Vulkan driver for the NVIDIA card: wgpu sees only '${adapters:-nothing}'."
    say "Install the NVIDIA Vulkan ICD (libnvidia-gl, nvidia_icd.json) to run the GPU checks."
    exit 2
    ;;
esac
export WGPU_ADAPTER_NAME=NVIDIA WGPU_BACKEND=vulkan
"$BIN" info | tee "$OUT/info.txt" | head -6

# The card's memory bandwidth (GB/s), for the device-resident shares.
bw=${NYQUIST_GPU_BW_GBS:-}
if [ -z "$bw" ]; then
    case "$card" in
    *H200*) bw=4800 ;;
    *"H100 PCIe"*) bw=2000 ;;
    *H100*) bw=3350 ;;
    *A100*80GB*) bw=2039 ;;
    *A100*) bw=1555 ;;
    *L40S* | *L40*) bw=864 ;;
    *L4*) bw=300 ;;
    *A10*) bw=600 ;;
    *T4*) bw=320 ;;
    *"RTX 4090"*) bw=1008 ;;
    *) bw= ;;
    esac
fi
say "memory bandwidth: ${bw:-unknown (set NYQUIST_GPU_BW_GBS)} GB/s"

# The GPU tests on this adapter: the path against the f64 reference.
say "GPU tests (image path, stored layouts, GPU against CPU), $(left) s left"
timeout $(($(left) / 3)) cargo test --quiet --test library -- image_path:: stored_layouts:: gpu_vs_cpu:: \
    >"$OUT/tests.txt" 2>&1
rc=$?
grep -E "^test result|FAILED|panicked" "$OUT/tests.txt" | tee -a "$OUT/summary.txt"
[ $rc -eq 124 ] && say "the tests ran out of their share of the ten minutes"

# In-memory benchmark, with the device-resident rows as bandwidth shares.
say "in-memory bench, $(left) s left"
timeout $(($(left) / 2)) "$BIN" bench --runs 3 --no-cpu --csv "$OUT/bench.csv" >"$OUT/bench.txt" 2>&1
cat "$OUT/bench.txt" | tee -a "$OUT/summary.txt"
if [ -n "$bw" ] && [ -s "$OUT/bench.csv" ]; then
    python3 - "$OUT/bench.csv" "$bw" <<'EOF' | tee -a "$OUT/summary.txt"
import csv, sys
bw = float(sys.argv[2])
for r in csv.DictReader(open(sys.argv[1])):
    if "device" in r["competitor"] and float(r["ms"]) > 0:
        gbs = int(r["bytes"]) / (float(r["ms"]) / 1e3) / 1e9
        print(f"  {r['job']}: {r['ms']} ms, {gbs:.0f} GB/s = {100 * gbs / bw:.1f} % of {bw:.0f} GB/s")
EOF
fi

# Whole files: nyquist batch against libvips and Pillow, where installed.
say "whole-file bench, $(left) s left"
NYQUIST_BIN=$BIN timeout $(($(left) - 10)) python3 scripts/bench-files.py --jpegs 40 --pngs 8 --runs 3 \
    >"$OUT/files.txt" 2>&1
tail -25 "$OUT/files.txt" | tee -a "$OUT/summary.txt"
say "done in $(($(date +%s) - start)) s; figures in $OUT/"
