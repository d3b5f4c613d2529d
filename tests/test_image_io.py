"""Fit targets as users have them (fitting.load_image, load_stack) and the synthetic camera
that makes targets the fit's own model did not (fitting.degrade)."""

import pathlib
import re
import struct
import zlib

import colour
import jax.numpy as jnp
import numpy as np
import pytest
import tifffile
from PIL import Image

import fitting

RNG = np.random.default_rng(20240607)
H, W = 12, 16
LSB8 = 0.5 / 255  # half an 8-bit step
F32 = 2e-7  # float32 rounding of values in [0, 1]


def _u8(shape=(H, W, 3)):
    return RNG.integers(0, 256, shape).astype(np.uint8)


def _u16(shape=(H, W, 3)):
    return RNG.integers(0, 65536, shape).astype(np.uint16)


def _srgb_decode(v):
    return colour.cctf_decoding(np.asarray(v, dtype=float), function="sRGB")


def _write_png16(path, a):
    """A 16-bit PNG written by hand (Pillow cannot write 16-bit RGB), rows cycling through
    all five PNG filters so that the reader's unfiltering is exercised."""
    a = np.asarray(a, dtype=">u2")
    h, w = a.shape[:2]
    c = 1 if a.ndim == 2 else a.shape[2]
    rows = a.reshape(h, w * c).view(np.uint8).reshape(h, -1).astype(np.int64)
    bpp = 2 * c
    data = []
    for i in range(h):
        x = rows[i]
        up = rows[i - 1] if i else np.zeros_like(x)
        left = np.concatenate([np.zeros(bpp, np.int64), x[:-bpp]])
        upleft = np.concatenate([np.zeros(bpp, np.int64), up[:-bpp]])
        kind = i % 5
        if kind == 0:
            pred = 0
        elif kind == 1:
            pred = left
        elif kind == 2:
            pred = up
        elif kind == 3:
            pred = (left + up) // 2
        else:
            p = left + up - upleft
            pa, pb, pc = abs(p - left), abs(p - up), abs(p - upleft)
            pred = np.where((pa <= pb) & (pa <= pc), left, np.where(pb <= pc, up, upleft))
        data.append(bytes([kind]) + ((x - pred) % 256).astype(np.uint8).tobytes())

    def chunk(tag, body):
        crc = struct.pack(">I", zlib.crc32(tag + body))
        return struct.pack(">I", len(body)) + tag + body + crc

    colour_type = {1: 0, 2: 4, 3: 2, 4: 6}[c]
    ihdr = struct.pack(">IIBBBBB", w, h, 16, colour_type, 0, 0, 0)
    pathlib.Path(path).write_bytes(
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(b"".join(data))) + chunk(b"IEND", b"")
    )


def _smooth(h=48, w=64):
    """A smooth colour image in (0.05, 0.95): gradients and a blob."""
    y, x = np.mgrid[0:h, 0:w] / np.array([h, w])[:, None, None]
    blob = np.exp(-((x - 0.6) ** 2 + (y - 0.4) ** 2) / 0.05)
    img = np.stack([0.2 + 0.6 * x, 0.3 + 0.5 * blob, 0.8 - 0.6 * y], axis=-1)
    return img


# --------------------------------------------------------------------------- reading files


def test_png_8bit_rgb_round_trip(tmp_path):
    a = _u8()
    Image.fromarray(a).save(tmp_path / "a.png")
    raw = fitting.load_image(tmp_path / "a.png", linear=True)  # a pathlib.Path
    assert raw.dtype == np.float32 and raw.shape == (H, W, 3)
    np.testing.assert_allclose(raw, a / 255, atol=F32)
    lin = fitting.load_image(str(tmp_path / "a.png"))  # a str, sRGB decoded
    np.testing.assert_allclose(lin, _srgb_decode(a / 255), atol=F32)


def test_png_16bit_grey_round_trip(tmp_path):
    a = _u16((H, W))
    Image.fromarray(a).save(tmp_path / "g.png")  # Pillow writes uint16 as I;16
    out = fitting.load_image(tmp_path / "g.png", linear=True)
    assert out.shape == (H, W, 3)
    for k in range(3):
        np.testing.assert_allclose(out[..., k], a / 65535, atol=F32)


@pytest.mark.parametrize("channels", [3, 4, 2], ids=["rgb", "rgba", "grey_alpha"])
def test_png_16bit_colour_keeps_all_16_bits(tmp_path, channels):
    a = _u16((H, W, channels))
    _write_png16(tmp_path / "c.png", a)
    out = fitting.load_image(tmp_path / "c.png", linear=True)
    want = a[..., :3] if channels >= 3 else np.repeat(a[..., :1], 3, axis=-1)
    np.testing.assert_allclose(out, want / 65535, atol=F32)  # not just the high byte


def test_png_16bit_falls_back_to_8_bits_with_a_warning(tmp_path, monkeypatch):
    """Where the 16-bit decode (which leans on Pillow's internals) fails, the PNG is read
    at Pillow's 8 bits, and the reader says so."""
    from fitting.core import _image

    def broken(*args):
        raise RuntimeError("no")

    monkeypatch.setattr(_image, "_png16", broken)
    a = _u16()
    _write_png16(tmp_path / "c.png", a)
    with pytest.warns(UserWarning, match="8 bits"):
        out = fitting.load_image(tmp_path / "c.png", linear=True)
    np.testing.assert_allclose(out, (a >> 8) / 255, atol=F32)


def test_multiframe_png_frames(tmp_path):
    frames = [_u8(), _u8()]
    Image.fromarray(frames[0]).save(tmp_path / "a.png", save_all=True,
                                    append_images=[Image.fromarray(frames[1])])
    first = fitting.load_image(tmp_path / "a.png", linear=True)  # other formats: frame 0
    np.testing.assert_allclose(first, frames[0] / 255, atol=F32)
    np.testing.assert_allclose(fitting.load_image(tmp_path / "a.png", page=1, linear=True),
                               frames[1] / 255, atol=F32)
    np.testing.assert_allclose(fitting.load_stack(tmp_path / "a.png", linear=True),
                               np.stack(frames) / 255, atol=F32)


def test_png_rgba_drops_alpha_and_grey_is_replicated(tmp_path):
    a = _u8((H, W, 4))
    Image.fromarray(a).save(tmp_path / "a.png")
    np.testing.assert_allclose(
        fitting.load_image(tmp_path / "a.png", linear=True), a[..., :3] / 255, atol=F32
    )
    g = _u8((H, W))
    Image.fromarray(g).save(tmp_path / "g.png")
    out = fitting.load_image(tmp_path / "g.png", linear=True)
    np.testing.assert_allclose(out, np.repeat(g[..., None], 3, -1) / 255, atol=F32)
    # a palette image reads as its colours
    Image.fromarray(a[..., :3]).quantize(16).save(tmp_path / "p.png")
    pal = fitting.load_image(tmp_path / "p.png", linear=True)
    assert pal.shape == (H, W, 3) and np.abs(pal - a[..., :3] / 255).mean() < 0.15


def test_jpeg_round_trip(tmp_path):
    a = np.round(_smooth() * 255).astype(np.uint8)
    Image.fromarray(a).save(tmp_path / "a.jpg", quality=95)
    out = fitting.load_image(tmp_path / "a.jpg", linear=True)
    assert out.shape == a.shape and out.dtype == np.float32
    assert np.abs(out - a / 255).max() < 0.04
    assert np.abs(out - a / 255).mean() < 0.005


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
def test_tiff_round_trip(tmp_path, dtype):
    a = _u8() if dtype == np.uint8 else _u16()
    scale = np.iinfo(dtype).max
    tifffile.imwrite(tmp_path / "a.tif", a, photometric="rgb")
    np.testing.assert_allclose(fitting.load_image(tmp_path / "a.tif", linear=True), a / scale,
                               atol=F32)
    # planar (samples-first) storage and grey read the same way
    tifffile.imwrite(tmp_path / "p.tif", np.moveaxis(a, -1, 0), photometric="rgb",
                     planarconfig="separate")
    np.testing.assert_allclose(fitting.load_image(tmp_path / "p.tif", linear=True), a / scale,
                               atol=F32)
    tifffile.imwrite(tmp_path / "g.tif", a[..., 1], photometric="minisblack")
    g = fitting.load_image(tmp_path / "g.tif")
    np.testing.assert_allclose(g[..., 2], _srgb_decode(a[..., 1] / scale), atol=F32)


def test_tiff_float_palette_and_min_is_white(tmp_path):
    f = RNG.random((H, W, 3)).astype(np.float32)
    tifffile.imwrite(tmp_path / "f.tif", f, photometric="rgb")
    np.testing.assert_allclose(fitting.load_image(tmp_path / "f.tif", linear=True), f)
    g = _u8((H, W))
    tifffile.imwrite(tmp_path / "w.tif", g, photometric="miniswhite")
    out = fitting.load_image(tmp_path / "w.tif", linear=True)
    np.testing.assert_allclose(out[..., 0], (255 - g) / 255, atol=F32)
    cmap = _u16((3, 256))
    tifffile.imwrite(tmp_path / "p.tif", g, photometric="palette", colormap=cmap)
    out = fitting.load_image(tmp_path / "p.tif", linear=True)
    np.testing.assert_allclose(out, np.moveaxis(cmap[:, g], 0, -1) / 65535, atol=F32)


def test_multipage_tiff_pages_and_stack(tmp_path):
    pages = _u16((3, H, W, 3))
    tifffile.imwrite(tmp_path / "s.tif", pages, photometric="rgb")
    for k in range(3):
        np.testing.assert_allclose(
            fitting.load_image(tmp_path / "s.tif", page=k, linear=True), pages[k] / 65535,
            atol=F32,
        )
    with pytest.raises(ValueError, match=r"page.*3 pages|3 pages.*page"):
        fitting.load_image(tmp_path / "s.tif")  # which page? the reader does not guess
    with pytest.raises(ValueError, match="page=3 is out of range"):
        fitting.load_image(tmp_path / "s.tif", page=3)
    stack = fitting.load_stack(tmp_path / "s.tif", linear=True)
    assert stack.shape == (3, H, W, 3) and stack.dtype == np.float32
    np.testing.assert_allclose(stack, pages / 65535, atol=F32)


def test_load_stack_from_lists_and_arrays(tmp_path):
    a, b = _u8(), _u8()
    Image.fromarray(a).save(tmp_path / "a.png")
    stack = fitting.load_stack([tmp_path / "a.png", b, jnp.asarray(b[..., 0])], linear=True)
    assert stack.shape == (3, H, W, 3)
    np.testing.assert_allclose(stack[0], a / 255, atol=F32)
    np.testing.assert_allclose(stack[1], b / 255, atol=F32)
    np.testing.assert_allclose(stack[2, ..., 1], b[..., 0] / 255, atol=F32)
    four = np.stack([a, b]) / 255.0
    np.testing.assert_allclose(fitting.load_stack(four, linear=True), four, atol=F32)
    # a black frame (a grain at extinction) is a valid member of a stack
    dark = fitting.load_stack([np.zeros((H, W)), b], linear=True)
    assert np.all(dark[0] == 0)


# --------------------------------------------------------------------------- values


def test_srgb_decoding_reference_values():
    """0.5 encoded is 0.214041 linear (IEC 61966-2-1); 0.04045 is the breakpoint, below
    which the curve is linear (/ 12.92)."""
    v = np.array([[0.0, 0.5, 0.04045, 0.02, 1.0]])
    out = fitting.load_image(v)
    np.testing.assert_allclose(out[0, :, 0], [0.0, 0.21404114, 0.0031308, 0.02 / 12.92, 1.0],
                               rtol=1e-6, atol=1e-8)
    code = np.array([[0, 128, 255]], dtype=np.uint8)
    want = ((128 / 255 + 0.055) / 1.055) ** 2.4
    assert fitting.load_image(code)[0, 1, 0] == pytest.approx(want, rel=1e-6)


def test_arrays_follow_the_same_rules():
    f = RNG.random((H, W, 3))
    np.testing.assert_allclose(fitting.load_image(f, linear=True), f, atol=F32)  # unchanged
    np.testing.assert_allclose(fitting.load_image(jnp.asarray(f)), _srgb_decode(f), atol=F32)
    rgba = np.concatenate([f, np.ones((H, W, 1))], axis=-1)
    np.testing.assert_allclose(fitting.load_image(rgba, linear=True), f, atol=F32)
    grey = fitting.load_image(f[..., 0], linear=True)
    assert grey.shape == (H, W, 3) and np.all(grey[..., 0] == grey[..., 2])
    u16 = _u16()
    np.testing.assert_allclose(fitting.load_image(u16, linear=True), u16 / 65535, atol=F32)
    # a uniform colour (a plate's interference colour) is a valid target
    uniform = np.broadcast_to(np.array([0.2, 0.5, 0.3]), (H, W, 3))
    assert fitting.load_image(uniform).shape == (H, W, 3)
    out = fitting.load_image(f)
    assert out.flags.c_contiguous and not np.shares_memory(out, f)


# --------------------------------------------------------------------------- bad inputs


def _bad_cases(tmp_path):
    (tmp_path / "junk.png").write_bytes(b"not an image at all")
    (tmp_path / "junk.tif").write_bytes(b"II*\x00" + b"\xff" * 12)
    ok = RNG.random((H, W, 3))
    return [
        (tmp_path / "missing.png", {}, "missing.png"),
        (tmp_path / "junk.png", {}, "junk.png"),
        (tmp_path / "junk.tif", {}, "junk.tif"),
        (tmp_path, {}, "directory"),
        (np.zeros((H, W, 2)), {}, r"\(H, W, 3\)"),
        (np.zeros((3, H, W)) + ok[..., 0], {}, "channels first"),
        (np.zeros((2, H, W, 3)), {}, "load_stack"),
        (np.zeros((H,)), {}, "shape"),
        (np.zeros((0, W, 3)), {}, "empty"),
        (np.full((H, W, 3), 0.5), {}, "constant"),
        (np.zeros((H, W), np.uint8), {}, "constant"),
        (np.where(ok > 0.5, np.nan, ok), {}, "NaN"),
        (np.where(ok > 0.5, np.inf, ok), {}, "inf"),
        (ok * 1.5, {}, r"\[0, 1\]"),
        (ok - 0.1, {}, r"\[0, 1\]"),
        (np.arange(-5, 7, dtype=np.int16).reshape(3, 4), {}, "negative"),
        (np.array([["a", "b"]]), {}, "numeric"),
    ]


def test_bad_inputs_raise_value_errors_naming_the_argument(tmp_path):
    for arg, kw, what in _bad_cases(tmp_path):
        with pytest.raises(ValueError, match="path_or_array") as info:
            fitting.load_image(arg, **kw)
        msg = str(info.value)
        assert re.search(what, msg), (what, msg)
        if isinstance(arg, pathlib.Path):
            assert str(arg) in msg  # says which file


def test_bad_page_and_linear_arguments(tmp_path):
    f = RNG.random((H, W, 3))
    Image.fromarray(_u8()).save(tmp_path / "a.png")
    with pytest.raises(ValueError, match="page applies to files only"):
        fitting.load_image(f, page=0)
    with pytest.raises(ValueError, match="page=1 is out of range"):
        fitting.load_image(tmp_path / "a.png", page=1)
    with pytest.raises(ValueError, match="page must be"):
        fitting.load_image(tmp_path / "a.png", page="0")
    with pytest.raises(ValueError, match="linear must be"):
        fitting.load_image(f, linear="yes")


def test_bad_stacks_raise_value_errors_naming_the_argument(tmp_path):
    a = RNG.random((H, W, 3))
    tifffile.imwrite(tmp_path / "s.tif", _u8((2, H, W, 3)), photometric="rgb")
    cases = [
        ([], "empty list"),
        (a, "4-D array"),
        ([a, a[:-1]], r"same size.*path_or_arrays\[1\]"),
        ([a, np.full((H, W), np.nan)], r"path_or_arrays\[1\] contains NaN"),
        ([a, tmp_path / "s.tif"], r"path_or_arrays\[1\].*multi-page"),
        ([np.zeros((H, W)), np.zeros((H, W))], "constant"),
        (np.zeros((0, H, W, 3)), "empty"),
    ]
    for arg, what in cases:
        with pytest.raises(ValueError, match="path_or_arrays") as info:
            fitting.load_stack(arg)
        assert re.search(what, str(info.value)), (what, info.value)


# --------------------------------------------------------------------------- degrade


def test_degrade_defaults_are_the_identity_and_gains_multiply():
    img = _smooth()
    out = fitting.degrade(img)
    assert out.dtype == np.float32 and out.shape == img.shape
    np.testing.assert_allclose(out, img, atol=F32)
    gains = (0.5, 1.0, 1.2)
    out = fitting.degrade(img, gains=gains, exposure=0.8, background=0.05)
    np.testing.assert_allclose(out, np.clip(img * np.array(gains) * 0.8 + 0.05, 0, 1), atol=F32)
    # the sensor clips: an over-exposed image saturates at 1
    assert fitting.degrade(img, exposure=10.0).max() == 1.0
    # vignetting: × (1 + v ρ²), ρ from the frame's centre over the half-diagonal, before
    # the background; a 4 × 6 frame's corner pixel centre sits at ρ² = (2.5² + 1.5²)/13
    flat = np.full((4, 6, 3), 0.5)
    out = fitting.degrade(flat, vignetting=-0.3, background=0.01)
    rho2 = (2.5**2 + 1.5**2) / 13.0
    np.testing.assert_allclose(out[0, 0], 0.5 * (1 - 0.3 * rho2) + 0.01, atol=F32)
    np.testing.assert_allclose(out[1, 2], 0.5 * (1 - 0.3 * (0.5**2 + 0.5**2) / 13.0) + 0.01,
                               atol=F32)


def test_degrade_noise_has_the_asked_std_and_is_deterministic():
    flat = np.full((128, 128, 3), 0.5)
    out = fitting.degrade(flat, noise=0.02, seed=3)
    for k in range(3):
        assert out[..., k].std() == pytest.approx(0.02, rel=0.05)
        assert out[..., k].mean() == pytest.approx(0.5, abs=1e-3)
    np.testing.assert_array_equal(out, fitting.degrade(flat, noise=0.02, seed=3))
    assert not np.array_equal(out, fitting.degrade(flat, noise=0.02, seed=4))
    gen = fitting.degrade(flat, noise=0.02, seed=np.random.default_rng(3))
    np.testing.assert_array_equal(out, gen)


def test_degrade_blur_keeps_the_mean_and_lowers_the_variance():
    x = RNG.random((64, 64, 3)) * 0.8 + 0.1
    out = fitting.degrade(x, blur_px=2.0)
    np.testing.assert_allclose(out.mean(axis=(0, 1)), x.mean(axis=(0, 1)), atol=2e-3)
    assert np.all(out.var(axis=(0, 1)) < x.var(axis=(0, 1)) / 10)
    flat = np.full((16, 16, 3), 0.3)
    np.testing.assert_allclose(fitting.degrade(flat, blur_px=5.0), flat, atol=F32)


def test_degrade_shift_moves_a_feature_by_the_asked_amount():
    y, x = np.mgrid[0:64, 0:64].astype(float)
    blob = np.exp(-((y - 30.0) ** 2 + (x - 25.0) ** 2) / (2 * 3.0**2))
    img = np.repeat(blob[..., None], 3, axis=-1)

    def centroid(a):
        w = a[..., 1]
        return np.array([(w * y).sum(), (w * x).sum()]) / w.sum()

    for shift in [(2.3, -1.6), (-4.0, 7.25)]:
        moved = fitting.degrade(img, shift_px=shift)
        np.testing.assert_allclose(centroid(moved) - centroid(img), shift, atol=1e-5)


def test_degrade_jpeg_stays_close_and_gamma_is_a_tone_error():
    img = _smooth()
    out = fitting.degrade(img, jpeg_quality=85)
    err = np.abs(out - img)
    assert err.mean() < 0.01 and np.percentile(err, 99) < 0.04
    assert not np.array_equal(out, fitting.degrade(img, jpeg_quality=20))
    g = fitting.degrade(img, gamma=1.8)
    np.testing.assert_allclose(g, _srgb_decode(img ** (1 / 1.8)), atol=1e-6)
    both = fitting.degrade(img, gamma=1.8, jpeg_quality=90)
    assert np.abs(both - g).mean() < 0.01


def test_degrade_bad_settings_raise_value_errors_naming_the_argument():
    img = _smooth(8, 8)
    cases = {
        "image": [np.zeros((8, 8, 2)), np.full((8, 8, 3), np.nan), np.zeros((0, 8, 3))],
        "gains": [(1.0, 2.0), -1.0, (1.0, np.inf, 1.0), "red"],
        "exposure": [-0.1, np.nan, (1.0, 2.0)],
        "background": [(0.1, 0.2), np.inf],
        "vignetting": [-0.95, np.nan, (0.1, 0.2)],
        "blur_px": [-1.0, np.inf],
        "shift_px": [1.0, (1.0, np.nan), (1, 2, 3)],
        "noise": [-0.01, np.nan],
        "gamma": [0.0, -2.2, "srgb"],
        "jpeg_quality": [0, 101, 85.0, True],
        "seed": ["abc"],
    }
    for name, values in cases.items():
        for v in values:
            kw = {} if name == "image" else {name: v}
            arg = v if name == "image" else img
            with pytest.raises(ValueError, match=name):
                fitting.degrade(arg, **kw)


# --------------------------------------------------------------------------- photographs


@pytest.mark.parametrize("orientation", range(1, 9))
def test_load_image_honours_the_exif_orientation(tmp_path, orientation):
    """A phone's picture taken on its side: turned as Pillow's ImageOps.exif_transpose
    (what a viewer shows) turns it."""
    from PIL import Image, ImageOps

    rng = np.random.default_rng(orientation)
    a = rng.integers(0, 256, (6, 9, 3), dtype=np.uint8)
    im = Image.fromarray(a)
    exif = im.getexif()
    exif[0x0112] = orientation
    path = tmp_path / "phone.jpg"
    im.save(path, exif=exif, quality=100)
    with Image.open(path) as im2:
        want = np.asarray(ImageOps.exif_transpose(im2))
    got = fitting.load_image(path)
    np.testing.assert_array_equal(got, fitting.load_image(want))
    assert got.shape[:2] == ((9, 6) if orientation >= 5 else (6, 9))


def test_load_image_white_level_for_12_bit_data():
    rng = np.random.default_rng(0)
    raw = rng.integers(0, 4096, (8, 8, 3)).astype(np.uint16)
    raw[0, 0] = 4095
    full = fitting.load_image(raw, linear=True, white_level=4095)
    assert full.max() == 1.0
    np.testing.assert_allclose(full, raw / 4095.0, rtol=1e-6)
    np.testing.assert_array_equal(fitting.load_image(raw, linear=True, white_level="auto"),
                                  full)
    with pytest.raises(ValueError, match="white_level"):
        fitting.load_image(raw, white_level=1000)   # below the data: nothing is clipped
    with pytest.raises(ValueError, match="white_level"):
        fitting.load_image(raw, white_level="max")
    with pytest.raises(ValueError, match="white_level"):
        fitting.load_image(raw.astype(np.float32) / 4095, white_level=4095)


def test_load_stack_white_level_is_one_for_the_stack():
    """A 12-bit stage series in 16-bit files: one full scale, read off the brightest image,
    so that a darker frame (a grain near extinction) stays darker."""
    rng = np.random.default_rng(1)
    bright = rng.integers(0, 4096, (6, 6, 3)).astype(np.uint16)
    bright[0, 0] = 4000
    dark = (bright // 8).astype(np.uint16)
    stack = fitting.load_stack([bright, dark], linear=True, white_level="auto")
    np.testing.assert_allclose(stack[0], bright / 4095.0, rtol=1e-6)
    np.testing.assert_allclose(stack[1], dark / 4095.0, rtol=1e-6)
    with pytest.raises(ValueError, match="white_level"):
        fitting.load_stack([bright, dark.astype(np.uint8)], white_level="auto")
    with pytest.raises(ValueError, match="white_level"):
        fitting.load_stack([bright, dark], white_level=1000)
