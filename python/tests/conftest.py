"""Shared fixtures: the CLI binary the API is checked against, and the
bundled photos."""

import os
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ASSETS = ROOT / "assets"


@pytest.fixture(scope="session")
def nyquist_bin() -> str:
    """The `nyquist` binary of this checkout (NYQUIST_BIN, or cargo's)."""
    given = os.environ.get("NYQUIST_BIN")
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for p in [given, target / "debug" / "nyquist", target / "release" / "nyquist"]:
        if p and Path(p).is_file():
            return str(p)
    found = shutil.which("nyquist")
    if found:
        return found
    pytest.fail("no nyquist binary: build it (make build) or set NYQUIST_BIN")


@pytest.fixture(scope="session")
def photos() -> list:
    """The bundled photos (PNG and JPEG)."""
    return sorted(p for p in ASSETS.iterdir() if p.suffix in (".png", ".jpg"))
