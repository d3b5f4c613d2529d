"""A biaxial slab between two isotropic media: its plane-wave Jones matrix split into the
fast (inner sheet) and slow (outer sheet) paths, the pupil fields of both paths, and the
closed normal-incidence form — the biaxial counterparts of `tsjax.optics._slab`.

The modes are those of `tsjax.optics._biaxial`; the faces are solved by the general
2 × 2 mode matching of `tsjax.optics._faces` (exact anisotropic Fresnel transmission at
both faces, one pass). Path 0 is the fast wave, path 1 the slow one, with ``dkz =
kz₁ − kz₀ ≥ 0``; the orientation ``r`` (..., 3, 3) has the indicatrix X, Y, Z as its
columns in the specimen frame, the stage already turned.
"""

from __future__ import annotations

import jax.numpy as jnp

from ._biaxial import biaxial_modes, section_indices
from ._faces import ModeSet, transmission
from ._jones import pupil_to_ps
from ._modes import isotropic_kz, isotropic_modes, transverse_basis

__all__ = ["biaxial_jones_terms", "biaxial_slab_vectors", "biaxial_normal_incidence_vectors"]


def _isotropic_modeset(n, kx, ky):
    n = jnp.broadcast_to(n, jnp.broadcast_shapes(*(jnp.shape(v) for v in (n, kx, ky))))
    kz = isotropic_kz(n, kx, ky)
    return ModeSet(*isotropic_modes(n, kx, ky, kz), *isotropic_modes(n, kx, ky, -kz)), kz


def biaxial_jones_terms(n_alpha, n_beta, n_gamma, r, kx, ky, n_in, n_out, model):
    """``J = J₀ e^{iφ₀} + J₁ e^{iφ₁}``: ``(j0, j1, kz0, dkz)``, real (..., 2, 2) matrices
    from the (p, s) amplitudes in ``n_in`` to those in ``n_out`` (scaled by
    sqrt(kz_out/kz_in), so that |J e|² is the power transmittance), the fast wave's kz and
    ``kz_slow − kz_fast``. ``model`` as in `tsjax.plane_wave_transmittance`."""
    kz0, dkz, e_f, h_f, e_b, h_b = biaxial_modes(n_alpha, n_beta, n_gamma, r, kx, ky)
    if model == "fresnel":
        crystal = ModeSet(e_f, h_f, e_b, h_b)
        side_in, kz_in = _isotropic_modeset(n_in, kx, ky)
        side_out, kz_out = _isotropic_modeset(n_out, kx, ky)
        y = transmission(side_in, crystal)  # (fast, slow) <- (p, s)_in
        x = jnp.sqrt(kz_out / kz_in)[..., None, None] * transmission(crystal, side_out)
        return x[..., :, 0:1] * y[..., 0:1, :], x[..., :, 1:2] * y[..., 1:2, :], kz0, dkz
    # Lossless projection onto the fast wave's vibration direction (its E projected on
    # the (p, s) basis of its own wave) and the direction orthogonal to it: unitary.
    cb, sb, kt = transverse_basis(kx, ky)
    n0 = jnp.sqrt(kx * kx + ky * ky + kz0 * kz0)
    p0 = jnp.stack([kz0 * cb, kz0 * sb, -kt], axis=-1) / n0[..., None]
    e0 = e_f[..., 0]
    up = e0[..., 0] * p0[..., 0] + e0[..., 1] * p0[..., 1] + e0[..., 2] * p0[..., 2]
    us = e0[..., 0] * -sb + e0[..., 1] * cb
    norm = jnp.sqrt(up * up + us * us)
    u = jnp.stack([up, us], axis=-1) / norm[..., None]
    v = jnp.stack([-u[..., 1], u[..., 0]], axis=-1)
    return u[..., :, None] * u[..., None, :], v[..., :, None] * v[..., None, :], kz0, dkz


def biaxial_slab_vectors(n_alpha, n_beta, n_gamma, r, kx, ky, polarizer_rad, n_in, n_out,
                         model, pre=(1.0, 1.0), post=(1.0, 1.0), factor=None):
    """The fast and slow paths' output fields in the pupil for unit input from the
    polariser: ``(w0, w1, kz0, dkz)``, each ``w`` a pair ``(w_x, w_y)`` (as
    `tsjax.optics._slab.slab_vectors`). ``pre``, ``post`` and ``factor`` are the (p, s)
    factors and the common factor ``(num, den)`` of further isotropic faces (a mounting,
    `tsjax.scene._mounting.face_factors`), with ``n_in`` and ``n_out`` then the medium on
    both sides of the crystal; ``factor`` None: no further faces."""
    j0, j1, kz0, dkz = biaxial_jones_terms(n_alpha, n_beta, n_gamma, r, kx, ky, n_in, n_out,
                                           model)
    cb, sb, _ = transverse_basis(kx, ky)
    e_in = pupil_to_ps(polarizer_rad, cb, sb)
    e_p, e_s = e_in[..., 0] * pre[0], e_in[..., 1] * pre[1]
    common = 1.0 if factor is None else factor[0] / factor[1]

    def pupil(j):
        p = (j[..., 0, 0] * e_p + j[..., 0, 1] * e_s) * (post[0] * common)
        s = (j[..., 1, 0] * e_p + j[..., 1, 1] * e_s) * (post[1] * common)
        return (p * cb - s * sb, p * sb + s * cb)  # radial p, azimuthal s → x, y

    return pupil(j0), pupil(j1), kz0, dkz


def biaxial_normal_incidence_vectors(n_alpha, n_beta, n_gamma, r, polarizer_rad, n_in,
                                     n_out, model, factor=1.0):
    """`biaxial_slab_vectors` at ``kx = ky = 0`` in closed form: the indicatrix section
    normal to z gives the two indices and vibration directions
    (`tsjax.optics._biaxial.section_indices`); each wave crosses the faces like a scalar
    wave of admittance equal to its index, ``t = 2 n_in/(n_in + n) · 2n/(n + n_out)``
    (times sqrt(n_out/n_in) for power, and ``factor`` for further isotropic faces)."""
    n0, dn, psi = section_indices(n_alpha, n_beta, n_gamma, r)
    n1 = n0 + dn
    if model == "fresnel":
        scale = 4 * jnp.sqrt(n_in * n_out) * factor
        f0 = scale * n0 / ((n_in + n0) * (n0 + n_out))
        f1 = scale * n1 / ((n_in + n1) * (n1 + n_out))
    else:
        f0 = f1 = jnp.ones_like(dn) * factor
    v0 = (jnp.cos(psi), jnp.sin(psi))
    v1 = (-v0[1], v0[0])
    e = (jnp.cos(polarizer_rad), jnp.sin(polarizer_rad))
    out = []
    for v, f in ((v0, f0), (v1, f1)):
        c = (v[0] * e[0] + v[1] * e[1]) * f
        out.append((v[0] * c, v[1] * c))
    return out[0], out[1], n0, dn
