"""nyquist.ray on a local Ray cluster: ragged batches, the folder job
against `nyquist batch`, bad files, a worker killed mid-run, and reruns."""

import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import nyquist
import nyquist.ray as nr

import ray  # make test installs it: a missing Ray fails, never skips


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, ignore_reinit_error=True, logging_level="ERROR")
    yield
    ray.shutdown()


@pytest.fixture
def mixed(tmp_path, photos):
    """Photos of different sizes in nested folders, and two corrupt files."""
    src = tmp_path / "in"
    (src / "sub").mkdir(parents=True)
    for i, p in enumerate(photos):
        shutil.copy(p, (src / "sub" if i % 2 else src) / p.name)
    (src / "broken.jpg").write_bytes(b"\xff\xd8\xff\xe0 truncated")
    png = photos[0].read_bytes()
    (src / "sub" / "cut.png").write_bytes(png[: len(png) // 3])
    return src


def test_map_batches_resizes_ragged_batches(local_ray):
    rng = np.random.default_rng(4)
    images = [rng.integers(0, 256, size=(20 + 7 * i, 30 + 3 * i, 3), dtype=np.uint8) for i in range(6)]
    ds = ray.data.from_items([{"image": a, "i": i} for i, a in enumerate(images)])
    out = ds.map_batches(nr.NyquistResize, fn_constructor_kwargs={"width": 16}, concurrency=1, batch_size=4)
    rows = sorted(out.take_all(), key=lambda r: r["i"])
    assert len(rows) == len(images)
    for row, a in zip(rows, images):
        assert np.array_equal(row["image"], nyquist.resize(a, width=16))


def test_the_folder_job_matches_nyquist_batch_and_reports_bad_files(local_ray, mixed, tmp_path, nyquist_bin):
    out = tmp_path / "ray-out"
    seen = []
    summary = nr.resize_images(mixed, out, width=96, concurrency=2, batch_size=3,
                               progress=lambda done, total: seen.append((done, total)))
    files = len([p for p in mixed.rglob("*") if p.is_file()])
    assert [d for d, _ in seen] == list(range(1, files + 1)) and {t for _, t in seen} == {files}, seen
    failed = sorted(Path(p).name for p, _ in summary.failed)
    assert failed == ["broken.jpg", "cut.png"], summary
    for p, e in summary.failed:
        assert Path(p).name in e, e
    want = tmp_path / "batch-out"
    r = subprocess.run([nyquist_bin, "batch", str(mixed), "-o", str(want), "--width", "96"], capture_output=True, text=True)
    assert "broken.jpg" in r.stderr and "cut.png" in r.stderr, r.stderr
    made = sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file() and not p.name.startswith("."))
    expected = sorted(p.relative_to(want) for p in want.rglob("*") if p.is_file() and not p.name.startswith("."))
    assert made == expected and len(made) == summary.done
    for rel in made:
        assert np.array_equal(nyquist.imread(out / rel), nyquist.imread(want / rel)), rel
    # A rerun finds everything done.
    again = nr.resize_images(mixed, out, width=96, concurrency=2)
    assert again.done == 0 and again.skipped == summary.done and len(again.failed) == 2


def test_a_worker_killed_mid_run_leaves_every_output_whole(local_ray, mixed, tmp_path):
    out = tmp_path / "killed"
    marker = tmp_path / "died"
    summary = nr.resize_images(
        mixed, out, width=64, concurrency=1, batch_size=2, _worker_env={"NYQUIST_RAY_DIE_AFTER": f"1:{marker}"}
    )
    assert marker.exists(), "the worker was meant to die once"
    files = [p for p in out.rglob("*") if p.is_file() and not p.name.startswith(".")]
    assert not [p for p in files if nr.TMP_SUFFIX in p.name], "temporary files were left"
    good = len([p for p in mixed.rglob("*") if p.is_file()]) - 2
    assert len(files) == good and summary.done + summary.skipped == good, summary
    for p in files:
        nyquist.imread(p)  # whole: decodes
    rerun = nr.resize_images(mixed, out, width=64, concurrency=1)
    assert rerun.done == 0 and rerun.skipped == good


def test_a_file_that_kills_its_worker_every_time_is_reported_and_the_rest_are_done(local_ray, mixed, tmp_path):
    out = tmp_path / "poisoned"
    poison = next(p for p in sorted(mixed.rglob("*.png")) if p.name != "cut.png")
    summary = nr.resize_images(mixed, out, width=32, concurrency=1, batch_size=3,
                               _worker_env={"NYQUIST_RAY_DIE_ON": poison.name})
    failed = {Path(p).name: e for p, e in summary.failed}
    assert sorted(failed) == sorted(["broken.jpg", "cut.png", poison.name]), summary
    assert "the worker died" in failed[poison.name] and str(poison) in failed[poison.name]
    good = len([p for p in mixed.rglob("*") if p.is_file()]) - 3
    files = [p for p in out.rglob("*") if p.is_file() and not p.name.startswith(".")]
    assert len(files) == good == summary.done + summary.skipped, summary
    assert not [p for p in files if nr.TMP_SUFFIX in p.name]


def test_bad_options_fail_at_once_without_starting_ray(tmp_path, mixed, monkeypatch):
    def started(*args, **kwargs):
        raise AssertionError("Ray was started")

    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", started)
    with pytest.raises(ValueError, match="give the output size"):
        nr.resize_images(mixed, tmp_path / "o")
    with pytest.raises(ValueError, match="filter"):
        nr.resize_images(mixed, tmp_path / "o", width=8, filter="nope")
    with pytest.raises(TypeError, match="colour"):
        nr.resize_images(mixed, tmp_path / "o", width=8, colour="red")
    with pytest.raises(ValueError, match="batch_size"):
        nr.resize_images(mixed, tmp_path / "o", width=8, batch_size=0)


def test_hidden_files_and_an_output_folder_inside_the_input_are_left_out(local_ray, tmp_path, photos):
    src = tmp_path / "in"
    (src / ".cache").mkdir(parents=True)
    shutil.copy(photos[0], src / photos[0].name)
    shutil.copy(photos[0], src / ".cache" / photos[0].name)
    shutil.copy(photos[0], src / ".hidden.png")
    first = nr.resize_images(src, src / "thumbs", width=32)
    again = nr.resize_images(src, src / "thumbs", width=32)
    assert (first.done, again.done, again.skipped) == (1, 0, 1), (first, again)
    assert [p.name for p in (src / "thumbs").rglob("*") if p.is_file() and not p.name.startswith(".")] == [photos[0].name]


def test_the_command_line_module_runs_and_says_what_it_did(mixed, tmp_path):
    out = tmp_path / "cli-out"
    r = subprocess.run(
        [sys.executable, "-m", "nyquist.ray", str(mixed), str(out), "--width", "48", "--concurrency", "1"],
        capture_output=True, text=True, timeout=600,
    )
    assert r.returncode == 1, r.stderr  # the two corrupt files
    assert "resized" in r.stdout and "broken.jpg" in r.stdout, r.stdout
    r = subprocess.run([sys.executable, "-m", "nyquist.ray", str(tmp_path / "nowhere"), str(out), "--width", "48"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 2 and "no such file or folder" in r.stderr, r.stderr


def test_an_interrupted_command_keeps_its_finished_outputs_and_a_rerun_completes(tmp_path, photos):
    src = tmp_path / "many"
    src.mkdir()
    for k in range(60):
        for p in photos:
            shutil.copy(p, src / f"{p.stem}-{k}{p.suffix}")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "nyquist.ray", str(src), str(out), "--width", "48", "--concurrency", "1",
           "--batch-size", "4"]
    # SIGINT at its default in the child: a shell without job control (CI's
    # background `make test`) starts its jobs ignoring it, and Python keeps
    # an ignored SIGINT ignored.
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 300
    # An output, not the manifest (which the workers open as they start).
    while not (out.exists() and any(not p.name.startswith(".") and nr.TMP_SUFFIX not in p.name for p in out.iterdir())):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    stdout, err = proc.communicate(timeout=300)
    total = len(list(src.iterdir()))
    made = [p for p in out.iterdir() if nr.TMP_SUFFIX not in p.name and not p.name.startswith(".")]
    assert proc.returncode == 130 and "interrupted" in err, (proc.returncode, err, stdout)
    assert 0 < len(made) < total, len(made)
    for p in made:
        nyquist.imread(p)  # whole
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert f"{total - len(made)} resized, {len(made)} skipped" in r.stdout, r.stdout
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == sorted(p.name for p in src.iterdir())


def test_reruns_use_batchs_manifest_and_redo_what_other_options_change(local_ray, mixed, tmp_path, nyquist_bin):
    out = tmp_path / "shared"
    r = subprocess.run([nyquist_bin, "batch", str(mixed), "-o", str(out), "--width", "40"], capture_output=True, text=True)
    assert r.returncode == 1, r.stderr  # the two corrupt files
    good = len([p for p in mixed.rglob("*") if p.is_file()]) - 2
    same = nr.resize_images(mixed, out, width=40, concurrency=1)
    assert (same.done, same.skipped) == (0, good), same
    other = nr.resize_images(mixed, out, width=24, concurrency=1)
    assert (other.done, other.skipped) == (good, 0), other
    r = subprocess.run([nyquist_bin, "batch", str(mixed), "-o", str(out), "--width", "24"], capture_output=True, text=True)
    assert f"0 done, {good} skipped, 2 failed" in r.stderr, r.stderr
    again = nr.resize_images(mixed, out, width=24, filter="lanczos", concurrency=1)
    assert again.done == good, "the filter is part of the key"


def test_a_file_no_batch_wrote_is_refused_unless_overwrite(local_ray, tmp_path, photos):
    src = tmp_path / "in"
    src.mkdir()
    shutil.copy(photos[0], src / photos[0].name)
    out = tmp_path / "out"
    out.mkdir()
    mine = out / photos[0].name
    mine.write_bytes(b"not ours")
    refused = nr.resize_images(src, out, width=16)
    assert refused.done == 0 and "not written by a batch" in refused.failed[0][1], refused
    assert mine.read_bytes() == b"not ours"
    forced = nr.resize_images(src, out, width=16, overwrite=True)
    assert forced.done == 1 and nyquist.imread(mine).shape[1] == 16


def test_the_command_line_module_takes_batchs_options_and_writes_its_files(mixed, tmp_path, nyquist_bin):
    flags = ["--fit", "40x30", "--filter", "lanczos", "--lobes", "2", "--edge", "reflect", "--light", "srgb",
             "--format", "png", "--shift=-0.25,0.5"]
    out, want = tmp_path / "ray", tmp_path / "batch"
    dry = subprocess.run([sys.executable, "-m", "nyquist.ray", str(mixed), str(out), *flags, "--dry-run"],
                         capture_output=True, text=True, timeout=600)
    assert dry.returncode == 0 and "would write" in dry.stdout and not out.exists(), dry.stderr
    r = subprocess.run([sys.executable, "-m", "nyquist.ray", str(mixed), str(out), *flags, "--concurrency", "1"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 1, r.stderr  # the two corrupt files
    subprocess.run([nyquist_bin, "batch", str(mixed), "-o", str(want), *flags], capture_output=True, text=True)
    made = sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file() and not p.name.startswith("."))
    assert made and made == sorted(p.relative_to(want) for p in want.rglob("*") if p.is_file() and not p.name.startswith("."))
    for rel in made:
        assert (out / rel).read_bytes() == (want / rel).read_bytes(), rel
    bad = subprocess.run([sys.executable, "-m", "nyquist.ray", str(mixed), str(out), "--fit", "4y4"],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "--fit expects WxH or N" in bad.stderr, bad.stderr
