"""Michel-Lévy interference colours: a plate at 45° between polars, and the classic chart.

A birefringent plate with its vibration directions at 45° to the polars transmits the
fraction ``sin²(π Γ(λ) / λ)`` of the light between crossed polars and
``cos²(π Γ(λ) / λ)`` between parallel polars, where ``Γ = |Δn| · d`` is its retardation
in nm. Weighting that transmittance by CIE D65 and the CIE 1931 2° observer (the weights of
`tsjax.colour._cie`) gives the interference colour of each retardation; the colours are
written in `jax.numpy` and so are differentiable with respect to the retardation.

Reference wavelength: with a ``dispersion``, ``Γ`` is the retardation at
``reference_nm``, by default the sodium D line, 589.3 nm, at which handbooks tabulate
minerals' indices and birefringences (the data module's constant entries are 589.3 nm
values), so that ``Γ = |Δn| · d`` from a table is the right argument. Accessories are
quoted at 550 nm (`RetarderPlate.retardation_550_nm`, the first-order red); pass
``reference_nm=550.0`` to draw theirs. Without dispersion Γ is the same at every
wavelength and the reference is immaterial. (The chart's order boundaries at multiples
of 550 nm are the conventional first-order red, not a reference wavelength.)
"""

from __future__ import annotations

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._checks import as_float_array
from ._cie import SPECTRAL_RANGE_NM, bin_weights, spectrum_to_xyz, xyz_to_srgb

__all__ = ["michel_levy", "michel_levy_xyz", "plot_michel_levy"]

#: Width in nm of the wavelength bins the transmittance is integrated over.
GRID_STEP_NM = 1.0
#: Default wavelength in nm (sodium D) at which a dispersive material's Γ equals the given
#: Γ (``reference_nm``).
REFERENCE_WAVELENGTH_NM = 589.3
#: Retardation in nm of the first-order red ("sensitive tint") and of each order.
FIRST_ORDER_RED_NM = 550.0

_POLARS = ("crossed", "parallel")


@functools.lru_cache(maxsize=4)
def _grid(step_nm: float = GRID_STEP_NM):
    """Bin centres (L,) in nm and bin-integrated XYZ weights (L, 3), float64 numpy."""
    lo, hi = SPECTRAL_RANGE_NM
    n = round((hi - lo) / step_nm)
    edges = np.linspace(lo, hi, n + 1)
    return 0.5 * (edges[:-1] + edges[1:]), bin_weights(edges)


def _is_tracer(x) -> bool:
    return isinstance(x, jax.core.Tracer)


def _check_polars(polars) -> None:
    if not isinstance(polars, str) or polars not in _POLARS:
        raise ValueError(f"polars must be 'crossed' or 'parallel', got {polars!r}")


def _as_retardation(retardation_nm):
    """Retardation as a floating jnp array (N,), checked when concrete.

    A floating array keeps its dtype (float32 stays float32 with x64 on); anything else
    becomes the default float dtype.
    """
    if not _is_tracer(retardation_nm):
        r = np.asarray(retardation_nm)
        if r.ndim > 1:
            raise ValueError(
                f"retardation_nm must be a scalar or a 1-D array, got shape {r.shape}"
            )
        if not (np.issubdtype(r.dtype, np.integer) or np.issubdtype(r.dtype, np.floating)):
            raise ValueError(f"retardation_nm must be real numbers, got dtype {r.dtype}")
        if not np.all(np.isfinite(r)):
            raise ValueError(f"retardation_nm must be finite, got {r}")
        if np.any(r < 0):
            raise ValueError(f"retardation_nm must be >= 0 (it is |Δn|·d), got {r}")
    elif retardation_nm.ndim > 1:
        raise ValueError(
            f"retardation_nm must be a scalar or a 1-D array, got shape {retardation_nm.shape}"
        )
    r = as_float_array(retardation_nm)
    return jnp.atleast_1d(r.astype(r.dtype))  # drop weak typing: the output has r's dtype


def _check_reference(reference_nm) -> float:
    try:
        ref = float(reference_nm)
    except (TypeError, ValueError, jax.errors.ConcretizationTypeError):
        raise ValueError(f"reference_nm must be a wavelength in nm (a Python number), got "
                         f"{reference_nm!r}") from None
    if not np.isfinite(ref) or ref <= 0:
        raise ValueError(f"reference_nm must be a finite wavelength > 0 in nm, got {ref}")
    return ref


def _dispersion_ratio(dispersion, lam_nm, dtype, reference_nm=REFERENCE_WAVELENGTH_NM):
    """Δn(λ) / Δn(reference_nm) (L,) in ``dtype`` at the wavelengths ``lam_nm`` (L,) in
    nm."""
    biref = getattr(dispersion, "birefringence", None)
    if not callable(biref):
        raise ValueError(
            "dispersion must be None or a material with a callable `birefringence` "
            f"(e.g. tsjax.mineral('quartz')), got {type(dispersion).__name__}"
        )
    ref, dn = _birefringence_at(dispersion, jnp.asarray(lam_nm, dtype=dtype), reference_nm)
    if not _is_tracer(ref):
        value = np.asarray(ref)
        if value.shape != () or not np.isfinite(value) or value == 0:
            raise ValueError(
                f"dispersion: birefringence at {reference_nm:g} nm must be a finite nonzero "
                f"scalar, got {value}"
            )
    return (dn / ref).astype(dtype)


@eqx.filter_jit
def _birefringence_at(material, lam_nm, reference_nm=REFERENCE_WAVELENGTH_NM):
    """(Δn(reference_nm), Δn(lam_nm) (L,)) of ``material``, in the material's own dtype
    (``reference_nm`` a Python float: static)."""
    # A Python float is weakly typed, so the material is evaluated in its own dtype (under
    # strict dtype promotion a float32 λ would not meet float64 coefficients).
    ref = jnp.asarray(material.birefringence(reference_nm))
    dn = jnp.asarray(material.birefringence(lam_nm.astype(ref.dtype)))
    return ref, dn


def michel_levy_xyz(retardation_nm, polars="crossed", dispersion=None,
                    reference_nm=REFERENCE_WAVELENGTH_NM):
    """CIE XYZ (N, 3) of the interference colours of retardations ``retardation_nm``.

    The plate lies at 45° between ``polars`` (``"crossed"``: transmittance
    ``sin²(πΓ(λ)/λ)``; ``"parallel"``: ``cos²(πΓ(λ)/λ)``) under CIE D65, seen by the
    CIE 1931 2° observer; XYZ is normalised so that transmittance 1 gives
    `tsjax.white_xyz()` (Y = 1).

    Arguments:
        retardation_nm: Γ = |Δn|·d in nm, ≥ 0: a scalar (giving N = 1) or a 1-D array
            (N,). A floating array keeps its dtype; other input gets the default float.
        polars: ``"crossed"`` or ``"parallel"``.
        dispersion: None (Γ the same at every wavelength) or a material such as
            ``tsjax.mineral("quartz")``, whose signed ``birefringence(λ)`` scales Γ:
            ``Γ(λ) = Γ · Δn(λ) / Δn(reference_nm)``.
        reference_nm: the wavelength in nm at which Γ is given when there is a
            dispersion: 589.3 (default, sodium D: the line at which minerals' Δn are
            tabulated, so ``Γ = Δn_table · d``); 550.0 for an accessory's
            ``retardation_550_nm`` or a fit's 550 nm retardation. Ignored without one.

    The spectrum is integrated over 380–780 nm in 1 nm bins: each bin's weight is the
    exact integral of D65 × CMF over it (summed from the 0.05 nm table of
    `tsjax.colour._cie`), and the transmittance is taken at the bin centre. Against an
    independent 0.125 nm float64 integration with colour-science this is within
    ΔE2000 ≈ 0.01 (float32) for Γ up to 4000 nm (tests/test_michel_levy.py), so no finer
    grid is needed. Differentiable with respect to ``retardation_nm`` (and a dispersion's
    coefficients); the gradient is finite everywhere, Γ = 0 included. Inputs are checked
    only when concrete (not under `jax.jit`/`jax.grad` tracing).
    """
    _check_polars(polars)
    reference_nm = _check_reference(reference_nm)
    r = _as_retardation(retardation_nm)
    lam_np, weights = _grid()
    ratio = None if dispersion is None else _dispersion_ratio(dispersion, lam_np, r.dtype,
                                                              reference_nm)
    return _xyz_kernel(
        r, ratio, jnp.asarray(lam_np, dtype=r.dtype), jnp.asarray(weights, dtype=r.dtype),
        polars == "crossed",
    )


@functools.partial(jax.jit, static_argnames="crossed")
def _xyz_kernel(r, ratio, lam, weights, crossed):
    """XYZ (N, 3) of retardations r (N,) nm, Δn ratios (L,) or None, bins lam (L,) nm."""
    gamma = r[:, None] if ratio is None else r[:, None] * ratio[None, :]
    s = jnp.sin(jnp.pi * gamma / lam[None, :])
    t = s * s if crossed else 1.0 - s * s
    return spectrum_to_xyz(t, weights)


def michel_levy(retardation_nm, polars="crossed", dispersion=None,
                reference_nm=REFERENCE_WAVELENGTH_NM):
    """sRGB (N, 3) in [0, 1] of the interference colours of retardations ``retardation_nm``.

    The colours of `michel_levy_xyz` (same arguments: Γ in nm, ``polars``, ``dispersion``
    and the wavelength ``reference_nm`` at which a dispersive Γ is given, 589.3 nm by
    default) encoded as IEC 61966-2-1 sRGB, with out-of-gamut colours clipped in linear
    RGB.
    """
    return _xyz_to_srgb(michel_levy_xyz(retardation_nm, polars=polars, dispersion=dispersion,
                                        reference_nm=reference_nm))


_xyz_to_srgb = jax.jit(xyz_to_srgb)


def _ordinal(k: int) -> str:
    if 10 <= k % 100 <= 20:
        return f"{k}th"
    suffix = {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


def plot_michel_levy(
    max_retardation_nm=1800.0,
    max_thickness_um=50.0,
    birefringences=(0.009, 0.018, 0.03, 0.06, 0.1, 0.172),
    ax=None,
    polars="crossed",
    dispersion=None,
    reference_nm=REFERENCE_WAVELENGTH_NM,
):
    """The Michel-Lévy chart: interference colour against retardation and thickness.

    The x axis is the retardation Γ from 0 to ``max_retardation_nm`` (nm), the y axis the
    thickness d from 0 to ``max_thickness_um`` (µm); the background is the
    `michel_levy` colour of each x. Straight lines from the origin are the plates of
    constant birefringence ``Δn`` in ``birefringences`` (Γ = Δn · d · 1000), labelled with
    their Δn where they leave the chart; dashed vertical lines mark the order boundaries
    at multiples of 550 nm, and the first-order red (sensitive tint) at 550 nm is marked.

    Arguments:
        max_retardation_nm: right edge of the chart in nm (> 0).
        max_thickness_um: top edge of the chart in µm (> 0).
        birefringences: the |Δn| of the lines drawn (each > 0).
        ax: a matplotlib Axes to draw into, or None for a new `matplotlib.figure.Figure`
            (no pyplot state; works with any backend).
        polars, dispersion, reference_nm: as for `michel_levy` (Γ at 589.3 nm by
            default with a dispersion).

    Returns the matplotlib Figure drawn on. Each birefringence line is a `Line2D` with
    gid ``"birefringence"``; the background is the Axes' only image.
    """
    _check_polars(polars)
    max_r = float(max_retardation_nm)
    max_d = float(max_thickness_um)
    if not np.isfinite(max_r) or max_r <= 0:
        raise ValueError(f"max_retardation_nm must be finite and > 0, got {max_retardation_nm}")
    if not np.isfinite(max_d) or max_d <= 0:
        raise ValueError(f"max_thickness_um must be finite and > 0, got {max_thickness_um}")
    biref = np.asarray(birefringences, dtype=float).reshape(-1)
    if not np.all(np.isfinite(biref)) or np.any(biref <= 0):
        raise ValueError(f"birefringences must be finite and > 0, got {birefringences}")

    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(11, 6.5), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure

    # Background: one column of colour per pixel-ish step in Γ, centred on its Γ.
    n_cols = 1200
    edges = np.linspace(0.0, max_r, n_cols + 1)
    rgb = np.asarray(michel_levy(0.5 * (edges[:-1] + edges[1:]), polars, dispersion,
                                 reference_nm))
    ax.imshow(
        rgb[None, :, :], extent=(0.0, max_r, 0.0, max_d), origin="lower", aspect="auto",
        interpolation="nearest", zorder=0,
    )
    ax.set_xlim(0.0, max_r)
    ax.set_ylim(0.0, max_d)

    # Order boundaries and names.
    n_orders = int(np.ceil(max_r / FIRST_ORDER_RED_NM - 1e-9))
    for k in range(1, n_orders + 1):
        boundary = k * FIRST_ORDER_RED_NM
        if boundary < max_r:
            ax.axvline(boundary, color="k", ls="--", lw=0.9, alpha=0.7, zorder=2)
        centre = (k - 0.5) * FIRST_ORDER_RED_NM
        if centre < max_r:
            ax.text(  # at the top, where the Δn lines have spread apart
                centre, 0.985 * max_d, f"{_ordinal(k)} order", ha="center", va="top",
                fontsize=10, zorder=4,
                bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.75),
            )

    # First-order red (sensitive tint).
    if FIRST_ORDER_RED_NM <= max_r:
        ax.annotate(
            "1st-order red\n(sensitive tint, 550 nm)", xy=(FIRST_ORDER_RED_NM, 0.5 * max_d),
            xytext=(8, 0), textcoords="offset points", ha="left", va="center", fontsize=9,
            zorder=4, bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.75),
        )
        ax.plot(
            [FIRST_ORDER_RED_NM], [0.5 * max_d], marker="o", ms=5, color="k", zorder=4,
            gid="sensitive-tint",
        )

    # Lines of constant birefringence, Γ (nm) = Δn · d (µm) · 1000.
    for dn in biref:
        slope = dn * 1000.0  # nm of Γ per µm of thickness
        if slope * max_d <= max_r:  # leaves through the top
            x_end, y_end = slope * max_d, max_d
            text = dict(xy=(x_end, y_end), xytext=(0, 3), ha="center", va="bottom")
        else:  # leaves through the right edge
            x_end, y_end = max_r, max_r / slope
            text = dict(xy=(x_end, y_end), xytext=(3, 0), ha="left", va="center")
        ax.plot([0.0, x_end], [0.0, y_end], color="k", lw=0.8, zorder=3, gid="birefringence")
        ax.annotate(
            f"{dn:g}", textcoords="offset points", fontsize=9, annotation_clip=False, **text
        )

    ax.set_xlabel("Retardation Γ (nm)")
    ax.set_ylabel("Thickness d (µm)")
    suffix = "" if dispersion is None else f", {getattr(dispersion, 'name', 'dispersive')}"
    ax.set_title(f"Michel-Lévy chart (D65, {polars} polars{suffix})", pad=22)
    ax.text(
        1.0, 1.0, "Δn", transform=ax.transAxes, ha="left", va="bottom", fontsize=9,
        fontweight="bold",
    )
    return fig
