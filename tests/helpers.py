"""Shared scenes, tolerances and utilities for the tests."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import tsjax

# Named tolerances, one per dtype.
ATOL = {jnp.float32: 1e-4, jnp.float64: 1e-10}
FD_RTOL = 1e-5  # gradients against float64 central differences


def cast(tree, dtype):
    """Every floating array leaf of ``tree`` as ``dtype``."""
    return jax.tree.map(lambda x: x.astype(dtype) if eqx.is_inexact_array(x) else x, tree)


def random_plates(n, seed=0, max_thickness_um=60.0, birefringence=(-0.2, 0.2)):
    """``n`` random plates with constant indices, as lists of (plate, dict of params)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        n_o = rng.uniform(1.45, 1.9)
        dn = rng.uniform(*birefringence)
        p = dict(
            n_o=n_o,
            n_e=n_o + dn,
            thickness_um=rng.uniform(0.5, max_thickness_um),
            tilt_deg=rng.uniform(0, 180),
            azimuth_deg=rng.uniform(-180, 180),
        )
        m = tsjax.UniaxialMaterial(n_o=p["n_o"], n_e=p["n_e"])
        out.append((tsjax.Plate(m, p["thickness_um"], p["tilt_deg"], p["azimuth_deg"]), p))
    return out


def e_index_normal(n_o, n_e, tilt_rad):
    """Index of the e wave travelling along the normal, axis tilted by ``tilt_rad``."""
    return n_o * n_e / np.sqrt(n_o**2 * np.sin(tilt_rad) ** 2 + n_e**2 * np.cos(tilt_rad) ** 2)


def central_difference(f, x, h=1e-6):
    return (f(x + h) - f(x - h)) / (2 * h)
