"""The camera of a map's stack, common to every image and pixel, solved first on a sample
of pixels: per-channel gains, a per-channel background (stray light, a black level) and a
radial vignetting (a Gauss–Newton step in them with every pixel's own parameters
eliminated).

The camera sees ``model · gains · f + background`` with ``f = 1 + vignetting · ρ²`` (ρ a
pixel's distance from the frame's centre over its half-diagonal; `fitting.degrade`'s
definition). A pixel's residual is the same with its target and weight corrected,
``t' = (t − background)/f`` and ``w' = w f²``, against ``model · gains``: so the per-pixel
fits (`fitting.map._solve`) see the corrected stack and only the gains, unchanged."""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from tsjax.internal import kernel_options

from ._physics import _model, _residual_of, _Setup
from ._solve import _at_steps, _differences
from ._tiles import _run_tiled

_VIGNETTING_BOUNDS = (-0.9, 3.0)


class MapCamera(NamedTuple):
    """The camera common to a map's stack (numpy)."""

    gains: np.ndarray       # (3,)
    background: np.ndarray  # (3,), in units of full scale
    vignetting: float       # brightness ∝ 1 + vignetting · ρ²


def corrected(flat, vflat, r2, camera: MapCamera):
    """The targets (P, N, 3) and weights (P, N) that the pixel fits see: their residual
    against ``model · gains`` is the camera's."""
    f = 1.0 + camera.vignetting * r2
    return ((flat - camera.background[None, None, :]) / f[:, None, None],
            vflat * (f * f)[:, None])


def camera_units(target, valid, weight):
    """The corrected targets (P, N, 3) back in the camera's units (× the fall-off f, the
    background left out), where the noise does not grow towards the corners; ``valid``
    the images that see each pixel (P, N), ``weight`` their corrected weights (w f²)."""
    return target * np.sqrt(weight / np.maximum(valid, 1e-30))[..., None]


def _camera_terms(u, target, weight, r2, gains, vignetting, data, setup):
    """One pixel's share of the Gauss–Newton step on the camera (gains, background,
    vignetting: 7 values), its own parameters eliminated (Schur complement): ``(S (7, 7),
    v (7,))``, the step being −(ΣS)⁻¹ Σv. ``target`` and ``weight`` are corrected."""
    # the model at u and at u ± h (one vmapped copy of the physics): the residual's
    # central differences in u (as `_linearised`), and the model colours at u
    ms = _at_steps(lambda p: _model(p, data, setup), u)                 # (5, N, 3)
    ju, r = _differences(jax.vmap(lambda m: _residual_of(m, target, weight, gains))(ms))
    m = ms[4]
    f = 1.0 + vignetting * r2
    sw = jnp.sqrt(weight)[:, None]                      # √w' = √w · f
    eye = jnp.eye(3, dtype=m.dtype)[None]
    jg = ((m * sw)[:, :, None] * eye).reshape(-1, 3)    # ∂r/∂gains
    jb = jnp.broadcast_to((sw / f)[:, :, None] * eye, m.shape + (3,)).reshape(-1, 3)
    jv = (m * gains[None, :] * sw * (r2 / f)).reshape(-1, 1)
    jc = jnp.concatenate([jg, jb, jv], axis=1)
    a = ju.T @ ju + 1e-12 * jnp.eye(2, dtype=m.dtype)
    b = ju.T @ jc
    s = jc.T @ jc - b.T @ jnp.linalg.solve(a, b)
    v = jc.T @ r - b.T @ jnp.linalg.solve(a, ju.T @ r)
    return s, v


@functools.cache
def _batched_camera_terms():
    """`_camera_terms` over a sample of pixels, a hot kernel: one program per stack setup
    (static) and sample shape (made on first use: the compiler options ask for the
    backend)."""
    return jax.jit(jax.vmap(_camera_terms, in_axes=(0, 0, 0, 0, None, None, None, None)),
                   static_argnums=7, compiler_options=kernel_options(wide_vectors=False))


def _solve_camera(setup, flat, vflat, r2, pick, data, tile, devices, n_sample, iterations,
                  background=True, vignetting=True) -> MapCamera:
    """The camera common to the stack, on a sample of pixels: each round fits the pixels
    (on the targets corrected by the camera so far), then takes the Gauss–Newton step of
    the joint problem in the camera with every pixel's parameters eliminated; pixels
    whose cost is far above the median are left out from the second round.
    (Alternating closed-form gains and pixel fits crawls here: a first-order grey's
    brightness trades gain against retardation.) ``background`` and ``vignetting``:
    whether those are fitted (else 0)."""
    cam = MapCamera(np.ones(3), np.zeros(3), 0.0)
    free = np.r_[[True] * 3, [bool(background)] * 3, [bool(vignetting)]]
    rng = np.random.default_rng(0)
    sample = pick if pick.size <= n_sample else rng.choice(pick, n_sample, False)
    setup_s = _Setup(**{**setup.__dict__, "steps": max(setup.steps, 2)})
    dtype = jnp.result_type(float)
    for round_ in range(int(iterations)):
        t, w = corrected(flat[sample], vflat[sample], r2[sample], cam)
        g = jnp.asarray(cam.gains, dtype)
        u, cost, _, _ = _run_tiled(setup_s, t, w, g, data, tile, devices)
        if round_ == 1:
            # pixels that the crystal's model does not explain (another mineral, a
            # boundary's mixed colours, dirt) would pull the camera: from the second round
            # on, the sample keeps those within 9 × the median cost
            keep = np.asarray(cost) <= 9.0 * np.median(cost)
            if keep.sum() >= 16 and not keep.all():
                sample, u, t, w = sample[keep], u[keep], t[keep], w[keep]
        s, v = _batched_camera_terms()(jnp.asarray(u, dtype), jnp.asarray(t, dtype),
                                     jnp.asarray(w, dtype), jnp.asarray(r2[sample], dtype),
                                     g, jnp.asarray(cam.vignetting, dtype), data, setup)
        s = np.asarray(s, float).sum(0)[np.ix_(free, free)]
        v = np.asarray(v, float).sum(0)[free]
        step = np.zeros(7)
        step[free] = -np.linalg.solve(s + 1e-12 * np.trace(s) * np.eye(len(v)), v)
        gains = np.maximum(cam.gains + step[:3], 1e-3 * np.max(cam.gains))
        cam = MapCamera(gains, cam.background + step[3:6],
                        float(np.clip(cam.vignetting + step[6], *_VIGNETTING_BOUNDS)))
        if np.max(np.abs(step)) < 1e-4 * np.max(gains):
            break
    return cam
