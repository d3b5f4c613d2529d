"""Plane-wave modes of isotropic and uniaxial media, as pure functions.

Conventions (fixed; see the README):

- z is the direction of travel and the plate normal.
- A plane wave is labelled by its reduced transverse wave vector ``(kx, ky)`` (units of
  k0 = 2π/λ), the same in every planar layer. ``kz`` is in the same units, so a layer of
  thickness d adds the phase ``k0 · kz · d``; fields go as exp(i(k·r − ωt)).
- In an isotropic medium the Jones basis is (p, s) with (p, s, k̂) right-handed and
  ``s = (−sin β, cos β, 0)``, β the azimuth of (kx, ky); at normal incidence p = x, s = y.
- The optic axis is ``c = (sin t cos a, sin t sin a, cos t)``.

Every function broadcasts over leading axes; vectors carry a trailing axis of 3. The
fields returned are those of unit electric-field amplitude, with the magnetic field in
units of E/Z0 (``H = k × E`` in reduced units).
"""

from __future__ import annotations

import jax.numpy as jnp

__all__ = [
    "optic_axis",
    "isotropic_kz",
    "uniaxial_kz",
    "isotropic_modes",
    "uniaxial_modes",
    "transverse_basis",
]


def safe_sqrt(x):
    """`sqrt(max(x, 0))` whose gradient is finite (zero) at and below zero."""
    ok = x > 0
    return jnp.where(ok, jnp.sqrt(jnp.where(ok, x, 1)), 0)


def _dot(a, b):
    # written out: XLA on CPU does not fuse a reduction over a trailing axis of 3
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _cross(a, b):
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return jnp.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


def optic_axis(tilt_rad, azimuth_rad):
    """Unit optic axis `(sin t cos a, sin t sin a, cos t)`; shape (..., 3)."""
    st = jnp.sin(tilt_rad)
    return jnp.stack(
        [st * jnp.cos(azimuth_rad), st * jnp.sin(azimuth_rad), jnp.cos(tilt_rad) + 0 * st],
        axis=-1,
    )


def transverse_basis(kx, ky):
    """`(cos β, sin β)` of the transverse wave vector; β = 0 at normal incidence."""
    k2 = kx * kx + ky * ky
    ok = k2 > 0
    inv = 1 / jnp.sqrt(jnp.where(ok, k2, 1))
    cb = jnp.where(ok, kx * inv, 1)
    sb = jnp.where(ok, ky * inv, 0)
    return cb, sb, safe_sqrt(k2)


def isotropic_kz(n, kx, ky):
    """`kz = sqrt(n² − kx² − ky²)` of the forward wave in an isotropic medium."""
    return safe_sqrt(n * n - kx * kx - ky * ky)


def uniaxial_kz(n_o, n_e, axis, kx, ky):
    """Normal components of the forward o and e wave vectors in a uniaxial medium.

    The e wave satisfies the index ellipsoid ``k·ε·k = n_o² n_e²`` with
    ``ε = n_o² I + (n_e² − n_o²) c cᵀ``: a quadratic ``A kz² + 2B kz + C = 0``. Its
    difference from ``kz_o = sqrt(n_o² − K²)`` is written without cancellation,

        kz_e − kz_o = Δ/A · (−c_z (K·c_t) + G / (n_o sqrt(D') + A kz_o)),
        Δ = (n_e − n_o)(n_e + n_o),  A = n_o² + Δ c_z²,
        D' = A (n_e² − K²) − Δ (K·c_t)²,
        G = A n_o² |c_t|² + A K² c_z² − n_o² (K·c_t)²,

    so that it is proportional to Δ and keeps its relative accuracy in float32 however
    thick the plate (the naive root loses ~1e-3 rad on a 1 mm plate).

    Returns:
        ``(kz_o, dkz, kz_e_backward)``: the o-wave kz, the difference ``kz_e − kz_o`` of
        the forward waves, and the kz of the backward (reflected) e wave.
    """
    cx, cy, cz = axis[..., 0], axis[..., 1], axis[..., 2]
    k2 = kx * kx + ky * ky
    kc = kx * cx + ky * cy
    ct2 = cx * cx + cy * cy
    no2 = n_o * n_o
    delta = (n_e - n_o) * (n_e + n_o)
    a = no2 + delta * cz * cz
    kz_o = safe_sqrt(no2 - k2)
    sqrt_d = n_o * safe_sqrt(a * (no2 + delta - k2) - delta * kc * kc)
    g = a * no2 * ct2 + a * k2 * cz * cz - no2 * kc * kc
    b_over_a = delta * cz * kc / a
    dkz = delta / a * (-cz * kc + g / (sqrt_d + a * kz_o))
    kz_e_back = -b_over_a - sqrt_d / a
    return kz_o, dkz, kz_e_back


def _wave_vector(kx, ky, kz):
    return jnp.stack([kx, ky, kz], axis=-1)


def _s_vector(cb, sb):
    return jnp.stack([-sb, cb, jnp.zeros_like(cb)], axis=-1)


def isotropic_modes(n, kx, ky, kz):
    """Unit-amplitude (p, s) modes of an isotropic medium for the wave ``(kx, ky, kz)``.

    ``kz`` may be negative (a backward wave). Returns ``(E, H)``, each (..., 3, 2) with the
    last axis (p, s); (p, s, k̂) is right-handed for either direction.
    """
    cb, sb, kt = transverse_basis(kx, ky)
    s = _s_vector(cb, sb)
    p = jnp.stack([kz * cb, kz * sb, -kt], axis=-1) / n[..., None]
    k = _wave_vector(kx, ky, kz)
    e = jnp.stack([p, s], axis=-1)
    h = jnp.stack([_cross(k, p), _cross(k, s)], axis=-1)
    return e, h


def _safe_unit(v):
    """``v / |v|``, finite (and with finite gradients) where ``v`` vanishes."""
    n2 = _dot(v, v)
    ok = n2 > 0
    return v / jnp.sqrt(jnp.where(ok, n2, 1))[..., None]


def uniaxial_modes(n_o, axis, kx, ky, kz_o, kz_e):
    """Unit-amplitude o and e modes of a uniaxial medium; ``(E, H)``, each (..., 3, 2).

    The o field is along ``k_o × c``; the e field along ``c − (k_e·c) k_e / n_o²`` (the
    direction for which ``D = εE`` is transverse). Both vanish along the optic axis,
    where the medium is isotropic for the wave, and near it they are dominated by
    rounding. So within an angle ~sqrt(eps) of the axis (3e-4 rad in float32, 1.5e-8 in
    float64) both modes switch *together* to the isotropic pair (s, k̂_e × s): the
    retardation there is ~Δ·angle², so the switch changes T by far less than rounding,
    and values and gradients stay finite.
    """
    cb, sb, _ = transverse_basis(kx, ky)
    s = _s_vector(cb, sb)
    k_o = _wave_vector(kx, ky, kz_o)
    k_e = _wave_vector(kx, ky, kz_e)
    no2 = n_o * n_o
    u = _cross(k_o, axis)
    eps = float(jnp.finfo(jnp.result_type(u)).eps)
    isotropic = (_dot(u, u) <= eps * no2)[..., None]
    v_e = axis - (_dot(k_e, axis) / no2)[..., None] * k_e
    k_e_hat = k_e / jnp.sqrt(_dot(k_e, k_e))[..., None]
    e_o = jnp.where(isotropic, s, _safe_unit(u))
    e_e = jnp.where(isotropic, _safe_unit(_cross(k_e_hat, s)), _safe_unit(v_e))
    e = jnp.stack([e_o, e_e], axis=-1)
    h = jnp.stack([_cross(k_o, e_o), _cross(k_e, e_e)], axis=-1)
    return e, h


def poynting_z(e, h):
    """z-component of ``E × H`` for each mode column of (..., 3, M) fields: (..., M)."""
    return e[..., 0, :] * h[..., 1, :] - e[..., 1, :] * h[..., 0, :]
