#!/usr/bin/env python3
"""What shrink-on-load costs, on content chosen to show it: camera-sized
JPEGs (3000x2000, quality 90) of thin white lines on black, text, a star
field, and the bench's photos where scripts/bench-files.py has made them,
resized to 256 wide. A measurement for the README, not a test.

For each light, `nyquist resize` as it runs by default against the same
job with `--exact-decode` (PSNR, max and mean abs error in 8-bit LSB, and
the output's mean value beside the exact one's); beside it, Pillow's
`thumbnail` (draft and reduce) against Pillow's own full decode with the
same filter (BICUBIC), which is the bound `--light srgb` is held to.

Usage: scripts/shrink-error.py [--width 256] [--keep DIR]
Needs Pillow and numpy; NYQUIST_BIN names the binary (default: cargo's
debug build).
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

ROOT = Path(__file__).resolve().parent.parent
BIN = os.environ.get("NYQUIST_BIN", str(ROOT / "target" / "debug" / "nyquist"))
# Mesa asks for it (the Makefile sets it too).
os.environ.setdefault("XDG_RUNTIME_DIR", f"/tmp/nyquist-xdg-{os.getuid()}")
os.makedirs(os.environ["XDG_RUNTIME_DIR"], mode=0o700, exist_ok=True)
SIZE = (3000, 2000)


def lines():
    """One-pixel white lines on black, every 7 pixels, both ways."""
    img = np.zeros(SIZE[::-1], np.uint8)
    img[::7, :] = 255
    img[:, ::7] = 255
    return Image.fromarray(img).convert("RGB")


def text():
    """Black text on white, 14 to 28 pixels high."""
    img = Image.new("RGB", SIZE, "white")
    d = ImageDraw.Draw(img)
    y, size = 10, 14
    while y < SIZE[1] - 40:
        font = ImageFont.truetype(str(ROOT / "assets" / "fonts" / "DejaVuSans.ttf"), size)
        d.text((10, y), "Sphinx of black quartz, judge my vow. 0123456789 " * 3, fill="black", font=font)
        y += size + 6
        size = 14 + (size - 13) % 15
    return img


def stars():
    """A star field: 6000 points of 1 to 3 pixels, of every brightness."""
    rng = np.random.default_rng(7)
    img = np.zeros(SIZE[::-1], np.float64)
    ys, xs = rng.integers(0, SIZE[1] - 3, 6000), rng.integers(0, SIZE[0] - 3, 6000)
    for y, x, v, r in zip(ys, xs, rng.uniform(0.2, 1.0, 6000), rng.integers(1, 4, 6000)):
        img[y:y + r, x:x + r] = np.maximum(img[y:y + r, x:x + r], v)
    return Image.fromarray((img * 255).round().astype(np.uint8)).convert("RGB")


def compare(a, b):
    x, y = np.asarray(Image.open(a).convert("RGB"), np.float64), np.asarray(Image.open(b).convert("RGB"), np.float64)
    d = np.abs(x - y)
    se = (d * d).mean()
    psnr = math.inf if se == 0 else 10 * math.log10(255 * 255 / se)
    return psnr, int(d.max()), d.mean(), x.mean(), y.mean()


def nyquist(src, out, width, *flags):
    subprocess.run([BIN, "resize", str(src), "-o", str(out), "--width", str(width), "-q", *flags], check=True)


def pillow(src, out, width, thumb):
    im = Image.open(src)
    if thumb:
        im.thumbnail((width, 10**6), Image.BICUBIC)
    else:
        im = im.convert("RGB")
        im = im.resize((width, round(im.height * width / im.width)), Image.BICUBIC)
    im.save(out)


def fmt(psnr):
    return "exact" if psnr == math.inf else f"{psnr:.1f} dB"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--width", type=int, default=256)
    p.add_argument("--keep", type=Path, help="write the JPEGs here and keep them")
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        d = a.keep or Path(tmp)
        d.mkdir(parents=True, exist_ok=True)
        files = []
        for name, make in (("lines", lines), ("text", text), ("stars", stars)):
            f = d / f"{name}.jpg"
            make().save(f, quality=90)
            files.append(f)
        bench = Path(os.environ.get("TMPDIR", "/tmp")) / "nyquist-bench-files" / "jpeg"
        files += sorted(bench.glob("*.jpg"))[:2]
        print(f"{SIZE[0]}x{SIZE[1]} JPEG, quality 90 -> {a.width} wide; error against the same tool's full decode", file=sys.stderr)
        print("| file | nyquist, linear light (default) | nyquist, `--light srgb` | Pillow `thumbnail` |")
        print("|---|---|---|---|")
        for f in files:
            cells = []
            for flags in ((), ("--light", "srgb")):
                x, y = Path(tmp) / "x.png", Path(tmp) / "y.png"
                nyquist(f, x, a.width, *flags)
                nyquist(f, y, a.width, *flags, "--exact-decode")
                psnr, mx, mean, mx_mean, exact_mean = compare(x, y)
                cells.append(f"{fmt(psnr)}, max {mx}, mean {mean:.2f} (level {mx_mean:.1f} / {exact_mean:.1f})")
            x, y = Path(tmp) / "x.png", Path(tmp) / "y.png"
            pillow(f, x, a.width, True)
            pillow(f, y, a.width, False)
            psnr, mx, mean, mx_mean, exact_mean = compare(x, y)
            cells.append(f"{fmt(psnr)}, max {mx}, mean {mean:.2f} (level {mx_mean:.1f} / {exact_mean:.1f})")
            print(f"| {f.stem} | " + " | ".join(cells) + " |")
            sys.stdout.flush()


if __name__ == "__main__":
    main()
