"""Shared targets, tolerances and utilities of the fitting tests (conoscopic, orthoscopic
and the engine): one frame shape and one stack layout, so that each fit's programs
compile once per parameter structure."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import FD_RTOL

import fitting
import tsjax
from fitting.core import _engine, _params

NA = 0.85
FRAME = (136, 160)   # every conoscopic target: one shape, one compiled fit per structure
FIGURE_PX = 112      # the rendered square figure, pasted into the frame off-centre
CORNER = (9, 30)     # (row, column) of the figure's top-left corner in the frame
GAINS = (1.1, 0.95, 0.85)  # the camera's white balance
STAGES = (0.0, 22.5, 45.0, 67.5)
CROSSED_AND_PLATE = dict(stage_deg=STAGES * 2, accessory=[None] * 4 + ["gypsum"] * 4)

# tolerances, named
CONOSCOPIC_TOL = dict(tilt_deg=0.3, azimuth_deg=1.0, thickness=0.02, polarizer_deg=0.5,
                      px=1.0)
# the material unknown: d·|Δn| and the mean index trade against each other a little
UNKNOWN_MATERIAL_TOL = dict(product=0.05, n_mean=0.03, tilt_deg=0.5, azimuth_deg=1.5,
                            polarizer_deg=1.0)
ORTHOSCOPIC_TOL = dict(retardation=0.005, slow_axis_deg=0.3, tilt_deg=0.5)
DETECT_TOL = dict(px=1.0, polarizer_deg=2.0, melatope=0.05)
FLOAT32_RTOL = 1e-3   # a float32 fit against the float64 one (retardation), and its cost
FLOAT32_ATOL = 1e-4   # the model's colours in float32 (README: thin sections within 1e-4)

QUARTZ = tsjax.mineral("quartz")
CALCITE = tsjax.mineral("calcite")




def angle_error(a, b, period=360.0):
    """|a − b| modulo ``period``, in [0, period/2]."""
    return abs((a - b + period / 2) % period - period / 2)


def retardation_nm(material, thickness_um, tilt_deg, wavelength_nm=550.0):
    """d·|n_e(t) − n_o| at normal incidence."""
    n_o, n_e = float(material.n_o(wavelength_nm)), float(material.n_e(wavelength_nm))
    t = math.radians(tilt_deg)
    n_t = n_o * n_e / math.sqrt((n_e * math.cos(t)) ** 2 + (n_o * math.sin(t)) ** 2)
    return 1e3 * thickness_um * abs(n_t - n_o)


def conoscopic_target(material, thickness_um, tilt_deg, azimuth_deg, polarizer_deg, *,
                      accessory=None, seed=0, noise=0.015, orientation=None):
    """A Monte Carlo figure (not the fits' quadrature) in a black frame, off-centre,
    through a camera (white balance, blur, noise, JPEG): the target and the true
    aperture in the frame's pixels. A biaxial material is oriented by ``orientation``
    (``tilt_deg`` and ``azimuth_deg`` then 0)."""
    plate = (tsjax.Plate(material, thickness_um, orientation=orientation)
             if orientation is not None else
             tsjax.Plate(material, thickness_um, tilt_deg, azimuth_deg))
    scope = tsjax.Microscope(plate,
                             mode="conoscopic", na=NA, polarizer_deg=polarizer_deg,
                             analyzer_deg=polarizer_deg + 90.0, accessory=accessory)
    img = tsjax.render(scope, shape=(FIGURE_PX, FIGURE_PX), n_rays=FIGURE_PX**2 * 160,
                       sampler="mc", key=jax.random.key(seed))
    rgb = np.clip(np.asarray(tsjax.xyz_to_linear_srgb(img.xyz), float), 0.0, 1.0)
    frame = np.zeros((*FRAME, 3))
    r0, c0 = CORNER
    frame[r0:r0 + FIGURE_PX, c0:c0 + FIGURE_PX] = rgb
    target = fitting.degrade(frame, seed=seed, gains=GAINS, blur_px=0.7, noise=noise,
                             jpeg_quality=85)
    aperture = dict(centre_x=c0 + FIGURE_PX / 2, centre_y=r0 + FIGURE_PX / 2,
                    radius_px=FIGURE_PX / 2)
    return target, aperture


def orthoscopic_colours(material, thickness_um, tilt_deg, azimuth_deg, stage_deg,
                        accessory, *, seed=0, noise=0.0, orientation=None):
    """Mean linear-RGB colours (N, 3) of small Monte Carlo renders of one grain, one per
    (stage angle, accessory), through a camera with white-balance gains and noise; a
    biaxial grain by its ``orientation`` (tilt and azimuth then unused)."""
    rng = np.random.default_rng(seed)
    plate = (tsjax.Plate(material, thickness_um, tilt_deg, azimuth_deg) if orientation is None
             else tsjax.Plate(material, thickness_um, orientation=orientation))
    out = []
    for i, (s, a) in enumerate(zip(stage_deg, accessory, strict=True)):
        scope = tsjax.Microscope(plate, stage_deg=s, accessory=a, mounting=None)
        img = tsjax.render(scope, shape=(4, 4), n_rays=4 * 4 * 40 * 64, sampler="mc",
                           key=jax.random.key(1000 * seed + i))
        out.append(np.asarray(tsjax.xyz_to_linear_srgb(img.xyz), float).mean(axis=(0, 1)))
    colours = np.array(out) * np.array(GAINS)
    return colours + noise * rng.standard_normal(colours.shape)


class _Captured(Exception):
    pass


def capture_problem(monkeypatch, module, fit, *args, **kwargs):
    """What ``fit`` hands the engine (model, derive, spec, data, target, weight, starts,
    options), without solving: ``module.solve`` is replaced by a recorder."""
    seen = {}

    def recorder(model, derive, spec, data, target, weight, starts, **options):
        seen.update(model=model, derive=derive, spec=spec, data=dict(data), target=target,
                    weight=weight, starts=starts, options=options)
        raise _Captured

    monkeypatch.setattr(module, "solve", recorder)
    with pytest.raises(_Captured):
        fit(*args, **kwargs)
    monkeypatch.undo()
    return seen


def make_problem(seen):
    """The engine's static `Problem` for what a fit handed it."""
    return _engine.Problem(model=seen["model"], derive=seen["derive"],
                           spec=_params.structure(seen["spec"]),
                           camera=seen["options"].get("camera") or _engine.Camera())


def residual_of(seen):
    """The engine's flat residual r(x) of the free parameters' unconstrained vector x,
    and a point x0 (the spec's start values)."""
    spec = seen["spec"]
    names = [n for n, p in spec.items() if p.free]
    residual = _engine._residual_fn(make_problem(seen))
    args = (seen["data"], jnp.asarray(seen["target"]), jnp.asarray(seen["weight"]),
            _params.fixed_values(spec))
    y0 = _params.to_unconstrained(spec)
    x0 = jnp.stack([y0[n] for n in names])
    return (lambda x: residual({n: x[i] for i, n in enumerate(names)}, args)), x0, names



def check_derivatives(residual, x0, names, reverse=True, h=1e-6):
    """The forward-mode Jacobian of the residual (what Levenberg–Marquardt uses) and, with
    ``reverse``, the reverse-mode gradient of the cost |r|² against central differences."""
    jac = np.asarray(jax.jit(jax.jacfwd(residual))(x0))
    r0 = np.asarray(residual(x0))
    grad = np.asarray(jax.jit(jax.grad(lambda x: jnp.sum(residual(x) ** 2)))(x0)) \
        if reverse else None
    for i, name in enumerate(names):
        e = jnp.zeros_like(x0).at[i].set(h)
        up, down = np.asarray(residual(x0 + e)), np.asarray(residual(x0 - e))
        np.testing.assert_allclose(jac[:, i], (up - down) / (2 * h), rtol=FD_RTOL,
                                   atol=FD_RTOL * np.max(np.abs(jac)), err_msg=name)
        if reverse:
            fd = (np.sum(up**2) - np.sum(down**2)) / (2 * h)
            scale = max(np.max(np.abs(grad)), 1e-12)
            assert abs(grad[i] - fd) <= FD_RTOL * scale, (name, grad[i], fd)
    assert np.all(np.isfinite(jac)) and np.ptp(r0) > 0


def bad(name, match, **kwargs):
    """A row of a bad-input table: the arguments and the words the error must contain."""
    return pytest.param(kwargs, match, id=name)
