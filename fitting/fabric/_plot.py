"""Fabric plots of c-axes: a CIP-style colour look-up, the c-axis map with its legend and
the equal-area pole figure (matplotlib and mplstereonet, imported when a plot is drawn).

The conventions (the frame, axes as lines, trend and plunge, the equal-area projection,
unresolved dips) are those of `fitting.fabric._statistics`.
"""

from __future__ import annotations

import math
import numbers
import warnings

import numpy as np

from ._statistics import _lower_hemisphere, _trend_plunge, _vectors, _weights

__all__ = ["c_axis_colours", "plot_c_axis_map", "plot_pole_figure"]

_UNRESOLVED_GREY = 0.5  # the "directional" look-up's colour for an axis of unknown dip
_SCHEMES = ("axial", "directional")


def _dip_resolved(dip_resolved, shape, name="dip_resolved"):
    """``dip_resolved`` as a boolean array of ``shape`` (None: all True)."""
    if dip_resolved is None:
        return np.ones(shape, dtype=bool)
    d = np.asarray(dip_resolved)
    if d.dtype != np.bool_:
        raise ValueError(f"{name} must be boolean, got dtype {d.dtype}")
    if d.ndim and d.shape != tuple(shape):
        raise ValueError(f"{name} must have shape {tuple(shape)} (one per axis), got {d.shape}")
    return np.broadcast_to(d, shape)


def _mplstereonet():
    """mplstereonet, imported (which registers the ``"equal_area_stereonet"`` projection)
    without its class-definition warning: mplstereonet 0.6 overrides ``Axes.cla``, which
    matplotlib >= 3.6 flags as pending deprecation at import."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"Overriding `Axes.cla`",
                                category=PendingDeprecationWarning)
        import mplstereonet
    return mplstereonet


def _root_figure(ax):
    try:
        return ax.get_figure(root=True)  # matplotlib >= 3.10: not a SubFigure
    except TypeError:
        return ax.figure


def _lambert(c):
    """Lower-hemisphere unit vectors ``(..., 3)`` → equal-area disk coordinates ``(..., 2)``
    (unit disk, north up, east right)."""
    return c[..., :2] / np.sqrt(1.0 - c[..., 2:3])


def _inverse_lambert(xy):
    """Unit-disk coordinates ``(..., 2)`` (``X² + Y² <= 1``) → lower-hemisphere unit vectors
    ``(..., 3)``."""
    r2 = np.sum(xy * xy, axis=-1, keepdims=True)
    return np.concatenate([xy * np.sqrt(np.clip(2.0 - r2, 0.0, None)), r2 - 1.0], axis=-1)


# ----------------------------------------------------------------------------- colour


def c_axis_colours(c_axis, dip_resolved=None, *, scheme="axial"):
    """A CIP-style colour for each c-axis (after Heilbronner & Pauli 1993; Heilbronner &
    Barrett 2014, *Image Analysis in Earth Sciences*, ch. on CIP): hue by trend,
    saturation by plunge, in HSV with value 1.

    Saturation is ``cos²(plunge)`` (= x² + y² of the unit axis): vertical axes are white,
    horizontal ones fully saturated. The hue depends on ``scheme``:

    - ``"axial"`` (default; in the spirit of CIP's symmetric "Spectrum" look-up): hue =
      ``2 * trend`` (mod 360°), i.e. the full colour circle spans trends 0–180°. An axis
      and its mirror at trend + 180° get the same colour, so the colour depends on the
      axis only through ``c cᵀ``: it is continuous everywhere on the hemisphere, across
      the section plane (horizontal axes) and at the vertical, and it never shows a dip
      direction it does not know — ``dip_resolved`` is checked but changes nothing.
      Colours: trend 0° (N–S) red, 30° yellow, 60° green, 90° (E–W) cyan, 120° blue, 150°
      magenta.
    - ``"directional"`` (like CIP's "Standard" look-up): hue = ``trend`` over the full
      circle (0° red, 120° green, 240° blue), so the dip direction shows. Like CIP's, it
      jumps where an axis crosses the section plane (trend t and t + 180° meet there:
      horizontal axes take the hue of their trend in [0, 180)). Axes with
      ``dip_resolved`` False are drawn neutral grey (0.5, 0.5, 0.5) rather than in the
      colour of one of their two possible orientations.

    Args:
        c_axis: axes ``(..., 3)`` (any length but zero, either end).
        dip_resolved: optional booleans ``(...)``; False where the dip is unresolved.
        scheme: ``"axial"`` or ``"directional"``.

    Returns:
        sRGB ``(..., 3)`` in [0, 1] (display values, ready for ``imshow``).

    Raises:
        ValueError: bad ``c_axis`` (shape, NaN, zero length), ``dip_resolved`` (dtype,
            shape) or ``scheme``.
    """
    from matplotlib.colors import hsv_to_rgb

    if scheme not in _SCHEMES:
        raise ValueError(f"scheme must be one of {_SCHEMES}, got {scheme!r}")
    c = _lower_hemisphere(_vectors(c_axis))
    resolved = _dip_resolved(dip_resolved, c.shape[:-1])
    trend, _ = _trend_plunge(c)
    saturation = np.clip(c[..., 0] ** 2 + c[..., 1] ** 2, 0.0, 1.0)
    turns = 2.0 if scheme == "axial" else 1.0
    hue = np.mod(turns * trend / 360.0, 1.0)
    hsv = np.stack([hue, saturation, np.ones_like(hue)], axis=-1)
    rgb = np.clip(hsv_to_rgb(hsv.reshape(-1, 3)).reshape(hsv.shape), 0.0, 1.0)
    if scheme == "directional":
        rgb = np.where(resolved[..., None], rgb, _UNRESOLVED_GREY)
    return rgb


def _legend_image(n=201, scheme="axial"):
    """The look-up on the lower-hemisphere equal-area disk: RGBA ``(n, n, 4)`` for
    ``imshow(..., origin="lower", extent=(-1, 1, -1, 1))``; row 0 is the south edge,
    column 0 the west edge; outside the disk transparent."""
    s = np.linspace(-1.0, 1.0, n)
    xy = np.stack(np.meshgrid(s, s, indexing="xy"), axis=-1)  # [row=Y, col=X]
    inside = np.sum(xy * xy, axis=-1) <= 1.0
    c = _inverse_lambert(np.where(inside[..., None], xy, 0.0))
    rgb = c_axis_colours(c, scheme=scheme)
    return np.concatenate([rgb, inside[..., None].astype(np.float64)], axis=-1)


def _draw_legend(ax, scheme, any_unresolved):
    from matplotlib.patches import Circle

    ax.imshow(_legend_image(scheme=scheme), origin="lower", extent=(-1, 1, -1, 1),
              interpolation="bilinear")
    ax.add_patch(Circle((0, 0), 1.0, fill=False, lw=0.8, color="k"))
    for label, (x, y), ha, va in [("N", (0, 1.08), "center", "bottom"),
                                  ("E", (1.08, 0), "left", "center"),
                                  ("S", (0, -1.08), "center", "top"),
                                  ("W", (-1.08, 0), "right", "center")]:
        ax.text(x, y, label, ha=ha, va=va, fontsize=8)
        ax.plot([0.93 * x / 1.08, x / 1.08], [0.93 * y / 1.08, y / 1.08], "k-", lw=0.8)
    ax.plot([0], [0], "k+", ms=5, mew=0.8)
    ax.set_xlim(-1.35, 1.35)
    ax.set_ylim(-1.35, 1.35)
    ax.set_aspect("equal")
    ax.axis("off")
    words = "lower hemisphere,\nequal area"
    if scheme == "directional" and any_unresolved:
        words += "\ngrey: dip unresolved"
    ax.set_title(f"c-axis\n({words})", fontsize=7)


# ---------------------------------------------------------------------------- the map


def plot_c_axis_map(c_axis, mask=None, dip_resolved=None, ax=None, legend=True,
                    extent_um=None, title=None, *, scheme="axial"):
    """The c-axis map coloured by `c_axis_colours`, with its legend.

    Masked pixels are black (no look-up colour is black: vertical axes are white).
    The legend beside the map is the lower-hemisphere equal-area disk coloured with the
    same look-up, north (image up) at the top and east (image right) to the right.

    Args:
        c_axis: ``(H, W, 3)`` axes in the section frame, row 0 the top of the image.
            Pixels outside ``mask`` are not read (they may be NaN).
        mask: optional booleans ``(H, W)``, True where there is a c-axis to show.
        dip_resolved: optional booleans ``(H, W)``; see `c_axis_colours`.
        ax: a matplotlib Axes to draw the map on (the legend then goes in an inset to its
            right, outside it: leave room). None: a new `matplotlib.figure.Figure` (no
            pyplot state) with the map and the legend side by side.
        legend: draw the legend.
        extent_um: optional ``(left, right, bottom, top)`` of the image in µm, as for
            ``imshow``; the axes are then labelled in µm. None: pixel columns and rows.
        title: optional title of the map.
        scheme: ``"axial"`` or ``"directional"``; see `c_axis_colours`.

    Returns:
        The `matplotlib.figure.Figure` drawn on.

    Raises:
        ValueError: bad ``c_axis``, ``mask``, ``dip_resolved``, ``extent_um``, ``ax`` or
            ``scheme``.
    """
    try:
        raw = np.asarray(c_axis, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"c_axis must be an array of 3-vectors: {e}") from None
    if raw.ndim != 3 or raw.shape[-1] != 3:
        raise ValueError(f"c_axis must have shape (H, W, 3), got {raw.shape}")
    hw = raw.shape[:2]
    if mask is None:
        m = np.ones(hw, dtype=bool)
    else:
        m = np.asarray(mask)
        if m.dtype != np.bool_:
            raise ValueError(f"mask must be boolean, got dtype {m.dtype}")
        if m.shape != hw:
            raise ValueError(f"mask must have shape {hw}, like c_axis, got {m.shape}")
    resolved = _dip_resolved(dip_resolved, hw)
    if extent_um is not None:
        try:
            extent = tuple(float(v) for v in extent_um)
        except (TypeError, ValueError):
            raise ValueError("extent_um must be (left, right, bottom, top) in µm") from None
        if len(extent) != 4 or not all(math.isfinite(v) for v in extent):
            raise ValueError("extent_um must be 4 finite numbers (left, right, bottom, top)")
        if extent[0] == extent[1] or extent[2] == extent[3]:
            raise ValueError("extent_um must have left != right and bottom != top")
    if scheme not in _SCHEMES:
        raise ValueError(f"scheme must be one of {_SCHEMES}, got {scheme!r}")
    if ax is not None and not hasattr(ax, "imshow"):
        raise ValueError(f"ax must be a matplotlib Axes, got {type(ax).__name__}")

    rgba = np.zeros((*hw, 4))
    rgba[..., 3] = 1.0
    if np.any(m):
        shown = _vectors(raw[m], "c_axis")  # only the pixels shown must be valid
        rgba[m, :3] = c_axis_colours(shown, resolved[m], scheme=scheme)

    if ax is None:
        from matplotlib.figure import Figure

        aspect = hw[1] / hw[0]
        if extent_um is not None:
            aspect = abs(extent[1] - extent[0]) / abs(extent[3] - extent[2])
        aspect = float(np.clip(aspect, 0.25, 4.0))
        height = 4.0
        fig = Figure(figsize=(height * aspect + (1.9 if legend else 0.4), height + 0.4),
                     layout="constrained")
        if legend:
            gs = fig.add_gridspec(1, 2, width_ratios=[height * aspect, 1.5])
            ax = fig.add_subplot(gs[0])
            lax = fig.add_subplot(gs[1])
        else:
            ax = fig.add_subplot()
    else:
        fig = _root_figure(ax)
        lax = ax.inset_axes([1.04, 0.45, 0.5, 0.55]) if legend else None

    kw = {"interpolation": "nearest"}
    if extent_um is not None:
        ax.imshow(rgba, extent=extent, origin="upper", **kw)
        ax.set_xlabel("x (µm)")
        ax.set_ylabel("y (µm)")
    else:
        ax.imshow(rgba, origin="upper", **kw)
        ax.set_xlabel("column (pixel)")
        ax.set_ylabel("row (pixel)")
    if title is not None:
        ax.set_title(title)
    if legend:
        _draw_legend(lax, scheme, bool(np.any(~resolved & m)))
    return fig


# ---------------------------------------------------------------------- pole figure


def _density_mud(plunge, trend, weights, sigma=3.0, gridsize=100):
    """mplstereonet's exponential Kamb density (Vollmer 1995) on its counter grid, in
    multiples of uniform density (MUD).

    mplstereonet returns ``(Σ wᵢ kᵢ − 0.5) / s``: the kernel sum ``kᵢ = exp(f (|cos dᵢ| −
    1))``, ``f = 2 (1 + n/σ²)``, with the weights scaled to mean 1, offset and divided by
    its standard deviation ``s`` under uniformity, negative values set to 0. This undoes
    the offset and the scale and divides by the sum's mean for a uniform distribution,
    ``n (1 − e^{−f}) / f``. Where mplstereonet has set a value to 0 (a sum below 0.5,
    i.e. below ``0.5 f / (n (1 − e^{−f}))`` ≈ 0.11 MUD for large n) 0 is returned.

    Returns ``lon, lat, mud`` (radians, radians, MUD), each ``(gridsize, gridsize)``.
    """
    mplstereonet = _mplstereonet()
    n = float(np.size(plunge))
    # mplstereonet scales the weights in place: give it a copy.
    lon, lat, z = mplstereonet.density_grid(
        np.array(plunge), np.array(trend), measurement="lines", method="exponential_kamb",
        sigma=sigma, gridsize=gridsize, weights=np.array(weights, dtype=np.float64))
    f = 2.0 * (1.0 + n / sigma**2)
    s = math.sqrt(n * (f / 2.0 - 1.0) / f**2)
    expected = n * (-math.expm1(-f)) / f
    mud = np.where(z > np.finfo(np.float64).tiny, (z * s + 0.5) / expected, 0.0)
    return lon, lat, mud


def plot_pole_figure(c_axis, weights=None, ax=None, contours=True, points=True, title=None,
                     *, dip_resolved=None, sigma=3.0):
    """A lower-hemisphere equal-area (Schmidt) pole figure of c-axes, by mplstereonet.

    North (top) is image up (+y), east (right) is image right (+x), as on the map.

    Density contours are mplstereonet's exponential Kamb estimate (Vollmer 1995, Computers
    & Geosciences 21, 31–49), shown in multiples of uniform density (MUD; 1 = a uniform
    distribution; values below about 0.1 are shown as 0), with a colour bar. They are
    weighted by ``weights`` (mplstereonet scales them to mean 1, so only ratios matter).
    The counting costs ``gridsize² × G``: pass grains (with their areas as weights) rather
    than every pixel of a map.

    Axes with ``dip_resolved`` False are drawn as open circles at both of their possible
    orientations (trend and trend + 180°), each with half the weight in the contours;
    resolved ones are filled dots.

    Args:
        c_axis: ``(G, 3)`` axes in the section frame (any length but zero, either end).
        weights: optional non-negative ``(G,)``, e.g. grain areas.
        ax: an mplstereonet axes (``fig.add_subplot(projection="equal_area_stereonet")``).
            None: a new `matplotlib.figure.Figure` (no pyplot state).
        contours: draw the density contours and their colour bar.
        points: draw the axes as points.
        title: optional title.
        dip_resolved: optional booleans ``(G,)``.
        sigma: the Kamb smoothing (expected standard deviations of a uniform count; larger
            is smoother), mplstereonet's default 3.

    Returns:
        The `matplotlib.figure.Figure` drawn on.

    Raises:
        ValueError: bad ``c_axis``, ``weights``, ``dip_resolved``, ``sigma`` or ``ax``.
    """
    mplstereonet = _mplstereonet()
    c = _lower_hemisphere(_vectors(c_axis, ndim=2))
    if c.shape[0] == 0:
        raise ValueError("c_axis is empty: (G, 3) with G >= 1 needed")
    w = _weights(weights, c.shape[0])
    resolved = _dip_resolved(dip_resolved, c.shape[:1])
    if isinstance(sigma, bool) or not isinstance(sigma, numbers.Real) or not (
            math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma must be a positive number, got {sigma!r}")
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(5.6, 4.8), layout="constrained")
        ax = fig.add_subplot(projection="equal_area_stereonet")
    elif not isinstance(ax, mplstereonet.StereonetAxes):
        raise ValueError(
            "ax must be an mplstereonet axes (projection='equal_area_stereonet'), got "
            f"{type(ax).__name__}")
    else:
        fig = _root_figure(ax)

    trend, plunge = _trend_plunge(c)
    mirror_trend = np.mod(trend + 180.0, 360.0)
    un = ~resolved
    all_trend = np.concatenate([trend, mirror_trend[un]])
    all_plunge = np.concatenate([plunge, plunge[un]])
    all_w = np.concatenate([np.where(un, 0.5, 1.0) * w, 0.5 * w[un]])

    if contours:
        from matplotlib.ticker import MaxNLocator

        lon, lat, mud = _density_mud(all_plunge, all_trend, all_w, sigma=float(sigma))
        top = float(np.max(mud))
        levels = MaxNLocator(nbins=8).tick_values(0.0, max(top, 1.0))
        levels = levels[levels >= 0]
        if levels[-1] < top:
            levels = np.append(levels, top)
        cs = ax.contourf(lon, lat, mud, levels=levels, cmap="Blues")
        fig.colorbar(cs, ax=ax, shrink=0.75, pad=0.08,
                     label="density (multiples of uniform)")
    if points:
        # mplstereonet.line → longitude/latitude, as ax.line does; plotted as one Line2D
        # (ax.line would make one per point).
        if np.any(resolved):
            lon, lat = mplstereonet.line(plunge[resolved], trend[resolved])
            ax.plot(lon, lat, "o", ls="none", ms=3.5, mfc="k", mec="k", label="c-axis")
        if np.any(un):
            lon, lat = mplstereonet.line(np.concatenate([plunge[un], plunge[un]]),
                                         np.concatenate([trend[un], mirror_trend[un]]))
            ax.plot(lon, lat, "o", ls="none", ms=4, mfc="none", mec="k", mew=0.8,
                    label="dip unresolved (both)")
    ax.grid(True, lw=0.3, color="0.6")
    # mplstereonet draws its azimuth labels on a hidden polar axes that a layout engine
    # does not move (it sets positions with ``_set_position``): label in axes units.
    ax.set_azimuth_ticks([])
    for label, xy, ha, va in [("N", (0.5, 1.02), "center", "bottom"),
                              ("E", (1.02, 0.5), "left", "center"),
                              ("S", (0.5, -0.02), "center", "top"),
                              ("W", (-0.02, 0.5), "right", "center")]:
        ax.text(*xy, label, transform=ax.transAxes, ha=ha, va=va)
    ax.set_title(title if title is not None else f"c-axes, lower hemisphere (n = {len(c)})",
                 pad=18)
    return fig
