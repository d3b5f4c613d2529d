"""Polarisation algebra: Jones vectors, coherency matrices, polarisers, and the coherent
sum of a ray's descendants.

A ray's polarisation is a 2 × 2 coherency matrix ``CM = ⟨E E†⟩`` in the (p, s) basis;
polarising elements act as ``CM' = M CM M†`` (formula 9 of the paper). After the ideal
polariser the state is pure, ``CM = e eᵀ`` (formula 7, with unit intensity: the
illuminant's spectrum enters in the colour step). A birefringent element splits a pure
state into descendants, one per path through its modes; each carries a real, *signed*
amplitude after the analyser and a phase. The sign matters: between crossed polars the o
and e projections have opposite signs, which is an extra phase of π (the paper's
intensity-only formula 3 loses it and would make a zero-retardation plate bright).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax.numpy as jnp

__all__ = [
    "Paths",
    "coherent_intensity",
    "cos2pi",
    "coherency_matrix",
    "apply_modifier",
    "linear_polarizer",
    "pupil_to_ps",
]


class Paths(NamedTuple):
    """The descendants of one emitted ray, after the analyser.

    Attributes:
        amplitude: (..., M) real signed amplitudes; ``amplitude²`` is each descendant's
            intensity (transmittance units).
        phase: (..., M) phases in cycles (units of 2π), relative to descendant 0.
        reference_phase: (...,) absolute phase of descendant 0 in cycles, from the
            entrance face (the paper's points A and B).
    """

    amplitude: jnp.ndarray
    phase: jnp.ndarray
    reference_phase: jnp.ndarray

    def absolute_phase(self):
        return self.phase + self.reference_phase[..., None]


# cos(2π r) on |r| ≤ 1/4 from its Taylor series in r² (through r^16: error < 3e-10),
# the coefficients computed here, not typed in.
_COS_COEFFS = tuple((-1) ** k * (2 * math.pi) ** (2 * k) / math.factorial(2 * k) for k in range(9))


def cos2pi(cycles):
    """``cos(2π · cycles)`` by range reduction and a polynomial; |error| < 1e-7 in float32.

    XLA's ``cos`` costs several ns an element on CPU for the large arguments that phases
    are (tens to thousands of radians); this costs a few fused multiply-adds.
    """
    r = cycles - jnp.floor(cycles + 0.5)  # [-1/2, 1/2]
    a = jnp.abs(r)
    flip = a > 0.25
    x = jnp.where(flip, 0.5 - a, a)  # [0, 1/4]
    x2 = x * x
    acc = jnp.full_like(x2, _COS_COEFFS[-1])
    for c in _COS_COEFFS[-2::-1]:
        acc = acc * x2 + c
    return jnp.where(flip, -acc, acc)


def coherent_intensity(paths: Paths, cos=cos2pi):
    """``|Σ_m a_m exp(2πi φ_m)|² = Σ_m Σ_k a_m a_k cos 2π(φ_m − φ_k)`` (formula 5).

    ``paths`` may also be a tuple of `Paths` (the analyser out: the descendants behind
    two crossed analysers), whose intensities add: the two components do not
    interfere."""
    if not isinstance(paths, Paths):
        return sum(coherent_intensity(p, cos) for p in paths)
    a, phi = paths.amplitude, paths.phase
    m = a.shape[-1]
    # written out: XLA on CPU does not fuse a reduction over a tiny trailing axis
    total = a[..., 0] * a[..., 0]
    for i in range(1, m):
        total = total + a[..., i] * a[..., i]
    for i in range(m):
        for j in range(i + 1, m):
            total = total + 2 * a[..., i] * a[..., j] * cos(phi[..., j] - phi[..., i])
    return total


def pupil_to_ps(angle_rad, cb, sb):
    """Components in the (p, s) basis of a unit pupil vector at ``angle_rad`` from +x.

    An ideal aplanatic condenser maps the pupil field's radial part (along (cos β, sin β))
    to p and its azimuthal part to s. Returns (..., 2).
    """
    c, s = jnp.cos(angle_rad), jnp.sin(angle_rad)
    return jnp.stack([c * cb + s * sb, s * cb - c * sb], axis=-1)


def _complex_dtype(*arrays):
    """complex128 if any input is double precision, else complex64 (no implicit promotion)."""
    wide = any(jnp.finfo(a.dtype).bits == 64 for a in arrays if jnp.issubdtype(a.dtype,
                                                                              jnp.inexact))
    return jnp.complex128 if wide else jnp.complex64


def coherency_matrix(jones):
    """``E E†`` of Jones vectors (..., 2): (..., 2, 2), complex."""
    jones = jnp.asarray(jones)
    jones = jones.astype(_complex_dtype(jones))
    return jones[..., :, None] * jnp.conj(jones[..., None, :])


def apply_modifier(m, cm):
    """``M · CM · M†`` (formula 9), for (..., 2, 2) Jones matrices and coherency matrices."""
    m, cm = jnp.asarray(m), jnp.asarray(cm)
    dtype = _complex_dtype(m, cm)
    m, cm = m.astype(dtype), cm.astype(dtype)
    return jnp.einsum("...ij,...jk,...lk->...il", m, cm, jnp.conj(m))


def linear_polarizer(angle_rad):
    """Jones matrix of an ideal linear polariser with transmission axis at ``angle_rad``
    (in the basis in which the angle is measured): ``u uᵀ``, u = (cos, sin)."""
    u = jnp.stack([jnp.cos(angle_rad), jnp.sin(angle_rad)], axis=-1)
    return u[..., :, None] * u[..., None, :]

