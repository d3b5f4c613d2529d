"""Closed-form and search starts read off a conoscopic photograph: the aperture circle,
the polariser frame (the isogyres' directions) and the melatope (where they cross).

Pixel coordinates: ``x = column + 0.5``, ``y = row + 0.5`` (pixel centres), y downwards
as the image is stored; the fits turn them into the conoscopic frame (+y up).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["detect_aperture", "detect_cross", "detect_rim", "ring_centre"]


def _luminance(image):
    return np.asarray(image, float).mean(axis=-1)


def _box_blur(a, r=1):
    out = np.zeros_like(a)
    pad = np.pad(a, r, mode="edge")
    for i in range(2 * r + 1):
        for j in range(2 * r + 1):
            out += pad[i:i + a.shape[0], j:j + a.shape[1]]
    return out / (2 * r + 1) ** 2


def _fit_circle(x, y):
    """Algebraic (Kåsa) circle through points: centre and radius."""
    a = np.stack([x, y, np.ones_like(x)], axis=-1)
    b = x * x + y * y
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    cx, cy = sol[0] / 2, sol[1] / 2
    return cx, cy, float(np.sqrt(max(sol[2] + cx * cx + cy * cy, 0.0)))


def detect_aperture(image, mask=None, n_angles=360):
    """The lit aperture circle of a conoscopic figure: ``(cx, cy, radius)`` in pixels.

    The lit area is thresholded; from its centroid, rays at ``n_angles`` directions find
    the outermost lit pixel; rays that leave the frame while lit (a circle clipped by the
    frame) or end far inside (along a dark isogyre) are dropped, and a circle is fitted to
    the rest, twice, from the new centre.
    """
    lum = _box_blur(_luminance(image), 1)
    h, w = lum.shape
    valid = np.ones_like(lum, bool) if mask is None else np.asarray(mask) > 0
    hi = np.percentile(lum[valid], 99)
    lo = np.percentile(lum[valid], 5)
    lit = (lum > lo + 0.12 * (hi - lo)) & valid
    if lit.sum() < 20:
        raise ValueError("image: no lit aperture found (the image is dark everywhere)")
    rows, cols = np.nonzero(lit)
    cx, cy = cols.mean() + 0.5, rows.mean() + 0.5
    radius = np.sqrt(lit.sum() / np.pi)
    angles = np.linspace(0, 2 * np.pi, n_angles, endpoint=False)
    for _ in range(3):
        steps = np.arange(0.0, 2.0 * max(h, w), 0.5)
        xs = cx + np.cos(angles)[:, None] * steps
        ys = cy + np.sin(angles)[:, None] * steps
        inside = (xs >= 0) & (xs < w) & (ys >= 0) & (ys < h)
        ci = np.clip(xs.astype(int), 0, w - 1)
        ri = np.clip(ys.astype(int), 0, h - 1)
        on = lit[ri, ci] & inside
        last = np.where(on.any(axis=1), on.shape[1] - 1 - np.argmax(on[:, ::-1], axis=1), 0)
        # the ray must be back in the dark before it leaves the frame
        beyond = np.minimum(last + 4, on.shape[1] - 1)
        ok = on.any(axis=1) & inside[np.arange(n_angles), beyond]
        r_edge = steps[last] + 0.25
        if ok.sum() < 12:
            break
        med = np.median(r_edge[ok])
        ok &= np.abs(r_edge - med) < 0.15 * med + 2
        for _ in range(3):  # drop rays that end inside, along an isogyre
            ex = cx + np.cos(angles[ok]) * r_edge[ok]
            ey = cy + np.sin(angles[ok]) * r_edge[ok]
            ncx, ncy, nr = _fit_circle(ex, ey)
            dist = np.hypot(cx + np.cos(angles) * r_edge - ncx, cy + np.sin(angles) * r_edge - ncy)
            keep = ok & (np.abs(dist - nr) < max(1.5, 0.02 * nr))
            if keep.sum() < 12:
                break
            ok = keep
        cx, cy, radius = ncx, ncy, nr
    return float(cx), float(cy), float(radius)


def detect_cross(image, centre, radius, mask=None, polarizer_deg=None, step_deg=1.0):
    """The isogyre cross: ``(polarizer_deg, (u, v))``, the polariser's direction in
    degrees mod 90 in (−45°, 45°] and the melatope in units of the aperture radius (+y up).

    Near the melatope the isogyres are two dark lines along the polarisers. For each trial
    direction P the pupil's luminance is averaged along lines parallel to P and to P + 90°
    (bins one pixel wide); the darkest line of each family gives a score, and the best P
    the cross. Lines with few pixels (near the rim) are ignored, so the melatope found
    lies inside the aperture; the fit's global stage searches beyond it.
    """
    lum = _box_blur(_luminance(image), 1)
    h, w = lum.shape
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    u, v = (xx - centre[0]) / radius, (centre[1] - yy) / radius
    sel = np.hypot(u, v) < 0.95
    if mask is not None:
        sel &= np.asarray(mask) > 0
    pu, pv, pl = u[sel], v[sel], lum[sel] / max(lum[sel].mean(), 1e-12)
    n_bins = int(2 * radius) + 3
    angles = (np.arange(-45.0, 45.0, step_deg) if polarizer_deg is None
              else np.array([float(polarizer_deg)]))
    best = (np.inf, 0.0, 0.0, 0.0)
    for p in angles:
        t = np.deg2rad(p)
        c, s = np.cos(t), np.sin(t)
        line = []
        for coord in (-s * pu + c * pv, c * pu + s * pv):  # lines along P, along P + 90°
            idx = np.clip(((coord + 1) * radius).astype(int), 0, n_bins - 1)
            cnt = np.bincount(idx, minlength=n_bins)
            tot = np.bincount(idx, pl, minlength=n_bins)
            k = np.ones(3)
            cnt_s, tot_s = np.convolve(cnt, k, "same"), np.convolve(tot, k, "same")
            mean = np.where(cnt_s >= 0.4 * cnt_s.max(), tot_s / np.maximum(cnt_s, 1), np.inf)
            j = int(np.argmin(mean))
            line.append((mean[j], (j + 0.5) / radius - 1))
        score = line[0][0] + line[1][0]
        if score < best[0]:
            b, a = line[0][1], line[1][1]
            best = (score, p, c * a - s * b, s * a + c * b)
    return float(best[1]), (float(best[2]), float(best[3]))


RIMS = ("whole", "clipped", "none")


def _rim_points(lum, lit, valid):
    """Lit pixels beyond which the image stays dark all the way to the frame's edge,
    along the luminance's descent: candidate rim points ``(x, y)``. (Outside the aperture
    nothing is lit; an isogyre's dark band is lit again beyond it.)"""
    h, w = lum.shape
    pad = np.pad(lit, 1, mode="edge")
    edge = lit & valid & ~(pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:])
    gy, gx = np.gradient(lum)
    rows, cols = np.nonzero(edge)
    g = np.hypot(gx[rows, cols], gy[rows, cols])
    keep = g > 0
    rows, cols, g = rows[keep], cols[keep], g[keep]
    dx, dy = -gx[rows, cols] / g, -gy[rows, cols] / g
    ok = np.ones(rows.size, bool)
    steps = 0
    for step in np.arange(2.0, 1.5 * max(h, w)):
        x = cols + 0.5 + dx * step
        y = rows + 0.5 + dy * step
        inside = (x >= 0) & (x < w) & (y >= 0) & (y < h)
        if not (inside & ok).any():
            break
        xi = np.clip(x.astype(int), 0, w - 1)
        yi = np.clip(y.astype(int), 0, h - 1)
        ok &= ~inside | (~lit[yi, xi] & valid[yi, xi])
        steps += 1
    # at least 2 px of dark in the frame beyond the edge
    x2, y2 = cols + 0.5 + dx * 3, rows + 0.5 + dy * 3
    ok &= (x2 >= 0) & (x2 < w) & (y2 >= 0) & (y2 < h)
    return cols[ok] + 0.5, rows[ok] + 0.5


def _edge_points(lum, lo, hi, valid):
    """The aperture's edge, where the isogyres reach it: the sharpest luminance steps whose
    dark side sits at the noise floor (below 5 % of the range) and whose lit side is lit,
    thinned to their maxima along the gradient: points ``(x, y)``. The rim is a step blurred
    by the optics only, the isogyres' and rings' flanks are many pixels wide, so the
    rim's gradient is the steepest in the image."""
    h, w = lum.shape
    gy, gx = np.gradient(lum)
    g = np.hypot(gx, gy)
    strong = valid & (g > 0.35 * np.percentile(g[valid], 99.5))
    rows, cols = np.nonzero(strong)
    gr = g[rows, cols]
    ux, uy = gx[rows, cols] / gr, gy[rows, cols] / gr   # towards the lit side

    def at(step):
        x = np.clip((cols + 0.5 + ux * step).astype(int), 0, w - 1)
        y = np.clip((rows + 0.5 + uy * step).astype(int), 0, h - 1)
        return x, y

    keep = np.ones(rows.size, bool)
    for step in (-1.0, 1.0):   # a maximum along the gradient
        x, y = at(step)
        keep &= g[y, x] <= gr
    x, y = at(-3.0)
    keep &= lum[y, x] < lo + 0.05 * (hi - lo)
    x, y = at(3.0)
    keep &= lum[y, x] > lo + 0.12 * (hi - lo)
    return cols[keep] + 0.5, rows[keep] + 0.5


def _conic(px, py):
    """Rows (N, 6) of the conic's design ``x², xy, y², x, y, 1``."""
    return np.stack([px * px, px * py, py * py, px, py, np.ones_like(px)], axis=-1)


def _ellipse_params(c):
    """Centre, semi-axes and angle of the conic ``c`` (6,), or None if not an ellipse."""
    a, b, cc, d, e, f = c
    if not b * b - 4 * a * cc < 0:
        return None
    m = np.array([[2 * a, b], [b, 2 * cc]])
    try:
        x0, y0 = np.linalg.solve(m, [-d, -e])
    except np.linalg.LinAlgError:
        return None
    f0 = a * x0 * x0 + b * x0 * y0 + cc * y0 * y0 + d * x0 + e * y0 + f
    vals, vecs = np.linalg.eigh(np.array([[a, b / 2], [b / 2, cc]]))
    if not (np.all(-f0 / vals > 0)):
        return None
    axes = np.sqrt(-f0 / vals)
    angle = math.atan2(vecs[1, 0], vecs[0, 0])
    return float(x0), float(y0), float(axes[0]), float(axes[1]), float(angle)


def _ransac_ellipse(px, py, rng, tol, trials=500):
    """An ellipse through most of the points ``(px, py)``: random 5-point conics (their
    null space), scored by the Sampson distance (the algebraic error over its gradient,
    a first-order geometric distance) within ``tol``; refitted on the best set's inliers.
    ``(cx, cy, a, b, angle)`` or None."""
    n = px.size
    if n < 12:
        return None
    # centred and scaled coordinates keep the conic's design well conditioned
    mx, my = px.mean(), py.mean()
    sc = max(np.std(px), np.std(py), 1e-9)
    x, y = (px - mx) / sc, (py - my) / sc
    d = _conic(x, y)
    best_in = None
    for _ in range(trials):
        idx = rng.choice(n, 5, replace=False)
        c = np.linalg.svd(d[idx])[2][-1]
        f = d @ c
        gx = 2 * c[0] * x + c[1] * y + c[3]
        gy = c[1] * x + 2 * c[2] * y + c[4]
        dist = np.abs(f) / np.maximum(np.hypot(gx, gy), 1e-12) * sc
        inl = dist < tol
        if best_in is None or inl.sum() > best_in.sum():
            if _ellipse_params(c) is not None:
                best_in = inl
    if best_in is None or best_in.sum() < 12:
        return None
    c = np.linalg.svd(d[best_in])[2][-1]
    e = _ellipse_params(c)
    if e is None:
        return None
    x0, y0, a, b, t = e
    return x0 * sc + mx, y0 * sc + my, a * sc, b * sc, t


def _ransac_circle(px, py, rng, tol, trials=300):
    """A circle through most of the points: ``(cx, cy, r, r, 0, x_in, y_in)`` (as an
    ellipse, with its inliers) or None."""
    n = px.size
    if n < 12:
        return None
    best = None
    for _ in range(trials):
        idx = rng.choice(n, 3, replace=False)
        cx, cy, r = _fit_circle(px[idx], py[idx])
        if not np.isfinite(r) or r <= 0:
            continue
        inl = np.abs(np.hypot(px - cx, py - cy) - r) < tol
        if best is None or inl.sum() > best.sum():
            best = inl
    if best is None or best.sum() < 12:
        return None
    cx, cy, r = _fit_circle(px[best], py[best])
    inl = np.abs(np.hypot(px - cx, py - cy) - r) < tol
    return cx, cy, r, r, 0.0, px[inl], py[inl]


def _axis_ellipse(px, py, start, tol, start_tol, rounds=5):
    """An axis-aligned ellipse ``A x² + C y² + D x + E y + F = 0`` fitted by least squares
    to the points near it, from ``start`` (an ellipse tuple), the inliers taken again each
    round within a tolerance that narrows from ``start_tol`` to ``tol``:
    ``(cx, cy, a, b, 0)`` or None."""
    cx, cy, a, b = start[:4]
    for t in np.geomspace(start_tol, tol, rounds):
        rho = np.hypot((px - cx) / a, (py - cy) / b)
        inl = np.abs(rho - 1) * math.sqrt(a * b) < t
        if inl.sum() < 8:
            return None
        x, y = px[inl], py[inl]
        m = np.stack([x * x, y * y, x, y, np.ones_like(x)], axis=-1)
        c = np.linalg.svd(m, full_matrices=False)[2][-1]
        A, C, D, E, F = c if c[0] > 0 else -c
        if not (A > 0 and C > 0):
            return None
        cx, cy = -D / (2 * A), -E / (2 * C)
        k = D * D / (4 * A) + E * E / (4 * C) - F
        if not k > 0:
            return None
        a, b = math.sqrt(k / A), math.sqrt(k / C)
    return cx, cy, a, b, 0.0


def detect_rim(image, mask=None, seed=0):
    """Whether the aperture's rim is in view, and where: ``(kind, (cx, cy, radius))`` with
    ``kind`` ``"whole"`` (the rim inside the frame), ``"clipped"`` (cut by the frame) or
    ``"none"`` (no rim in view: the lit field fills the frame), the circle then None;
    ``radius`` is the geometric mean of the rim ellipse's semi-axes.

    Rim points are first the sharpest steps whose dark side sits at the noise floor
    (`_edge_points`), then, if those give no rim, lit pixels beyond which the image stays
    dark out to the frame's edge (`_rim_points`). A circle is found among them by RANSAC,
    then an axis-aligned ellipse (`_axis_ellipse`, well posed on a short arc) or a general
    one (`_ransac_ellipse`; axis ratio below 1.5). The first candidate is believed whose
    arc in view spans at least 30° (edge points) or 60° (the others), with a dark band
    beyond it (≥ 75 % of the pixels from 1.06 to 1.2 radii below the lit threshold, in the
    brightest channel) and a mostly lit band inside (≥ 40 % from 0.8 to 0.95 radii: the
    isogyres darken the rest).
    """
    # the brightest channel: a deep blue or red ring is lit, outside the aperture none is
    lum = _box_blur(np.asarray(image, float).max(axis=-1), 1)
    h, w = lum.shape
    valid = np.ones_like(lum, bool) if mask is None else np.asarray(mask) > 0
    hi = np.percentile(lum[valid], 99)
    lo = np.percentile(lum[valid], 5)
    if not hi > lo:
        raise ValueError("image: no lit aperture found (the image is uniform)")
    lit = lum > lo + 0.12 * (hi - lo)
    if (lit & valid).sum() < 20:
        raise ValueError("image: no lit aperture found (the image is dark everywhere)")
    rng = np.random.default_rng(seed)
    # the sharp edge's points are the rim's own: an arc of 30° of them is believed; the
    # descent test's need 60°
    for points, sectors in ((_edge_points(lum, lo, hi, valid), 3),
                            (_rim_points(lum, lit, valid), 6)):
        found = _rim_from(points, lum, lit, valid, rng, sectors)
        if found[0] != "none":
            return found
    return "none", None


def _rim_from(points, lum, lit, valid, rng, min_sectors):
    """`detect_rim`'s answer from candidate rim points (or ``("none", None)``)."""
    h, w = lum.shape
    px, py = points
    if px.size < 12:
        return "none", None
    # a circle first (three points pin it, so an arc is enough), tolerant of a resized
    # photograph's ellipse; an ellipse where the rim's inliers allow one
    ellipse = _ransac_circle(px, py, rng, tol=1.0 + 0.025 * max(h, w))
    if ellipse is None:
        return "none", None
    # the axis-aligned ellipse of a resized photograph (4 parameters: well posed on a short
    # arc), else a general one, else the circle: the first that the bands confirm
    e3 = _axis_ellipse(px, py, ellipse, tol=1.0 + 0.01 * max(h, w),
                       start_tol=1.0 + 0.025 * max(h, w))
    e2 = _ransac_ellipse(ellipse[5], ellipse[6], rng, tol=1.0 + 0.005 * max(h, w))
    candidates = [e[:5] for e, most in ((e3, 0.3), (e2, 0.2))
                  if e is not None and abs(math.log(math.sqrt(e[2] * e[3]) / ellipse[2])) < most]
    for e in candidates + [ellipse[:5]]:
        found = _confirmed(e, lit, valid, min_sectors)
        if found[0] != "none":
            return found
    return "none", None


def _confirmed(ellipse, lit, valid, min_sectors):
    """`detect_rim`'s answer for one candidate ellipse, checked by the bands beside it."""
    h, w = lit.shape
    ex, ey, ea, eb, et = ellipse
    if not (4 < min(ea, eb) and max(ea, eb) < 1.5 * min(ea, eb) and max(ea, eb) < 5 * max(h, w)):
        return "none", None
    # the bands' check, in the ellipse's own radius
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    c, s_ = np.cos(et), np.sin(et)
    du, dv = (xx - ex) * c + (yy - ey) * s_, -(xx - ex) * s_ + (yy - ey) * c
    rho = np.hypot(du / ea, dv / eb)
    ang = np.arctan2(dv / eb, du / ea)
    outer = valid & (rho > 1.06) & (rho < 1.2)
    inner = valid & (rho > 0.8) & (rho < 0.95)
    if outer.sum() < 12 or inner.sum() < 12:
        return "none", None
    sectors = np.unique(((ang[outer] + np.pi) / (np.pi / 18)).astype(int))
    dark_beyond = 1.0 - lit[outer].mean()
    lit_inside = lit[inner].mean()
    if sectors.size < min_sectors or dark_beyond < 0.75 or lit_inside < 0.4:
        return "none", None
    # the ellipse's extent along x and y
    half_x = np.hypot(ea * c, eb * s_)
    half_y = np.hypot(ea * s_, eb * c)
    cx, cy, r = ex, ey, float(np.sqrt(ea * eb))
    inside = (cx - half_x >= -1 and cy - half_y >= -1 and cx + half_x <= w + 1
              and cy + half_y <= h + 1)
    return ("whole" if inside else "clipped"), (float(cx), float(cy), r)


def ring_centre(image, mask=None, start=None, iterations=6):
    """The centre of the isochromes: the point the colour gradients point at, ``(x, y)`` in
    pixels (it may lie outside the frame).

    Between crossed polars a uniaxial figure's spectrum is ``sin²2φ · sin²(πΓ/λ)``: the
    isogyres scale every wavelength alike, so the chromaticity (r, g) = (R, G)/(R + G + B)
    depends on the retardation alone, and its gradients are normal to the isochromes,
    which ring the melatope. The point is the weighted least-squares intersection of the
    gradient lines (a radial-symmetry centre), refined by reweighting: lines far from the
    current centre count less (Cauchy weights at 10 % of the frame), and so do lines
    through far pixels (their direction says less about the centre's position).
    """
    rgb = np.stack([_box_blur(np.asarray(image, float)[..., c], 1) for c in range(3)], -1)
    s = rgb.sum(-1)
    h, w = s.shape
    valid = np.ones((h, w), bool) if mask is None else np.asarray(mask) > 0
    bright = s > 0.1 * np.percentile(s[valid], 95)
    chroma = rgb[..., :2] / np.maximum(s, 1e-9)[..., None]
    gy, gx = np.gradient(chroma, axis=(0, 1))
    t_xx = (gx * gx).sum(-1)
    t_yy = (gy * gy).sum(-1)
    t_xy = (gx * gy).sum(-1)
    mag = t_xx + t_yy
    sel = valid & bright & (mag > np.percentile(mag[valid & bright], 50)) if (
        valid & bright).sum() > 20 else valid
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    px, py = xx[sel], yy[sel]
    # the line through p along the gradient: (c − p) ⟂ the isochrome's tangent; its
    # normal-projector is (|g|² I − g gᵀ) / |g|² summed over the two channels
    a11, a22, a12 = (mag - t_xx)[sel], (mag - t_yy)[sel], -t_xy[sel]
    b = s[sel]
    c = np.array(start if start is not None else (w / 2, h / 2), float)
    scale = 0.1 * max(h, w)
    for _ in range(iterations):
        dx, dy = c[0] - px, c[1] - py
        dist2 = (a11 * dx * dx + 2 * a12 * dx * dy + a22 * dy * dy) / np.maximum(
            mag[sel], 1e-30)
        wgt = b / (1 + dist2 / scale**2) / np.maximum(np.hypot(dx, dy), 0.05 * scale)
        m = np.array([[np.sum(wgt * a11), np.sum(wgt * a12)],
                      [np.sum(wgt * a12), np.sum(wgt * a22)]])
        rhs = np.array([np.sum(wgt * (a11 * px + a12 * py)),
                        np.sum(wgt * (a12 * px + a22 * py))])
        try:
            c = np.linalg.solve(m + 1e-12 * np.trace(m) * np.eye(2), rhs)
        except np.linalg.LinAlgError:
            break
    return float(c[0]), float(c[1])
