"""The physics of one target of a map (a pixel or a grain's mean colours): the stack's
static description, the crystal of two parameters, the model colours of every image
through tsjax, the residual, and the colour curve at 45° the orders are read from."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

import tsjax

_NOMINAL_UM = 30.0   # the generic crystal's thickness when the material is unknown
_GENERIC_N = 1.55
_REFERENCE_NM = 550.0
_CLIP = 1e-3         # the soft clip of the model's colours at 0 (as fitting's camera)


@dataclass(frozen=True)
class _Setup:
    """Static description of a stack: hashable, it keys the compiled programs."""

    mode: str                 # "axis" (material and thickness), "thickness", "generic"
    normal: tuple             # indices of the normal-incidence images
    oblique: tuple            # indices of the oblique-beam images
    crossed: tuple            # normal incidence, no plate: the harmonic's images
    n_images: int
    n_orders: int
    n_az: int
    n_dip: int
    steps: int


def _crystal(u, data, mode):
    """(material, thickness µm, tilt°, azimuth°) of the parameters ``u`` (2,).

    axis: u = tan(t/2)(cos φ, sin φ), the stereographic c-axis (smooth through the
    normal; |u| > 1 is the same line dipping the other way); otherwise u = (ln Γ, φ)."""
    if mode == "axis":
        r2 = u[0] * u[0] + u[1] * u[1]
        safe = r2 > 1e-20
        r = jnp.sqrt(jnp.where(safe, r2, 1.0))
        tilt = jnp.where(safe, 2 * jnp.arctan(r), 0.0)
        az = jnp.arctan2(jnp.where(safe, u[1], 0.0), jnp.where(safe, u[0], 1.0))
        return data["material"], data["thickness_um"], jnp.rad2deg(tilt), jnp.rad2deg(az)
    gamma = jnp.exp(u[0])
    slow = jnp.rad2deg(u[1])
    if mode == "thickness":
        m = data["material"]
        dn = m.n_e(_REFERENCE_NM) - m.n_o(_REFERENCE_NM)
        d = gamma / (1e3 * jnp.abs(dn))
        return m, d, 90.0, slow + jnp.where(dn > 0, 0.0, 90.0)
    dn = gamma / (1e3 * _NOMINAL_UM)
    tab = data["table_nm"]
    m = tsjax.UniaxialMaterial(
        n_o=data["generic_n_o"],
        n_e=type(data["generic_n_o"])(tab, _GENERIC_N + dn * data["relative_dispersion"]))
    return m, _NOMINAL_UM, 90.0, slow


def _images(u, data, setup: _Setup, which):
    """Model linear RGB (n, 3) of the images ``which`` (``"normal"`` or ``"oblique"``)."""
    material, d, tilt, az = _crystal(u, data, setup.mode)
    idx = setup.normal if which == "normal" else setup.oblique
    if not idx:
        return jnp.zeros((0, 3))
    sel = np.asarray(idx)
    plate = data["plate"]

    def one(stage, pol, has_plate, k):
        acc = None if plate is None else tsjax.RetarderPlate(
            plate.retardation_550_nm * has_plate, plate.slow_axis_deg, plate.dispersion)
        kwargs = {} if which == "normal" else {"illumination": k}
        scope = tsjax.Microscope(
            tsjax.Plate(material, d, tilt, az), stage_deg=stage, polarizer_deg=pol,
            analyzer_deg=pol + data["analyzer_offset_deg"], accessory=acc,
            mounting=data["mounting"], **kwargs)
        return tsjax.wave_transmittance(scope, data["lam"]) @ data["rgb_weights"]

    return jax.vmap(one)(data["stage_deg"][sel], data["polarizer_deg"][sel],
                         data["has_plate"][sel], data["illumination"][sel])


def _model(u, data, setup: _Setup):
    """(N, 3) model colours of the whole stack, in image order, softly clipped at 0."""
    parts = [_images(u, data, setup, "normal"), _images(u, data, setup, "oblique")]
    order = np.argsort(np.asarray(setup.normal + setup.oblique))
    x = jnp.concatenate(parts)[order]
    return 0.5 * (x + jnp.sqrt(x * x + _CLIP**2))


def _residual_of(model, target, weight, gains):
    """The residual (N·3,) of the model colours ``model`` (N, 3) through ``gains``."""
    return ((model * gains[None, :] - target) * jnp.sqrt(weight)[:, None]).reshape(-1)


def _residual(u, target, weight, gains, data, setup):
    return _residual_of(_model(u, data, setup), target, weight, gains)


def _curve(data, setup, max_retardation_nm):
    """The crystal's colour at 45° to crossed polars (no plate, normal incidence) over a
    grid of tilts (material and thickness known) or retardations: ``(values, (G, 3),
    gap)``, ``gap`` the grid steps that separate two orders."""
    if setup.mode == "axis":
        values = np.deg2rad(np.linspace(0.0, 90.0, 361))
        us = np.stack([np.tan(values / 2), np.zeros_like(values)], -1)
        gap = 20
    else:
        values = np.log(np.geomspace(5.0, max_retardation_nm, 600))
        us = np.stack([values, np.zeros_like(values)], -1)
        gap = 30
    one = _Setup(mode=setup.mode, normal=(0,), oblique=(), crossed=(0,), n_images=1,
                 n_orders=1, n_az=1, n_dip=1, steps=0)
    # one image: the slow or c-axis direction turned to 45° from the polariser at 0
    d1 = dict(data, stage_deg=jnp.asarray([45.0]), polarizer_deg=jnp.zeros(1),
              has_plate=jnp.zeros(1), illumination=jnp.zeros((1, 2)))
    return jnp.asarray(values), _curve_colours(jnp.asarray(us), d1, one), gap


@functools.partial(jax.jit, static_argnums=2)
def _curve_colours(us, data, setup: _Setup):
    """`_model`'s first colour at each of ``us`` (one compiled program per setup: the
    thickness scan calls `_curve` at every factor it tries, with new data each time)."""
    return jax.vmap(lambda u: _model(u, data, setup)[0])(us)
