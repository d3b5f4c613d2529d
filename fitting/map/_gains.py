"""The camera's per-channel gains, common to a map's stack, solved first on a sample of
pixels (a Gauss–Newton step in the gains with every pixel's parameters eliminated)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ._physics import _model, _Setup
from ._solve import _bound_residual, _linearised
from ._tiles import _run_tiled


def _gain_terms(u, target, weight, gains, data, setup):
    """One pixel's share of the Gauss–Newton step on the gains with its own parameters
    eliminated (Schur complement): ``(S (3, 3), v (3,))``, the step being −(ΣS)⁻¹ Σv."""
    ju, r = _linearised(_bound_residual(target, weight, gains, data, setup), u)
    m = _model(u, data, setup) * jnp.sqrt(weight)[:, None]  # ∂r/∂g_c, channel by channel
    jg = (m[:, :, None] * jnp.eye(3)[None]).reshape(-1, 3)
    a = ju.T @ ju + 1e-12 * jnp.eye(2)
    b = ju.T @ jg
    s = jg.T @ jg - b.T @ jnp.linalg.solve(a, b)
    v = jg.T @ r - b.T @ jnp.linalg.solve(a, ju.T @ r)
    return s, v


# one program per stack setup (static) and sample shape
_batched_gain_terms = jax.jit(jax.vmap(_gain_terms, in_axes=(0, 0, 0, None, None, None)),
                              static_argnums=5)


def _solve_gains(setup, flat, vflat, pick, data, tile, devices, n_sample, iterations):
    """The camera's per-channel gains, common to the stack, on a sample of pixels: each
    round fits the pixels, then takes the Gauss–Newton step of the joint problem in the
    gains with every pixel's parameters eliminated. (Alternating closed-form gains and
    pixel fits crawls here: a first-order grey's brightness trades gain against
    retardation.)"""
    gains = np.ones(3)
    rng = np.random.default_rng(0)
    sample = pick if pick.size <= n_sample else rng.choice(pick, n_sample, False)
    setup_s = _Setup(**{**setup.__dict__, "steps": max(setup.steps, 2)})
    t, w = flat[sample], vflat[sample]
    dtype = jnp.result_type(float)
    for _ in range(int(iterations)):
        g = jnp.asarray(gains, dtype)
        u, _, _, _ = _run_tiled(setup_s, t, w, g, data, tile, devices)
        s, v = _batched_gain_terms(jnp.asarray(u, dtype), jnp.asarray(t, dtype),
                                   jnp.asarray(w, dtype), g, data, setup)
        step = -np.linalg.solve(np.asarray(s).sum(0) + 1e-12 * np.eye(3),
                                np.asarray(v).sum(0))
        gains = np.maximum(gains + step, 1e-3 * np.max(gains))
        if np.max(np.abs(step)) < 1e-4 * np.max(gains):
            break
    return gains
