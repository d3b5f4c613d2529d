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

import equinox as eqx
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


# --- orthoscopic stacks as cameras give them -------------------------------------------

ORTHO_STAGES = [0.0, 22.5, 45.0, 67.5] * 2
ORTHO_PLATES = [False] * 4 + [True] * 4
_ORTHO_MINERALS = ("quartz", "calcite", "corundum", "apatite", "dolomite", "zircon",
                   "beryl", "tourmaline", "nepheline")
_LAMPS = ("A", "A", "LED-B3", "LED-B4", "LED-BH1")


class _CauchyRatio(eqx.Module):
    """n_e of a first-order plate whose Δn(λ) ∝ 1 + b (550²/λ² − 1): a Cauchy-type
    dispersion, not the fit's multiple of quartz's."""

    b: float

    def __call__(self, wavelength_nm):
        return 1.5 + 0.01 * (1.0 + self.b * ((550.0 / wavelength_nm) ** 2 - 1.0))


ORTHO_NUISANCES = ("lamp", "plate", "stage", "wedge", "balance", "look", "jpeg")


def orthoscopic_photograph(seed, *, retardation_range=(50.0, 1800.0), shape=(16, 16),
                           rays_per_px=96, degrade=True, nuisances=ORTHO_NUISANCES):
    """One grain's stack (4 stage angles crossed, then the same 4 with a first-order plate)
    as a microscope camera gives it, and its truth.

    Made by another path than `fitting.fit_orthoscopic`'s model: Monte Carlo renders of a
    slight thickness wedge (±1–3 % across the grain) under a tungsten-halogen or white-LED
    lamp (CIE A, LED-B3/B4/BH1), a plate of 530–575 nm with a Cauchy-type dispersion,
    stage angles set to within ±0.5° of the nominal ones the fit is told, a partial
    automatic white balance, one exposure for the stack (highlights may clip), sensor
    noise, a "vivid" S-curve (0.2–0.6), a saturation boost (1.1–1.5) and JPEG (75–92).

    Returns ``(images, truth)``: a list of 8 float32 (H, W, 3) linear-RGB images (as
    `fitting.load_image` reads the JPEGs) and a dict with the material's name,
    ``retardation_nm`` (the grain's mean, at 550 nm), ``slow_axis_deg``, ``tilt_deg``,
    ``azimuth_deg``, ``thickness_um`` (mean), ``plate_nm``, ``lamp``.

    ``nuisances``: the subset of `ORTHO_NUISANCES` to apply (the others at their plain
    values: D65, a 550 nm quartz-like plate, exact stage angles, a flat grain, gains only,
    no look, no JPEG), to tell which one a fit fails on.
    """
    on = set(nuisances)
    if not on <= set(ORTHO_NUISANCES):
        raise ValueError(f"nuisances: unknown {sorted(on - set(ORTHO_NUISANCES))}")
    rng = np.random.default_rng([seed, 7])
    name = str(rng.choice(_ORTHO_MINERALS))
    material = tsjax.mineral(name)
    n_o, n_e = float(material.n_o(550.0)), float(material.n_e(550.0))
    tilt = float(rng.uniform(20.0, 90.0))
    azimuth = float(rng.uniform(0.0, 180.0))
    t = math.radians(tilt)
    n_t = n_o * n_e / math.sqrt((n_e * math.cos(t)) ** 2 + (n_o * math.sin(t)) ** 2)
    gamma = float(rng.uniform(*retardation_range))
    thickness = gamma / (1e3 * abs(n_t - n_o))
    wedge = float(rng.uniform(0.01, 0.03)) if "wedge" in on else 0.0  # half-range
    fov = 100.0
    angle = math.degrees(math.atan(2 * wedge * thickness / fov))
    lamp = str(rng.choice(_LAMPS)) if "lamp" in on else "D65"
    plate_nm = float(rng.uniform(530.0, 575.0)) if "plate" in on else 550.0
    plate = tsjax.RetarderPlate(plate_nm, 45.0, tsjax.UniaxialMaterial(
        n_o=1.5, n_e=_CauchyRatio(float(rng.uniform(0.0, 0.15)) if "plate" in on else 0.03)))
    jitter = rng.uniform(-0.5, 0.5, len(ORTHO_STAGES)) * ("stage" in on)
    h, w = shape
    linear = []
    for i, (stage, has_plate) in enumerate(zip(ORTHO_STAGES, ORTHO_PLATES, strict=True)):
        scope = tsjax.Microscope(
            tsjax.Wedge(material, angle, thickness * (1 - wedge), tilt, azimuth),
            stage_deg=stage + float(jitter[i]),
            accessory=plate if has_plate else None, field_of_view_um=fov)
        img = tsjax.render(scope, shape=shape, n_rays=h * w * rays_per_px,
                           key=jax.random.key(1000 * seed + i), illuminant=lamp)
        linear.append(np.asarray(tsjax.xyz_to_linear_srgb(img.xyz), float))
    slow = (azimuth + (0.0 if n_e > n_o else 90.0)) % 180.0
    truth = dict(name=name, retardation_nm=gamma, slow_axis_deg=slow, tilt_deg=tilt,
                 azimuth_deg=azimuth, thickness_um=thickness, plate_nm=plate_nm, lamp=lamp)
    if not degrade:
        return linear, truth
    # a partial automatic white balance towards the lamp's white, one exposure for all
    white = np.asarray(tsjax.xyz_to_linear_srgb(tsjax.white_xyz(lamp)), float)
    balance = float(rng.uniform(0.5, 1.0)) if "balance" in on else 1.0
    gains = white.max() / white ** balance * rng.uniform(0.9, 1.1, 3)
    gains = gains / gains.max()
    look = dict(exposure=float(rng.uniform(0.8, 1.3)), s_curve=float(rng.uniform(0.2, 0.6)),
                saturation=float(rng.uniform(1.1, 1.5)),
                jpeg_quality=int(rng.integers(75, 93)))
    if "look" not in on:
        look.update(s_curve=0.0, saturation=1.0)
    if "jpeg" not in on:
        look["jpeg_quality"] = None
    images = [fitting.degrade(np.clip(img, 0, None), seed=1000 * seed + i, gains=gains,
                              noise=0.01, **look)
              for i, img in enumerate(linear)]
    truth.update(look)
    return images, truth
