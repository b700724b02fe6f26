#!/usr/bin/env python3
"""Whole-file benchmark (a benchmark, not a test): what batch users run.

Generates camera-sized files from the bundled photos (3000x2000, with a
sensor-like grain so that they compress like photographs: JPEG quality 90,
RGBA PNG and 16-bit RGB PNG), then times whole jobs end to end, decode to
encode, against the peers found on this machine in the same run:

  thumbs    JPEG -> 256 wide JPEG   vipsthumbnail (and --linear), Pillow Image.thumbnail
            (and again with nyquist in sRGB light, which shrinks on load)
  half-jpeg JPEG -> 50 % JPEG       vips resize --kernel mitchell, Pillow BICUBIC
            (and again with nyquist in sRGB light, as the peers filter)
  half-png  RGBA PNG and 16-bit PNG -> 50 % PNG   vips resize, Pillow (RGBA only)

Every peer runs with as many processes as there are cores (nyquist batch
uses them itself). Each job runs --runs times, nyquist and its peers
taking turns (the order reversed every other round); the median is
reported.

Usage: scripts/bench-files.py [--jpegs 40] [--pngs 12] [--runs 4] [--dir DIR]
Needs Pillow (to make the files); nyquist is built with `cargo build`
unless NYQUIST_BIN names a binary. NYQUIST_BASE_BIN names another nyquist
(an older commit's) that takes its turn in every job as one more peer, so
that a change is measured against the code before it in the same run.
"""

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CORES = os.cpu_count() or 2


def nyquist_bin():
    b = os.environ.get("NYQUIST_BIN")
    if b:
        return b
    subprocess.run(["cargo", "build", "--quiet"], cwd=ROOT, check=True)
    return str(ROOT / "target" / "debug" / "nyquist")


def generate(dirpath, jpegs, pngs):
    """The file set, made once per size and kept in dirpath."""
    from PIL import Image, ImageChops

    photos = sorted(p for p in (ROOT / "assets").iterdir() if p.suffix in (".png", ".jpg"))
    jdir, pdir, qdir = dirpath / "jpeg", dirpath / "png-rgba", dirpath / "png16"
    if len(list(jdir.glob("*.jpg"))) == jpegs and len(list(pdir.glob("*.png"))) == pngs:
        return jdir, pdir, qdir
    for d in (jdir, pdir, qdir):
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir(parents=True)
    size = (3000, 2000)
    bases = []
    for i, p in enumerate(photos):
        im = Image.open(p).convert("RGB")
        # Fill 3:2, then grain (zero-mean, sigma ~6 codes) for detail.
        scale = max(size[0] / im.width, size[1] / im.height)
        im = im.resize((round(im.width * scale), round(im.height * scale)), Image.LANCZOS)
        left, top = (im.width - size[0]) // 2, (im.height - size[1]) // 2
        im = im.crop((left, top, left + size[0], top + size[1]))
        noise = Image.merge("RGB", [Image.effect_noise(size, 6 + k) for k in range(3)])
        bases.append(ImageChops.add(im, noise, 1.0, -128))
    for i in range(jpegs):
        bases[i % len(bases)].save(jdir / f"photo{i:03}.jpg", quality=90)
    for i in range(pngs):
        im = bases[i % len(bases)].copy()
        alpha = Image.linear_gradient("L").resize(size)
        im.putalpha(alpha)
        im.save(pdir / f"photo{i:03}.png", compress_level=1)
    # 16-bit RGB PNGs (Pillow writes none): nyquist converts the first ones.
    src16 = dirpath / "png16-src"
    shutil.rmtree(src16, ignore_errors=True)
    src16.mkdir()
    for i in range(pngs):
        shutil.copy(jdir / f"photo{i % jpegs:03}.jpg", src16 / f"photo{i:03}.jpg")
    run([BIN, "batch", str(src16), "-o", str(qdir), "--format", "png", "--depth", "16", "--scale", "1"])
    shutil.rmtree(src16)
    return jdir, pdir, qdir


def images(d):
    """The images in d (not the manifest a batch leaves there)."""
    return sorted(p for p in d.iterdir() if p.suffix in (".jpg", ".png"))


def run(cmd, **kw):
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"error: {' '.join(map(str, cmd))} failed:\n{r.stderr[-2000:]}")


def timed(cmds, out, runs):
    """Median wall time of each job over runs, taking turns (nyquist, then
    each peer, then again, the order reversed every other round), so that
    a machine that drifts, or a peer's writes still being flushed, hits
    all alike; the output dir is emptied before each."""
    times = [[] for _ in cmds]
    for r in range(runs):
        turns = list(zip(cmds, times))
        for cmd, ts in turns if r % 2 == 0 else reversed(turns):
            shutil.rmtree(out, ignore_errors=True)
            out.mkdir(parents=True)
            t = time.perf_counter()
            cmd()
            ts.append(time.perf_counter() - t)
    return [statistics.median(ts) for ts in times]


def parallel(cmd_for, files, out):
    """Runs cmd_for(input, output) for every file, CORES at a time."""
    procs, i = [], 0
    files = list(files)
    while i < len(files) or procs:
        while i < len(files) and len(procs) < CORES:
            procs.append(subprocess.Popen(cmd_for(files[i], out / files[i].name), stderr=subprocess.PIPE))
            i += 1
        p = procs.pop(0)
        if p.wait() != 0:
            sys.exit(f"error: {' '.join(map(str, p.args))}: {p.stderr.read().decode()[-500:]}")


PILLOW = r"""
import os, sys
from multiprocessing import Pool
from PIL import Image
job, out, files = sys.argv[1], sys.argv[2], sys.argv[3:]
def one(f):
    im = Image.open(f)
    name = out + "/" + f.rsplit("/", 1)[1]
    if job == "thumbs":
        im.thumbnail((256, 100000))
        im.save(name, quality=90)
    else:
        im = im.resize((im.width // 2, im.height // 2), Image.BICUBIC)
        im.save(name, quality=90) if name.endswith(".jpg") else im.save(name)
if __name__ == "__main__":
    with Pool(os.cpu_count() or 2) as p:
        p.map(one, files)
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--jpegs", type=int, default=40)
    ap.add_argument("--pngs", type=int, default=12)
    ap.add_argument("--runs", type=int, default=4)
    ap.add_argument("--dir", type=Path, default=Path(os.environ.get("TMPDIR", "/tmp")) / "nyquist-bench-files")
    a = ap.parse_args()
    global BIN
    BIN = nyquist_bin()
    jdir, pdir, qdir = generate(a.dir, a.jpegs, a.pngs)
    out = a.dir / "out"
    have = {t: shutil.which(t) for t in ("vips", "vipsthumbnail")}
    try:
        import PIL  # noqa: F401

        have["pillow"] = True
    except ImportError:
        have["pillow"] = False
    found = [k for k, v in have.items() if v]
    print(f"peers found: {', '.join(found) or 'none'}; {CORES} cores; {a.runs} runs, median", file=sys.stderr)

    def nyq(src, *flags, bin=None):
        return lambda: run([bin or BIN, "batch", str(src), "-o", str(out), *flags])

    base = os.environ.get("NYQUIST_BASE_BIN")

    def pil(job, src):
        files = list(map(str, images(src)))
        return lambda: run([sys.executable, "-c", PILLOW, job, str(out), *files])

    half_jpeg_peers = [
        ("vips resize", have["vips"],
         lambda: parallel(lambda f, o: ["vips", "resize", str(f), str(o) + "[Q=90]", "0.5", "--kernel", "mitchell"], images(jdir), out)),
        ("Pillow BICUBIC", have["pillow"], pil("half", jdir)),
    ]
    thumb_peers = [
        ("vipsthumbnail", have["vipsthumbnail"],
         lambda: parallel(lambda f, o: ["vipsthumbnail", str(f), "-s", "256x", "-o", str(o) + "[Q=90]"], images(jdir), out)),
        ("Pillow thumbnail", have["pillow"], pil("thumbs", jdir)),
    ]
    jobs = [
        # The default decodes at full size (linear light through a scaled
        # IDCT would not be linear light); in sRGB light, as the peers
        # filter, the JPEG shrinks on load as theirs do.
        ("thumbs: JPEG -> 256 wide", jdir, ("--width", "256"), thumb_peers + [
            ("vipsthumbnail --linear", have["vipsthumbnail"],
             lambda: parallel(lambda f, o: ["vipsthumbnail", str(f), "-s", "256x", "--linear", "-o", str(o) + "[Q=90]"], images(jdir), out)),
        ]),
        ("thumbs, sRGB light: JPEG -> 256 wide", jdir, ("--width", "256", "--light", "srgb"), thumb_peers),
        ("half-jpeg: JPEG -> 50 %", jdir, ("--scale", "50%"), half_jpeg_peers),
        # The peers filter the stored sRGB values; nyquist's default is
        # linear light. This row runs nyquist as they do.
        ("half-jpeg, sRGB light: JPEG -> 50 %", jdir, ("--scale", "50%", "--light", "srgb"), half_jpeg_peers),
        ("half-png: RGBA PNG -> 50 %", pdir, ("--scale", "50%"), [
            ("vips resize", have["vips"],
             lambda: parallel(lambda f, o: ["vips", "resize", str(f), str(o), "0.5", "--kernel", "mitchell"], images(pdir), out)),
            ("Pillow BICUBIC", have["pillow"], pil("half", pdir)),
        ]),
        ("half-png16: 16-bit PNG -> 50 %", qdir, ("--scale", "50%"), [
            ("vips resize", have["vips"],
             lambda: parallel(lambda f, o: ["vips", "resize", str(f), str(o), "0.5", "--kernel", "mitchell"], images(qdir), out)),
        ]),
    ]
    print("| job | files | nyquist batch files/s | peer | peer files/s | nyquist / peer |")
    print("|---|---|---|---|---|---|")
    for name, src, flags, peers in jobs:
        if base:
            peers = [("nyquist base", True, nyq(src, *flags, bin=base))] + peers
        nyq_cmd = nyq(src, *flags)
        n = len(images(src))
        found_peers = [(peer, cmd) for peer, ok, cmd in peers if ok]
        t, *tps = timed([nyq_cmd] + [cmd for _, cmd in found_peers], out, a.runs)
        for peer, ok, _ in peers:
            if not ok:
                print(f"| {name} | {n} | {n / t:.1f} | {peer} | not installed | |")
        for (peer, _), tp in zip(found_peers, tps):
            print(f"| {name} | {n} | {n / t:.1f} | {peer} | {n / tp:.1f} | {tp / t:.2f}x |")
        sys.stdout.flush()
    shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    main()
