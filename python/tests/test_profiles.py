"""Colour profiles read back through Little CMS (Pillow's ImageCms): a
wide-gamut file keeps its space and profile, or converts to sRGB as Little
CMS converts it."""

import io
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageCms

import nyquist

ROOT = Path(__file__).resolve().parents[2]
PROFILES = ROOT / "tests" / "data" / "profiles"
WIDE = ["adobe-rgb.icc", "prophoto.icc", "display-p3.icc"]
SRGB = ImageCms.createProfile("sRGB")
RELATIVE = ImageCms.Intent.RELATIVE_COLORIMETRIC


def card() -> Image.Image:
    """A 96x64 sRGB card: saturated blocks, ramps and one-pixel stripes."""
    y, x = np.mgrid[0:64, 0:96]
    img = np.zeros((64, 96, 3), np.uint8)
    blocks = np.array([[230, 20, 20], [20, 200, 40], [30, 40, 220], [240, 220, 30], [200, 30, 200], [20, 210, 220]])
    img[:21] = blocks[(x[:21] // 16) % 6]
    img[21:42, :, 0] = (x[21:42] * 2.6).astype(np.uint8)
    img[21:42, :, 1] = 255 - (x[21:42] * 2.6).astype(np.uint8)
    img[21:42, :, 2] = (y[21:42] * 4).astype(np.uint8)
    stripes = np.where(x[42:] % 2 == 0, 250, 5).astype(np.uint8)
    img[42:] = np.stack([stripes, stripes // 2 + 60, 255 - stripes], -1)
    return Image.fromarray(img)


def in_space(img: Image.Image, icc: bytes) -> Image.Image:
    """The sRGB image converted by Little CMS into the profile's space."""
    dst = ImageCms.ImageCmsProfile(io.BytesIO(icc))
    return ImageCms.profileToProfile(img, SRGB, dst, renderingIntent=RELATIVE)


def to_srgb(img: Image.Image, icc: bytes) -> np.ndarray:
    src = ImageCms.ImageCmsProfile(io.BytesIO(icc))
    return np.asarray(ImageCms.profileToProfile(img.convert("RGB"), src, SRGB, renderingIntent=RELATIVE), np.int32)


@pytest.mark.parametrize("name", WIDE)
@pytest.mark.parametrize("ext", ["png", "jpg", "tif", "webp"])
def test_a_wide_gamut_file_shows_the_srgb_originals_colours_in_both_profile_modes(tmp_path, name, ext):
    icc = (PROFILES / name).read_bytes()
    save = {"quality": 100, "subsampling": 0} if ext == "jpg" else {"lossless": True} if ext == "webp" else {}
    # The encoders at their most faithful, so that only colour is compared.
    enc = {"quality": 100} if ext == "jpg" else {"lossless": True} if ext == "webp" else {}
    original, tagged = tmp_path / f"srgb.{ext}", tmp_path / f"tagged.{ext}"
    card().save(original, **save)
    in_space(card(), icc).save(tagged, icc_profile=icc, **save)
    reference = tmp_path / f"reference.{ext}"
    nyquist.resize_file(original, reference, width=40, backend="cpu", **enc)
    want = np.asarray(Image.open(reference).convert("RGB"), np.int32)

    kept = tmp_path / f"kept.{ext}"
    nyquist.resize_file(tagged, kept, width=40, backend="cpu", **enc)
    out = Image.open(kept)
    assert out.info.get("icc_profile") == icc, "the profile is carried"
    err = np.abs(to_srgb(out, icc) - want).mean()
    assert err <= 2.0, f"keep: mean error {err:.2f} LSB as Little CMS shows it"

    web = tmp_path / f"web.{ext}"
    nyquist.resize_file(tagged, web, width=40, backend="cpu", profile="srgb", **enc)
    out = Image.open(web)
    assert not out.info.get("icc_profile"), "sRGB is written untagged"
    err = np.abs(np.asarray(out.convert("RGB"), np.int32) - want).mean()
    assert err <= 2.0, f"srgb: mean error {err:.2f} LSB"


@pytest.mark.parametrize("name", WIDE)
def test_profile_srgb_converts_as_little_cms_does(tmp_path, name):
    icc = (PROFILES / name).read_bytes()
    tagged = tmp_path / "tagged.png"
    in_space(card(), icc).save(tagged, icc_profile=icc)
    out = tmp_path / "out.png"
    # Scale 1 copies the pixels: only the conversion is left to compare.
    nyquist.resize_file(tagged, out, scale=1.0, profile="srgb", backend="cpu")
    ours = np.asarray(Image.open(out).convert("RGB"), np.int32)
    lcms = to_srgb(Image.open(tagged), icc)
    # Little CMS's 8-bit transform runs through an optimised 16-bit table:
    # it rounds apart from nyquist's f64 curves by one step, rarely two.
    diff = np.abs(ours - lcms)
    assert diff.max() <= 2 and diff.mean() <= 0.15 and (diff > 1).mean() <= 0.005


def test_a_grey_profile_linearises_by_its_own_gamma(tmp_path):
    icc = (PROFILES / "grey-gamma-1.8.icc").read_bytes()
    path = tmp_path / "grey.png"
    Image.fromarray(np.array([[0, 255]], np.uint8)).save(path, icc_profile=icc)
    out = tmp_path / "out.png"
    nyquist.resize_file(path, out, size=(1, 1), filter="box", backend="cpu")
    result = Image.open(out)
    assert result.getpixel((0, 0)) == round(255 * 0.5 ** (1 / 1.8))
    assert result.info.get("icc_profile") == icc


def test_a_bad_profile_keyword_names_the_choices(tmp_path):
    path = tmp_path / "in.png"
    card().save(path)
    with pytest.raises(ValueError, match="profile must be 'keep' or 'srgb'"):
        nyquist.resize_file(path, tmp_path / "out.png", width=10, profile="p3")


def test_a_broken_profile_warns_and_reads_as_srgb(tmp_path):
    path = tmp_path / "broken.png"
    card().save(path, icc_profile=b"not a profile")
    with pytest.warns(UserWarning, match="broken.png: its ICC profile is unreadable"):
        nyquist.resize_file(path, tmp_path / "out.png", width=10, backend="cpu")


CMYK_PROFILE = Path("/usr/share/color/icc/ghostscript/default_cmyk.icc")


def cmyk_jpeg(path, icc):
    """A CMYK photo card: ramps of each ink and of black, saved by Pillow,
    which writes Adobe's inverted samples and APP14 marker."""
    y, x = np.mgrid[0:48, 0:64]
    cmyk = np.stack([x * 4, y * 5, (x + y) * 2, np.where(y > 36, x * 3, 0)], -1).clip(0, 255).astype(np.uint8)
    Image.fromarray(cmyk, "CMYK").save(path, quality=95, icc_profile=icc)
    assert b"Adobe" in path.read_bytes()[:400], "the file is Adobe-style (inverted samples)"


def test_a_cmyk_jpeg_converts_through_its_profile_as_little_cms_does(tmp_path):
    assert CMYK_PROFILE.exists(), "make test installs libgs-common (ghostscript's CMYK profile)"
    icc = CMYK_PROFILE.read_bytes()
    src = tmp_path / "cmyk.jpg"
    cmyk_jpeg(src, icc)
    out = tmp_path / "out.png"
    # Scale 1 copies the pixels: only the conversion is left to compare.
    with pytest.warns(UserWarning, match=r"CMYK converted to sRGB through its profile \(Artifex"):
        nyquist.resize_file(src, out, scale=1.0, backend="cpu")
    ours = np.asarray(Image.open(out).convert("RGB"), np.int32)
    lcms = np.asarray(
        ImageCms.profileToProfile(
            Image.open(src),
            ImageCms.ImageCmsProfile(io.BytesIO(icc)),
            ImageCms.createProfile("sRGB"),
            renderingIntent=ImageCms.Intent.RELATIVE_COLORIMETRIC,
            outputMode="RGB",
        ),
        np.int32,
    )
    diff = np.abs(ours - lcms)
    print(f"MEASURED CMYK through its profile against Little CMS: mean {diff.mean():.3f}, max {diff.max()} LSB")
    # moxcms and Little CMS interpolate the profile's tables apart: 0.40
    # LSB mean, 2 at most, measured.
    assert diff.mean() <= 0.8 and diff.max() <= 3, (diff.mean(), diff.max())
    # Without the profile, the inks convert naively: far from it.
    naive = tmp_path / "naive.jpg"
    Image.open(src).save(naive, quality=95)
    nyquist.resize_file(naive, tmp_path / "naive.png", scale=1.0, backend="cpu")
    far = np.abs(np.asarray(Image.open(tmp_path / "naive.png").convert("RGB"), np.int32) - lcms).mean()
    assert far > 3 * max(diff.mean(), 1.0), far


def test_a_cmyk_jpeg_with_a_broken_profile_warns_and_converts_without_it(tmp_path):
    broken = bytearray(CMYK_PROFILE.read_bytes()[:200])
    broken[128:] = b"\xff" * 72  # the tag table is garbage
    src = tmp_path / "broken-cmyk.jpg"
    cmyk_jpeg(src, bytes(broken))
    with pytest.warns(UserWarning, match="broken-cmyk.jpg: its ICC profile is unreadable.*; converted without it"):
        nyquist.resize_file(src, tmp_path / "out.png", width=32, backend="cpu")
