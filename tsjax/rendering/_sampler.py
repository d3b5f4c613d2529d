"""How rays are chosen: Monte Carlo (the paper's loop) and a deterministic quadrature.

A sampler turns a ray's global index into a point of the image plane — its pixel and the
offset inside it, in pixel units — and a wavelength bin with the wavelength inside it.
The microscope maps the image point to a point of the specimen (orthoscopy) or to a wave
direction (conoscopy); the per-ray physics is the same for every sampler.
"""

from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._checks import host_array
from ._random import ray_uniforms

__all__ = ["Sampler", "MonteCarlo", "Quadrature", "Rays"]


class Rays(NamedTuple):
    """A chunk of emitted rays: pixel row and column, offsets in [0, 1) inside the pixel
    (fx along +column, fy along +row, i.e. downwards), wavelength bin, the wavelength's
    fraction in [0, 1) across its bin, and the wavelength in nm; all (R,)."""

    row: jnp.ndarray
    col: jnp.ndarray
    fx: jnp.ndarray
    fy: jnp.ndarray
    bin: jnp.ndarray
    frac: jnp.ndarray
    wavelength_nm: jnp.ndarray


def _wavelength(bin_, frac, edges_lo: float, bin_width: float, dtype):
    return (jnp.asarray(edges_lo, dtype) + (bin_.astype(dtype) + frac) * bin_width).astype(dtype)


class Sampler(eqx.Module):
    """Abstract ray sampler.

    A sampler is *contiguous* when ray ``g`` of a render goes to pixel-and-bin
    ``g mod (pixels · bins)``: a chunk of rays then covers a contiguous run of the map,
    which is added as a slice instead of scattered ray by ray (3–4 × faster here).
    """

    @property
    def contiguous(self) -> bool:
        raise NotImplementedError

    def total_rays(self, n_rays, n_pixels: int, n_bins: int) -> int:
        raise NotImplementedError

    def counts(self, total: int, n_pixels: int, n_bins: int):
        """Rays per (pixel, bin), (n_pixels · n_bins,), if known in advance, else None."""
        raise NotImplementedError

    def batch_offset(self, start: int, n_pixels: int, n_bins: int) -> int:
        """Where a batch starting at global ray ``start`` begins in the sampler's pattern."""
        return start % (n_pixels * n_bins)

    def generate(self, counter, pattern, seeds, shape, n_bins, lo_nm, bin_width_nm,
                 dtype) -> Rays:
        """Rays (R,) for the uint32 random ``counter`` (the global ray index mod 2³², hashed
        with ``seeds``) and the int32 ``pattern`` position (the in-batch index plus the
        batch's `batch_offset`)."""
        raise NotImplementedError


class MonteCarlo(Sampler):
    """Random rays: uniform points on the source and uniform wavelengths (the paper's loop).

    Arguments:
        stratified: True (default) jitters: ray ``i`` goes to pixel-and-bin
            ``i mod (pixels · bins)``, at a uniform random point of the pixel and a uniform
            random wavelength of the bin. Every ray is still a uniform random source point
            and wavelength within its stratum, the expectation is the paper's, the noise is
            lower, no pixel or bin goes empty, and the deposit is a contiguous add (about
            twice as fast). False is the paper's loop literally: each ray an independent
            uniform point on the whole source and wavelength in 380–780 nm; the map counts
            the rays that land in each pixel and bin.
        continuous_wavelength: True (default) draws λ uniformly inside its bin, so a
            high-retardation plate is not aliased; False uses the bin centres, like the
            paper's discrete samples λ = 380 + 400 ξ / n.
    """

    stratified: bool = eqx.field(default=True, static=True)
    continuous_wavelength: bool = eqx.field(default=True, static=True)

    @property
    def contiguous(self):
        return self.stratified

    def total_rays(self, n_rays, n_pixels, n_bins):
        if n_rays is None:
            return 16 * n_pixels * n_bins  # 16 rays per pixel and wavelength bin
        if int(n_rays) != n_rays or n_rays < 1:
            raise ValueError(f"n_rays must be a positive integer, got {n_rays}")
        if self.stratified and n_rays < n_pixels * n_bins:
            raise ValueError(
                f"n_rays ({n_rays}) must be at least pixels × wavelength bins "
                f"({n_pixels * n_bins}) for the stratified sampler, or some pixels get no "
                "light; use MonteCarlo(stratified=False) for fewer rays"
            )
        return int(n_rays)

    def counts(self, total, n_pixels, n_bins):
        if not self.stratified:
            return None
        strata = n_pixels * n_bins
        base, extra = divmod(total, strata)
        return host_array(base + (np.arange(strata) < extra), np.int32)  # (no program)

    def generate(self, counter, pattern, seeds, shape, n_bins, lo_nm, bin_width_nm, dtype):
        h, w = shape
        u_x, u_y, u_l = ray_uniforms(counter, seeds, 3, dtype)
        if self.stratified:
            stratum = pattern % (h * w * n_bins)
            bin_ = stratum % n_bins
            pixel = stratum // n_bins
            row, col = pixel // w, pixel % w
            fx, fy, fl = u_x, u_y, u_l
        else:
            sx, sy, sl = u_x * w, u_y * h, u_l * n_bins
            col = jnp.minimum(sx.astype(jnp.int32), w - 1)
            row = jnp.minimum(sy.astype(jnp.int32), h - 1)
            bin_ = jnp.minimum(sl.astype(jnp.int32), n_bins - 1)
            fx, fy, fl = sx - col.astype(dtype), sy - row.astype(dtype), sl - bin_.astype(dtype)
        if not self.continuous_wavelength:
            fl = jnp.full_like(fl, 0.5)
        lam = _wavelength(bin_, fl, lo_nm, bin_width_nm, dtype)
        return Rays(row, col, fx, fy, bin_, fl, lam)


class Quadrature(Sampler):
    """Deterministic rays: a fixed grid of points in every pixel and of wavelengths in
    every bin (midpoint rule). Smooth in every scene parameter, so it is the sampler to
    differentiate; it needs no key.

    Arguments:
        points_per_pixel: p, for a p × p grid of points in each pixel (1: its centre).
        samples_per_bin: m wavelengths in each bin, at the midpoints of m equal parts.
    """

    points_per_pixel: int = eqx.field(default=1, static=True)
    samples_per_bin: int = eqx.field(default=4, static=True)

    @property
    def contiguous(self):
        return True

    def __check_init__(self):
        for name in ("points_per_pixel", "samples_per_bin"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise ValueError(f"{name} must be a positive integer, got {v}")

    def _per_stratum(self):
        return self.points_per_pixel**2 * self.samples_per_bin

    def total_rays(self, n_rays, n_pixels, n_bins):
        total = n_pixels * n_bins * self._per_stratum()
        if total >= 2**31:
            raise ValueError(f"Quadrature: {total} rays is too many; use fewer points")
        if n_rays is not None and n_rays != total:
            raise ValueError(
                f"n_rays: the Quadrature sampler traces exactly {total} rays for this shape "
                f"and binning; pass n_rays=None"
            )
        return total

    def counts(self, total, n_pixels, n_bins):
        return host_array(np.full((n_pixels * n_bins,), self._per_stratum()), np.int32)

    def batch_offset(self, start, n_pixels, n_bins):
        return start

    def generate(self, counter, pattern, seeds, shape, n_bins, lo_nm, bin_width_nm, dtype):
        del counter, seeds
        h, w = shape
        p, m = self.points_per_pixel, self.samples_per_bin
        i = pattern
        strata = h * w * n_bins
        stratum, sub = i % strata, i // strata  # consecutive rays, consecutive strata
        bin_ = stratum % n_bins
        pixel = stratum // n_bins
        sp, sl = sub % (p * p), (sub // (p * p)) % m
        fx = ((sp % p).astype(dtype) + 0.5) / p
        fy = ((sp // p).astype(dtype) + 0.5) / p
        fl = (sl.astype(dtype) + 0.5) / m
        lam = _wavelength(bin_, fl, lo_nm, bin_width_nm, dtype)
        return Rays(pixel // w, pixel % w, fx, fy, bin_, fl, lam)
