"""Photograph-like conoscopic figures made by another path than the fit's model.

A figure is rendered by tsjax's Monte Carlo sampler (random rays and wavelengths, not the
fits' quadrature) over a pupil larger than the frame, cropped where a camera would see it,
then taken through `fitting.degrade` as a phone or microscope camera and image software
would: white balance, optical blur in linear light, sensor noise, a "vivid" S-curve with a
saturation boost and sharpening, resizing in sRGB space to another pixel aspect, and JPEG.

What these targets have that the conoscopic fit's model lacks: Monte Carlo noise, the
pixel-area average of a finer render, resampling with Lanczos (ringing) in encoded space,
unsharp-mask halos, JPEG's 8 × 8 block errors and chroma subsampling, the S-curve's shape
(the fit's tone model is another family) and saturation in encoded space. Each kind also
hides part of the geometry the fit relies on:

- ``"outside"``: the aperture circle lies outside the frame; the melatope is inside;
  8–15 orders of rings reach the frame's edge.
- ``"clipped"``: the aperture is clipped by the frame and the melatope sits near its rim.
- ``"whole"``: the whole aperture in view, off-centre, blurred in sRGB space.

Used by tests/test_photographs.py and benchmarks/fitting.py (which puts the repository
root on its path).
"""

from __future__ import annotations

import math

import jax
import numpy as np

import fitting
import tsjax

KINDS = ("outside", "clipped", "whole")
_MATERIALS = ("calcite", "quartz", "apatite", "dolomite", "zircon", "beryl")


def _render(material, thickness, tilt, azimuth, polarizer, na, size, rays_per_px, seed):
    scope = tsjax.Microscope(tsjax.Plate(material, thickness, tilt, azimuth),
                             mode="conoscopic", na=na, polarizer_deg=polarizer,
                             analyzer_deg=polarizer + 90.0)
    img = tsjax.render(scope, shape=(size, size), n_rays=size * size * rays_per_px,
                       key=jax.random.key(seed))
    return np.clip(np.asarray(tsjax.xyz_to_linear_srgb(img.xyz), float), 0, 1)


def conoscopic_photograph(kind, seed, *, size=None, rays_per_px=64, orders=(8.0, 15.0),
                          degrade=True):
    """One photograph-like figure of ``kind`` and its truth.

    ``size`` is the rendered pupil's diameter in pixels before cropping (default: enough
    for ~5 rendered pixels a fringe at the frame's edge); the photograph has 0.6–0.9 × the
    crop's rows after resizing. ``orders``: the range of ring orders at the frame's edge
    for ``"outside"``. Returns ``(image, truth)``: float32
    linear RGB (H, W, 3) as `fitting.load_image` would read the JPEG, and a dict with the
    material's name, ``thickness_um``, ``tilt_deg``, ``azimuth_deg`` (image frame, +y up),
    ``polarizer_deg``, the pupil's ``centre_x``/``centre_y``/``radius_px`` in the
    photograph's pixels (``radius_px`` the geometric mean of the rim ellipse's semi-axes,
    as `fitting.fit_conoscopic` reports it), ``aspect`` (horizontal over vertical pixel
    scale of the resize) and ``orders`` (d·Δn·K²/n_o²/λ at the frame's corner,
    paraxial).
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    rng = np.random.default_rng([seed, KINDS.index(kind)])
    name = str(rng.choice(_MATERIALS))
    material = tsjax.mineral(name)
    n_o = float(material.n_o(550.0))
    dn = abs(float(material.birefringence(550.0)))
    na = 0.85
    polarizer = float(rng.uniform(-45, 45))
    azimuth = float(rng.uniform(0, 360))
    a = math.radians(azimuth)
    if kind == "outside":
        crop = float(rng.uniform(0.55, 0.7))     # the frame's half-width in units of NA
        k_frame = crop * na
        orders = float(rng.uniform(*orders))
        gamma_um = orders * 0.55 * n_o**2 / k_frame**2   # d·Δn for `orders` at the edge
        k_mel = float(rng.uniform(0.0, 0.45)) * k_frame
        centre_uv = (0.0, 0.0)                   # the frame centred on the axis (±3 %)
        jitter = rng.uniform(-0.03, 0.03, 2) * crop
        centre_uv = (centre_uv[0] + jitter[0], centre_uv[1] + jitter[1])
    elif kind == "clipped":
        crop = float(rng.uniform(0.75, 0.9))
        gamma_um = float(rng.uniform(2.0, 8.0))
        k_mel = float(rng.uniform(0.65, 0.85)) * na
        # the frame moves towards the melatope: its rim side is cut by the frame
        shift = float(rng.uniform(0.15, 0.3))
        centre_uv = (shift * math.cos(a), shift * math.sin(a))
        orders = gamma_um * (crop * na) ** 2 / n_o**2 / 0.55
    else:
        crop = 1.25
        gamma_um = float(rng.uniform(0.8, 6.0))
        k_mel = float(rng.uniform(0.0, 0.6)) * na
        centre_uv = tuple(rng.uniform(-0.1, 0.1, 2))
        orders = gamma_um * na**2 / n_o**2 / 0.55
    thickness = gamma_um / dn
    tilt = math.degrees(math.asin(min(k_mel / n_o, 0.99)))
    if size is None:  # the edge's fringe spacing: half-frame / (2 orders), pupil radii
        size = int(min(800, max(192, 2 * 5 * 2 * orders / crop)))
        size += size % 2
    # render the pupil on a canvas big enough for the crop
    canvas = int(round(size * max(1.0, crop + max(abs(centre_uv[0]), abs(centre_uv[1])))))
    canvas += canvas % 2
    lit = _render(material, thickness, tilt, azimuth, polarizer, na, size, rays_per_px,
                  seed)
    big = np.zeros((canvas, canvas, 3))
    o = (canvas - size) // 2
    big[o:o + size, o:o + size] = lit
    half = size / 2
    # the frame: a square of half-side crop·half pupil radii, centred at centre_uv
    cx = canvas / 2 + centre_uv[0] * half
    cy = canvas / 2 - centre_uv[1] * half
    side = int(round(2 * crop * half))
    r0, c0 = int(round(cy - side / 2)), int(round(cx - side / 2))
    r0, c0 = min(max(r0, 0), canvas - side), min(max(c0, 0), canvas - side)
    frame = big[r0:r0 + side, c0:c0 + side]
    aspect = float(rng.uniform(1.05, 1.2)) * (1 if rng.uniform() < 0.5 else -1)
    rows = int(round(side * rng.uniform(0.6, 0.9)))
    if aspect > 0:   # shrunk vertically more than horizontally: rings narrower in y
        out_h, out_w = rows, int(round(rows * aspect))
    else:
        out_h, out_w = int(round(rows * -aspect)), rows
    sx, sy = out_w / side, out_h / side
    truth = dict(
        name=name, thickness_um=thickness, tilt_deg=tilt, azimuth_deg=azimuth,
        polarizer_deg=polarizer, kind=kind, orders=orders,
        centre_x=(canvas / 2 - c0) * sx, centre_y=(canvas / 2 - r0) * sy,
        radius_px=half * math.sqrt(sx * sy), aspect=sx / sy,
    )
    if not degrade:
        return frame, truth
    img = fitting.degrade(
        frame, seed=seed, gains=rng.uniform(0.8, 1.1, 3), blur_px=float(rng.uniform(0.3, 0.8)),
        noise=0.01, s_curve=float(rng.uniform(0.2, 0.5)),
        saturation=float(rng.uniform(1.0, 1.3)), sharpen=float(rng.uniform(0.0, 0.6)),
        encoded_blur_px=float(rng.uniform(0.0, 0.8)), resize=(out_h, out_w),
        jpeg_quality=int(rng.integers(80, 95)),
    )
    return img, truth
