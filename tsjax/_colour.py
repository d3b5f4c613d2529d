"""Spectrum → CIE XYZ → sRGB and CIELAB, differentiable, with CIE data from colour-science.

The observer is the CIE 1931 2° standard observer and the illuminant CIE D65, both taken
from colour-science (never retyped). XYZ is normalised so that D65 light passing with
transmittance 1 over 380–780 nm (parallel polars, no specimen) has Y = 1.
"""

from __future__ import annotations

import functools

import jax.numpy as jnp
import numpy as np

__all__ = [
    "SPECTRAL_RANGE_NM",
    "bin_edges",
    "bin_weights",
    "sample_weights",
    "white_xyz",
    "spectrum_to_xyz",
    "xyz_to_linear_srgb",
    "srgb_encode",
    "xyz_to_srgb",
    "xyz_to_lab",
]

SPECTRAL_RANGE_NM = (380.0, 780.0)
_FINE_STEP_NM = 0.05


@functools.lru_cache(maxsize=1)
def _fine_tables():
    """D65 × CMF on a fine grid over 380–780 nm, float64: (λ (F,), D65·cmf (F, 3))."""
    import colour

    shape = colour.SpectralShape(360, 830, 1)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape)
    d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(shape)  # CIE-recommended interpolation
    lo, hi = SPECTRAL_RANGE_NM
    n = round((hi - lo) / _FINE_STEP_NM)
    lam = lo + (np.arange(n) + 0.5) * _FINE_STEP_NM  # midpoints of the fine cells
    s = np.interp(lam, d65.wavelengths, d65.values)
    cmf = np.stack([np.interp(lam, cmfs.wavelengths, cmfs.values[:, k]) for k in range(3)], -1)
    w = s[:, None] * cmf * _FINE_STEP_NM
    return lam, w / w[:, 1].sum()


def bin_edges(n_bins: int) -> np.ndarray:
    """Edges (n_bins + 1,) in nm of ``n_bins`` equal wavelength bins over 380–780 nm."""
    if int(n_bins) != n_bins or n_bins < 1:
        raise ValueError(f"wavelength_bins must be a positive integer, got {n_bins}")
    lo, hi = SPECTRAL_RANGE_NM
    return np.linspace(lo, hi, int(n_bins) + 1)


def bin_weights(edges_nm) -> np.ndarray:
    """XYZ weights (L, 3) of wavelength bins: ``∫_bin D65 · cmf dλ / ∫ D65 ȳ dλ``.

    A spectrum of bin-mean transmittances dotted with these gives XYZ.
    """
    lam, w = _fine_tables()
    edges = np.asarray(edges_nm, dtype=float)
    idx = np.searchsorted(edges, lam, side="right") - 1
    out = np.zeros((len(edges) - 1, 3))
    ok = (idx >= 0) & (idx < len(edges) - 1)
    np.add.at(out, idx[ok], w[ok])
    return out


def sample_weights(wavelengths_nm) -> np.ndarray:
    """XYZ weights (L, 3) of monochromatic samples at ``wavelengths_nm`` (nm).

    Each sample's weight is D65 × cmf at that wavelength, normalised so that unit
    transmittance at every sample gives Y = 1 (the light is a set of equal-energy lines
    scaled by D65).
    """
    lam, w = _fine_tables()
    wl = np.asarray(wavelengths_nm, dtype=float).reshape(-1)
    lo, hi = SPECTRAL_RANGE_NM
    if wl.size == 0 or not np.all(np.isfinite(wl)) or np.any((wl < lo) | (wl > hi)):
        raise ValueError(f"wavelengths_nm must lie within {lo}–{hi} nm, got {wl}")
    out = np.stack([np.interp(wl, lam, w[:, k]) for k in range(3)], -1)
    return out / out[:, 1].sum()


def white_xyz() -> np.ndarray:
    """XYZ (3,) of D65 over 380–780 nm with Y = 1: the reference white."""
    return _fine_tables()[1].sum(axis=0)


def spectrum_to_xyz(spectrum, weights):
    """XYZ (..., 3) of a spectrum (..., L) under weights (L, 3)."""
    return jnp.einsum("...l,lk->...k", spectrum, jnp.asarray(weights, dtype=spectrum.dtype))


@functools.lru_cache(maxsize=1)
def _xyz_to_rgb_matrix() -> np.ndarray:
    import colour

    return np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB, dtype=float)


def xyz_to_linear_srgb(xyz):
    """Linear sRGB (..., 3) of XYZ (..., 3) (IEC 61966-2-1 primaries, D65 white)."""
    m = jnp.asarray(_xyz_to_rgb_matrix(), dtype=xyz.dtype)
    return jnp.einsum("kj,...j->...k", m, xyz)


def srgb_encode(linear):
    """IEC 61966-2-1 transfer function (gradient finite at 0)."""
    small = linear <= 0.0031308
    safe = jnp.where(small, 1.0, linear)
    return jnp.where(small, 12.92 * linear, 1.055 * safe ** (1 / 2.4) - 0.055)


def xyz_to_srgb(xyz):
    """Encoded sRGB in [0, 1], (..., 3). Colours outside the sRGB gamut are clipped in
    linear RGB before encoding (they are the saturated high-order colours' extremes)."""
    return srgb_encode(jnp.clip(xyz_to_linear_srgb(xyz), 0.0, 1.0))


def _lab_f(t):
    d = 6 / 29
    big = t > d**3
    safe = jnp.where(big, t, 1.0)
    return jnp.where(big, jnp.cbrt(safe), t / (3 * d * d) + 4 / 29)


def xyz_to_lab(xyz, white=None):
    """CIELAB (..., 3) of XYZ (..., 3), relative to ``white`` (default: D65 with Y = 1)."""
    w = jnp.asarray(white_xyz() if white is None else white, dtype=xyz.dtype)
    f = _lab_f(xyz / jnp.broadcast_to(w, xyz.shape))
    fx, fy, fz = f[..., 0], f[..., 1], f[..., 2]
    return jnp.stack([116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)], axis=-1)
