"""Data that is not a photo: numbers filtered as they are stored."""

import numpy as np
import pytest

import nyquist


def test_a_depth_map_keeps_its_numbers_in_stored_light():
    depth = np.array([[10000, 50000] * 4] * 4, np.uint16)
    out = nyquist.resize(depth, size=(4, 4), filter="box", light="stored", backend="cpu")
    assert (out == 30000).all(), out
    # The default decodes the numbers as sRGB first, which a depth map is not.
    linear = nyquist.resize(depth, size=(4, 4), filter="box", backend="cpu")
    assert abs(int(linear[0, 0]) - 30000) > 1000
    # "srgb" is the old spelling of the same thing.
    old = nyquist.resize(depth, size=(4, 4), filter="box", light="srgb", backend="cpu")
    assert (old == out).all()


def test_a_bad_light_names_the_choices():
    with pytest.raises(ValueError, match="light must be linear or stored"):
        nyquist.resize(np.zeros((4, 4), np.uint8), width=2, light="log")


def test_nearest_keeps_only_the_labels_of_a_mask():
    y, x = np.mgrid[0:61, 0:97]
    mask = np.choose((x * 7 + y * 3) // 5 % 3, [10, 30, 200]).astype(np.uint8)
    for size in [(31, 20), (9, 7), (200, 133)]:
        for name in ["nearest", "point"]:
            out = nyquist.resize(mask, size=size, filter=name)
            assert set(np.unique(out)) <= {10, 30, 200}, (size, name)
    # The box averages them when it shrinks.
    box = nyquist.resize(mask, size=(31, 20), filter="box", light="stored")
    assert not set(np.unique(box)) <= {10, 30, 200}


def test_alpha_none_filters_every_channel_alone():
    rng = np.random.default_rng(3)
    bands = rng.integers(0, 256, (40, 50, 4), dtype=np.uint8)
    bands[::3, :, 3] = 0  # zeros in the fourth band, which is no coverage
    kw = dict(size=(20, 16), filter="catmull-rom", light="stored", backend="cpu")
    out = nyquist.resize(bands, alpha="none", **kw)
    for k in range(4):
        alone = nyquist.resize(np.ascontiguousarray(bands[..., k]), **kw)
        assert (out[..., k] == alone).all(), f"band {k}"
    assert not (nyquist.resize(bands, **kw) == out).all(), "premultiplied, the bands mix"
    with pytest.raises(ValueError, match="alpha must be 'premultiply' or 'none'"):
        nyquist.resize(bands, width=10, alpha="straight")


def test_an_encoder_keyword_the_format_ignores_warns(tmp_path):
    src = tmp_path / "in.png"
    nyquist_img = np.zeros((20, 30, 3), np.uint8)
    from PIL import Image

    Image.fromarray(nyquist_img).save(src)
    with pytest.warns(UserWarning, match="PNG ignores quality="):
        nyquist.resize_file(src, tmp_path / "out.png", width=10, quality=80)
    lossy, lossless = tmp_path / "a.webp", tmp_path / "b.webp"
    nyquist.resize_file(src, lossy, width=10, quality=80)
    nyquist.resize_file(src, lossless, width=10, lossless=True)
    assert Image.open(lossy).size == Image.open(lossless).size == (10, 7)


def test_constant_floats_come_back_exactly_as_in_pillows_own_tests():
    # Pillow's test_image_resample: constant F images 512x9 -> 9x512 with
    # Lanczos 3 come back unchanged, up to f32's near-largest value.
    for backend in ("cpu", "gpu"):
        for value in (3.40282306e38, 1.0, 1.175494e-38, 1.192093e-7, -3.40282306e38):
            img = np.full((9, 512), value, np.float32)
            out = nyquist.resize(img, size=(9, 512), filter="lanczos3", backend=backend)
            assert out.shape == (512, 9) and out.dtype == np.float32
            assert (out == np.float32(value)).all(), (backend, value, out.min(), out.max())


def test_floats_near_the_limit_come_back_finite():
    rng = np.random.default_rng(3)
    img = (rng.uniform(-1, 1, (30, 40, 3)) * np.finfo(np.float32).max).astype(np.float32)
    img[:, ::5] = np.finfo(np.float32).max
    for backend in ("cpu", "gpu"):
        for name in ("lanczos3", "catmull-rom", "sinc"):
            out = nyquist.resize(img, size=(17, 13), filter=name, backend=backend)
            assert np.isfinite(out).all(), (backend, name)
