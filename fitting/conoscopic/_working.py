"""The working grids of an image fit: a photograph of any size is averaged onto one of a
few fixed grids, so that what is compiled depends on the grid, never on the photograph.

A grid of G × G cells covers the whole frame; its cells are the frame's pixels averaged
over their area (exactly, fractional pixels included), so they are rectangles of
``H/G × W/G`` original pixels. Each cell is modelled at its centre, in the original
pixels' coordinates (``x = column + 0.5``, ``y = row + 0.5``): the geometry the fit
reports is the photograph's, whatever the grid.

The grid is chosen by the ring density (`fringe_period_px`): at least ~3 cells a fringe at
the finest fringes the photograph resolves above its noise.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["GRIDS", "Grid", "to_grid", "fringe_period_px", "grid_for"]

GRIDS = (48, 80, 128)   # cells a side; the first is the coarse search's
CELLS_PER_FRINGE = 3.0


def _area_matrix(n_in: int, n_out: int, lo: float = 0.0, hi: float | None = None):
    """(n_out, n_in): row i averages the input samples over output cell i's extent, the
    cells dividing [lo, hi) (default the whole input) equally; fractional samples by
    their overlap."""
    hi = float(n_in) if hi is None else hi
    edges = lo + np.arange(n_out + 1) * ((hi - lo) / n_out)
    lo, hi = edges[:-1, None], edges[1:, None]
    k = np.arange(n_in)[None, :]
    overlap = np.clip(np.minimum(hi, k + 1) - np.maximum(lo, k), 0.0, None)
    return overlap / np.maximum(overlap.sum(axis=1, keepdims=True), 1e-12)


class Grid(NamedTuple):
    """An image on a working grid.

    Attributes:
        image: (G, G, 3) cell means, linear RGB.
        weight: (G, G) cell means of the mask's weights.
        x, y: (G, G) cell centres in the original image's pixel coordinates.
        cell: (cell_y, cell_x), a cell's extent in original pixels.
        shape: the original (H, W).
    """

    image: np.ndarray
    weight: np.ndarray
    x: np.ndarray
    y: np.ndarray
    cell: tuple
    shape: tuple


def to_grid(image, weight, g: int, window=None) -> Grid:
    """``image`` (H, W, 3) and its ``weight`` (H, W) averaged onto a g × g grid over the
    whole frame or over ``window = (x0, y0, x1, y1)`` (pixels, within the frame); the
    colour is weighted by the mask (a cell half in the mask is the mean of its masked
    part)."""
    h, w = image.shape[:2]
    x0, y0, x1, y1 = (0.0, 0.0, float(w), float(h)) if window is None else window
    ay, ax = _area_matrix(h, g, y0, y1), _area_matrix(w, g, x0, x1)
    wt = np.asarray(weight, float)
    wsum = ay @ wt @ ax.T
    num = np.einsum("ih,hwc->iwc", ay, np.asarray(image, float) * wt[..., None],
                    optimize=True)
    num = np.einsum("iwc,jw->ijc", num, ax, optimize=True)
    img = num / np.maximum(wsum, 1e-12)[..., None]
    cy, cx = (y1 - y0) / g, (x1 - x0) / g
    yy, xx = np.mgrid[0:g, 0:g]
    return Grid(img, wsum, x0 + (xx + 0.5) * cx, y0 + (yy + 0.5) * cy, (cy, cx), (h, w))


def fringe_period_px(image, weight=None, window=None) -> float:
    """The period, in original pixels, of the finest fringes the image resolves above its
    noise: from the radially averaged power spectrum of its luminance (Hann-windowed), the
    highest spatial frequency whose power stands 10× above the noise floor (the median
    power beyond 0.35 cycles a pixel). Inf for an image without fringes."""
    lum = np.asarray(image, float).mean(axis=-1)
    if window is not None:
        x0, y0, x1, y1 = (int(round(v)) for v in window)
        lum = lum[max(y0, 0):y1, max(x0, 0):x1]
        weight = None if weight is None else np.asarray(weight)[max(y0, 0):y1, max(x0, 0):x1]
    h, w = lum.shape
    if h < 8 or w < 8:
        return float("inf")
    if weight is not None:
        m = np.asarray(weight) > 0
        lum = np.where(m, lum, lum[m].mean() if m.any() else 0.0)
    lum = lum - lum.mean()
    win = np.outer(np.hanning(h), np.hanning(w))
    p = np.abs(np.fft.rfft2(lum * win)) ** 2
    fy = np.fft.fftfreq(h)[:, None]
    fx = np.fft.rfftfreq(w)[None, :]
    f = np.hypot(fy, fx)
    bins = np.linspace(0.0, 0.5, 65)
    idx = np.digitize(f.ravel(), bins) - 1
    ok = (idx >= 0) & (idx < 64)
    tot = np.bincount(idx[ok], p.ravel()[ok], minlength=64)
    cnt = np.bincount(idx[ok], minlength=64)
    prof = tot / np.maximum(cnt, 1)
    centres = 0.5 * (bins[1:] + bins[:-1])
    floor = np.median(prof[centres > 0.35])
    above = np.nonzero((prof > 10 * floor) & (centres > 1.5 / max(h, w)))[0]
    if above.size == 0:
        return float("inf")
    return float(1.0 / centres[above[-1]])


def grid_for(shape, period_px: float, grids=GRIDS) -> int:
    """The smallest working grid with at least `CELLS_PER_FRINGE` cells a fringe of
    ``period_px`` along the image's longer side; the largest grid if none has, and no grid
    finer than the image's own pixels (beyond the first)."""
    longest = max(shape)
    need = CELLS_PER_FRINGE * longest / max(period_px, 1e-9)
    for g in grids:
        if g >= need or g >= longest:
            return g
    return grids[-1]
