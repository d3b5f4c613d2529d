"""The biaxial slab's pupil fields for any wave direction in closed form: conoscopy's
ray kernel for biaxial crystals.

The same physics as `tsjax.optics._biaxial_slab.biaxial_slab_vectors` (the modes of
`tsjax.optics._biaxial`, exact Fresnel faces, one pass), written as scalar arithmetic in
the frame of the plane of incidence, as `tsjax.optics._oblique` is for uniaxial crystals,
whose closed-form faces (`oblique_faces`) it shares: the indicatrix is turned by −β, the
azimuth of K, so that the wave is ``(kt, 0, kz)``; each mode's tangential fields come
from its adjugate column ``E`` (unnormalised: a mode's scale cancels between the faces)
with ``H_x = −kz E_y``, ``H_y = kz E_x − kt E_z``. The tests check it against the general
2 × 2 solution to ~1e-12 in float64.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ._absorption import Coupled, coupling, loss_tensor
from ._biaxial import (
    _adjugate_column,
    _principal,
    _sheet_u,
    entries,
    principal_differences,
)
from ._modes import safe_sqrt
from ._oblique import oblique_faces

__all__ = ["biaxial_oblique_vectors"]


def _apply(r, v):
    """``R v`` of a principal-frame triple, as a triple (``r`` nested tuples)."""
    return tuple(r[j][0] * v[0] + r[j][1] * v[1] + r[j][2] * v[2] for j in range(3))


def _tangential(e, kt, kz):
    """``(E_x, E_y, H_x, H_y)`` of the field ``e`` of the wave ``(kt, 0, kz)``."""
    return e[0], e[1], -kz * e[1], kz * e[0] - kt * e[2]


def _pair(r, kt, kzb_signed, us, d1, d3, eta, eps):
    """The tangential fields of the two waves ``kz = kzb_signed + u`` of one direction."""
    zero = jnp.zeros_like(kt)
    waves, cols, degenerate = [], [], None
    for u in us:
        kz = kzb_signed + u
        col, level = _adjugate_column(*_principal(r, kt, zero, kz), (2 * kzb_signed + u) * u,
                                      d1, d3)
        size = col[0] * col[0] + col[1] * col[1] + col[2] * col[2]
        flat = size <= (16 * eps * level) ** 2
        degenerate = flat if degenerate is None else degenerate | flat
        cols.append(col)
        waves.append(kz)
    out, fields = [], []
    for m, kz in enumerate(waves):
        e_mode = _apply(r, cols[m])
        # the degenerate pair E = ε⁻¹ D, D = s = (0, 1, 0) and D = k × s = (−kz, 0, kt)
        d = (zero, zero + 1, zero) if m == 0 else (-kz, zero, kt)
        dp = _principal(r, *d)
        e_iso = _apply(r, tuple(eta[i] * dp[i] for i in range(3)))
        e = tuple(jnp.where(degenerate, i, c) for i, c in zip(e_iso, e_mode, strict=True))
        out.append(_tangential(e, kt, kz))
        fields.append(e)
    return out, fields


def biaxial_oblique_vectors(n_alpha, n_beta, n_gamma, r, kx, ky, polarizer_rad, n_in, n_out,
                            pre=(1.0, 1.0), post=(1.0, 1.0), factor=None, absorption=None):
    """`biaxial_slab_vectors` for the ``"fresnel"`` model, in closed form.

    Arguments as `tsjax.optics._oblique.oblique_slab_vectors`, with the principal indices
    and the rotation ``r`` ((..., 3, 3), columns the indicatrix X, Y, Z in the specimen
    frame, stage turned) in place of ``n_o, n_e, axis``.

    Returns:
        ``(w0, w1, kz0, dkz)``: the fast and slow paths' pupil fields as pairs
        ``(w_x, w_y)``, the fast wave's kz and ``kz_slow − kz_fast``; with ``absorption``
        ``(κ_α, κ_β, κ_γ)``, a fifth entry: the waves as a
        `tsjax.optics._absorption.Coupled`, whose absorption couples them.
    """
    k2 = kx * kx + ky * ky
    ok = k2 > 0
    inv_kt = jax.lax.rsqrt(jnp.where(ok, k2, 1))
    cb = jnp.where(ok, kx * inv_kt, 1)
    sb = jnp.where(ok, ky * inv_kt, 0)
    kt = kx * cb + ky * sb
    q = entries(r)
    # the indicatrix in the frame of the plane of incidence (rows x', y', z)
    rp = (tuple(cb * q[0][i] + sb * q[1][i] for i in range(3)),
          tuple(cb * q[1][i] - sb * q[0][i] for i in range(3)), q[2])
    eb, d1, d3 = principal_differences(n_alpha, n_beta, n_gamma)
    zero = jnp.zeros_like(kt)
    kzb = safe_sqrt(eb - k2)
    u0, u1, b0, b1 = (_sheet_u(rp, kt, zero, sign * kzb, eb, d1, d3, outer)
                      for sign in (1, -1) for outer in (False, True))
    # computed once: XLA's CPU fusion would otherwise copy the Newton iterations into
    # each of their many consumers
    kzb, u0, u1, b0, b1 = jax.lax.optimization_barrier((kzb, u0, u1, b0, b1))
    eps = float(jnp.finfo(jnp.result_type(kzb)).eps)
    eta = (1 / (n_alpha * n_alpha), 1 / eb, 1 / (n_gamma * n_gamma))
    (f0, f1), forward = _pair(rp, kt, kzb, (u0, u1), d1, d3, eta, eps)
    (g0, g1), _ = _pair(rp, kt, -kzb, (b0, b1), d1, d3, eta, eps)
    if absorption is None:
        w0, w1 = oblique_faces(f0, f1, g0, g1, k2, cb, sb, polarizer_rad, n_in, n_out, pre,
                               post, factor)
        return w0, w1, kzb + u0, u1 - u0
    x, t = oblique_faces(f0, f1, g0, g1, k2, cb, sb, polarizer_rad, n_in, n_out, pre, post,
                         factor, factored=True)
    flux = tuple(f[0] * f[3] - f[1] * f[2] for f in (f0, f1))
    loss = coupling(*(_principal(rp, *e) for e in forward), *flux,
                    loss_tensor((n_alpha, n_beta, n_gamma), absorption))
    w0, w1 = ((xm[0] * tm, xm[1] * tm) for xm, tm in zip(x, t, strict=True))
    return w0, w1, kzb + u0, u1 - u0, Coupled(x, t, flux, loss)
