"""Absorption of a weakly absorbing crystal's waves: each lossless mode's attenuation, to
first order in the absorption index κ (complex index n + iκ along each principal
direction, so ε'' = 2nκ there).

A mode of unit amplitude with real fields ``E`` and ``H = k × E`` (reduced units, H in
units of E/Z0) carries the power flux ``½ (E × H)_z`` along z and loses ``½ k0 E·ε''·E``
per unit volume; energy balance gives its amplitude decay per unit of k0·z,

    Im k_z = E·ε''·E / (2 (E × H)_z),

in the units of the kernels' ``kz`` (so that a slab of thickness d multiplies the mode's
amplitude by exp(−2π Im k_z · d/λ), as its phase advances by 2π k_z d/λ). For an
isotropic medium at normal incidence it is κ (Beer–Lambert, intensity exp(−4πκd/λ)); an o
wave gets n_o κ_o / k_z,o, the first order of Im sqrt((n_o + iκ_o)² − K²). The faces'
Fresnel factors keep their lossless values (their change is of order κ/n).

The kernels call these with their own (unnormalised) mode fields: the ratio does not
depend on a mode's scale.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

__all__ = ["uniaxial_rate", "normal_incidence_rate", "loss_tensor",
           "attenuated", "Coupled", "coupling", "propagator", "coupled_vectors", "as_complex"]


def loss_tensor(indices, kappas):
    """The principal values of ε'' = 2nκ for each principal direction."""
    return tuple(2 * n * k for n, k in zip(indices, kappas, strict=True))


def uniaxial_rate(e, axis, flux, eps2_o, eps2_e):
    """``Im k_z`` of a uniaxial crystal's mode of field ``e`` (a triple, any scale) and
    z-flux ``flux`` (``(E × H)_z`` of the same scale): ε'' = ε''_o I + (ε''_e − ε''_o) c cᵀ."""
    e2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
    ec = e[0] * axis[0] + e[1] * axis[1] + e[2] * axis[2]
    return (eps2_o * e2 + (eps2_e - eps2_o) * ec * ec) / (2 * flux)


def normal_incidence_rate(d2_principal, n_wave, indices, kappas):
    """``Im k_z`` at normal incidence of the wave of index ``n_wave`` whose unit
    vibration direction (its D, in the section) has the squared components
    ``d2_principal`` along the principal axes of ``indices``: ``n³ Σ_i κ_i (D·u_i)² /
    n_i³`` (E = ε⁻¹D, its transverse part D/n², the flux n |D|²/n⁴)."""
    n3 = n_wave * n_wave * n_wave
    return n3 * sum(k * d2 / (n * n * n)
                    for d2, n, k in zip(d2_principal, indices, kappas, strict=True))


def attenuated(vectors, rates, thickness_um, wavelength_nm):
    """Each path's pupil field ``(w_x, w_y)`` times ``exp(−2π Im k_z d/λ)`` of its own
    mode (``rates``, one per vector), d in µm and λ in nm."""
    k = -2 * jnp.pi * thickness_um * 1e3 / wavelength_nm
    out = []
    for w, rate in zip(vectors, rates, strict=True):
        f = jnp.exp(k * rate)
        out.append((w[0] * f, w[1] * f))
    return out


class Coupled(NamedTuple):
    """An absorbing crystal's two waves whose absorption couples them (a biaxial crystal:
    its absorption tensor need not be diagonal in the basis of the lossless waves), as a
    kernel returns them: ``x`` each wave's output field in the pupil per unit amplitude
    (pairs), ``t`` the waves' amplitudes after the entrance face, ``flux`` each wave's
    power flux along z per unit amplitude², and ``loss = (a00, a11, a01)`` the absorption
    in the flux-normalised basis (`coupling`)."""

    x: tuple
    t: tuple
    flux: tuple
    loss: tuple


def coupling(e0, e1, flux0, flux1, eps2):
    """``(a00, a11, a01)``: ``a_mn = E_m·ε''·E_n / (2 sqrt(f_m f_n))`` of the two waves'
    fields ``e0, e1`` (their components along the principal axes, any scale) and z-fluxes
    ``f`` (of the same scale), ε'' = diag(``eps2``) there. ``a_mm`` is each wave's ``Im
    k_z``."""
    def dot(a, b):
        return sum(v * p * q for v, p, q in zip(eps2, a, b, strict=True))

    return (dot(e0, e0) / (2 * flux0), dot(e1, e1) / (2 * flux1),
            dot(e0, e1) / (2 * jnp.sqrt(flux0 * flux1)))


def as_complex(x):
    """A real array as complex (strict dtype promotion has no implicit real → complex)."""
    return jax.lax.complex(x, jnp.zeros_like(x))


def _decayed_cos_sinc(z, decay_exponent):
    """``(e^{−a} cos √z, e^{−a} sin √z / √z)`` of complex ``z`` and real ``a`` ≥ 0: both
    entire in z, by their series near z = 0 (where √z has no derivative), so that values
    and gradients stay finite at the degeneracies of the propagator (its exceptional
    points); elsewhere the decay is folded into the exponentials ``e^{±i√z − a}``, whose
    real exponents stay ≤ 0 in a passive crystal (|Im √z| ≤ a: neither eigenwave grows),
    so that a thick plate that absorbs one wave far more than the other neither overflows
    nor gives inf · 0."""
    small = jnp.abs(z) < 0.1
    r = jnp.sqrt(jnp.where(small, 1.0, z))
    a = as_complex(decay_exponent)
    ir = jax.lax.complex(-jnp.imag(r), jnp.real(r))  # i√z
    e_plus, e_minus = jnp.exp(ir - a), jnp.exp(-ir - a)
    c_big, s_big = (e_plus + e_minus) / 2, (e_plus - e_minus) / (2 * ir)
    zs = jnp.where(small, z, 0.0)
    decay = jnp.exp(-a)
    c_small = decay * (1 - zs / 2 * (1 - zs / 12 * (1 - zs / 30 * (1 - zs / 56))))
    s_small = decay * (1 - zs / 6 * (1 - zs / 20 * (1 - zs / 42 * (1 - zs / 72))))
    return jnp.where(small, c_small, c_big), jnp.where(small, s_small, s_big)


def propagator(dkz, loss, w):
    """``(u00, u11, u01)``: the coupled waves' propagator over ``w = k₀d`` in the
    flux-normalised basis, relative to wave 0's phase ``e^{iw kz₀}`` (complex, symmetric).

    In that basis the waves propagate as ``exp(i k₀ z H)``, ``H = K + iA`` with ``K =
    diag(kz₀, kz₁)`` and ``A`` the absorption (`coupling`). With ``H = kz₀ + Δ/2 + iā +
    N``, ``N² = Ω²``, the propagator is ``e^{iw(kz₀ + Δ/2)} e^{−wā} (cos wΩ + i w
    sinc(wΩ) N)``, an entire function of Ω²: finite where the absorption makes the two
    waves' eigenvalues meet (the singular axes near each optic axis), where a split into
    eigenwaves would not be."""
    a00, a11, a01 = loss
    half = 0.5 * dkz
    n00 = jax.lax.complex(-half, 0.5 * (a00 - a11))
    n01 = jax.lax.complex(jnp.zeros_like(a01), a01)
    c, s = _decayed_cos_sinc(as_complex(w * w) * (n00 * n00 + n01 * n01),
                             0.5 * w * (a00 + a11))
    iws = jax.lax.complex(jnp.zeros_like(w), w) * s
    pref = jax.lax.complex(jnp.cos(w * half), jnp.sin(w * half))
    return pref * (c + iws * n00), pref * (c - iws * n00), pref * iws * n01


def coupled_vectors(coupled: Coupled, dkz, thickness_um, wavelength_nm):
    """The slab's output for coupled absorbing waves (`propagator`): two real descendants,
    the real and imaginary parts of the complex pupil field, both at wave 0's phase
    (their relative phases ``(0, 1/4)`` cycles)."""
    (x0, x1), (t0, t1), (f0, f1), loss = coupled
    u00, u11, u01 = propagator(dkz, loss, 2 * jnp.pi * thickness_um * 1e3 / wavelength_nm)
    r = jnp.sqrt(f1 / f0)
    t0, t1 = as_complex(t0), as_complex(t1)
    # wave 0's and wave 1's amplitudes at the exit face
    m0 = u00 * t0 + u01 * as_complex(r) * t1
    m1 = u11 * t1 + u01 * t0 / as_complex(r)
    v = [as_complex(x0[i]) * m0 + as_complex(x1[i]) * m1 for i in range(2)]
    return [(jnp.real(v[0]), jnp.real(v[1])), (jnp.imag(v[0]), jnp.imag(v[1]))]
