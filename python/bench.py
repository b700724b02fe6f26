#!/usr/bin/env python3
"""The Python package's benchmark (a benchmark, not a test), in one run on
one machine:

1. `nyquist.resize` on a 4096² RGBA8 array to 2048 wide, against the Rust
   API's host-to-host time on the same job (`cargo bench --bench api`), the
   two taking turns;
2. `python -m nyquist.ray` (a local Ray) against `nyquist batch` on the same
   JPEG files to 256 wide, in files/s, with Ray's own overhead: start-up,
   and the time outside nyquist's work.

Usage: python python/bench.py [--runs 7] [--files DIR] [--copies 5[,50]]
DIR holds JPEGs (scripts/bench-files.py makes camera-sized ones in
/tmp/nyquist-bench-files/jpeg); by default the bundled photos are used.
"""

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import nyquist

ROOT = Path(__file__).resolve().parent.parent


def rust_api(runs):
    r = subprocess.run(
        ["cargo", "bench", "--quiet", "--profile", "dev", "--bench", "api"],
        cwd=ROOT, capture_output=True, text=True, env={**os.environ, "RUNS": str(runs)}, check=True,
    )
    return [float(line.split()[1]) for line in r.stdout.splitlines() if line.startswith("run_ms")]


class PythonApi:
    """nyquist.resize on the Rust bench's image, its pipelines built."""

    def __init__(self):
        n = 4096
        y, x = np.mgrid[0:n, 0:n].astype(np.uint32)
        channels = [(x * 7 + y * 13) % 256, (x ^ y) % 256, (x * y) % 256, np.full_like(x, 255)]
        self.img = np.stack(channels, axis=-1).astype(np.uint8)
        del y, x, channels
        self.resizer = nyquist.Resizer()
        self.resizer.resize(self.img, width=2048)

    def runs(self, runs):
        ms = []
        for _ in range(runs):
            t = time.perf_counter()
            self.resizer.resize(self.img, width=2048)
            ms.append((time.perf_counter() - t) * 1e3)
        return ms


def files_job(src_dir, copies, runs, nyquist_bin):
    """Median seconds of `nyquist batch`, `python -m nyquist.ray` (a local Ray
    started and stopped) and `resize_images` on a running Ray, taking turns,
    on `copies` copies of each photo."""
    work = Path(tempfile.mkdtemp(prefix="nyquist-bench-"))
    src = work / "in"
    src.mkdir()
    photos = sorted(p for p in Path(src_dir).iterdir() if p.suffix.lower() in (".jpg", ".jpeg"))
    if not photos:
        sys.exit(f"{src_dir}: no JPEG files")
    for k in range(copies):
        for p in photos:
            shutil.copy(p, src / f"{p.stem}-{k}{p.suffix}")
    n = len(photos) * copies
    batch, cold, warm, work_s = [], [], [], []
    import nyquist.ray as nr
    import ray

    def timed(argv, out):
        shutil.rmtree(out, ignore_errors=True)
        t = time.perf_counter()
        subprocess.run(argv, check=True, capture_output=True)
        return time.perf_counter() - t

    batch_argv = [nyquist_bin, "batch", str(src), "-o", str(work / "batch"), "--width", "256"]
    for _ in range(runs):
        batch.append(timed(batch_argv, work / "batch"))
        cold.append(timed([sys.executable, "-m", "nyquist.ray", str(src), str(work / "cold"), "--width", "256"],
                          work / "cold"))
    ray.init(include_dashboard=False, logging_level="ERROR")
    try:
        for _ in range(runs):
            # nyquist batch again, taking turns with the runs on a running Ray.
            batch.append(timed(batch_argv, work / "batch"))
            out = work / "warm"
            shutil.rmtree(out, ignore_errors=True)
            s = nr.resize_images(src, out, width=256)
            warm.append(s.seconds)
            work_s.append(s.work_seconds)
    finally:
        ray.shutdown()
    shutil.rmtree(work, ignore_errors=True)
    med = statistics.median
    return n, med(batch), med(cold), med(warm), med(work_s)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=7)
    p.add_argument("--files", default=str(ROOT / "assets"))
    p.add_argument("--copies", type=lambda v: [int(c) for c in v.split(",")], default=[5],
                   help="copies of each photo, one job per comma-separated count (10,50)")
    a = p.parse_args()
    med = statistics.median
    api = PythonApi()
    rust, py = [], []
    for _ in range(3):  # taking turns, so that a drifting machine hits both alike
        rust += rust_api(a.runs)
        py += api.runs(a.runs)
    print(f"device: {api.resizer.device}, {os.cpu_count()} cores")
    print(f"4096² RGBA8 -> 2048 wide: Rust API median {med(rust):.1f} ms, nyquist.resize median {med(py):.1f} ms:"
          f" {med(py) / med(rust):.3f}x the Rust time")
    nyquist_bin = os.environ.get("NYQUIST_BIN", str(ROOT / "target" / "debug" / "nyquist"))
    for copies in a.copies:
        n, batch, cold, warm, work_s = files_job(a.files, copies, max(1, a.runs // 2), nyquist_bin)
        print(f"{n} JPEGs to 256 wide: nyquist batch {n / batch:.1f} files/s; "
              f"python -m nyquist.ray {n / cold:.1f} files/s with start-up ({batch / cold:.2f}x batch), "
              f"{n / warm:.1f} files/s on a running Ray ({batch / warm:.2f}x batch)")
        fixed = cold - warm
        # Files at which a cold run reaches 0.7x: n / (n / r + fixed) = 0.7 r, r = batch's files/s.
        print(f"  Ray's overhead: {fixed:.1f} s to start and stop a local Ray; on a running Ray, {warm:.2f} s of"
              f" wall time for {work_s:.2f} s of nyquist work summed over threads; a cold run reaches 0.7x batch"
              f" from about {0.7 / 0.3 * fixed * n / batch:.0f} files")


if __name__ == "__main__":
    main()
