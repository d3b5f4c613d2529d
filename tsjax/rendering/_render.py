"""`render`: trace rays through a microscope into an interference map, and the warning
for materials used outside their data's range. (The `Image` it returns is in
`tsjax.rendering._image`; JAX's persistent compilation cache, which `render`'s docstring
mentions, is `tsjax._cache`.)
"""

from __future__ import annotations

import functools
import math
import warnings
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from tqdm import tqdm

from .._cache import kernel_options
from .._checks import host_array
from ..colour import _cie as _colour
from ..materials._material import BiaxialMaterial, UniaxialMaterial
from ..scene._microscope import Microscope
from ._image import Image
from ._interference_map import IntensityMap, InterferenceMap, PaperMap
from ._sampler import MonteCarlo, Quadrature, Sampler

__all__ = ["render", "ValidRangeWarning"]


def _as_sampler(sampler) -> Sampler:
    if isinstance(sampler, Sampler):
        return sampler
    if sampler == "mc":
        return MonteCarlo()
    if sampler == "quadrature":
        return Quadrature()
    raise ValueError(f"sampler must be 'mc', 'quadrature' or a Sampler, got {sampler!r}")


def _as_map(interference_map) -> InterferenceMap:
    if isinstance(interference_map, InterferenceMap):
        return interference_map
    if interference_map == "intensity":
        return IntensityMap()
    if interference_map == "paper":
        return PaperMap()
    raise ValueError(
        "interference_map must be 'intensity', 'paper' or an InterferenceMap, "
        f"got {interference_map!r}"
    )


def _check_shape(shape) -> tuple[int, int]:
    try:
        h, w = (int(s) for s in shape)
    except (TypeError, ValueError):
        raise ValueError(
            f"shape must be a pair (H, W) of positive integers, got {shape!r}"
        ) from None
    if h < 1 or w < 1 or (h, w) != tuple(shape):
        raise ValueError(f"shape must be a pair (H, W) of positive integers, got {shape!r}")
    return h, w


def _cast(tree, dtype):
    """Every inexact array of ``tree`` as ``dtype``: concrete ones converted on the host
    (`host_array`: no conversion program for each), traced ones by JAX."""
    def cast(x):
        if not eqx.is_inexact_array(x) or (x.dtype == dtype and not x.weak_type):
            return x
        return x.astype(dtype) if isinstance(x, jax.core.Tracer) else host_array(x, dtype)
    return jax.tree.map(cast, tree)


_HALVES = 2  # independent parts of each chunk (see _trace_batch)


def _trace_batch(state, scene, lines_nm, seeds, counter_base, offset, n_valid, sampler, imap,
                 shape, n_bins, lo_nm, bin_width_nm, chunk, n_chunks, dtype):
    """Trace one batch: ``n_chunks`` chunks of ``chunk`` rays, of which the first
    ``n_valid`` are real (the rest, padding, are masked, and chunks wholly past them
    skipped). A pure function of arrays; ``shape`` … ``dtype`` are static."""
    h, w = shape
    n = h * w * n_bins
    tracer = scene.tracer()

    # Each step traces its chunk as two independent halves: XLA's CPU runtime runs
    # independent kernels side by side but splits few kernels across cores, so two chains
    # keep both cores busy (1.2–1.6 × here, benchmarks/).
    sub = chunk // _HALVES

    def trace_chunk(i, state):
        for k in range(_HALVES):
            state = part(i * chunk + k * sub, state)
        return state

    def body(i, state):
        # n_chunks is rounded up to a power of two, so that any ray count reuses a few
        # compiled programs; the chunks past the batch's rays cost a branch, not a trace
        return jax.lax.cond(i * chunk < n_valid, trace_chunk, lambda i, s: s, i, state)

    # Under reverse mode the loop keeps only each chunk's inputs and traces the chunk again
    # in the backward pass, so memory under grad is bounded like the forward pass's
    # (benchmarks/gradient_memory.py); forward mode, vmap and plain calls are unchanged.
    body = jax.checkpoint(body, prevent_cse=False)

    def part(start, state):
        local = start + jnp.arange(sub, dtype=jnp.int32)
        # The global ray index mod 2³² is the random counter (batches, powers of two, never
        # straddle a multiple of 2³²; the seeds change from one 2³² block to the next), so
        # the image does not depend on the batching.
        counter = local.astype(jnp.uint32) + counter_base
        rays = sampler.generate(
            counter, local + offset, seeds, shape, n_bins, lo_nm, bin_width_nm, dtype
        )
        if lines_nm is not None:  # monochromatic light: one wavelength per "bin"
            rays = rays._replace(wavelength_nm=lines_nm.at[rays.bin].get(mode="clip"))
        x, y, kx, ky, inside = scene.image_to_wave(rays.row, rays.col, rays.fx, rays.fy, shape)
        paths = tracer.paths(x, y, kx, ky, rays, inside)
        flat = (rays.row * w + rays.col) * n_bins + rays.bin
        first = (offset + start) % n if sampler.contiguous else None
        return imap.deposit(state, flat, paths, local < n_valid, first)

    return jax.lax.fori_loop(0, n_chunks, body, state)


_STATIC = ("shape", "n_bins", "lo_nm", "bin_width_nm", "chunk", "n_chunks", "dtype")


@functools.cache
def _compiled_trace(backend: str, nested: bool):
    """`_trace_batch` jitted for ``backend``, a hot kernel (`tsjax._cache.kernel_options`:
    full optimisation, 512-bit vectors and XLA's new fusion emitters on CPU). JAX takes
    compiler options only at the top level, so a render inside a transformation (grad, an
    outer jit) compiles without."""
    options = None if nested else kernel_options(fusion_emitters=True)
    return jax.jit(_trace_batch, static_argnames=_STATIC, compiler_options=options)


def _pow2_ceil(k: int) -> int:
    return 1 << (k - 1).bit_length()


class _Plan(NamedTuple):
    """What a render computes, fixed before tracing (host-side, hashable): the image
    plane, the spectral sampling, the ray count and its batching, the strategies."""

    shape: tuple[int, int]
    n_bins: int
    lo_nm: float
    bin_width_nm: float
    lines_nm: tuple[float, ...] | None  # monochromatic light, else None
    total: int  # rays
    chunk: int  # rays per step of the ray loop
    per_batch: int  # rays per compiled call
    sampler: Sampler
    imap: InterferenceMap
    dtype: np.dtype

    @property
    def n_batches(self) -> int:
        return math.ceil(self.total / self.per_batch)

    @property
    def n_cells(self) -> int:
        return self.shape[0] * self.shape[1] * self.n_bins


def _make_plan(microscope, shape, n_rays, sampler, interference_map, wavelength_bins,
               wavelengths_nm, dtype, chunk_size, batch_size, stderr=False):
    """Check the arguments of `render` and fix its plan: ``(plan, centres, edges)``."""
    if not isinstance(microscope, Microscope):
        raise ValueError(f"microscope must be a Microscope, got {type(microscope).__name__}")
    h, w = _check_shape(shape)
    sampler = _as_sampler(sampler)
    imap = _as_map(interference_map)
    if stderr not in (True, False):
        raise ValueError(f"stderr must be True or False, got {stderr!r}")
    if stderr:
        if not isinstance(sampler, MonteCarlo):
            raise ValueError(
                "stderr: the standard error is that of random rays; a deterministic sampler "
                f"({type(sampler).__name__}) has none (its error is a fixed bias: compare "
                "with more points_per_pixel / samples_per_bin instead)"
            )
        if not isinstance(imap, IntensityMap):
            raise ValueError(
                "stderr: available with the intensity map only (the paper's map lets all "
                "of a bin's light interfere at once, so a bin is no mean of per-ray values)"
            )
        imap = IntensityMap(second_moment=True)
    dtype = jnp.dtype(dtype)
    if dtype not in (jnp.dtype(jnp.float32), jnp.dtype(jnp.float64)):
        raise ValueError(f"dtype must be float32 or float64, got {dtype}")
    if dtype == jnp.float64 and not jax.config.jax_enable_x64:
        raise ValueError("dtype=float64 needs jax.config.update('jax_enable_x64', True)")
    if isinstance(imap, PaperMap) and microscope.analyzer_deg is None:
        raise ValueError(
            "interference_map='paper' needs the analyser in (its phase bins interfere all of "
            "a cell's light at once); with analyzer_deg=None use the intensity map"
        )
    if isinstance(imap, PaperMap) and microscope.mode != "orthoscopic":
        raise ValueError(
            "interference_map='paper' is available in orthoscopy only: in conoscopy its "
            "direction bins (φ, z to 0.01) would need ~10¹² bytes for 64 × 48 cells"
        )
    for name, v in (("chunk_size", chunk_size), ("batch_size", batch_size)):
        # each chunk is traced as _HALVES independent parts: a chunk of fewer rays would
        # have parts of none, and the image would come out black
        if int(v) != v or v < _HALVES or int(v) & (int(v) - 1) or v > 2**30:
            raise ValueError(f"{name} must be a power of two from {_HALVES} to 2**30, got {v}")
    if wavelengths_nm is None:
        edges = _colour.bin_edges(wavelength_bins)
        centres, lines = 0.5 * (edges[1:] + edges[:-1]), None
    else:
        centres = np.asarray(wavelengths_nm, dtype=float)
        if centres.ndim > 1:
            raise ValueError(f"wavelengths_nm must be a 1-D list of wavelengths, got {centres}")
        centres = centres.reshape(-1)
        lo, hi = _colour.SPECTRAL_RANGE_NM
        if (centres.size == 0 or not np.all(np.isfinite(centres))
                or np.any((centres < lo) | (centres > hi))):
            raise ValueError(f"wavelengths_nm must lie within {lo}–{hi} nm, got {centres}")
        edges = np.concatenate([centres, centres[-1:]])
        lines = tuple(float(v) for v in centres)
    n_bins = len(centres)
    n_pixels = h * w
    if n_pixels * n_bins > 2**30:
        raise ValueError(
            f"shape: {h} × {w} pixels × {n_bins} wavelengths is more than 2**30 map cells"
        )
    total = sampler.total_rays(n_rays, n_pixels, n_bins)
    chunk = int(min(chunk_size, max(1024, 1 << (total - 1).bit_length())))
    plan = _Plan(
        shape=(h, w), n_bins=n_bins, lo_nm=float(edges[0]),
        bin_width_nm=float(edges[1] - edges[0]), lines_nm=lines, total=total, chunk=chunk,
        per_batch=max(chunk, int(batch_size)), sampler=sampler, imap=imap, dtype=dtype,
    )
    return plan, centres, edges


def _is_traced(*trees) -> bool:
    """Whether we are inside a transformation (grad, vmap, an outer jit)."""
    return any(isinstance(v, jax.core.Tracer)
               for v in jax.tree.leaves((trees, jnp.zeros(()) + 0)))


@jax.jit
def _batch_seeds(key, high):
    """The four uint32 seeds of the rays whose global index is ``high · 2³² + …``."""
    return jax.random.bits(jax.random.fold_in(key, high), (4,), jnp.uint32)


@functools.partial(jax.jit, static_argnums=(2, 3))
def _collect(state, counts, imap: InterferenceMap, shape: tuple[int, int, int]):
    """The (H, W, L) spectrum of a map's state; ``counts`` as `Sampler.counts` gives them
    (an argument, so that ray counts share this program)."""
    return imap.collect(state, math.prod(shape), counts).reshape(shape)


@functools.partial(jax.jit, static_argnums=(2, 3))
def _collect_stderr(state, counts, imap: InterferenceMap, shape: tuple[int, int, int]):
    """The (H, W, L) standard error of `_collect`'s spectrum (a map with the second
    moment)."""
    return imap.collect_stderr(state, math.prod(shape), counts).reshape(shape)


def _render_spectrum(plan: _Plan, microscope: Microscope, key, progress: bool = False):
    """The render core: the (H, W, L) mean transmittance of ``microscope`` for a `_Plan`
    (see `_render_core`, which also gives the standard error)."""
    return _render_core(plan, microscope, key, progress)[0]


def _render_core(plan: _Plan, microscope: Microscope, key, progress: bool = False):
    """The render core: ``(spectrum, stderr)``, the (H, W, L) mean transmittance of
    ``microscope`` for a `_Plan` and its standard error (None unless the plan's map keeps
    the second moment).

    A pure function of ``microscope`` and ``key`` (plan static): it can be jitted whole
    (``jax.jit(functools.partial(_render_spectrum, plan))``), vmapped over microscopes and
    differentiated in either mode. It runs the plan's batches one compiled call each; the
    last batch's chunk count is rounded up to a power of two (the extra chunks are
    skipped), so ray counts share a few compiled programs. ``progress`` shows a tqdm bar
    over the batches (host-side only, when not traced)."""
    h, w = plan.shape
    n, chunk, per_batch, sampler, imap = (plan.n_cells, plan.chunk, plan.per_batch,
                                          plan.sampler, plan.imap)
    scene = _cast(microscope, plan.dtype)
    lines = None if plan.lines_nm is None else jnp.asarray(plan.lines_nm, plan.dtype)
    state = imap.init(n, chunk, sampler.contiguous, plan.dtype)
    nested = _is_traced(scene, key)
    trace = _compiled_trace(jax.default_backend(), nested)
    batches = tqdm(range(plan.n_batches), disable=not progress or nested, desc="tsjax.render",
                   unit="batch")
    for b in batches:
        start = b * per_batch
        n_valid = min(per_batch, plan.total - start)
        high, low = divmod(start, 2**32)
        # (NumPy scalars: as arguments they make no conversion program of their own)
        seeds = _batch_seeds(key, np.uint32(high))
        offset = np.int32(sampler.batch_offset(start, h * w, plan.n_bins))
        state = trace(
            state, scene, lines, seeds, np.uint32(low), offset, np.int32(n_valid), sampler, imap,
            shape=plan.shape, n_bins=plan.n_bins, lo_nm=plan.lo_nm,
            bin_width_nm=plan.bin_width_nm, chunk=chunk,
            n_chunks=_pow2_ceil(math.ceil(n_valid / chunk)), dtype=plan.dtype,
        )
    counts = sampler.counts(plan.total, h * w, plan.n_bins)
    spectrum = _collect(state, counts, imap, (h, w, plan.n_bins))
    has_stderr = isinstance(imap, IntensityMap) and imap.second_moment
    stderr = _collect_stderr(state, counts, imap, (h, w, plan.n_bins)) if has_stderr else None
    return spectrum, stderr


# ------------------------------------------------------------------------------------------
# Materials outside their data's valid range


class ValidRangeWarning(UserWarning):
    """A render uses a material outside the wavelength range its index data covers: the
    formula is extrapolated there, or (constant entries, valid at 589.3 nm only) the
    indices carry no dispersion. Issued once per material name per process; silence it
    with ``warnings.filterwarnings("ignore", category=tsjax.ValidRangeWarning)``."""


_WARNED: set[str] = set()
_LINE_TOLERANCE_NM = 1.0  # a constant entry's wavelength (589.3) ± this is "at" it


def _materials(microscope):
    out = list(microscope.specimen.materials())
    dispersion = getattr(microscope.accessory, "dispersion", None)
    if isinstance(dispersion, UniaxialMaterial):
        out.append(dispersion)
    return out


def _warn_valid_ranges(microscope, lo_nm: float, hi_nm: float) -> None:
    """Warn (once per material name) where the rendered ``lo_nm``–``hi_nm`` leaves a
    material's ``valid_range_nm``."""
    for m in _materials(microscope):
        if not isinstance(m, (UniaxialMaterial, BiaxialMaterial)) or m.name in _WARNED:
            continue
        a, b = (float(v) for v in m.valid_range_nm)
        if a == b:  # indices at one wavelength, no dispersion
            if max(abs(lo_nm - a), abs(hi_nm - a)) <= _LINE_TOLERANCE_NM:
                continue
            msg = (f"{m.name}: its indices are the {a:g} nm values with no dispersion (the "
                   f"data's valid_range_nm is ({a:g}, {b:g})); this render uses "
                   f"{lo_nm:g}–{hi_nm:g} nm, so the birefringence is taken as constant "
                   "over it and its dispersion (anomalous interference colours) is missing")
        elif a <= lo_nm and hi_nm <= b:
            continue
        else:
            msg = (f"{m.name}: its index formula is valid over {a:g}–{b:g} nm "
                   f"(valid_range_nm); this render uses {lo_nm:g}–{hi_nm:g} nm, where the "
                   "formula is extrapolated")
        _WARNED.add(m.name)
        warnings.warn(msg + " (warned once per material; silence with warnings."
                      "filterwarnings('ignore', category=tsjax.ValidRangeWarning))",
                      ValidRangeWarning, stacklevel=3)


# ------------------------------------------------------------------------------------------
# render


def render(
    microscope: Microscope,
    shape=(48, 64),
    n_rays: int | None = None,
    key=None,
    sampler="mc",
    interference_map="intensity",
    wavelength_bins: int = 40,
    wavelengths_nm=None,
    dtype=jnp.float32,
    chunk_size: int = 2**16,
    batch_size: int = 2**24,
    progress: bool | None = None,
    illuminant=_colour.DEFAULT_ILLUMINANT,
    stderr: bool = False,
) -> Image:
    """Render what the microscope shows.

    Arguments:
        microscope: the `Microscope` (specimen, illumination, polars).
        shape: ``(H, W)`` in pixels; row 0 is the top (+y).
        n_rays: rays to trace (Monte Carlo); None for the sampler's default. The
            Quadrature sampler fixes its own count.
        key: a JAX PRNG key (``jax.random.key(0)`` or a legacy ``PRNGKey``); the same key
            gives the same image. Default ``jax.random.key(0)``.
        sampler: ``"mc"`` (`MonteCarlo()`: random points and wavelengths, stratified over
            pixels and bins; ``MonteCarlo(stratified=False)`` is the paper's loop
            literally), ``"quadrature"`` (`Quadrature`, deterministic and smooth) or a
            `Sampler`.
        interference_map: ``"intensity"`` (`IntensityMap`), ``"paper"`` (`PaperMap`) or an
            `InterferenceMap`.
        wavelength_bins: L equal bins over 380–780 nm of the illuminant's white light.
        wavelengths_nm: instead, monochromatic light: a list of L wavelengths in nm
            (380–780), each rendered exactly (the spectrum axis holds them; the colour
            weights them by illuminant × CMF). ``bin_edges_nm`` then repeats the last line.
        dtype: float32 (default) or float64 (needs ``jax_enable_x64``).
        chunk_size: rays per step of the ray loop (a power of two, at least 2); memory is
            bounded by it, whatever ``n_rays`` is (under ``jax.grad`` too: each chunk is
            traced again in the backward pass rather than stored).
        batch_size: rays per compiled call (a power of two); a progress bar counts them.
        progress: show a tqdm progress bar (None: only for renders of 8 calls or more, and
            never while traced inside a transformation).
        illuminant: the light: ``"D65"`` (default, daylight), ``"A"`` (a tungsten-halogen
            lamp, 2856 K), a CIE LED illuminant (``"LED-B1"`` … ``"LED-B5"``,
            ``"LED-BH1"``, ``"LED-RGB1"``, ``"LED-V1"``, ``"LED-V2"``), any name in
            ``colour.SDS_ILLUMINANTS`` covering 380–780 nm, or a
            ``colour.SpectralDistribution`` (e.g. ``colour.sd_blackbody(3200)``). It
            weights the spectrum into colour only (the spectrum is a transmittance):
            `Image.xyz` has Y = 1 for the open microscope under it, `Image.lab` is
            relative to its white, `Image.srgb` is not white-balanced (see `Image`).
        stderr: also estimate the Monte Carlo standard error of every pixel and bin
            (`Image.spectrum_stderr`, and from it `Image.xyz_stderr`, `lab_stderr`, …),
            from the second moment of the rays' transmittance, summed in the interference
            map beside the first (one more float per map cell). Monte Carlo samplers and
            the intensity map only: a `Quadrature` render is deterministic — its error is
            a fixed bias, not a spread — and the paper's map has no per-ray mean; both
            raise. Off by default (`Image.spectrum_stderr` is None): the second stream
            into the map costs ~20–25 % of a conoscopic render's time here and 20–80 % of
            an orthoscopic one's (the cheapest ray loop; ~6 % for the i.i.d. sampler).

    Returns:
        An `Image`.

    ``render`` is a pure function of the microscope and the key: it can be called inside
    ``jax.jit``, ``jax.vmap``, ``jax.grad`` and ``jax.jacfwd`` with the microscope's
    parameters as tracers (every other argument must be a Python value). Internally the
    arguments are checked and fixed into a plan on the host, and a pure core traces the
    plan's batches of rays and collects the spectrum; the progress bar is a host-side
    wrapper around it. Ray counts share a few compiled programs (the last batch is padded
    to a power of two of chunks), and JAX's persistent compilation cache, enabled when
    tsjax is first used (`enable_compilation_cache`), keeps them across processes.

    A material whose data do not cover the rendered wavelengths (``valid_range_nm``)
    issues a `ValidRangeWarning`, once per material name per process.
    """
    plan, centres, edges = _make_plan(microscope, shape, n_rays, sampler, interference_map,
                                      wavelength_bins, wavelengths_nm, dtype, chunk_size,
                                      batch_size, stderr)
    if plan.lines_nm is None:
        weights = _colour.bin_weights(edges, illuminant)
        lo_nm, hi_nm = float(edges[0]), float(edges[-1])
    else:
        weights = _colour.sample_weights(centres, illuminant)
        lo_nm, hi_nm = min(plan.lines_nm), max(plan.lines_nm)
    white = tuple(float(v) for v in _colour.white_xyz(illuminant))
    _warn_valid_ranges(microscope, lo_nm, hi_nm)
    if key is None:
        key = jax.random.key(0)
    if not isinstance(key, jax.Array):
        raise ValueError(
            f"key must be a JAX PRNG key such as jax.random.key(0), got {type(key).__name__}"
        )
    show = plan.n_batches >= 8 if progress is None else bool(progress)
    spectrum, spectrum_stderr = _render_core(plan, microscope, key, progress=show)
    name = _colour.illuminant_name(illuminant)
    return Image(
        spectrum=spectrum,
        wavelengths_nm=host_array(centres, plan.dtype),
        bin_edges_nm=host_array(edges, plan.dtype),
        weights=host_array(weights, plan.dtype),
        n_rays=plan.total,
        map_nbytes=plan.imap.nbytes(plan.n_cells, plan.chunk, plan.sampler.contiguous,
                                    plan.dtype),
        white=white,
        illuminant=name,
        spectrum_stderr=spectrum_stderr,
    )
