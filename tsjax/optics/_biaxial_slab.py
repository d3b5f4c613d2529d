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

import jax
import jax.numpy as jnp

from ._absorption import Coupled, as_complex, coupling, loss_tensor, propagator
from ._biaxial import biaxial_modes, entries, section_indices
from ._faces import ModeSet, transmission
from ._jones import pupil_to_ps
from ._modes import isotropic_kz, isotropic_modes, poynting_z, transverse_basis

__all__ = ["biaxial_faces", "biaxial_jones_terms", "biaxial_absorbing_jones",
           "biaxial_slab_vectors", "biaxial_normal_incidence_vectors"]


def _isotropic_modeset(n, kx, ky):
    n = jnp.broadcast_to(n, jnp.broadcast_shapes(*(jnp.shape(v) for v in (n, kx, ky))))
    kz = isotropic_kz(n, kx, ky)
    return ModeSet(*isotropic_modes(n, kx, ky, kz), *isotropic_modes(n, kx, ky, -kz)), kz


def biaxial_faces(n_alpha, n_beta, n_gamma, r, kx, ky, n_in, n_out, model, absorption=None):
    """The slab's faces apart: ``(x, y, kz0, dkz, coupled)`` with ``y`` (..., 2, 2) the
    (fast, slow) mode amplitudes from the (p, s) amplitudes in ``n_in`` and ``x`` (..., 2,
    2) the (p, s) amplitudes in ``n_out`` (power-scaled) from the modes'. ``coupled``:
    None, or with ``absorption`` ``(κ_α, κ_β, κ_γ)``, ``(flux, loss)``: the waves' z-fluxes
    per unit amplitude² in the basis of ``x`` and ``y`` and their absorption
    (`tsjax.optics._absorption.coupling`)."""
    kz0, dkz, e_f, h_f, e_b, h_b = biaxial_modes(n_alpha, n_beta, n_gamma, r, kx, ky)
    if model == "fresnel":
        crystal = ModeSet(e_f, h_f, e_b, h_b)
        side_in, kz_in = _isotropic_modeset(n_in, kx, ky)
        side_out, kz_out = _isotropic_modeset(n_out, kx, ky)
        y = transmission(side_in, crystal)  # (fast, slow) <- (p, s)_in
        x = jnp.sqrt(kz_out / kz_in)[..., None, None] * transmission(crystal, side_out)
        flux, sign = poynting_z(e_f, h_f), 1.0
    else:
        # Lossless projection onto the fast wave's vibration direction (its E projected on
        # the (p, s) basis of its own wave) and the direction orthogonal to it: unitary.
        cb, sb, kt = transverse_basis(kx, ky)
        n0 = jnp.sqrt(kx * kx + ky * ky + kz0 * kz0)
        p0 = jnp.stack([kz0 * cb, kz0 * sb, -kt], axis=-1) / n0[..., None]

        def projected(e):  # a field's (p, s) components in the fast wave's basis
            return (e[..., 0] * p0[..., 0] + e[..., 1] * p0[..., 1] + e[..., 2] * p0[..., 2],
                    e[..., 0] * -sb + e[..., 1] * cb)

        up, us = projected(e_f[..., 0])
        norm = jnp.sqrt(up * up + us * us)
        u = jnp.stack([up, us], axis=-1) / norm[..., None]
        v = jnp.stack([-u[..., 1], u[..., 0]], axis=-1)
        x = jnp.stack([u, v], axis=-1)  # columns: the two vibration directions
        y = jnp.swapaxes(x, -1, -2)
        flux = jnp.ones_like(x[..., 0, :])
        # the slow wave's field as v or −v: the sign its coupling takes in this basis
        vp, vs = projected(e_f[..., 1])
        sign = jnp.where(vp * v[..., 0] + vs * v[..., 1] < 0, -1.0, 1.0)
    if absorption is None:
        return x, y, kz0, dkz, None
    q = entries(r)
    e_p = [tuple(sum(q[j][i] * e_f[..., j, m] for j in range(3)) for i in range(3))
           for m in range(2)]
    true_flux = poynting_z(e_f, h_f)
    a00, a11, a01 = coupling(*e_p, true_flux[..., 0], true_flux[..., 1],
                             loss_tensor((n_alpha, n_beta, n_gamma), absorption))
    return x, y, kz0, dkz, (flux, (a00, a11, a01 * sign))


def biaxial_jones_terms(n_alpha, n_beta, n_gamma, r, kx, ky, n_in, n_out, model):
    """``J = J₀ e^{iφ₀} + J₁ e^{iφ₁}``: ``(j0, j1, kz0, dkz)``, real (..., 2, 2) matrices
    from the (p, s) amplitudes in ``n_in`` to those in ``n_out`` (scaled by
    sqrt(kz_out/kz_in), so that |J e|² is the power transmittance), the fast wave's kz and
    ``kz_slow − kz_fast``. ``model`` as in `tsjax.plane_wave_transmittance`."""
    x, y, kz0, dkz, _ = biaxial_faces(n_alpha, n_beta, n_gamma, r, kx, ky, n_in, n_out,
                                      model)
    return x[..., :, 0:1] * y[..., 0:1, :], x[..., :, 1:2] * y[..., 1:2, :], kz0, dkz


def biaxial_absorbing_jones(n_alpha, n_beta, n_gamma, r, kx, ky, n_in, n_out, model,
                            absorption, w):
    """The complex Jones matrix (..., 2, 2) of an absorbing biaxial slab, ``w = 2π d/λ``:
    ``e^{iw kz₀} X F⁻¹ U F Y`` with U the coupled waves' propagator
    (`tsjax.optics._absorption.propagator`) and F = diag(sqrt flux)."""
    x, y, kz0, dkz, (flux, loss) = biaxial_faces(n_alpha, n_beta, n_gamma, r, kx, ky, n_in,
                                                 n_out, model, absorption)
    u00, u11, u01 = propagator(dkz, loss, w)
    ratio = as_complex(jnp.sqrt(flux[..., 1] / flux[..., 0]))
    u = [[u00, u01 * ratio], [u01 / ratio, u11]]
    j = sum(u[m][n][..., None, None] * as_complex(x[..., :, m:m + 1] * y[..., n:n + 1, :])
            for m in range(2) for n in range(2))
    return j * jax.lax.complex(jnp.cos(w * kz0), jnp.sin(w * kz0))[..., None, None]


def biaxial_slab_vectors(n_alpha, n_beta, n_gamma, r, kx, ky, polarizer_rad, n_in, n_out,
                         model, pre=(1.0, 1.0), post=(1.0, 1.0), factor=None,
                         absorption=None):
    """The fast and slow paths' output fields in the pupil for unit input from the
    polariser: ``(w0, w1, kz0, dkz)``, each ``w`` a pair ``(w_x, w_y)`` (as
    `tsjax.optics._slab.slab_vectors`). ``pre``, ``post`` and ``factor`` are the (p, s)
    factors and the common factor ``(num, den)`` of further isotropic faces (a mounting,
    `tsjax.scene._mounting.face_factors`), with ``n_in`` and ``n_out`` then the medium on
    both sides of the crystal; ``factor`` None: no further faces. ``absorption``: None, or
    ``(κ_α, κ_β, κ_γ)``, and then a fifth entry, the waves as a
    `tsjax.optics._absorption.Coupled`."""
    x, y, kz0, dkz, coupled = biaxial_faces(n_alpha, n_beta, n_gamma, r, kx, ky, n_in, n_out,
                                            model, absorption)
    cb, sb, _ = transverse_basis(kx, ky)
    e_in = pupil_to_ps(polarizer_rad, cb, sb)
    e_p, e_s = e_in[..., 0] * pre[0], e_in[..., 1] * pre[1]
    common = 1.0 if factor is None else factor[0] / factor[1]
    t = [y[..., m, 0] * e_p + y[..., m, 1] * e_s for m in range(2)]

    def pupil(m):  # mode m's output field per unit amplitude, (p, s) → x, y
        p = x[..., 0, m] * (post[0] * common)
        s = x[..., 1, m] * (post[1] * common)
        return (p * cb - s * sb, p * sb + s * cb)  # radial p, azimuthal s → x, y

    xs = [pupil(m) for m in range(2)]
    w0, w1 = ((xm[0] * tm, xm[1] * tm) for xm, tm in zip(xs, t, strict=True))
    if coupled is None:
        return w0, w1, kz0, dkz
    flux, loss = coupled
    return w0, w1, kz0, dkz, Coupled(tuple(xs), tuple(t), (flux[..., 0], flux[..., 1]), loss)


def biaxial_normal_incidence_vectors(n_alpha, n_beta, n_gamma, r, polarizer_rad, n_in,
                                     n_out, model, factor=1.0, absorption=None):
    """`biaxial_slab_vectors` at ``kx = ky = 0`` in closed form: the indicatrix section
    normal to z gives the two indices and vibration directions
    (`tsjax.optics._biaxial.section_indices`); each wave crosses the faces like a scalar
    wave of admittance equal to its index, ``t = 2 n_in/(n_in + n) · 2n/(n + n_out)``
    (times sqrt(n_out/n_in) for power, and ``factor`` for further isotropic faces).
    ``absorption``: None, or ``(κ_α, κ_β, κ_γ)``; then also the waves as a
    `tsjax.optics._absorption.Coupled` (each wave's field E = n² ε⁻¹ D of its vibration
    direction D, flux n)."""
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
    if absorption is None:
        return out[0], out[1], n0, dn
    # each wave as the mode whose transverse field is its vibration direction v (flux n,
    # or 1 in the lossless projection), split at the faces
    if model == "fresnel":
        t_in = [2 * n_in / (n_in + n) for n in (n0, n1)]
        t_out = [2 * n / (n + n_out) * jnp.sqrt(n_out / n_in) * factor for n in (n0, n1)]
        flux = (n0, n1)
    else:
        t_in, t_out = (1.0, 1.0), (factor, factor)
        flux = (jnp.ones_like(n0), jnp.ones_like(n0))
    x = tuple((v[0] * f, v[1] * f) for v, f in zip((v0, v1), t_out, strict=True))
    t = tuple((v[0] * e[0] + v[1] * e[1]) * f for v, f in zip((v0, v1), t_in, strict=True))
    q = entries(r)
    d = [tuple(q[0][i] * v[0] + q[1][i] * v[1] for i in range(3)) for v in (v0, v1)]
    # E = n² ε⁻¹ (v, 0) has the principal components n² D_i / n_i², flux n
    indices = (n_alpha, n_beta, n_gamma)
    e = [tuple(n * n * di / (ni * ni) for di, ni in zip(dm, indices, strict=True))
         for dm, n in zip(d, (n0, n1), strict=True)]
    loss = coupling(*e, n0, n1, loss_tensor(indices, absorption))
    return out[0], out[1], n0, dn, Coupled(x, t, flux, loss)
