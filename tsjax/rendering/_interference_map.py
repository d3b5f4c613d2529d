"""Interference maps: where the rays' light is collected before it becomes an image.

Only light that shares a point of the sensor, a direction, a polarisation and a
wavelength interferes. Two maps, both dense JAX arrays:

- `IntensityMap` (the default): cells × wavelength bins, holding intensity. The
  descendants of one emitted ray (its o and e parts) are summed coherently, as complex
  amplitudes, when the ray is traced; different emitted rays add in intensity, because the
  source is spatially incoherent. 4 bytes (float32) per cell and bin, plus a count.
  With ``second_moment=True`` it also sums each ray's squared transmittance, from which
  `render(..., stderr=True)` reports the Monte Carlo standard error of every cell.
- `PaperMap`: the paper's map, reproduced: cells × wavelength bins × discretised
  directions × phase bins of 0.01 rad. Every descendant is deposited on its own, equal
  bins merged by summing intensity, and the map is collected with formula 5,
  ``I = Σ_m Σ_k √(I_m I_k) cos(φ_m − φ_k) = |Σ_m √I_m e^{iφ_m}|²``. Unlike the paper we
  keep the sign of each descendant's projection on the analyser, as a phase of π, so that
  a plate of zero retardation is black between crossed polars. Because the collect step
  lets *all* the light in a cell, bin and direction interfere, it treats different
  emitted rays as mutually coherent: right when they all carry the same phases (a
  uniform plate, wavelengths at the bin centres), wrong as soon as the absolute phases
  n·d/λ spread inside a cell or bin — with wavelengths continuous over a 10 nm bin that
  is already so for a 30 µm section (n d Δλ/λ² ≈ 1.5 cycles), and a wedge spreads them
  across a cell. Such a map can then even report T > 1.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp

from ..optics._jones import Paths, coherent_intensity
from ..optics._modes import safe_sqrt

__all__ = ["InterferenceMap", "IntensityMap", "PaperMap"]


def _ratio(total, count):
    """``total / count`` with 0 where nothing was deposited."""
    ok = count > 0
    return jnp.where(ok, total / jnp.where(ok, count, 1), 0)


def _fold(padded, n):
    """Fold a run map of length ``n + chunk`` back onto its ``n`` cells (wrap-around)."""
    pad = (-padded.shape[0]) % n
    return jnp.pad(padded, (0, pad)).reshape(-1, n).sum(axis=0)


class InterferenceMap(eqx.Module):
    """Abstract map: ``init`` the state, ``deposit`` rays into it, ``collect`` a spectrum.

    ``n`` below is the number of (cell, wavelength bin) pairs; a flat bin is
    ``cell · n_bins + bin``.
    """

    def init(self, n: int, chunk: int, contiguous: bool, dtype):
        raise NotImplementedError

    def deposit(self, state, flat_bin, paths: Paths, valid, first=None):
        """Add a chunk of rays (R,). ``valid`` is false for padding rays. ``first`` is the
        flat bin of the chunk's first ray when the sampler is contiguous (ray j of the
        chunk then lies in flat bin ``(first + j) mod n``), else None."""
        raise NotImplementedError

    def collect(self, state, n: int, counts=None):
        """The mean transmittance per flat bin, (n,). ``counts`` are the rays per flat bin
        when the sampler knows them (contiguous samplers), else the map's own count."""
        raise NotImplementedError

    def collect_stderr(self, state, n: int, counts=None):
        """The standard error of `collect`'s mean per flat bin, (n,), for rays drawn at
        random within their bin; None when the map does not keep what it needs."""
        raise NotImplementedError

    def nbytes(self, n: int, chunk: int, contiguous: bool, dtype) -> int:
        raise NotImplementedError


def _add_run(run, first, values):
    """``run[first : first + R] += values`` (a contiguous deposit)."""
    r = values.shape[0]
    return jax.lax.dynamic_update_slice(run, jax.lax.dynamic_slice(run, (first,), (r,)) + values,
                                        (first,))


class IntensityMap(InterferenceMap):
    """Cells × wavelength bins of intensity (the default map).

    With a contiguous sampler it is one float per bin (plus one chunk of wrap-around);
    otherwise it also counts the rays in each bin.

    Arguments:
        second_moment: also sum each ray's squared transmittance t² (one more float per
            bin), so that `collect_stderr` gives the standard error of each bin's mean,
            ``sqrt(s² / N)`` with ``s² = (Σt² − (Σt)²/N) / (N − 1)`` the sample variance
            of its N rays (NaN where N < 2). `render(..., stderr=True)` sets it.
    """

    second_moment: bool = eqx.field(default=False, static=True)

    def init(self, n, chunk, contiguous, dtype):
        state = jnp.zeros((n + chunk,) if contiguous else (n, 2), dtype)
        if not self.second_moment:
            return state
        # Σt² in an array of its own: one more contiguous add (or scatter) a ray; packed
        # beside Σt the add or scatter loses XLA's fast path (1.6 × and 6 × slower here)
        return state, jnp.zeros((n + chunk,) if contiguous else (n,), dtype)

    def deposit(self, state, flat_bin, paths, valid, first=None):
        t = jnp.where(valid, coherent_intensity(paths), 0).reshape(-1)
        state, squares = state if self.second_moment else (state, None)
        if first is not None:
            state = _add_run(state, first, t)
            if squares is not None:
                squares = _add_run(squares, first, t * t)
        else:
            flat_bin, valid = flat_bin.reshape(-1), valid.reshape(-1)
            both = jnp.stack([t, valid.astype(t.dtype)], axis=-1)
            state = state.at[flat_bin].add(both, mode="promise_in_bounds")
            if squares is not None:
                squares = squares.at[flat_bin].add(t * t, mode="promise_in_bounds")
        return state if squares is None else (state, squares)

    def _sums(self, state, n, counts):
        """(Σt, Σt², N) per flat bin (Σt² None without the second moment)."""
        state, squares = state if self.second_moment else (state, None)
        if counts is not None:
            fold = None if squares is None else _fold(squares, n)
            return _fold(state, n), fold, counts.astype(state.dtype)
        return state[:, 0], squares, state[:, 1]

    def collect(self, state, n, counts=None):
        total, _, count = self._sums(state, n, counts)
        return _ratio(total, count)

    def collect_stderr(self, state, n, counts=None):
        if not self.second_moment:
            return None
        total, squares, count = self._sums(state, n, counts)
        ok = count > 1
        c = jnp.where(ok, count, 2)
        # float rounding can leave a tiny negative variance where every ray agrees
        var = jnp.maximum(squares - total * total / c, 0) / (c - 1)
        return jnp.where(ok, safe_sqrt(var / c), jnp.nan)

    def nbytes(self, n, chunk, contiguous, dtype):
        per = 2 if self.second_moment else 1
        return (per * (n + chunk) if contiguous else (per + 1) * n) * jnp.dtype(dtype).itemsize


class PaperMap(InterferenceMap):
    """The paper's interference map: cells × bins × directions × phase bins.

    Arguments:
        phase_step_rad: width of a phase bin (the paper: 0.01 rad, phases rounded to two
            decimals in [0, 2π), so 629 bins).

    Directions are discretised as the paper's (φ, z) to 0.01; only the directions the
    microscope can produce are stored — in orthoscopy every ray leaves along +z, so one.
    Memory: ``4 · cells · bins · 629`` bytes in float32 — 247 MB for the paper's 64 × 48
    cells with 32 wavelength samples.
    """

    phase_step_rad: float = eqx.field(default=0.01, static=True)

    @property
    def n_phase(self) -> int:
        return int(math.floor(2 * math.pi / self.phase_step_rad)) + 1

    def init(self, n, chunk, contiguous, dtype):
        del chunk, contiguous
        return jnp.zeros((n * self.n_phase,), dtype), jnp.zeros((n,), dtype)

    def deposit(self, state, flat_bin, paths, valid, first=None):
        del first  # the phase bins are scattered whatever the sampler
        if not isinstance(paths, Paths):
            raise ValueError("interference_map='paper' needs the analyser in (its phase bins "
                             "interfere all of a cell's light at once; with analyzer_deg "
                             "None use the intensity map)")
        intensity, count = state
        m = paths.amplitude.shape[-1]
        flat_bin, valid = flat_bin.reshape(-1), valid.reshape(-1)
        a = jnp.where(valid[:, None], paths.amplitude.reshape(-1, m), 0)
        phase = paths.absolute_phase().reshape(-1, m)
        # phase in cycles, + 1/2 cycle where the projection on the analyser is negative
        cycles = phase + jnp.where(a < 0, 0.5, 0.0)
        rad = (cycles - jnp.floor(cycles)) * (2 * math.pi)
        pbin = jnp.round(rad / self.phase_step_rad).astype(jnp.int32) % self.n_phase
        flat = flat_bin[:, None] * self.n_phase + pbin
        intensity = intensity.at[flat.reshape(-1)].add((a * a).reshape(-1))
        count = count.at[flat_bin].add(valid.astype(count.dtype))
        return intensity, count

    def collect(self, state, n, counts=None):
        intensity, count = state
        grid = intensity.reshape(n, self.n_phase)
        phi = jnp.arange(self.n_phase, dtype=intensity.dtype) * self.phase_step_rad
        amp = safe_sqrt(grid)
        re = jnp.einsum("cp,p->c", amp, jnp.cos(phi))
        im = jnp.einsum("cp,p->c", amp, jnp.sin(phi))
        total = re * re + im * im
        return _ratio(total, count if counts is None else counts.astype(total.dtype))

    def collect_stderr(self, state, n, counts=None):
        """None: formula 5 lets all the light of a bin interfere at once, so the bin's value
        is no mean of per-ray values and has no per-ray variance to estimate."""
        return None

    def nbytes(self, n, chunk, contiguous, dtype):
        return jnp.dtype(dtype).itemsize * n * (self.n_phase + 1)
