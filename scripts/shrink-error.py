#!/usr/bin/env python3
"""What shrink-on-load costs: PSNR and max abs error (8-bit LSB) of
`nyquist resize` with the default shrink-on-load against `--exact-decode`,
on the camera-sized JPEGs that scripts/bench-files.py makes from the
bundled photos, for several output widths (each decoding at another IDCT
scale). A measurement for the README, not a test.

Usage: scripts/shrink-error.py [DIR]   (default: the bench's file set)
"""

import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image

ROOT = Path(__file__).resolve().parent.parent
BIN = os.environ.get("NYQUIST_BIN", str(ROOT / "target" / "debug" / "nyquist"))


def main():
    d = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(os.environ.get("TMPDIR", "/tmp")) / "nyquist-bench-files" / "jpeg"
    files = sorted(d.glob("*.jpg"))[:int(os.environ.get("FILES", "6"))]
    if not files:
        sys.exit(f"no JPEGs in {d}: run scripts/bench-files.py first")
    print("| output width (from 3000) | IDCT scale | PSNR, dB (worst file) | max abs, LSB |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for width in (256, 375, 500, 750, 1000):
            worst_psnr, worst_max, scale = math.inf, 0, "?"
            for f in files:
                a, b = Path(tmp) / "a.png", Path(tmp) / "b.png"
                r = subprocess.run([BIN, "resize", str(f), "-o", str(a), "--width", str(width)],
                                   capture_output=True, text=True, check=True)
                scale = next((l.split("at ")[1].split(" scale")[0] for l in r.stderr.splitlines()
                              if "decoded at" in l), "1/1")
                subprocess.run([BIN, "resize", str(f), "-o", str(b), "--width", str(width), "--exact-decode", "-q"],
                               check=True)
                x, y = Image.open(a).tobytes(), Image.open(b).tobytes()
                se = sum((p - q) * (p - q) for p, q in zip(x, y))
                mx = max(abs(p - q) for p, q in zip(x, y))
                psnr = math.inf if se == 0 else 10 * math.log10(255 * 255 * len(x) / se)
                worst_psnr, worst_max = min(worst_psnr, psnr), max(worst_max, mx)
            print(f"| {width} | {scale} | {worst_psnr:.1f} | {worst_max} |")


if __name__ == "__main__":
    main()
