"""A section's common thickness, fitted to the whole map.

With the material known, a pixel's retardation at normal incidence fixes only the product of
the thickness and ``|n_e(t) − n_o|``: a wrong nominal thickness moves every tilt, and fits
as well. Oblique beams see each c-axis from other directions, whose retardations depend on
the tilt alone in a different way: together they pin the thickness at every pixel, weakly,
and many grains pin a common one well. The factor ``f`` on the nominal thickness is found by
a scan of the map's robust total cost (each pixel's cost capped at the 90th percentile of the
nominal fit's, so that grain boundaries and blemishes do not lead), refined by a parabola
through the three best points of a finer scan. Its standard error is a spatial block
jackknife (4 × 4 blocks of the frame): the pixels of one grain share one orientation and
their errors are not independent, so the count of pixels would overstate what is known.
"""

from __future__ import annotations

import warnings

import jax.numpy as jnp
import numpy as np

from ._physics import _curve
from ._tiles import _run_tiled

__all__ = ["fit_thickness_scale"]

_RANGE = (0.7, 1.4)      # the factors searched, × the nominal thickness
_COARSE = 11             # log-spaced factors over the range
_FINE = 7                # then over ± one coarse step about the best
_SAMPLE = 4096           # pixels the scan fits (spread over the frame)
_BLOCKS = 4              # the jackknife's blocks a side
_CAP_QUANTILE = 0.9      # each pixel's cost is capped at this quantile of the nominal's


def _with_thickness(data, setup, thickness_um, max_retardation_nm):
    d = dict(data, thickness_um=jnp.asarray(float(thickness_um)))
    values, curve, gap = _curve(d, setup, max_retardation_nm)
    d.update(curve=curve, curve_values=values, curve_gap=gap)
    return d


def _parabola_min(x, y):
    """The minimum of the parabola through the three points about the lowest of ``y``
    (at the lowest point itself where it lies at an end)."""
    i = int(np.argmin(y))
    if i == 0 or i == len(y) - 1:
        return float(x[i])
    (x0, x1, x2), (y0, y1, y2) = x[i - 1:i + 2], y[i - 1:i + 2]
    den = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den
    return float(np.clip(-b / (2 * a), x0, x2)) if a > 0 else float(x[i])


def fit_thickness_scale(setup, flat, vflat, pick, shape, gains, data, tile, devices,
                        max_retardation_nm, nominal_um, coarse=True):
    """The thickness (µm) that fits the map best, its standard error, and the scan
    ``(factors, robust costs)``; ``pick`` indexes the fitted pixels of the (H, W) frame.
    ``coarse``: scan the whole range first (else only ± one coarse step about the
    nominal: the second round, with the camera's gains solved again at the first round's
    thickness, which they had partly made up for)."""
    rng = np.random.default_rng(0)
    sample = np.sort(rng.choice(pick, min(pick.size, _SAMPLE), replace=False))
    h, w = shape
    rows, cols = sample // w, sample % w
    block = (rows * _BLOCKS // h) * _BLOCKS + cols * _BLOCKS // w
    cap = None

    def block_costs(f):
        nonlocal cap
        d = _with_thickness(data, setup, nominal_um * f, max_retardation_nm)
        _, cost, _, _ = _run_tiled(setup, flat[sample], vflat[sample], gains, d, tile,
                                   devices)
        cost = np.asarray(cost, float)
        if cap is None:
            cap = float(np.quantile(cost, _CAP_QUANTILE))
        return np.bincount(block, np.minimum(cost, cap), minlength=_BLOCKS**2)

    block_costs(1.0)  # the cap, from the nominal thickness
    lo, hi = np.log(_RANGE)
    step = (hi - lo) / (_COARSE - 1)
    grid = np.exp(np.linspace(lo, hi, _COARSE)) if coarse else np.ones(1)
    totals = np.array([block_costs(f).sum() for f in grid])
    centre = np.log(grid[int(np.argmin(totals))])
    if coarse and int(np.argmin(totals)) in (0, _COARSE - 1):
        warnings.warn(f"fit_thickness: the best thickness lies at an end of the range "
                      f"searched ({_RANGE[0]}–{_RANGE[1]} × thickness_um = {nominal_um:g} "
                      "µm): the nominal thickness is far off, or the oblique beams do not "
                      "pin it; the thickness reported is that end's", stacklevel=3)
    fine = np.exp(np.linspace(centre - step, centre + step, _FINE))
    per_block = np.stack([block_costs(f) for f in fine])  # (F, B)
    best = _parabola_min(np.log(fine), per_block.sum(1))
    used = np.flatnonzero(np.bincount(block, minlength=_BLOCKS**2) > 0)
    leave_out = np.array([_parabola_min(np.log(fine), per_block.sum(1) - per_block[:, b])
                          for b in used])
    n_b = len(used)
    sigma_log = float(np.sqrt((n_b - 1) / n_b * np.sum((leave_out - leave_out.mean()) ** 2)))
    # the scan's own resolution (a parabola on a grid) as a floor
    sigma_log = max(sigma_log, 2 * step / (_FINE - 1) / 10)
    factors = np.concatenate([grid, fine])
    order = np.argsort(factors)
    scan = (factors[order], np.concatenate([totals, per_block.sum(1)])[order])
    return nominal_um * float(np.exp(best)), nominal_um * float(np.exp(best)) * sigma_log, scan
