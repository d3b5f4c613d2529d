"""The slab's pupil fields for any wave direction in closed form: conoscopy's ray kernel.

This is the same physics as `tsjax.optics._slab.slab_vectors` (exact anisotropic Fresnel
transmission at both faces, one pass), solved by hand in the frame of the plane of
incidence and written as scalar arithmetic, so that XLA fuses a ray's whole computation
into a handful of loops. The tests check it against the general 2 × 2 mode-matching
solution (and so against the independent Berreman reference): to ~1e-12 in float64 away
from the optic axis; within ~1e-3 rad of it both solutions are limited alike by the
rounding of the vanishing mode fields (~sqrt(eps) in the fields).

Gradients with respect to kx and ky are exact except exactly at K = 0, where the plane
of incidence is undefined: there the frame is frozen along +x and only the derivative
along x is right (a conoscope's pixel is centred on K = 0 only when both image sides
are odd, and ``na`` enters K as ``na · (u, v)``, whose derivative there is zero anyway).
Exactly along the optic axis (within ~sqrt(eps)) gradients with respect to the axis and
the wave direction miss a first-order term of the isotropic switch (about 1 % there,
as in `tsjax.optics._slab.slab_vectors`); values are exact.

In the frame turned by β, the azimuth of ``K = (kx, ky)``, the wave is ``(kt, 0, kz)``
and the optic axis ``(a, b, c_z)``. The tangential fields ``(E_x, E_y, H_x, H_y)`` of
the modes, unnormalised (a mode's scale cancels between the faces), are

- isotropic n: p ``(kz/n, 0, 0, n)``, s ``(0, 1, −kz, 0)`` (kz → −kz for backward waves);
- o wave (E ∥ k × c): ``(−kz b, e, −kz e, −n_o² b)`` with ``e = kz a − kt c_z``;
- e wave (E ∥ n_o² c − (k·c) k): ``(n_o² a − g kt, n_o² b, −kz n_o² b,
  n_o² (kz a − kt c_z))`` with ``g = kt a + kz c_z``.

Entrance (isotropic ``n1`` → crystal): the incident (p, s) amplitudes u and the modes'
amplitudes t satisfy ``A t = (2 n1 kz1 u_p, 2 kz1 u_s)`` with rows ``n1² E_x + kz1 H_y``
and ``kz1 E_y − H_x``. Exit (crystal → ``n2``): a forward mode m and the reflected
backward modes q give ``B q = (kz2 H_y − n2² E_x, −(kz2 E_y + H_x))_m`` with rows
``n2² E_x − kz2 H_y`` and ``kz2 E_y + H_x`` over the backward modes, and then
``τ_s = E_y``, ``τ_p = H_y / n2`` of the total field. Near the optic axis both modes
switch together to the isotropic pair, as in `tsjax.optics._modes.uniaxial_modes` (the
forward and the backward waves each on their own test).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ._absorption import loss_tensor, uniaxial_rate
from ._gyration import coupling, gyrotropic_vectors
from ._modes import safe_sqrt

__all__ = ["oblique_slab_vectors", "oblique_faces"]


def _solve2(m00, m01, m10, m11, r0, r1):
    """``adj(M) r`` (the solution of ``M x = r`` times det M) and det M."""
    return (m11 * r0 - m01 * r1, m00 * r1 - m10 * r0), m00 * m11 - m01 * m10


def oblique_slab_vectors(n_o, n_e, axis, kx, ky, polarizer_rad, n_in, n_out,
                         pre=(1.0, 1.0), post=(1.0, 1.0), factor=None, gyration=None,
                         absorption=None):
    """`tsjax.optics._slab.slab_vectors` for the ``"fresnel"`` model, in closed form.

    Arguments:
        n_o, n_e: the crystal's indices.
        axis: the unit optic axis as a triple ``(c_x, c_y, c_z)``.
        kx, ky: the reduced transverse wave vector.
        polarizer_rad: the polariser's axis in the pupil.
        n_in, n_out: the isotropic media on either side of the crystal; pass the same
            object twice when they are the same medium (the power scale is then 1).
        pre, post, factor: (p, s) factors of further isotropic faces before and after
            the crystal, and a common factor ``(num, den)`` of them all (see
            `tsjax.scene._mounting.face_factors`); None: the power scale sqrt(kz_out / kz_in).

        gyration: None, or ``(g_axis, g_across)`` of an optically active crystal
            (`tsjax.optics._gyration`).
        absorption: None, or ``(κ_o, κ_e)`` of an absorbing crystal (not with
            ``gyration``); then the result has a fifth entry, the o and e waves' ``Im
            k_z`` (`tsjax.optics._absorption`).

    Returns:
        ``(w_o, w_e, kz_o, dkz)``: the o and e paths' output fields in the pupil as pairs
        ``(w_x, w_y)``, the o wave's kz and ``kz_e − kz_o``. With ``gyration``:
        ``(vectors, rates, offsets, kz_0)``, the four descendants of
        `tsjax.optics._gyration.gyrotropic_vectors` and descendant 0's kz.
    """
    cx, cy, cz = axis
    k2 = kx * kx + ky * ky
    ok = k2 > 0
    inv_kt = jax.lax.rsqrt(jnp.where(ok, k2, 1))
    cb = jnp.where(ok, kx * inv_kt, 1)
    sb = jnp.where(ok, ky * inv_kt, 0)
    kt = kx * cb + ky * sb  # |K|, with its radial derivative also at K = 0
    a = cx * cb + cy * sb
    b = cy * cb - cx * sb
    # the k_z of the o and e waves (`tsjax.optics._modes.uniaxial_kz` with K = (kt, 0))
    no2 = n_o * n_o
    delta = (n_e - n_o) * (n_e + n_o)
    big_a = no2 + delta * cz * cz
    kz_o = safe_sqrt(no2 - k2)
    ka = kt * a
    sqrt_d = n_o * safe_sqrt(big_a * (no2 + delta - k2) - delta * ka * ka)
    g = big_a * no2 * (a * a + b * b) + big_a * k2 * cz * cz - no2 * ka * ka
    inv_a = 1 / big_a
    dkz = delta * inv_a * (g / (sqrt_d + big_a * kz_o) - cz * ka)
    kz_e = kz_o + dkz
    kz_eb = -(delta * cz * ka + sqrt_d) * inv_a

    def o_mode(kz):
        e = kz * a - kt * cz
        return -kz * b, e, -kz * e, -no2 * b

    def e_mode(kz):
        g = ka + kz * cz
        return no2 * a - g * kt, no2 * b, -kz * no2 * b, no2 * (kz * a - kt * cz)

    # Along the optic axis both fields vanish: there the two modes switch together to the
    # isotropic (s, p) pair. The forward and the backward waves are tested apart (the
    # backward ones lie along the axis when it leans back, c_z < 0).
    eps = float(jnp.finfo(jnp.result_type(kz_o)).eps)
    zero, one = jnp.zeros_like(kz_o), jnp.ones_like(kz_o)

    def pick(kz, modes, isotropic):
        e_oy = kz * a - kt * cz  # |k_o × c|² = n_o² b² + e_oy²
        iso = no2 * b * b + e_oy * e_oy <= eps * no2
        return [tuple(jnp.where(iso, i, m) for m, i in zip(mode, pair, strict=True))
                for mode, pair in zip(modes, isotropic, strict=True)]

    o_f, e_f = pick(kz_o, (o_mode(kz_o), e_mode(kz_e)),
                    ((zero, one, -kz_o, zero), (kz_o, zero, zero, no2)))
    o_b, e_b = pick(-kz_o, (o_mode(-kz_o), e_mode(kz_eb)),
                    ((zero, one, kz_o, zero), (-kz_o, zero, zero, no2)))

    if gyration is None:
        w_o, w_e = oblique_faces(o_f, e_f, o_b, e_b, k2, cb, sb, polarizer_rad, n_in, n_out,
                                 pre, post, factor)
        if absorption is None:
            return w_o, w_e, kz_o, dkz
        # the forward modes' whole fields (E_z too), switched as their tangential parts
        e_oy = kz_o * a - kt * cz
        iso = no2 * b * b + e_oy * e_oy <= eps * no2
        g_e = ka + kz_e * cz
        fields = ((zero, one, zero), (-kz_o * b, e_oy, kt * b)), (
            (kz_o, zero, -kt), (no2 * a - g_e * kt, no2 * b, no2 * cz - g_e * kz_e))
        eps2 = loss_tensor((n_o, n_e), absorption)
        rates = tuple(
            uniaxial_rate(tuple(jnp.where(iso, i, m) for i, m in zip(*pair, strict=True)),
                          (a, b, cz), f[0] * f[3] - f[1] * f[2], *eps2)
            for pair, f in zip(fields, (o_f, e_f), strict=True))
        return w_o, w_e, kz_o, dkz, rates
    (x_o, x_e), (t_o, t_e) = oblique_faces(o_f, e_f, o_b, e_b, k2, cb, sb, polarizer_rad,
                                           n_in, n_out, pre, post, factor, factored=True)
    # the modes' flux along z, E_x H_y − E_y H_x, and the pair's handedness (E_o × E_e)_z
    flux = [m[0] * m[3] - m[1] * m[2] for m in (o_f, e_f)]
    sigma = jnp.where(o_f[0] * e_f[1] - o_f[1] * e_f[0] < 0, -1.0, 1.0)
    gamma = coupling(*gyration, (a, b, cz), kt, 0.0, kz_o + 0.5 * dkz)
    vectors, rates, offsets, shift = gyrotropic_vectors(x_o, x_e, t_o, t_e, *flux, sigma, dkz,
                                                        gamma)
    return vectors, rates, offsets, kz_o + shift


def oblique_faces(o_f, e_f, o_b, e_b, k2, cb, sb, polarizer_rad, n_in, n_out,
                  pre=(1.0, 1.0), post=(1.0, 1.0), factor=None, factored=False):
    """Both faces of a slab in closed form, in the frame of the plane of incidence: from
    the tangential fields ``(E_x, E_y, H_x, H_y)`` (unnormalised: a mode's scale cancels)
    of the crystal's forward modes ``o_f, e_f`` and backward modes ``o_b, e_b``, the two
    paths' output fields in the pupil ``(w_0, w_1)``, each a pair ``(w_x, w_y)``. ``k2``
    is K², ``(cb, sb)`` the azimuth of K; the other arguments as for
    `oblique_slab_vectors`. Shared by the uniaxial and the biaxial kernels. ``factored``:
    ``((x_0, x_1), (t_0, t_1))`` instead, each mode's output field per unit amplitude and
    its amplitude after the entrance face (``w_m = x_m t_m``)."""
    same = n_out is n_in
    kz1 = safe_sqrt(n_in * n_in - k2)
    kz2 = kz1 if same else safe_sqrt(n_out * n_out - k2)
    n1s, n2s = n_in * n_in, n_out * n_out
    # entrance: the polariser's pupil field as (p, s) of the incident wave
    cp, sp = jnp.cos(polarizer_rad), jnp.sin(polarizer_rad)
    u_p = (cp * cb + sp * sb) * pre[0]
    u_s = (sp * cb - cp * sb) * pre[1]
    (t_o, t_e), det_a = _solve2(
        n1s * o_f[0] + kz1 * o_f[3], n1s * e_f[0] + kz1 * e_f[3],
        kz1 * o_f[1] - o_f[2], kz1 * e_f[1] - e_f[2],
        2 * n_in * kz1 * u_p, 2 * kz1 * u_s,
    )
    # exit: the backward modes' matrix
    b00, b01 = n2s * o_b[0] - kz2 * o_b[3], n2s * e_b[0] - kz2 * e_b[3]
    b10, b11 = kz2 * o_b[1] + o_b[2], kz2 * e_b[1] + e_b[2]
    det_b = b00 * b11 - b01 * b10
    if factor is None:
        factor = (1.0, 1.0) if same else (jnp.sqrt(kz2 * kz1), kz1)
    # the one division of the ray: every denominator over one line (τ_p carries 1/n2)
    scale = factor[0] / (factor[1] * det_a * det_b * n_out)
    scale_p = post[0] * scale
    scale_s = post[1] * n_out * scale
    out = []
    for m, t in ((o_f, t_o), (e_f, t_e)):
        (q_o, q_e), _ = _solve2(b00, b01, b10, b11, kz2 * m[3] - n2s * m[0],
                                -(kz2 * m[1] + m[2]))
        t_ = 1.0 if factored else t
        p = (m[3] * det_b + q_o * o_b[3] + q_e * e_b[3]) * (t_ * scale_p)
        s = (m[1] * det_b + q_o * o_b[1] + q_e * e_b[1]) * (t_ * scale_s)
        out.append((p * cb - s * sb, p * sb + s * cb))  # radial p, azimuthal s → x, y
    if factored:
        return (out[0], out[1]), (t_o, t_e)
    return out[0], out[1]
