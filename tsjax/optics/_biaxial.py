"""Plane-wave modes of a general non-absorbing anisotropic (biaxial) medium, as pure
functions.

Conventions as in `tsjax.optics._modes`: z the plate normal and direction of travel,
``(kx, ky)`` the reduced transverse wave vector, ``kz`` in the same units, fields of unit
amplitude with ``H = k × E``. The medium is given by its principal indices
``n_α ≤ n_β ≤ n_γ`` and a rotation ``R`` (..., 3, 3) whose columns are the indicatrix
axes X, Y, Z in the specimen frame; ``ε = R diag(n_α², n_β², n_γ²) Rᵀ``.

**The k_z roots, in difference form.** With ``k_i`` the components of ``k`` in the
principal frame, write ``q = k² − n_β²`` and the small principal differences
``δ₁ = n_α² − n_β² ≤ 0``, ``δ₃ = n_γ² − n_β² ≥ 0``. The Fresnel equation
``det(ε + k kᵀ − k² I) = 0`` then reads (the cubic terms cancel exactly)

    A q² − B q + C = 0,   A = n_β² + δ₁ + δ₃,
    B = δ₁δ₃ + k₂²(δ₁ + δ₃) + k₁² δ₃ + k₃² δ₁,   C = k₂² δ₁ δ₃ ≤ 0,

whose discriminant ``B² − 4AC = B² + 4A k₂² |δ₁| δ₃`` is a sum of non-negative terms:
no cancellation, and it vanishes only along the optic axes (k₂ = 0, B = 0), where the
two sheets of the wave-vector surface touch. For a given transverse ``K`` each sheet's
root is ``kz = σ kz_β + u`` (σ = +1 forward, −1 backward, ``kz_β = sqrt(n_β² − K²)``),
with the small unknown ``u`` solving ``G(u) = 2σ kz_β u + u² − q_±(k(u)) = 0``, where
``q_±`` are the roots of the quadratic (taken in their cancellation-free forms). Since
``|dq_±/du| ≪ 2 kz``, G is monotone and Newton's method converges from the guess
``q_±(k(0))`` (quadratically away from the optic axes, and at least linearly, by the
ratio of the birefringence to the index, across them). Everything is a small quantity
computed from products of small quantities, so ``u_outer − u_inner`` — the phase
difference of the two modes — keeps its relative accuracy in float32 however thick the
plate. The last Newton step is written so that derivatives are those of the implicit
function (exact, cheap, and finite along the axes).

**Mode order.** Mode 0 is the inner sheet (the fast wave, smaller index), mode 1 the
outer (slow) one: ``dkz = kz₁ − kz₀ ≥ 0``. For a uniaxial crystal written as biaxial the
order is (o, e) when positive and (e, o) when negative.

**Fields.** ``E`` is a column of ``adj(ε + kkᵀ − k² I)`` (rank one where the root is
simple: every column is parallel to the mode's E), the one of the largest diagonal
entry, in the principal frame with diagonal ``a = (δ₁ − q, −q, δ₃ − q)`` — again small
quantities. Along an optic axis the adjugate vanishes (any D ⊥ k is a mode); where
either mode's column falls to the rounding level of its entries (within an angle ~ε of
an axis), both modes switch together to the degenerate pair ``E = ε⁻¹ D`` with
``D = s`` and ``D = k̂ × s``. Near the axis the fields turn quickly but the retardation
vanishes linearly with the angle, so the transmittance's error stays at the rounding
level ~ε·k₀dΔn and values and gradients stay finite.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ._modes import safe_sqrt, transverse_basis

__all__ = [
    "principal_differences",
    "biaxial_kz",
    "biaxial_fields",
    "biaxial_modes",
    "section_indices",
    "euler_rotation",
]


def principal_differences(n_alpha, n_beta, n_gamma):
    """``(n_β², δ₁, δ₃)`` with ``δ₁ = n_α² − n_β²`` and ``δ₃ = n_γ² − n_β²``, each
    difference of squares factored (no cancellation)."""
    return (n_beta * n_beta, (n_alpha - n_beta) * (n_alpha + n_beta),
            (n_gamma - n_beta) * (n_gamma + n_beta))


def entries(r):
    """A rotation as nested tuples ``r[j][i]`` of arrays (an array (..., 3, 3), or nested
    tuples already)."""
    if isinstance(r, tuple):
        return r
    return tuple(tuple(r[..., j, i] for i in range(3)) for j in range(3))


def _principal(r, kx, ky, kz):
    """Components ``(k₁, k₂, k₃)`` of ``(kx, ky, kz)`` along the columns of ``r``."""
    r = entries(r)
    return tuple(r[0][i] * kx + r[1][i] * ky + r[2][i] * kz for i in range(3))


def _q_roots(k1, k2, k3, eb, d1, d3):
    """``(q_inner, q_outer)`` of ``A q² − B q + C = 0`` in cancellation-free form, with
    their derivatives along ``(dk1, dk2, dk3)`` supplied later; also ``(A, B, C, s)``."""
    a = eb + d1 + d3
    s1, s2, s3 = k1 * k1, k2 * k2, k3 * k3
    b = d1 * d3 + s2 * (d1 + d3) + s1 * d3 + s3 * d1
    c = s2 * d1 * d3
    disc = b * b - 4 * a * c  # = B² + 4A k₂²|δ₁|δ₃ >= 0 term by term
    s = safe_sqrt(disc)
    pos = b >= 0
    big = jnp.where(pos, b + s, b - s)  # |B| + s, with B's sign
    ok = big != 0
    small = jnp.where(ok, 2 * c / jnp.where(ok, big, 1), 0)
    large = big / (2 * a)
    q_in = jnp.where(pos, small, large)
    q_out = jnp.where(pos, large, small)
    return q_in, q_out, (a, b, c, s)


def _q_derivative(k1, k2, k3, r1, r2, r3, d1, d3, abcs, outer):
    """d q_±/du along ``k(u) = k + u r``."""
    a, b, _, s = abcs
    db = 2 * (k1 * r1 * d3 + k2 * r2 * (d1 + d3) + k3 * r3 * d1)
    dc = 2 * k2 * r2 * d1 * d3
    ok = s > 0
    ds = jnp.where(ok, (b * db - 2 * a * dc) / jnp.where(ok, s, 1), 0)
    return (db + jnp.where(outer, ds, -ds)) / (2 * a)


def _newton_steps(dtype) -> int:
    # steps before the last (live) one: errors ≤ 3e-8 (float32) and 4e-15 (float64) in k_z
    # over birefringences to 0.25 and K to 0.99 n_α
    return 2 if jnp.finfo(dtype).bits <= 32 else 3


def _residual(u, c, r3, eb, d1, d3, kzb_signed, outer):
    """``G(u)`` and ``G'(u)`` of one sheet: ``c`` the principal components of k at u = 0,
    ``r3`` those of z."""
    k1, k2, k3 = (c[i] + u * r3[i] for i in range(3))
    q_in, q_out, abcs = _q_roots(k1, k2, k3, eb, d1, d3)
    g = (2 * kzb_signed + u) * u - jnp.where(outer, q_out, q_in)
    dg = 2 * (kzb_signed + u) - _q_derivative(k1, k2, k3, *r3, d1, d3, abcs, outer)
    return g, dg


def _sheet_u(r, kx, ky, kzb_signed, eb, d1, d3, outer):
    """``u`` of the sheet ``outer`` (a boolean array: the outer sheet, else the inner) for
    the wave ``kz = kzb_signed + u``."""
    c = _principal(r, kx, ky, kzb_signed)  # k at u = 0
    r3 = entries(r)[2]
    # the guess: q at k(0), then 2σ kz_β u + u² = q solved for u without cancellation
    q0_in, q0_out, _ = _q_roots(*c, eb, d1, d3)
    q0 = jnp.where(outer, q0_out, q0_in)
    root = jnp.sqrt(jnp.maximum(kzb_signed * kzb_signed + q0, 0))
    sigma = jnp.where(kzb_signed >= 0, 1, -1).astype(q0.dtype)
    # (at most half of kz_β away, so that it starts on the right side of the sheet)
    guess = jnp.maximum(q0 / (jnp.abs(kzb_signed) + root), -0.5 * jnp.abs(kzb_signed))
    u = jax.lax.stop_gradient(sigma * guess)
    frozen = jax.lax.stop_gradient((c, r3, eb, d1, d3, kzb_signed))
    kzb_frozen = frozen[-1]
    for _ in range(_newton_steps(u.dtype)):
        g, dg = _residual(u, *frozen, outer)
        step = g / dg
        # the forward and backward crossings of a sheet are roots of the same G: a step
        # may not take more than half of σ kz (which is > 0 at the root, |K| < n_α),
        # so that the iteration keeps to its own crossing near grazing incidence
        limit = 0.5 * sigma * (kzb_frozen + u)
        u = u - sigma * jnp.minimum(sigma * step, limit)
    # one last step with live inputs and a frozen slope: its value is the converged root
    # (to the square of the error), its derivative −∂G/∂θ / G', that of the implicit root
    g, dg = _residual(u, c, r3, eb, d1, d3, kzb_signed, outer)
    return u - g / jax.lax.stop_gradient(dg)


def _stacked(values, n, shape):
    """Each of ``values`` broadcast to ``shape`` with a leading axis of 1 (rank-explicit),
    to meet arrays of ``n`` stacked waves."""
    del n
    return [jnp.broadcast_to(v, shape)[None] for v in values]


def _roots(n_alpha, n_beta, n_gamma, r, kx, ky):
    """``(kzb, u0, u1, b0, b1)``: kz_β and the u of the forward inner and outer and the
    backward inner and outer waves (solved together, stacked on a leading axis)."""
    eb, d1, d3 = principal_differences(n_alpha, n_beta, n_gamma)
    kzb = safe_sqrt(eb - kx * kx - ky * ky)
    shape = jnp.broadcast_shapes(*(jnp.shape(v) for v in (kzb, d1, d3, kx, ky)),
                                 r.shape[:-2])
    lead = (4,) + (1,) * len(shape)
    sign = jnp.asarray([1, 1, -1, -1], kzb.dtype).reshape(lead)
    outer = jnp.asarray([False, True, False, True]).reshape(lead)
    eb4, d14, d34, kx4, ky4, kzb4 = _stacked((eb, d1, d3, kx, ky, kzb), 4, shape)
    r4 = jnp.broadcast_to(r, shape + (3, 3))[None]
    u = _sheet_u(r4, kx4, ky4, sign * kzb4, eb4, d14, d34, outer)
    return (jnp.broadcast_to(kzb, shape), u[0], u[1], u[2], u[3])


def biaxial_kz(n_alpha, n_beta, n_gamma, r, kx, ky):
    """The forward and backward ``kz`` of both sheets.

    Arguments (broadcast together; ``r`` with two trailing axes of 3):
        n_alpha, n_beta, n_gamma: principal indices.
        r: (..., 3, 3) rotation, columns the indicatrix X, Y, Z in the specimen frame.
        kx, ky: reduced transverse wave vector.

    Returns:
        ``(kz0, dkz, kz_back)``: the forward inner (fast) wave's kz, the difference
        ``kz1 − kz0 ≥ 0`` of the forward outer and inner waves, and the pair
        ``(kz0_back, kz1_back)`` of the backward inner and outer waves.
    """
    kzb, u0, u1, b0, b1 = _roots(n_alpha, n_beta, n_gamma, r, kx, ky)
    return kzb + u0, u1 - u0, (b0 - kzb, b1 - kzb)


def _adjugate_column(k1, k2, k3, q, d1, d3):
    """E (principal frame) of the mode with ``q = k² − n_β²``: the column of
    adj(diag(a) + kkᵀ), a = (δ₁ − q, −q, δ₃ − q), of the largest diagonal entry; and the
    rounding level of its entries."""
    a1, a2, a3 = d1 - q, -q, d3 - q
    s1, s2, s3 = k1 * k1, k2 * k2, k3 * k3
    m1 = a2 * a3 + s2 * a3 + s3 * a2
    m2 = a1 * a3 + s1 * a3 + s3 * a1
    m3 = a1 * a2 + s1 * a2 + s2 * a1
    o12, o13, o23 = -k1 * k2 * a3, -k1 * k3 * a2, -k2 * k3 * a1
    c1 = (m1, o12, o13)
    c2 = (o12, m2, o23)
    c3 = (o13, o23, m3)
    pick1 = (jnp.abs(m1) >= jnp.abs(m2)) & (jnp.abs(m1) >= jnp.abs(m3))
    pick2 = ~pick1 & (jnp.abs(m2) >= jnp.abs(m3))
    col = tuple(jnp.where(pick1, x, jnp.where(pick2, y, z)) for x, y, z in zip(c1, c2, c3,
                                                                                strict=True))
    scale = jnp.abs(d1) + jnp.abs(d3) + jnp.abs(q)  # the a's absolute rounding / eps
    level = scale * (s1 + s2 + s3 + scale)
    return col, level


def _to_specimen(r, v):
    """``R v`` for a principal-frame triple ``v``: (..., 3)."""
    return jnp.stack([r[..., j, 0] * v[0] + r[..., j, 1] * v[1] + r[..., j, 2] * v[2]
                      for j in range(3)], axis=-1)


def _cross(a, b):
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return jnp.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


def _unit(v):
    n2 = v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2]
    ok = n2 > 0
    return v / jnp.sqrt(jnp.where(ok, n2, 1))[..., None]


def biaxial_fields(n_alpha, n_beta, n_gamma, r, kx, ky, kzb_signed, u0, u1):
    """Unit-amplitude E and H (each (..., 3, 2), columns the modes) of the two waves
    ``kz = kzb_signed + u0`` (inner sheet) and ``kzb_signed + u1`` (outer) of one direction
    of travel (``kzb_signed = ±kz_β``); see the module's docstring for the switch to the
    degenerate pair along an optic axis."""
    eb, d1, d3 = principal_differences(n_alpha, n_beta, n_gamma)
    eps = float(jnp.finfo(jnp.result_type(u0)).eps)
    cb, sb, _ = transverse_basis(kx, ky)
    s_vec = jnp.stack([-sb, cb, jnp.zeros_like(cb)], axis=-1)
    # the inverse permittivity in the principal frame, for the degenerate pair E = ε⁻¹ D
    eta = (1 / (n_alpha * n_alpha), 1 / eb, 1 / (n_gamma * n_gamma))
    waves, cols, degenerate = [], [], None
    for u in (u0, u1):
        kz = kzb_signed + u
        k1, k2, k3 = _principal(r, kx, ky, kz)
        col, level = _adjugate_column(k1, k2, k3, (2 * kzb_signed + u) * u, d1, d3)
        size = col[0] * col[0] + col[1] * col[1] + col[2] * col[2]
        flat = size <= (16 * eps * level) ** 2
        degenerate = flat if degenerate is None else degenerate | flat
        cols.append(col)
        waves.append(jnp.stack([kx + 0 * kz, ky + 0 * kz, kz], axis=-1))
    e_out = []
    for m, k in enumerate(waves):
        e_mode = _unit(_to_specimen(r, cols[m]))
        d = s_vec if m == 0 else _unit(_cross(k, s_vec))
        dp = _principal(r, d[..., 0], d[..., 1], d[..., 2])
        e_iso = _unit(_to_specimen(r, tuple(eta[i] * dp[i] for i in range(3))))
        e_out.append(jnp.where(degenerate[..., None], e_iso, e_mode))
    h = [_cross(k, e) for k, e in zip(waves, e_out, strict=True)]
    return jnp.stack(e_out, axis=-1), jnp.stack(h, axis=-1)


def biaxial_modes(n_alpha, n_beta, n_gamma, r, kx, ky):
    """The four modes for the transverse ``(kx, ky)``: ``(kz0, dkz, e_fwd, h_fwd, e_bwd,
    h_bwd)`` with the fields (..., 3, 2) (inner sheet first)."""
    kzb, u0, u1, b0, b1 = _roots(n_alpha, n_beta, n_gamma, r, kx, ky)
    shape = kzb.shape
    # the forward and the backward pairs together, stacked on a leading axis
    na, nb, ng, kx2, ky2 = _stacked((n_alpha, n_beta, n_gamma, kx, ky), 2, shape)
    r2 = jnp.broadcast_to(r, shape + (3, 3))[None]
    e, h = biaxial_fields(na, nb, ng, r2, kx2, ky2, jnp.stack([kzb, -kzb]),
                          jnp.stack([u0, b0]), jnp.stack([u1, b1]))
    return kzb + u0, u1 - u0, e[0], h[0], e[1], h[1]


def section_indices(n_alpha, n_beta, n_gamma, r):
    """The two waves travelling along the plate normal z, in closed form: the indicatrix
    section normal to z.

    Returns ``(n_fast, dn, psi_fast)``: the smaller index, ``n_slow − n_fast ≥ 0``
    (without cancellation), and the azimuth (radians, from +x towards +y) of the fast
    wave's vibration direction (the slow one is at ``psi_fast + π/2``). With
    ``η = ε⁻¹ = η_β I + R diag(h₁, 0, h₃) Rᵀ``, the transverse block's eigenvalues are
    ``η_β + μ±``, ``μ± = (P + T)/2 ± sqrt(((P − T)/2)² + Q²)``.
    """
    eb, d1, d3 = principal_differences(n_alpha, n_beta, n_gamma)
    ea, eg = n_alpha * n_alpha, n_gamma * n_gamma
    h1, h3 = -d1 / (ea * eb), -d3 / (eb * eg)  # 1/ε_α − 1/ε_β >= 0, 1/ε_γ − 1/ε_β <= 0
    x1, x3 = r[..., 0, 0], r[..., 0, 2]
    y1, y3 = r[..., 1, 0], r[..., 1, 2]
    p = h1 * x1 * x1 + h3 * x3 * x3
    t = h1 * y1 * y1 + h3 * y3 * y3
    q = h1 * x1 * y1 + h3 * x3 * y3
    half = 0.5 * (p - t)
    rad = safe_sqrt(half * half + q * q)
    mean = 0.5 * (p + t)
    eta_b = 1 / eb
    big, small = eta_b + mean + rad, eta_b + mean - rad  # fast, slow
    sf, ss = jnp.sqrt(big), jnp.sqrt(small)
    n_fast = 1 / sf
    dn = 2 * rad / (sf * ss * (sf + ss))
    ok = rad > 0
    psi = 0.5 * jnp.arctan2(jnp.where(ok, 2 * q, 0), jnp.where(ok, 2 * half, 1))
    return n_fast, dn, psi


def euler_rotation(phi1_rad, theta_rad, phi2_rad):
    """The rotation ``Rz(φ₁) Rx(Θ) Rz(φ₂)`` (Bunge's z-x-z Euler angles, radians): (..., 3,
    3), columns the indicatrix X, Y, Z in the specimen frame. Θ is the angle of Z from
    the plate normal."""
    c1, s1 = jnp.cos(phi1_rad), jnp.sin(phi1_rad)
    c, s = jnp.cos(theta_rad), jnp.sin(theta_rad)
    c2, s2 = jnp.cos(phi2_rad), jnp.sin(phi2_rad)
    rows = [
        [c1 * c2 - s1 * c * s2, -c1 * s2 - s1 * c * c2, s1 * s],
        [s1 * c2 + c1 * c * s2, -s1 * s2 + c1 * c * c2, -c1 * s],
        [s * s2 + 0 * c1, s * c2 + 0 * c1, c + 0 * c1 * c2],
    ]
    return jnp.stack([jnp.stack(row, axis=-1) for row in rows], axis=-2)
