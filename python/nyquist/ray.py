"""nyquist on a Ray cluster: a callable class for ``Dataset.map_batches`` and
a folder-to-folder job that keeps ``nyquist batch``'s promises.

>>> import ray, nyquist.ray
>>> ds = ray.data.read_images("photos/")                       # doctest: +SKIP
>>> ds = ds.map_batches(nyquist.ray.NyquistResize, fn_constructor_kwargs={"width": 256},
...                     concurrency=2, num_gpus=0.5, batch_size=16)  # doctest: +SKIP

``resize_images(input, output_dir, width=256)`` (or ``python -m nyquist.ray
INPUT OUTDIR --width 256``) resizes every image file under ``input`` with the
CLI's codecs and shrink-on-load, and writes each output at its relative path:
- every output goes to a temporary file in its folder and is renamed into
  place, so a reader never sees a partial file;
- a task that Ray retries after its worker died rewrites the same name, so
  nothing is left half-written or duplicated, and temporary files of dead
  workers are removed at the end;
- a rerun skips the outputs that exist;
- a bad file is reported with its path, and the run goes on.

Ray gives each GPU actor a GPU through ``CUDA_VISIBLE_DEVICES``, which Vulkan
ignores: the actor maps it to its PCI bus id (``nvidia-smi``) and opens that
adapter, or falls back to the default one and says so in the log.
"""

from __future__ import annotations

import argparse
import logging
import os
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional

import numpy as np

from . import NyquistError, Resizer

log = logging.getLogger("nyquist.ray")

#: What temporary outputs are called: ``.STEM.<id>.nyquist-tmp.EXT`` (the
#: extension last, so that it still names the format).
TMP_SUFFIX = ".nyquist-tmp"

#: File names read as images (the CLI's decoders).
IMAGE_SUFFIXES = {
    ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".exr", ".webp", ".gif", ".bmp",
    ".pnm", ".ppm", ".pgm", ".pbm", ".pam", ".tga", ".qoi",
}

#: The keywords ``Resizer.resize_file`` takes besides the paths.
OPTION_KEYS = {
    "width", "height", "scale", "fit", "filter", "b", "c", "a", "lobes", "window", "beta", "sigma",
    "edge", "light", "only_shrink", "quality", "png_compression", "exact_decode",
}


def _pci_bus_ids() -> Dict[str, str]:
    """nvidia-smi's GPU index and UUID to PCI bus id, or nothing."""
    try:
        out = subprocess.run(
            ["nvidia-smi", "--query-gpu=index,uuid,pci.bus_id", "--format=csv,noheader"],
            capture_output=True, text=True, timeout=20, check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return {}
    ids: Dict[str, str] = {}
    for line in out.splitlines():
        parts = [p.strip() for p in line.split(",")]
        if len(parts) == 3:
            ids[parts[0]] = parts[2]
            ids[parts[1]] = parts[2]
    return ids


def actor_resizer() -> Resizer:
    """The resizer for this Ray worker: the GPU Ray assigned it, found by its
    PCI bus id, else the default adapter (logged)."""
    assigned: List[str] = []
    try:
        import ray

        if ray.is_initialized():
            assigned = [str(g) for g in ray.get_gpu_ids()]
    except ImportError:
        pass
    if not assigned:
        r = Resizer()
        log.info("nyquist: no GPU assigned by Ray; using %s", r.device)
        return r
    # CUDA_VISIBLE_DEVICES holds what Ray assigned (indices or UUIDs).
    visible = os.environ.get("CUDA_VISIBLE_DEVICES", ",".join(assigned)).split(",")
    bus_of = _pci_bus_ids()
    for gpu in visible[:1]:
        bus = bus_of.get(gpu.strip())
        if bus:
            try:
                r = Resizer(pci_bus_id=bus)
                log.info("nyquist: Ray GPU %s is PCI %s: %s", gpu, bus, r.device)
                return r
            except NyquistError as e:
                log.warning("nyquist: Ray GPU %s at PCI %s has no Vulkan adapter (%s)", gpu, bus, e)
    r = Resizer()
    log.warning("nyquist: could not map Ray GPU %s to an adapter; using the default, %s", visible, r.device)
    return r


class NyquistResize:
    """A callable class for ``Dataset.map_batches``: one ``Resizer`` per actor.

    Batches are dicts of numpy columns; ``column`` (default "image") holds the
    images, which may differ in size (ragged). The resized images replace
    them; other columns pass through.
    """

    def __init__(self, column: str = "image", **options: Any):
        unknown = set(options) - OPTION_KEYS
        if unknown:
            raise TypeError(f"unexpected keyword arguments {sorted(unknown)}")
        self.column = column
        self.options = options
        self.resizer = actor_resizer()

    def __call__(self, batch: Dict[str, Any]) -> Dict[str, Any]:
        images = list(batch[self.column])
        out = self.resizer.resize_many(images, **self.options)
        shapes = {(a.shape, a.dtype) for a in out}
        if len(shapes) == 1:
            batch[self.column] = np.stack(out)
        else:
            column = np.empty(len(out), dtype=object)
            column[:] = out
            batch[self.column] = column
        return batch


def _tmp_name(dst: Path) -> Path:
    return dst.with_name(f".{dst.stem}.{uuid.uuid4().hex[:12]}{TMP_SUFFIX}{dst.suffix}")


class _FileResizer:
    """The actor behind ``resize_images``: resizes each (src, dst) row to a
    temporary file and renames it into place. Its options are a class
    attribute (see ``resize_images``), not constructor arguments, which Ray
    would keep in the object store for restarts."""

    OPTIONS: Dict[str, Any] = {}

    def __init__(self):
        self.options = dict(self.OPTIONS)
        self.resizer = actor_resizer()
        self.done = 0
        # A test hook: the worker dies (as a killed node would) after this
        # many files, once per marker file.
        self.die_after = os.environ.get("NYQUIST_RAY_DIE_AFTER")

    def _maybe_die(self) -> None:
        if not self.die_after:
            return
        after, marker = self.die_after.split(":", 1)
        if self.done >= int(after) and not os.path.exists(marker):
            Path(marker).write_text(str(os.getpid()))
            os._exit(1)

    def __call__(self, batch: Dict[str, np.ndarray]) -> Dict[str, np.ndarray]:
        srcs = [str(s) for s in batch["src"]]
        dsts = [Path(str(d)) for d in batch["dst"]]
        status = ["skipped" if d.exists() else "" for d in dsts]
        errors = [""] * len(dsts)
        todo = [i for i, s in enumerate(status) if not s]
        tmps = {i: _tmp_name(dsts[i]) for i in todo}
        for i in todo:
            dsts[i].parent.mkdir(parents=True, exist_ok=True)
        t = time.perf_counter()
        # The whole batch in one call: its files spread over the cores.
        results = self.resizer.resize_files([srcs[i] for i in todo], [str(tmps[i]) for i in todo], **self.options)
        seconds = time.perf_counter() - t
        for i, err in zip(todo, results):
            if err is None:
                os.replace(tmps[i], dsts[i])
                status[i] = "done"
            else:
                status[i] = "failed"
                errors[i] = err
            if tmps[i].exists():
                tmps[i].unlink()
            self.done += 1
            self._maybe_die()
        share = seconds / max(1, len(todo))
        return {
            "src": batch["src"],
            "dst": batch["dst"],
            "status": np.array(status, dtype=object),
            "error": np.array(errors, dtype=object),
            "seconds": np.array([share if i in tmps else 0.0 for i in range(len(dsts))], dtype=np.float64),
        }


@dataclass
class Summary:
    """What ``resize_images`` did."""

    done: int = 0
    skipped: int = 0
    failed: List[tuple] = field(default_factory=list)
    seconds: float = 0.0
    #: Seconds spent in nyquist itself, summed over workers.
    work_seconds: float = 0.0

    @property
    def files_per_second(self) -> float:
        n = self.done + self.skipped + len(self.failed)
        return n / self.seconds if self.seconds > 0 else 0.0

    def __str__(self) -> str:
        text = f"{self.done} resized, {self.skipped} skipped (already there), {len(self.failed)} failed in {self.seconds:.1f} s"
        return text + "".join(f"\n{p}: {e}" for p, e in self.failed)


def _inputs(input: Path, output_dir: Path, suffix: Optional[str]) -> List[tuple]:
    if input.is_file():
        files = [(input, Path(input.name))]
    elif input.is_dir():
        # As nyquist batch walks: hidden entries and an output folder inside
        # the tree are left out, so that a rerun never reads its own outputs.
        out = output_dir.resolve()

        def wanted(p: Path) -> bool:
            rel = p.relative_to(input)
            return (
                p.is_file()
                and p.suffix.lower() in IMAGE_SUFFIXES
                and not any(part.startswith(".") for part in rel.parts)
                and out not in p.resolve().parents
            )

        files = sorted((p, p.relative_to(input)) for p in input.rglob("*") if wanted(p))
    else:
        raise FileNotFoundError(f"{input}: no such file or folder")
    out = []
    for src, rel in files:
        dst = output_dir / rel
        if suffix:
            dst = dst.with_suffix(suffix)
        out.append((str(src), str(dst)))
    return out


def _remove_temporaries(output_dir: Path) -> int:
    n = 0
    for p in output_dir.rglob(f"*{TMP_SUFFIX}*"):
        if p.is_file():
            p.unlink()
            n += 1
    return n


def _default_actors(ray: Any, num_gpus: float) -> int:
    """One actor per GPU share where GPUs are asked for, else one per node:
    each actor spreads its batches over its node's cores itself."""
    resources = ray.cluster_resources()
    if num_gpus:
        return max(1, int(resources.get("GPU", 0) / num_gpus))
    return max(1, len([n for n in ray.nodes() if n.get("Alive")]))


def resize_images(
    input: "str | os.PathLike",
    output_dir: "str | os.PathLike",
    *,
    format: Optional[str] = None,
    num_gpus: float = 0.0,
    concurrency: Optional[int] = None,
    batch_size: int = 64,
    address: Optional[str] = None,
    _worker_env: Optional[Dict[str, str]] = None,
    **options: Any,
) -> Summary:
    """Resizes every image under ``input`` into ``output_dir`` on Ray.

    ``format`` ("png", "jpeg", ...) changes the outputs' extension; by
    default each keeps its input's. ``num_gpus`` is each actor's share of a
    GPU (0 on a machine whose GPU Ray does not know, such as lavapipe);
    ``concurrency`` the number of actors (default: one per GPU share, or one
    per node without GPUs; each spreads its batches over its node's cores).
    ``address`` joins a running cluster; otherwise a local Ray starts.
    The other keywords are ``nyquist.resize_file``'s.
    """
    import ray

    unknown = set(options) - OPTION_KEYS
    if unknown:
        raise TypeError(f"unexpected keyword arguments {sorted(unknown)}")
    input, output_dir = Path(input), Path(output_dir)
    suffix = None
    if format:
        suffix = "." + {"jpeg": "jpg", "tiff": "tif"}.get(format.lower(), format.lower())
    rows = _inputs(input, output_dir, suffix)
    output_dir.mkdir(parents=True, exist_ok=True)
    _remove_temporaries(output_dir)
    summary = Summary()
    started = time.perf_counter()
    todo = [(s, d) for s, d in rows if not Path(d).exists()]
    summary.skipped = len(rows) - len(todo)
    if todo:
        if not ray.is_initialized():
            ray.init(address=address, ignore_reinit_error=True, logging_level=logging.WARNING)
        n = concurrency or _default_actors(ray, num_gpus)
        actor = type("FileResizer", (_FileResizer,), {"OPTIONS": dict(options)})
        ds = ray.data.from_items([{"src": s, "dst": d} for s, d in todo])
        ds = ds.map_batches(
            actor,
            batch_size=batch_size,
            compute=ray.data.ActorPoolStrategy(size=n),
            num_gpus=num_gpus or None,
            runtime_env={"env_vars": _worker_env} if _worker_env else None,
        )
        for row in ds.iter_rows():
            if row["status"] == "done":
                summary.done += 1
            elif row["status"] == "skipped":
                summary.skipped += 1
            else:
                summary.failed.append((row["src"], row["error"]))
            summary.work_seconds += float(row["seconds"])
    _remove_temporaries(output_dir)
    summary.seconds = time.perf_counter() - started
    return summary


def main(argv: Optional[Iterable[str]] = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m nyquist.ray",
        description="Resize every image under INPUT into OUTDIR on a Ray cluster (a local one by default).",
    )
    p.add_argument("input", help="an image file or a folder (searched recursively)")
    p.add_argument("outdir", help="where outputs go, at their relative paths")
    p.add_argument("--width", type=int)
    p.add_argument("--height", type=int)
    p.add_argument("--scale", type=float)
    p.add_argument("--filter")
    p.add_argument("--b", type=float)
    p.add_argument("--c", type=float)
    p.add_argument("--light", choices=["linear", "srgb"])
    p.add_argument("--format", help="output format (extension), default: the input's")
    p.add_argument("--quality", type=int)
    p.add_argument("--exact-decode", action="store_true")
    p.add_argument("--num-gpus", type=float, default=0.0, help="GPU share per actor (default 0)")
    p.add_argument("--concurrency", type=int, help="actors (default: one per GPU share, or per node)")
    p.add_argument("--address", help="a running Ray cluster to join (default: start a local one)")
    a = p.parse_args(None if argv is None else list(argv))
    options = {
        k: v
        for k, v in {
            "width": a.width, "height": a.height, "scale": a.scale, "filter": a.filter, "b": a.b, "c": a.c,
            "light": a.light, "quality": a.quality,
        }.items()
        if v is not None
    }
    if a.exact_decode:
        options["exact_decode"] = True
    try:
        summary = resize_images(
            a.input, a.outdir, format=a.format, num_gpus=a.num_gpus, concurrency=a.concurrency,
            address=a.address, **options,
        )
    except (ValueError, TypeError, FileNotFoundError, NyquistError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(summary)
    return 1 if summary.failed else 0


if __name__ == "__main__":
    # Run the imported module's main, not this copy's: Ray pickles classes
    # defined in __main__ by value, and the workers would then hold a
    # second, unrelated NyquistError.
    from nyquist.ray import main as _main

    sys.exit(_main())
