"""Mounted thin sections: glass slide, Canada balsam, the crystal, balsam, cover glass.

The isotropic layers are crossed in one pass with the exact Fresnel transmission of each
face (s and p differ off the normal, so an isotropic mounted stack leaks a little light
between crossed polars at high NA, as real ones do); the phases they add are common to
all of a ray's descendants and drop out.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

from ..data.glasses import GLASSES
from ..materials._material import IsotropicMaterial
from ..optics._modes import isotropic_kz

__all__ = ["Mounting", "as_mounting", "face_factors", "normal_incidence_factor"]


def _glass(name):
    e = GLASSES[name]
    return IsotropicMaterial(n=e.n, name=name, source=e.source)


class Mounting(eqx.Module):
    """The isotropic layers around the crystal: ``slide`` (below, where the light enters),
    ``balsam`` (on both sides of the crystal) and ``cover`` (above; None: the same glass as
    the slide, evaluated once)."""

    slide: IsotropicMaterial
    balsam: IsotropicMaterial
    cover: IsotropicMaterial | None = None

    def __check_init__(self):
        for name in ("slide", "balsam", "cover"):
            value = getattr(self, name)
            if not isinstance(value, IsotropicMaterial) and not (name == "cover" and
                                                                  value is None):
                raise ValueError(f"{name} must be an IsotropicMaterial")

    def layers(self) -> tuple[IsotropicMaterial, ...]:
        """The distinct isotropic media the light crosses: slide, balsam and (if set)
        cover glass."""
        return (self.slide, self.balsam) + (() if self.cover is None else (self.cover,))

    def indices(self, wavelength_nm):
        """``(n_slide, n_balsam, n_cover)`` at ``wavelength_nm``."""
        n_s = self.slide.n(wavelength_nm)
        n_c = n_s if self.cover is None else self.cover.n(wavelength_nm)
        return n_s, self.balsam.n(wavelength_nm), n_c


def standard_mounting() -> Mounting:
    """N-BK7 slide and cover glass, Canada balsam."""
    return Mounting(_glass("N-BK7"), _glass("canada_balsam"))


def as_mounting(mounting):
    if mounting is None or isinstance(mounting, Mounting):
        return mounting
    if mounting == "standard":
        return standard_mounting()
    raise ValueError(f"mounting must be None, 'standard' or a Mounting, got {mounting!r}")


def _face(n1, n2, kz1, kz2):
    """(t_p, t_s) of an isotropic face, for unit p and s fields on either side, as
    (numerator, denominator) pairs."""
    return (2 * n1 * n2 * kz1, n2 * n2 * kz1 + n1 * n1 * kz2), (2 * kz1, kz1 + kz2)


def face_factors(mounting: Mounting, wavelength_nm, kx, ky, n_in, n_out, indices=None):
    """Transmission of the isotropic faces before and after the crystal, without a
    division (they sit in the conoscopic ray loop, where each division is a loop).

    Returns ``(n_balsam, pre, post, (num, den))``: the medium on both sides of the
    crystal; the (p, s) factors of n_in → slide → balsam (``pre``) and of balsam → cover →
    n_out (``post``), each over a share of the common denominator; and the common factor
    ``num / den``, which includes the power scale sqrt(kz_out / kz_in) of the outer
    media. Only the products are meaningful: ``pre[0] · post[0] · num / den`` is the p
    transmission of all four faces times sqrt(kz_out / kz_in), and likewise for s.
    ``indices``: the mounting's `Mounting.indices` at ``wavelength_nm``, if already
    evaluated.
    """
    n_s, n_b, n_c = mounting.indices(wavelength_nm) if indices is None else indices
    kz = lambda n: isotropic_kz(n, kx, ky)
    k_in, k_s, k_b, k_out = kz(n_in), kz(n_s), kz(n_b), kz(n_out)
    k_c = k_s if n_c is n_s else kz(n_c)
    faces = (_face(n_in, n_s, k_in, k_s), _face(n_s, n_b, k_s, k_b),
             _face(n_b, n_c, k_b, k_c), _face(n_c, n_out, k_c, k_out))

    def pair(f, g):
        """(p, s) of two faces in a row over a common denominator."""
        (np_, dp), (ns, ds) = f
        (mp, ep), (ms, es) = g
        dp, ds = dp * ep, ds * es
        return (np_ * mp * ds, ns * ms * dp), dp * ds

    pre, den_pre = pair(*faces[:2])
    post, den_post = pair(*faces[2:])
    return n_b, pre, post, (jnp.sqrt(k_out * k_in), k_in * den_pre * den_post)


def normal_incidence_factor(mounting: Mounting, wavelength_nm, n_in, n_out):
    """`face_factors` along the normal, where p and s are alike: ``(n_balsam, τ)`` with
    ``τ = Π 2n₁/(n₁ + n₂) · sqrt(n_out / n_in)`` over the four isotropic faces (one
    division a ray: this sits in the orthoscopic ray loop)."""
    n_s, n_b, n_c = mounting.indices(wavelength_nm)
    num = 16 * n_in * n_s * n_b * n_c * jnp.sqrt(n_out / n_in)
    den = (n_in + n_s) * (n_s + n_b) * (n_b + n_c) * (n_c + n_out)
    return n_b, num / den
