"""A synthetic camera: turns a clean linear-light image into a fit target that the fit's own
model did not make — white balance, exposure, stray light, blur, mis-registration, sensor
noise and saturation, a tone curve, a camera's "vivid" look (S-curve, saturation boost,
sharpening), resizing and blurring in encoded space as image software does, and JPEG
compression.
"""

from __future__ import annotations

import io

import numpy as np

from ._image import _array_channels, _as_numeric_array

__all__ = ["degrade"]


def degrade(
    image,
    *,
    seed=0,
    gains=(1.0, 1.0, 1.0),
    exposure: float = 1.0,
    background=0.0,
    vignetting: float = 0.0,
    blur_px: float = 0.0,
    shift_px=(0.0, 0.0),
    noise: float = 0.0,
    gamma: float | None = None,
    jpeg_quality: int | None = None,
    s_curve: float = 0.0,
    saturation: float = 1.0,
    sharpen: float = 0.0,
    encoded_blur_px: float = 0.0,
    resize=None,
) -> np.ndarray:
    """``image`` as a camera would deliver it, as float32 linear-light RGB (H, W, 3).

    ``image`` is linear-light RGB, (H, W, 3), or grey (H, W) or (H, W, 1), or RGBA
    (H, W, 4) (alpha dropped), numpy or JAX; floats may be any finite values (linear RGB
    of saturated colours can leave [0, 1]: the sensor clips them), integers are scaled by
    their dtype's maximum. A tsjax render goes in as ``fitting.load_image(img.srgb)``.

    The camera, in this order (every step is skipped at its default):

    1. ``signal = exposure * gains * image``: exposure (a scalar) and per-channel gains
       (the white balance: a scalar or 3 values, >= 0).
    2. Vignetting: the signal × ``1 + vignetting · ρ²``, ρ the distance from the image's
       centre over its half-diagonal (negative: the corners darker, as a microscope
       camera's are; at least −0.9), then ``+ background``: stray light, in units of
       full scale, a scalar or 3 values, added after the gains (negative: a black level
       subtracted too far).
    3. Blur: a Gaussian point spread of standard deviation ``blur_px`` pixels (a sampled
       kernel truncated at 4 sigma, normalised to sum 1, separable; the image is
       mirrored at its edges, so a uniform image stays uniform).
    4. Mis-registration: the content moves by ``shift_px = (down, right)`` pixels, rows
       then columns, as in ``scipy.ndimage.shift``; sub-pixel shifts by bilinear
       interpolation (which moves a feature's centroid by exactly the shift, and smooths a
       little at fractional shifts), edges extended with their border values.
    5. Sensor noise: Gaussian, standard deviation ``noise`` in units of full scale (1.0),
       independent per pixel and channel, from ``numpy.random.default_rng(seed)``.
    6. Clipping to [0, 1]: the sensor's floor and full well. This is the physics of the
       camera, not a convenience — a clipped image is what a camera delivers (it also
       biases the mean of noisy pixels near 0 and 1, as real cameras do).
    7. Tone curve: with ``gamma=None`` the camera's curve is sRGB (or it stores linear
       data), which the reader inverts exactly: no tone error. With ``gamma=g`` the
       camera encodes ``v ** (1 / g)`` while the reader (``load_image``'s default)
       decodes the file as sRGB, so the target carries the mismatch between a power-law
       camera and the sRGB curve (small for g = 2.2 except in the darks; ``g = 1``: a
       linear file read as sRGB).
    8. The camera's look, on the encoded values ``e`` (each clipped to [0, 1] after it):
       an S-shaped tone curve ``e − s_curve · sin(2πe) / 2π`` (monotone for
       ``0 <= s_curve < 1``: contrast × (1 + s_curve) in the mid-tones, crushed shadows
       and highlights), a saturation boost ``luma + saturation · (e − luma)`` (Rec. 709
       luma weights), and unsharp masking ``e + sharpen · (e − G₁.₅ * e)`` (a Gaussian of
       1.5 px: halos beside dark isogyres).
    9. Image software, on the encoded values: a Gaussian blur of ``encoded_blur_px``
       (as Pillow's ``GaussianBlur`` and photo editors blur) and ``resize=(H, W)`` with
       Pillow's Lanczos filter (anti-aliased when shrinking), in encoded space; an
       (H, W) of another aspect ratio than the input's makes an anamorphic picture.
    10. JPEG (``jpeg_quality``, 1–100): the encoded values (sRGB, or the power law) go to
       8 bits, through Pillow's JPEG encoder at that quality (its default 4:2:0 chroma
       subsampling) and decoder, in memory, and are decoded back to linear light as sRGB.

    Returns:
        float32 (H, W, 3), linear light, in [0, 1] — what ``load_image`` would read from
        this camera's file. Deterministic for a given ``seed`` (an int, or anything
        ``numpy.random.default_rng`` takes).

    Raises:
        ValueError: naming the argument, for a wrong shape, NaN or inf in ``image``, or a
            setting out of range.
    """
    x = _linear_input(image)
    gains = _per_channel(gains, "gains", nonnegative=True)
    exposure = _scalar(exposure, "exposure", nonnegative=True)
    background = _per_channel(background, "background", nonnegative=False)
    vignetting = _scalar(vignetting, "vignetting", nonnegative=False)
    if vignetting < -0.9:
        raise ValueError(f"vignetting must be at least -0.9 (the corners still lit); got "
                         f"{vignetting!r}")
    blur_px = _scalar(blur_px, "blur_px", nonnegative=True)
    shift = np.asarray(shift_px, dtype=float) if _numeric(shift_px) else None
    if shift is None or shift.shape != (2,) or not np.all(np.isfinite(shift)):
        raise ValueError(f"shift_px must be two finite numbers (down, right); got {shift_px!r}")
    noise = _scalar(noise, "noise", nonnegative=True)
    if gamma is not None and (
        not _numeric(gamma) or np.ndim(gamma) != 0 or not np.isfinite(gamma) or gamma <= 0
    ):
        raise ValueError(f"gamma must be a finite number > 0, or None (sRGB); got {gamma!r}")
    if jpeg_quality is not None and (
        isinstance(jpeg_quality, (bool, np.bool_))
        or not isinstance(jpeg_quality, (int, np.integer))
        or not 1 <= jpeg_quality <= 100
    ):
        raise ValueError(
            f"jpeg_quality must be an integer in 1..100 or None; got {jpeg_quality!r}"
        )
    s_curve = _scalar(s_curve, "s_curve", nonnegative=True)
    if s_curve >= 1.0:
        raise ValueError(f"s_curve must be in [0, 1) (a monotone curve); got {s_curve!r}")
    saturation = _scalar(saturation, "saturation", nonnegative=True)
    sharpen = _scalar(sharpen, "sharpen", nonnegative=True)
    encoded_blur_px = _scalar(encoded_blur_px, "encoded_blur_px", nonnegative=True)
    if resize is not None:
        size = np.asarray(resize) if _numeric(resize) else None
        if (size is None or size.shape != (2,) or size.dtype.kind not in "iu"
                or np.any(size < 1)):
            raise ValueError(f"resize must be None or two positive integers (H, W); got "
                             f"{resize!r}")
        resize = (int(size[0]), int(size[1]))
    look = s_curve > 0 or saturation != 1.0 or sharpen > 0
    software = encoded_blur_px > 0 or resize is not None
    try:
        rng = np.random.default_rng(seed)
    except (TypeError, ValueError) as err:
        raise ValueError(f"seed must be an int or a numpy Generator; got {seed!r}") from err

    x = x * (exposure * gains)
    if vignetting != 0.0:
        x = x * (1.0 + vignetting * frame_rho2(x.shape[:2]))[..., None]
    x = x + background
    if blur_px > 0.0:
        x = _gaussian_blur(x, blur_px)
    for axis in (0, 1):
        if shift[axis] != 0.0:
            x = _shift_axis(x, float(shift[axis]), axis)
    if noise > 0.0:
        x = x + rng.normal(0.0, noise, size=x.shape)
    x = np.clip(x, 0.0, 1.0)
    if gamma is not None or jpeg_quality is not None or look or software:
        import colour

        encoded = (
            colour.cctf_encoding(x, function="sRGB") if gamma is None
            else x ** (1.0 / float(gamma))
        )
        if s_curve > 0:
            encoded = encoded - s_curve * np.sin(2 * np.pi * encoded) / (2 * np.pi)
        if saturation != 1.0:
            luma = encoded @ np.array([0.2126, 0.7152, 0.0722])
            encoded = np.clip(luma[..., None] + saturation * (encoded - luma[..., None]),
                              0.0, 1.0)
        if sharpen > 0:
            encoded = np.clip(encoded + sharpen * (encoded - _gaussian_blur(encoded, 1.5)),
                              0.0, 1.0)
        if encoded_blur_px > 0:
            encoded = _gaussian_blur(encoded, encoded_blur_px)
        if resize is not None:
            encoded = _resize(encoded, resize)
        if jpeg_quality is not None:
            encoded = _jpeg_round_trip(encoded, int(jpeg_quality))
        x = colour.cctf_decoding(encoded, function="sRGB")
    return np.ascontiguousarray(x, dtype=np.float32)


def _linear_input(image) -> np.ndarray:
    a = _array_channels(_as_numeric_array(image, "image"), "image")
    if a.dtype.kind in "biu":
        top = 1 if a.dtype.kind == "b" else np.iinfo(a.dtype).max
        if a.dtype.kind == "i" and a.min() < 0:
            raise ValueError(f"image has negative integer values (min {a.min()})")
        x = a / float(top)
    else:
        x = a.astype(np.float64)
        if not np.all(np.isfinite(x)):
            raise ValueError("image contains NaN or inf")
    return np.repeat(x, 3, axis=-1) if x.shape[-1] == 1 else x


def _numeric(v) -> bool:
    try:
        return np.asarray(v).dtype.kind in "biuf"
    except (TypeError, ValueError):
        return False


def _scalar(v, name: str, *, nonnegative: bool) -> float:
    if not _numeric(v) or np.ndim(v) != 0 or not np.isfinite(v) or (nonnegative and v < 0):
        need = "a finite number >= 0" if nonnegative else "a finite number"
        raise ValueError(f"{name} must be {need}; got {v!r}")
    return float(v)


def _per_channel(v, name: str, *, nonnegative: bool) -> np.ndarray:
    """A scalar or 3 values, as float64 (3,)."""
    a = np.asarray(v, dtype=float) if _numeric(v) else None
    if (
        a is None or a.shape not in ((), (3,)) or not np.all(np.isfinite(a))
        or (nonnegative and np.any(a < 0))
    ):
        need = "finite and >= 0" if nonnegative else "finite"
        raise ValueError(f"{name} must be a number or 3 numbers (R, G, B), {need}; got {v!r}")
    return np.broadcast_to(a, (3,)).astype(float)


def _gaussian_blur(x: np.ndarray, sigma: float) -> np.ndarray:
    """Separable Gaussian blur of (H, W, C) over its first two axes, edges mirrored
    (d c b a | a b c d)."""
    r = max(1, int(np.ceil(4.0 * sigma)))
    t = np.arange(-r, r + 1, dtype=float)
    w = np.exp(-0.5 * (t / sigma) ** 2)
    w /= w.sum()
    for axis in (0, 1):
        y = np.moveaxis(x, axis, 0)
        n = y.shape[0]
        yp = np.pad(y, [(r, r)] + [(0, 0)] * (y.ndim - 1), mode="symmetric")
        out = np.zeros_like(y)
        for k, wk in enumerate(w):
            out += wk * yp[k:k + n]
        x = np.moveaxis(out, 0, axis)
    return x


def _shift_axis(x: np.ndarray, s: float, axis: int) -> np.ndarray:
    """Content of ``x`` moved by ``s`` pixels along ``axis`` (linear interpolation, borders
    extended): out[i] = x(i - s)."""
    n = x.shape[axis]
    src = np.arange(n, dtype=float) - s
    i0 = np.floor(src)
    f = src - i0
    i0 = i0.astype(np.intp)
    a = np.take(x, np.clip(i0, 0, n - 1), axis=axis)
    b = np.take(x, np.clip(i0 + 1, 0, n - 1), axis=axis)
    shape = [1] * x.ndim
    shape[axis] = n
    f = f.reshape(shape)
    return (1.0 - f) * a + f * b


def _resize(encoded: np.ndarray, size) -> np.ndarray:
    """Encoded values (H, W, 3) resized to ``size`` = (H', W') with Pillow's Lanczos filter,
    channel by channel in 32-bit float (no quantisation)."""
    from PIL import Image

    h, w = size
    chans = [np.asarray(Image.fromarray(np.ascontiguousarray(encoded[..., c], np.float32))
                        .resize((w, h), Image.Resampling.LANCZOS))
             for c in range(encoded.shape[-1])]
    return np.clip(np.stack(chans, axis=-1).astype(np.float64), 0.0, 1.0)


def _jpeg_round_trip(encoded: np.ndarray, quality: int) -> np.ndarray:
    """Encoded values in [0, 1] (H, W, 3) through an 8-bit JPEG at ``quality``, in memory."""
    from PIL import Image

    u8 = np.round(np.clip(encoded, 0.0, 1.0) * 255.0).astype(np.uint8)
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(u8)).save(buf, format="JPEG", quality=quality)
    buf.seek(0)
    with Image.open(buf) as im:
        return np.asarray(im.convert("RGB"), dtype=np.float64) / 255.0


def frame_rho2(shape):
    """ρ² at every pixel centre of an (H, W) frame: the squared distance from the frame's
    centre over its half-diagonal's (1 in the corners)."""
    h, w = shape
    y, x = np.mgrid[0:h, 0:w] + 0.5
    return ((x - w / 2) ** 2 + (y - h / 2) ** 2) / ((h * h + w * w) / 4)
