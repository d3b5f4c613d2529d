"""`OrientationMap.segment`'s grains: the misorientation between neighbouring pixels (and
their colour difference in noise units), the merging of neighbours that agree, and each
grain's fit from its mean colours, started from its pixels' consensus."""

from __future__ import annotations

import numpy as np

from ._gains import camera_units
from ._physics import _Setup
from ._results import (
    _DIP_RATIO,
    BELIEVED_CHI2,
    Grains,
    _axis_sigma_deg,
    _derived,
    _lower_c_axis,
    _retardation,
)
from ._tiles import _run_tiled


def _colour_differences(omap, pairs):
    """For each neighbour direction, (H, W−1) or (H−1, W): the RMS colour difference of
    two neighbours over the stack in units of the images' noise at their brightness. The
    noise (camera and photon noise grow with the signal) is the median difference of all
    neighbour pairs of like brightness (16 quantile bins), which are mostly inside
    grains."""
    h, w = omap.shape
    prob = omap._problem
    t = camera_units(prob["target"], prob["valid"], prob["weight"]).reshape(h, w, -1)
    v = np.repeat(prob["valid"].reshape(h, w, -1), 3, axis=-1)
    d2s, levels = [], []
    for a, b in pairs:
        both = v[a] * v[b]
        n = np.maximum(both.sum(-1), 1.0)
        d2s.append((both * (t[a] - t[b]) ** 2).sum(-1) / n)
        levels.append((both * (t[a] + t[b])).sum(-1) / (2 * n))
    inside = [omap.mask[a] & omap.mask[b] for a, b in pairs]
    d2_in = np.concatenate([d[m] for d, m in zip(d2s, inside, strict=True)])
    lv_in = np.concatenate([lv[m] for lv, m in zip(levels, inside, strict=True)])
    if d2_in.size == 0:
        return [np.zeros_like(d) for d in d2s]
    edges = np.unique(np.quantile(lv_in, np.linspace(0, 1, 17)))
    which = np.clip(np.searchsorted(edges, lv_in, side="right") - 1, 0, max(len(edges) - 2, 0))
    centre = np.array([np.median(lv_in[which == k]) for k in range(max(len(edges) - 1, 1))
                       if np.any(which == k)])
    noise2 = np.array([np.median(d2_in[which == k]) for k in range(max(len(edges) - 1, 1))
                       if np.any(which == k)])
    floor = max(float(np.median(d2_in)), 1e-12) * 1e-2
    noise2 = np.maximum(noise2, floor)
    return [np.sqrt(d / np.interp(lv, centre, noise2))
            for d, lv in zip(d2s, levels, strict=True)]


def _misorientation_edges(omap, threshold_deg):
    """(H, W) the largest angle (degrees) between a pixel's orientation and its 4
    neighbours': the axial angle between c-axes (either dip where unresolved), else the
    slow directions' angle and the relative retardation (1 % counted as 1°); pairs whose
    colours agree within 3 noise units count as ``threshold_deg`` times that fraction
    (a pair inside a grain differs by about 1 unit: the median)."""
    h, w = omap.shape
    edge = np.zeros((h, w))
    if omap.c_axis is not None:
        c = omap.c_axis
        mirror = c * np.array([-1.0, -1.0, 1.0])  # the other dip of the same extinction
    pairs = [((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
             ((slice(1, None), slice(None)), (slice(None, -1), slice(None)))]
    diffs = _colour_differences(omap, pairs)
    for a, b in pairs:
        if omap.c_axis is not None:
            cos = np.abs(np.sum(c[a] * c[b], -1))
            unresolved = ~(omap.dip_resolved[a] & omap.dip_resolved[b])
            cos = np.where(unresolved, np.maximum(cos, np.abs(np.sum(c[a] * mirror[b], -1))),
                           cos)
            ang = np.rad2deg(np.arccos(np.clip(cos, 0.0, 1.0)))
        else:
            d = np.abs((omap.slow_axis_deg[a] - omap.slow_axis_deg[b] + 90) % 180 - 90)
            g1, g2 = omap.retardation_nm[a], omap.retardation_nm[b]
            ang = np.maximum(d, 100 * np.abs(g1 - g2) / np.maximum(np.maximum(g1, g2), 1.0))
        ang = np.where(np.isfinite(ang), ang, 180.0)
        # optically indistinguishable neighbours: the colour difference in noise units
        ang = np.minimum(ang, threshold_deg * diffs.pop(0) / 3.0)
        edge[a] = np.maximum(edge[a], ang)
        edge[b] = np.maximum(edge[b], ang)
    return np.where(omap.mask, edge, np.inf)


_MERGE_SIGMAS = 3.0
_MERGE_FLOOR_DEG = 0.25


def _merge_neighbours(grains, threshold_deg):
    """Labels with adjacent grains merged (union–find) where their axes agree within 3
    standard errors (plus 0.25°) and within ``threshold_deg``; None when no pair does."""
    labels = grains.labels
    pairs = []
    for a, b in ((labels[:, 1:], labels[:, :-1]), (labels[1:], labels[:-1])):
        keep = (a != b) & (a >= 0) & (b >= 0)
        pairs.append(np.stack([a[keep], b[keep]], -1))
    pairs = np.unique(np.sort(np.concatenate(pairs), axis=1), axis=0)
    if pairs.size == 0:
        return None
    i, j = pairs[:, 0], pairs[:, 1]
    if grains.c_axis is not None:
        c = grains.c_axis
        cos = np.abs(np.sum(c[i] * c[j], -1))
        mirror = c[j] * np.array([-1.0, -1.0, 1.0])
        unresolved = ~(grains.dip_resolved[i] & grains.dip_resolved[j])
        cos = np.where(unresolved, np.maximum(cos, np.abs(np.sum(c[i] * mirror, -1))), cos)
        ang = np.rad2deg(np.arccos(np.clip(cos, 0, 1)))
    else:
        d = np.abs((grains.slow_axis_deg[i] - grains.slow_axis_deg[j] + 90) % 180 - 90)
        g1, g2 = grains.retardation_nm[i], grains.retardation_nm[j]
        ang = np.maximum(d, 100 * np.abs(g1 - g2) / np.maximum(np.maximum(g1, g2), 1.0))
    # one grain split in two: its parts agree within their errors (and threshold_deg)
    sigma = np.hypot(grains.uncertainty_deg[i], grains.uncertainty_deg[j])
    close = pairs[ang < np.minimum(threshold_deg, _MERGE_SIGMAS * sigma + _MERGE_FLOOR_DEG)]
    if close.size == 0:
        return None
    parent = np.arange(len(grains))

    def root(k):
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for a, b in close:
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([root(k) for k in range(len(grains))])
    _, new = np.unique(roots, return_inverse=True)
    return np.where(labels >= 0, new[np.maximum(labels, 0)], -1)


def _fit_grains(omap, labels, steps):
    from skimage.morphology import dilation, footprint_rectangle
    from skimage.segmentation import find_boundaries

    from ..fabric._statistics import trend_plunge

    prob = omap._problem
    g = int(labels.max()) + 1
    flat = labels.reshape(-1)
    inside = flat >= 0
    counts = np.bincount(flat[inside], minlength=g)
    # a grain's colours from its interior: 2 px from its boundary (the images' blur and
    # mis-registration mix neighbours there), or all of it when it has none
    edge = dilation(find_boundaries(labels, connectivity=1, mode="thick"),
                    footprint_rectangle((3, 3))).reshape(-1)
    core = inside & ~edge
    has_core = np.bincount(flat[core], minlength=g) > 0
    use = inside & (core | ~has_core[np.maximum(flat, 0)])
    target, valid = prob["target"], prob["weight"]  # (P, N, 3), (P, N)
    wsum = _group_sums(flat[use], valid[use], g)
    mean = _grouped_median(target[use], valid[use], flat[use], g)
    # the noise variance of each grain's median colours, from its pixels' scatter
    resid = (target[use] - mean[flat[use]]) ** 2 * valid[use][..., None]
    scatter = np.bincount(flat[use], resid.sum((1, 2)), minlength=g) / np.maximum(
        np.bincount(flat[use], 3 * valid[use].sum(1), minlength=g), 1.0)
    var_mean = (np.pi / 2) * scatter / np.maximum(np.bincount(flat[use], minlength=g), 1)
    weight = wsum / np.maximum(wsum.max(axis=1, keepdims=True), 1e-12)  # ∝ 1/σ² of a mean
    setup = prob["setup"]
    setup_g = _Setup(**{**setup.__dict__, "steps": max(steps, 1)})
    extra = _consensus(omap, flat, use, g, setup)
    u, cost, ata, ratio = _run_tiled(setup_g, mean, weight, prob["gains"], prob["data"],
                                     prob["tile"], prob["devices"], refine_alternative=True,
                                     extra=extra)
    out = _derived(u, setup.mode, prob["material"])
    n_obs = 3 * np.maximum((weight > 0).sum(1), 1)
    sigma = _axis_sigma_deg(u if setup.mode == "axis" else None, ata, cost,
                            int(np.median(n_obs)) - 2)
    rows, cols = np.mgrid[0:labels.shape[0], 0:labels.shape[1]]
    cx = np.bincount(flat[inside], (cols.reshape(-1)[inside] + 0.5), minlength=g)
    cy = np.bincount(flat[inside], (labels.shape[0] - rows.reshape(-1)[inside] - 0.5),
                     minlength=g)
    centroid = np.stack([cx, cy], -1) / np.maximum(counts, 1)[:, None] * omap.pixel_um
    # the dip: the mirror fit worse by 3 standard deviations of the images' noise (the
    # likelihood ratio against the grain's own pixel scatter, not its residual, which
    # holds the model's mismatch as well)
    resolved = np.zeros(g, bool) if setup.n_dip < 2 else \
        cost * (ratio - 1.0) > _DIP_RATIO * np.maximum(var_mean, 1e-30)
    # does the model explain the grain? its pixels' median reduced χ² against the stack's
    # noise (the grain's mean colours are too precise to judge the model by: a 0.5 %
    # mismatch is many of their standard errors)
    if omap.chi2_reduced is not None:
        px = omap.chi2_reduced.reshape(-1)
        chi2 = np.array([np.nanmedian(px[flat == k]) if np.any(flat == k) else np.nan
                         for k in range(g)])
    else:
        chi2 = np.full(g, np.nan)
    c_axis = tilt = az = trend = plunge = None
    if setup.mode == "axis":
        tilt, az = out["tilt_deg"], out["azimuth_deg"]
        c_axis = _lower_c_axis(tilt, az)
        trend, plunge = trend_plunge(c_axis)
        gamma = _retardation(prob["material"], prob["thickness_um"], tilt)
    else:
        gamma = out["retardation_nm"]
    return Grains(labels=labels, c_axis=c_axis, tilt_deg=tilt, azimuth_deg=az,
                  trend_deg=trend, plunge_deg=plunge, retardation_nm=gamma,
                  slow_axis_deg=out["slow_axis_deg"], uncertainty_deg=sigma,
                  dip_resolved=resolved, size_px=counts, centroid_um=centroid,
                  quality=np.sqrt(cost / n_obs), chi2_reduced=chi2,
                  believed=chi2 < BELIEVED_CHI2)


def _group_sums(group, values, g):
    """(G, K) sums of the rows of ``values`` (P, K) by ``group`` (P,) (a bincount a
    column: far faster than ``np.add.at``)."""
    return np.stack([np.bincount(group, values[:, k], minlength=g)
                     for k in range(values.shape[1])], -1)


def _grouped_median(target, valid, group, g):
    """(G, N, 3) the median colour of each group's pixels in each image (robust to the
    neighbours' pixels that a segmentation leaves at a grain's edge), over the pixels
    seen in that image."""
    order = np.argsort(group, kind="stable")
    bounds = np.searchsorted(group[order], np.arange(g + 1))
    out = np.zeros((g,) + target.shape[1:])
    for k in range(g):
        rows = order[bounds[k]:bounds[k + 1]]
        if rows.size == 0:
            continue
        t = np.where(valid[rows][..., None] > 0, target[rows], np.nan)
        with np.errstate(all="ignore"):
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # an image sees none
                m = np.nanmedian(t, axis=0)
        out[k] = np.where(np.isfinite(m), m, 0.0)
    return out


def _consensus(omap, flat, use, g, setup):
    """Starts (G, 2, 2) for each grain from its pixels' fits: the principal axis of their
    c-axes' orientation tensor and its dip mirror (material and thickness known), else the
    median retardation with the mean slow direction and the direction across it."""
    idx = flat[use]
    if setup.mode == "axis":
        c = omap.c_axis.reshape(-1, 3)[use]
        tensor = _group_sums(idx, (c[:, :, None] * c[:, None, :]).reshape(-1, 9), g)
        tensor = tensor.reshape(g, 3, 3) + 1e-12 * np.eye(3)
        _, vec = np.linalg.eigh(tensor)
        up = vec[:, :, -1] * np.where(vec[:, 2:3, -1] < 0, -1.0, 1.0)  # upward end
        t = np.arccos(np.clip(up[:, 2], -1, 1))
        a = np.arctan2(up[:, 1], up[:, 0])
        u = np.tan(t / 2)[:, None] * np.stack([np.cos(a), np.sin(a)], -1)
        return np.stack([u, -u], 1)
    gamma = omap.retardation_nm.reshape(-1)[use]
    slow = np.deg2rad(omap.slow_axis_deg.reshape(-1)[use])
    lg = np.zeros(g)
    for k in range(g):  # medians per grain (a sort each; grains are few)
        sel = gamma[idx == k]
        lg[k] = np.log(np.median(sel)) if sel.size else np.log(100.0)
    cs = np.bincount(idx, np.cos(2 * slow), minlength=g)
    sn = np.bincount(idx, np.sin(2 * slow), minlength=g)
    phi = np.arctan2(sn, cs) / 2
    return np.stack([np.stack([lg, phi], -1), np.stack([lg, phi + np.pi / 2], -1)], 1)
