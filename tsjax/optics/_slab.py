"""A uniaxial slab between two isotropic media: its plane-wave Jones matrix, split into
the o and e paths, and the public plane-wave transmittance of a `Plate` (a biaxial
plate's goes through `tsjax.optics._biaxial_slab`, chosen by the material's type)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from .._checks import as_float_array, check_finite, common_float_dtype
from ..scene._specimen import Plate
from ._absorption import (
    attenuated,
    coupled_vectors,
    loss_tensor,
    normal_incidence_rate,
    uniaxial_rate,
)
from ._biaxial_slab import biaxial_absorbing_jones, biaxial_jones_terms, biaxial_slab_vectors
from ._faces import ModeSet, transmission
from ._gyration import active_phases, coupling, eigen_split, gyrotropic_vectors
from ._jones import Paths, coherent_intensity, pupil_to_ps
from ._modes import (
    isotropic_kz,
    isotropic_modes,
    optic_axis,
    poynting_z,
    transverse_basis,
    uniaxial_kz,
    uniaxial_modes,
)

__all__ = ["Plate", "slab_paths", "jones_matrix", "plane_wave_transmittance", "MODELS"]

MODELS = ("fresnel", "projection")




def check_model(model: str) -> None:
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")


def _isotropic_modeset(n, kx, ky):
    kz = isotropic_kz(n, kx, ky)
    return ModeSet(*isotropic_modes(n, kx, ky, kz), *isotropic_modes(n, kx, ky, -kz)), kz


def slab_jones_terms(n_o, n_e, axis, kx, ky, n_in, n_out, model):
    """Split the slab's Jones matrix as ``J = J_o e^{iφ_o} + J_e e^{iφ_e}``.

    Returns ``(j_o, j_e, kz_o, dkz)``: real (..., 2, 2) matrices from the (p, s) amplitudes
    in ``n_in`` to those in ``n_out`` (scaled by sqrt(kz_out/kz_in), so that |J e|² is the
    power transmittance), and the o-wave kz and ``kz_e − kz_o``.
    """
    x, y, _, _, kz_o, dkz = slab_factors(n_o, n_e, axis, kx, ky, n_in, n_out, model)
    j_o = x[..., :, 0:1] * y[..., 0:1, :]
    j_e = x[..., :, 1:2] * y[..., 1:2, :]
    return j_o, j_e, kz_o, dkz


def slab_factors(n_o, n_e, axis, kx, ky, n_in, n_out, model):
    """The slab's faces apart: ``(x, y, flux, sigma, kz_o, dkz)`` with ``y`` (..., 2, 2)
    the (o, e) mode amplitudes from the (p, s) amplitudes in ``n_in``, ``x`` (..., 2, 2)
    the (p, s) amplitudes in ``n_out`` (power-scaled) from the modes', ``flux`` (..., 2)
    each mode's power flux along z per unit amplitude², ``sigma`` the handedness of the
    (o, e) pair (``(E_o × E_e)_z``'s sign): what an optically active slab's coupling of
    the modes needs (`tsjax.optics._gyration`)."""
    kz_o, dkz, kz_e_back = uniaxial_kz(n_o, n_e, axis, kx, ky)
    kz_e = kz_o + dkz
    e_fwd, h_fwd = uniaxial_modes(n_o, axis, kx, ky, kz_o, kz_e)
    if model == "fresnel":
        crystal = ModeSet(e_fwd, h_fwd, *uniaxial_modes(n_o, axis, kx, ky, -kz_o, kz_e_back))
        side_in, kz_in = _isotropic_modeset(n_in, kx, ky)
        side_out, kz_out = _isotropic_modeset(n_out, kx, ky)
        y = transmission(side_in, crystal)  # (o, e) <- (p, s)_in
        x = jnp.sqrt(kz_out / kz_in)[..., None, None] * transmission(crystal, side_out)
        e, h = e_fwd, h_fwd
        flux = e[..., 0, :] * h[..., 1, :] - e[..., 1, :] * h[..., 0, :]
        cross = e[..., 0, 0] * e[..., 1, 1] - e[..., 1, 0] * e[..., 0, 1]
        sigma = jnp.where(cross < 0, -1.0, 1.0)
    else:
        # Lossless projection onto the o and e vibration directions in the transverse
        # plane of the o wave: a unitary Jones matrix.
        cb, sb, kt = transverse_basis(kx, ky)
        p_o = jnp.stack([kz_o * cb, kz_o * sb, -kt], axis=-1) / n_o[..., None]
        e_o = e_fwd[..., 0]
        up = e_o[..., 0] * p_o[..., 0] + e_o[..., 1] * p_o[..., 1] + e_o[..., 2] * p_o[..., 2]
        us = e_o[..., 0] * -sb + e_o[..., 1] * cb
        norm = jnp.sqrt(up * up + us * us)
        u = jnp.stack([up, us], axis=-1) / norm[..., None]
        v = jnp.stack([-u[..., 1], u[..., 0]], axis=-1)
        x = jnp.stack([u, v], axis=-1)  # columns: the o and e vibration directions
        y = jnp.swapaxes(x, -1, -2)
        flux = jnp.ones_like(x[..., 0, :])
        sigma = jnp.ones_like(kz_o)  # u × v = +1 in the (p, s) basis
    return x, y, flux, sigma, kz_o, dkz


def _active_coupling(gyration, axis, kx, ky, kz_o, dkz):
    return coupling(*gyration, (axis[..., 0], axis[..., 1], axis[..., 2]), kx, ky,
                    kz_o + 0.5 * dkz)


def active_jones_matrix(n_o, n_e, axis, kx, ky, n_in, n_out, model, gyration, w):
    """The complex Jones matrix (..., 2, 2) of an optically active slab, ``w = 2π d/λ``:
    ``e^{iwk̄} X [cos(wΩ) + i sin(wΩ) Ñ] Y`` (`tsjax.optics._gyration`; Ñ the eigenwaves'
    N in the faces' mode amplitudes)."""
    x, y, flux, sigma, kz_o, dkz = slab_factors(n_o, n_e, axis, kx, ky, n_in, n_out, model)
    gamma = _active_coupling(gyration, axis, kx, ky, kz_o, dkz)
    omega, q, c = eigen_split(dkz, gamma, sigma)
    r = jnp.sqrt(flux[..., 1] / flux[..., 0])
    zero = jnp.zeros_like(q)
    n_re = jnp.stack([jnp.stack([-q, zero], -1), jnp.stack([zero, q], -1)], -2)
    n_im = jnp.stack([jnp.stack([zero, c * r], -1), jnp.stack([-c / r, zero], -1)], -2)
    xy, xny_re, xny_im = x @ y, x @ n_re @ y, x @ n_im @ y
    kbar = kz_o + 0.5 * dkz
    ph = jax.lax.complex(jnp.cos(w * kbar), jnp.sin(w * kbar))[..., None, None]
    cos, sin = jnp.cos(w * omega)[..., None, None], jnp.sin(w * omega)[..., None, None]
    # cos(wΩ) XY + i sin(wΩ) X Ñ Y, Ñ = N_re + i N_im
    return ph * jax.lax.complex(cos * xy - sin * xny_im, sin * xny_re), kz_o


def active_slab_vectors(n_o, n_e, axis, kx, ky, polarizer_rad, n_in, n_out, model, gyration,
                        pre=(1.0, 1.0), post=(1.0, 1.0)):
    """`slab_vectors` of an optically active slab: ``(vectors, rates, offsets, kz_0)``,
    the four descendants of `tsjax.optics._gyration.gyrotropic_vectors`."""
    x, y, flux, sigma, kz_o, dkz = slab_factors(n_o, n_e, axis, kx, ky, n_in, n_out, model)
    cb, sb, _ = transverse_basis(kx, ky)
    e_in = pupil_to_ps(polarizer_rad, cb, sb)
    e_p, e_s = e_in[..., 0] * pre[0], e_in[..., 1] * pre[1]
    t = [y[..., m, 0] * e_p + y[..., m, 1] * e_s for m in range(2)]

    def pupil(m):  # mode m's output field per unit amplitude, (p, s) → x, y
        p, s_ = x[..., 0, m] * post[0], x[..., 1, m] * post[1]
        return (p * cb - s_ * sb, p * sb + s_ * cb)

    gamma = _active_coupling(gyration, axis, kx, ky, kz_o, dkz)
    vectors, rates, offsets, shift = gyrotropic_vectors(
        pupil(0), pupil(1), t[0], t[1], flux[..., 0], flux[..., 1], sigma, dkz, gamma)
    return vectors, rates, offsets, kz_o + shift


def active_paths_through(vectors, rates, offsets, kz_0, analyzer_rad, thickness_um,
                         wavelength_nm) -> Paths:
    """An active slab's four descendants after the analyser (no accessory)."""
    ca, sa = jnp.cos(analyzer_rad), jnp.sin(analyzer_rad)
    amp = jnp.stack([ca * v[0] + sa * v[1] for v in vectors], axis=-1)
    phase, reference = active_phases(rates, offsets, kz_0, thickness_um, wavelength_nm)
    return Paths(amplitude=amp, phase=phase, reference_phase=reference)


def slab_rates(n_o, n_e, axis, kx, ky, absorption):
    """The o and e waves' ``Im k_z`` (`tsjax.optics._absorption`) for the absorption
    indices ``(κ_o, κ_e)``, from their lossless fields."""
    kz_o, dkz, _ = uniaxial_kz(n_o, n_e, axis, kx, ky)
    e, h = uniaxial_modes(n_o, axis, kx, ky, kz_o, kz_o + dkz)
    flux = poynting_z(e, h)
    eps2 = loss_tensor((n_o, n_e), absorption)
    c = (axis[..., 0], axis[..., 1], axis[..., 2])
    return tuple(uniaxial_rate(tuple(e[..., i, m] for i in range(3)), c, flux[..., m], *eps2)
                 for m in range(2))


def slab_vectors(n_o, n_e, axis, kx, ky, polarizer_rad, n_in, n_out, model, pre=(1.0, 1.0),
                 post=(1.0, 1.0), absorption=None):
    """The o and e paths' output fields in the pupil (after the aplanatic objective), for
    unit input from the polariser: ``(w_o, w_e, kz_o, dkz)`` with each ``w`` a pair
    ``(w_x, w_y)``. Independent of the thickness; the phases follow as ``k0 kz d``.

    ``pre`` and ``post`` are (p, s) factors of further isotropic faces before and after
    the slab (a mounting, see `tsjax.scene._mounting.face_factors`). ``absorption``:
    None, or ``(κ_o, κ_e)``, and then a fifth entry, the waves' ``Im k_z``
    (`slab_rates`)."""
    j_o, j_e, kz_o, dkz = slab_jones_terms(n_o, n_e, axis, kx, ky, n_in, n_out, model)
    cb, sb, _ = transverse_basis(kx, ky)
    e_in = pupil_to_ps(polarizer_rad, cb, sb)
    e_p, e_s = e_in[..., 0] * pre[0], e_in[..., 1] * pre[1]

    def pupil(j):
        p = (j[..., 0, 0] * e_p + j[..., 0, 1] * e_s) * post[0]
        s = (j[..., 1, 0] * e_p + j[..., 1, 1] * e_s) * post[1]
        return (p * cb - s * sb, p * sb + s * cb)  # radial p, azimuthal s → x, y

    if absorption is None:
        return pupil(j_o), pupil(j_e), kz_o, dkz
    return pupil(j_o), pupil(j_e), kz_o, dkz, slab_rates(n_o, n_e, axis, kx, ky, absorption)


def slab_amplitudes(n_o, n_e, axis, kx, ky, polarizer_rad, analyzer_rad, n_in, n_out, model):
    """Signed amplitudes after the analyser of the o and e paths through the slab, and the
    wave's ``kz_o`` and ``kz_e − kz_o``: ``(amp (..., 2), kz_o, dkz)``. Independent of the
    thickness; the phases follow as ``k0 kz d``."""
    w_o, w_e, kz_o, dkz = slab_vectors(n_o, n_e, axis, kx, ky, polarizer_rad, n_in, n_out,
                                       model)
    ca, sa = jnp.cos(analyzer_rad), jnp.sin(analyzer_rad)
    amp = [ca * w[0] + sa * w[1] for w in (w_o, w_e)]
    return jnp.stack(amp, axis=-1), kz_o, dkz


def normal_incidence_factors(n_o, n_e, axis, n_in, n_out, model):
    """The o and e waves' transmission factors through the slab at ``kx = ky = 0``, in
    closed form, and their k_z: ``(f_o, f_e, kz_o, dkz)``.

    At normal incidence the tangential fields of the o and e modes are orthogonal and
    the boundary problem decouples: each mode crosses the faces like a scalar wave with
    admittance ``Y_o = n_o`` and ``Y_e = kz_e`` (the e field's normal component carries
    no tangential H), so ``t = 2 n_in / (n_in + Y) · 2 Y / (Y + n_out)``, scaled by
    sqrt(n_out / n_in) for power. The tests check this against the general 2 × 2 solution.
    """
    cz = axis[..., 2]
    ct2 = axis[..., 0] * axis[..., 0] + axis[..., 1] * axis[..., 1]
    delta = (n_e - n_o) * (n_e + n_o)
    a = n_o * n_o + delta * cz * cz
    dkz = delta * n_o * ct2 / (n_e * jnp.sqrt(a) + a)
    if model == "fresnel":
        kz_e = n_o + dkz
        scale = 4 * jnp.sqrt(n_in * n_out)
        f_o = scale * n_o / ((n_in + n_o) * (n_o + n_out))
        f_e = scale * kz_e / ((n_in + kz_e) * (kz_e + n_out))
    else:
        f_o = f_e = jnp.ones_like(dkz)
    return f_o, f_e, n_o, dkz


def normal_incidence_vectors(n_o, n_e, axis, azimuth_rad, polarizer_rad, n_in, n_out, model,
                             factor=1.0, absorption=None):
    """`slab_vectors` at ``kx = ky = 0`` in closed form: each path's output field is its
    vibration direction v times ``(v · e) f`` (e along the axis' azimuth, o across it).
    ``factor`` is that of further isotropic faces (the same for p and s at normal
    incidence). ``absorption``: None, or ``(κ_o, κ_e)``; then also the two waves'
    ``Im k_z`` (`tsjax.optics._absorption`): κ_o, and for the e wave, which vibrates at
    the tilt t to the axis' normal plane, ``n³ (κ_e sin²t / n_e³ + κ_o cos²t / n_o³)``."""
    f_o, f_e, kz_o, dkz = normal_incidence_factors(n_o, n_e, axis, n_in, n_out, model)
    f_o, f_e = f_o * factor, f_e * factor
    ve = (jnp.cos(azimuth_rad), jnp.sin(azimuth_rad))
    vo = (-ve[1], ve[0])
    e = (jnp.cos(polarizer_rad), jnp.sin(polarizer_rad))
    out = []
    for v, f in ((vo, f_o), (ve, f_e)):
        c = (v[0] * e[0] + v[1] * e[1]) * f
        out.append((v[0] * c, v[1] * c))
    if absorption is None:
        return out[0], out[1], kz_o, dkz
    kappa_o, kappa_e = absorption
    st2 = axis[..., 0] * axis[..., 0] + axis[..., 1] * axis[..., 1]
    rate_e = normal_incidence_rate((st2, axis[..., 2] * axis[..., 2]), kz_o + dkz, (n_e, n_o),
                                   (kappa_e, kappa_o))
    return out[0], out[1], kz_o, dkz, (kappa_o + 0 * rate_e, rate_e)


def normal_incidence_active_vectors(n_o, n_e, axis, azimuth_rad, polarizer_rad, n_in, n_out,
                                    model, gyration, factor=1.0):
    """`normal_incidence_vectors` of an optically active slab: ``(vectors, rates, offsets,
    kz_0)`` (`tsjax.optics._gyration`), the faces in closed form: each mode enters with
    ``2 n_in / (n_in + Y)`` and leaves with ``2Y / (Y + n_out)`` (power-scaled), its flux
    per unit tangential field Y (``n_o``, ``kz_e``)."""
    _, _, kz_o, dkz = normal_incidence_factors(n_o, n_e, axis, n_in, n_out, model)
    ve = (jnp.cos(azimuth_rad), jnp.sin(azimuth_rad))
    vo = (-ve[1], ve[0])
    e = (jnp.cos(polarizer_rad), jnp.sin(polarizer_rad))
    admittance = (kz_o, kz_o + dkz)
    xs, ts = [], []
    for v, y in zip((vo, ve), admittance, strict=True):
        c = v[0] * e[0] + v[1] * e[1]
        if model == "fresnel":
            t_in = 2 * n_in / (n_in + y)
            t_out = 2 * y / (y + n_out) * jnp.sqrt(n_out / n_in) * factor
        else:
            t_in, t_out = 1.0, factor
        ts.append(c * t_in)
        xs.append((v[0] * t_out, v[1] * t_out))
    flux = admittance if model == "fresnel" else (1.0, 1.0)
    flux = tuple(jnp.broadcast_to(f, jnp.shape(kz_o)) for f in flux)
    gamma = _active_coupling(gyration, axis, jnp.zeros_like(kz_o), jnp.zeros_like(kz_o),
                             kz_o, dkz)
    vectors, rates, offsets, shift = gyrotropic_vectors(
        xs[0], xs[1], ts[0], ts[1], *flux, -jnp.ones_like(kz_o), dkz, gamma)
    return vectors, rates, offsets, kz_o + shift


def paths_through(amplitude, kz_o, dkz, thickness_um, wavelength_nm) -> Paths:
    """The o and e descendants of a slab of ``thickness_um`` (µm) at ``wavelength_nm``."""
    cycles_per_unit_kz = thickness_um * 1e3 / wavelength_nm
    return Paths(
        amplitude=amplitude,
        phase=jnp.stack([jnp.zeros_like(dkz), dkz * cycles_per_unit_kz], axis=-1),
        reference_phase=kz_o * cycles_per_unit_kz,
    )


def slab_paths(n_o, n_e, axis, thickness_um, wavelength_nm, kx, ky, polarizer_rad,
               analyzer_rad, n_in, n_out, model) -> Paths:
    """The o and e descendants of a plane wave through the slab, after the analyser.

    All arguments broadcast together (``axis`` with a trailing 3). Angles in radians,
    thickness in µm, wavelength in nm; ``(kx, ky)`` the reduced transverse wave vector.
    """
    amp, kz_o, dkz = slab_amplitudes(
        n_o, n_e, axis, kx, ky, polarizer_rad, analyzer_rad, n_in, n_out, model
    )
    return paths_through(amp, kz_o, dkz, thickness_um, wavelength_nm)


def _validate_wave(wavelength_nm, kx, ky, n_in, n_out, polarizer_deg=0.0, analyzer_deg=0.0):
    check_finite("wavelength_nm", wavelength_nm, minimum=1e-9)
    check_finite("kx", kx)
    check_finite("ky", ky)
    check_finite("polarizer_deg", polarizer_deg)
    check_finite("analyzer_deg", analyzer_deg)
    check_finite("n_in", n_in, minimum=1.0)
    check_finite("n_out", n_out, minimum=1.0)


def _broadcast_plane_wave(plate, wavelength_nm, kx, ky, polarizer_deg, analyzer_deg, n_in,
                          n_out):
    args = [
        as_float_array(v)
        for v in (
            wavelength_nm, kx, ky, polarizer_deg, analyzer_deg, n_in, n_out,
            plate.thickness_um, plate.tilt_deg, plate.azimuth_deg,
        )
    ]
    dtype = common_float_dtype(*args)  # python scalars are weak: float32 inputs stay float32
    args = jnp.broadcast_arrays(*(a.astype(dtype) for a in args))
    lam, kx, ky, pol, ana, n_in, n_out, d, tilt, azim = args
    axis = optic_axis(jnp.deg2rad(tilt), jnp.deg2rad(azim))
    n_o = plate.material.n_o(lam)
    n_e = plate.material.n_e(lam)
    return lam, kx, ky, jnp.deg2rad(pol), jnp.deg2rad(ana), n_in, n_out, d, axis, n_o, n_e


def _broadcast_biaxial(plate, wavelength_nm, kx, ky, polarizer_deg, analyzer_deg, n_in,
                       n_out):
    """As `_broadcast_plane_wave` for a biaxial plate: ``(..., r, (n_α, n_β, n_γ))`` with
    the orientation ``r`` (3, 3) in the common dtype (it broadcasts as a constant)."""
    args = [as_float_array(v) for v in (wavelength_nm, kx, ky, polarizer_deg, analyzer_deg,
                                        n_in, n_out, plate.thickness_um)]
    r = plate.rotation()
    # the default orientation (the identity) adapts to the inputs' dtype, like a float
    dtype = common_float_dtype(*args, *(() if plate.orientation is None else (r,)))
    args = jnp.broadcast_arrays(*(a.astype(dtype) for a in args))
    lam, kx, ky, pol, ana, n_in, n_out, d = args
    indices = plate.material.indices(lam)
    return (lam, kx, ky, jnp.deg2rad(pol), jnp.deg2rad(ana), n_in, n_out, d, r.astype(dtype),
            indices)


def _evanescent_guard(value, kx, ky, n_in, n_out, n_o, n_e, n_3=None):
    """``value``, after checking that every medium's index is physical (n ≥ 1) and that
    the wave propagates in every medium (kx² + ky² < n²). With concrete inputs a failed
    check raises ValueError naming the argument; inside a transformation (jit, grad,
    vmap), where nothing can be raised without a host callback (which would keep the whole
    program out of JAX's persistent compilation cache), such waves give NaN."""
    k2 = kx * kx + ky * ky
    nmin = jnp.minimum(jnp.minimum(n_in, n_out), jnp.minimum(n_o, n_e))
    bad = ~(n_o >= 1) | ~(n_e >= 1)
    if n_3 is not None:
        nmin = jnp.minimum(nmin, n_3)
        bad = bad | ~(n_3 >= 1)
    evanescent = k2 >= nmin * nmin
    if any(isinstance(v, jax.core.Tracer) for v in (bad, evanescent)):
        return jnp.where(bad | evanescent, jnp.nan, value)
    if np.any(np.asarray(bad)):
        raise ValueError("wavelength_nm: the material's dispersion formula gives no "
                         "physical index there (n < 1 or NaN); see its valid_range_nm")
    if np.any(np.asarray(evanescent)):
        raise ValueError("kx, ky: kx² + ky² must be below n² of every medium")
    return value


def jones_matrix(plate: Plate, wavelength_nm, kx=0.0, ky=0.0, n_in=1.0, n_out=1.0,
                 model="fresnel"):
    """Complex Jones matrix (..., 2, 2) of the plate for one plane wave, from (p, s) in
    ``n_in`` to (p, s) in ``n_out``, scaled so that ``|J e|²`` is the power
    transmittance of the unit-power input ``e``. Wavelength in nm; phase from z = 0."""
    check_model(model)
    _validate_wave(wavelength_nm, kx, ky, n_in, n_out)
    if plate.biaxial:
        lam, kx, ky, _, _, n_in, n_out, d, r, indices = _broadcast_biaxial(
            plate, wavelength_nm, kx, ky, 0.0, 0.0, n_in, n_out
        )
        extra = [i[..., None, None] for i in indices[1:]]
        n_o = indices[0]
        if plate.material.absorbing:  # the absorption couples the two waves
            j = biaxial_absorbing_jones(*indices, r, kx, ky, n_in, n_out, model,
                                        plate.material.kappas(lam), 2 * jnp.pi * d * 1e3 / lam)
            return _evanescent_guard(j, kx[..., None, None], ky[..., None, None],
                                     n_in[..., None, None], n_out[..., None, None],
                                     n_o[..., None, None], *extra)
        j_o, j_e, kz_o, dkz = biaxial_jones_terms(*indices, r, kx, ky, n_in, n_out, model)
    else:
        lam, kx, ky, _, _, n_in, n_out, d, axis, n_o, n_e = _broadcast_plane_wave(
            plate, wavelength_nm, kx, ky, 0.0, 0.0, n_in, n_out
        )
        extra = [n_e[..., None, None]]
        if plate.material.optically_active:
            j, _ = active_jones_matrix(n_o, n_e, axis, kx, ky, n_in, n_out, model,
                                       plate.material.gyration(lam),
                                       2 * jnp.pi * d * 1e3 / lam)
            return _evanescent_guard(j, kx[..., None, None], ky[..., None, None],
                                     n_in[..., None, None], n_out[..., None, None],
                                     n_o[..., None, None], *extra)
        j_o, j_e, kz_o, dkz = slab_jones_terms(n_o, n_e, axis, kx, ky, n_in, n_out, model)
    w = 2 * jnp.pi * d * 1e3 / lam
    rates = (0.0, 0.0)
    if plate.material.absorbing:  # each wave's amplitude decays as exp(−w Im k_z)
        rates = slab_rates(n_o, n_e, axis, kx, ky, plate.material.kappas(lam))

    def phasor(phase, rate):
        loss = jnp.exp(-w * rate)
        return jax.lax.complex(loss * jnp.cos(phase), loss * jnp.sin(phase))[..., None, None]

    ph_o, ph_e = phasor(w * kz_o, rates[0]), phasor(w * (kz_o + dkz), rates[1])
    j = j_o.astype(ph_o.dtype) * ph_o + j_e.astype(ph_e.dtype) * ph_e
    return _evanescent_guard(j, kx[..., None, None], ky[..., None, None],
                             n_in[..., None, None], n_out[..., None, None],
                             n_o[..., None, None], *extra)


def plane_wave_transmittance(plate: Plate, wavelength_nm, kx=0.0, ky=0.0, polarizer_deg=0.0,
                             analyzer_deg=90.0, n_in=1.0, n_out=1.0, model="fresnel"):
    """Power transmittance of one plane wave through polariser, plate and analyser.

    Arguments (all broadcast together):
        plate: the `Plate`, uniaxial or biaxial (`BiaxialMaterial`: the exact modes of a
            general anisotropic slab, `tsjax.optics._biaxial`).
        wavelength_nm: vacuum wavelength in nm.
        kx, ky: reduced transverse wave vector ``n sinθ (cos β, sin β)``.
        polarizer_deg, analyzer_deg: transmission axes in degrees from +x towards +y
            (in the pupil, mapped to (p, s) by an ideal aplanatic condenser/objective).
        n_in, n_out: indices of the media before and after the plate.
        model: ``"fresnel"`` (exact anisotropic Fresnel transmission at both faces, one
            pass) or ``"projection"`` (no interface losses).

    Returns:
        Transmittance (power out / power in along z, relative to the light leaving the
        ideal polariser). Parallel polars with no plate and no losses give 1.
    """
    check_model(model)
    _validate_wave(wavelength_nm, kx, ky, n_in, n_out, polarizer_deg, analyzer_deg)
    if plate.biaxial:
        lam, kx, ky, pol, ana, n_in, n_out, d, r, indices = _broadcast_biaxial(
            plate, wavelength_nm, kx, ky, polarizer_deg, analyzer_deg, n_in, n_out
        )
        absorption = plate.material.kappas(lam) if plate.material.absorbing else None
        w0, w1, kz0, dkz, *coupled = biaxial_slab_vectors(*indices, r, kx, ky, pol, n_in,
                                                          n_out, model, absorption=absorption)
        ca, sa = jnp.cos(ana), jnp.sin(ana)
        if coupled:  # one complex field: its real and imaginary parts a quarter cycle apart
            v = coupled_vectors(coupled[0], dkz, d, lam)
            amp = jnp.stack([ca * w[0] + sa * w[1] for w in v], axis=-1)
            paths = Paths(amp, jnp.stack(jnp.broadcast_arrays(0.0 * kz0, 0.25 + 0 * kz0), -1),
                          kz0 * d * 1e3 / lam)
        else:
            amp = jnp.stack([ca * w[0] + sa * w[1] for w in (w0, w1)], axis=-1)
            paths = paths_through(amp, kz0, dkz, d, lam)
        t = coherent_intensity(paths, cos=lambda c: jnp.cos(2 * jnp.pi * c))
        return _evanescent_guard(t, kx, ky, n_in, n_out, *indices)
    lam, kx, ky, pol, ana, n_in, n_out, d, axis, n_o, n_e = _broadcast_plane_wave(
        plate, wavelength_nm, kx, ky, polarizer_deg, analyzer_deg, n_in, n_out
    )
    if plate.material.optically_active:
        active = active_slab_vectors(n_o, n_e, axis, kx, ky, pol, n_in, n_out, model,
                                     plate.material.gyration(lam))
        paths = active_paths_through(*active, ana, d, lam)
    elif plate.material.absorbing:
        w_o, w_e, kz_o, dkz, rates = slab_vectors(n_o, n_e, axis, kx, ky, pol, n_in, n_out,
                                                  model, absorption=plate.material.kappas(lam))
        ca, sa = jnp.cos(ana), jnp.sin(ana)
        amp = [ca * w[0] + sa * w[1] for w in attenuated((w_o, w_e), rates, d, lam)]
        paths = paths_through(jnp.stack(amp, axis=-1), kz_o, dkz, d, lam)
    else:
        paths = slab_paths(n_o, n_e, axis, d, lam, kx, ky, pol, ana, n_in, n_out, model)
    t = coherent_intensity(paths, cos=lambda c: jnp.cos(2 * jnp.pi * c))
    return _evanescent_guard(t, kx, ky, n_in, n_out, n_o, n_e)
