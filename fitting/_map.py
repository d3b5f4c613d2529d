"""`fit_orthoscopic_map`: the c-axis of every pixel (and, after `OrientationMap.segment`,
of every grain) of a thin section from a stack of orthoscopic images.

The stack holds one section at several settings: stage angles (the specimen turned, so
the images are registered back to the stage-0 frame here), polariser angles (the crossed
polars turned together, the stage fixed: the fabric analyser's way, images already
registered), the first-order red plate in or out, and oblique parallel beams
(`tsjax.Microscope`'s ``illumination``), which tell which way a c-axis dips.

Method, per pixel (vectorised, chunked on the host, sharded over every JAX device):

1. the extinction direction mod 90° in closed form, from the 4θ harmonic of the crossed
   normal-incidence images (I ∝ sin² 2(φ + θ − P)), and the colour at 45° to the polars;
2. the order: that colour against the colour curve of the crystal (tsjax physics at 45°)
   over every tilt (material known) or retardation (unknown), the two best minima kept;
3. the slow/fast and dip choices (φ or φ + 90°, the axis dipping one way or the other)
   and the order, by the whole stack's residual, with the exact tsjax physics (Fresnel
   faces, the plate, oblique beams) — only the choices that the stack can tell apart;
4. damped Gauss–Newton steps on the whole stack with that physics, then the Jacobian for
   the standard errors (the delta method; optimistic where pixels are correlated).

The camera's per-channel gains are common to the stack and solved in closed form, first
on a sample of pixels. Grains (`OrientationMap.segment`): a watershed of the
misorientation between neighbouring pixels (scikit-image), then each grain's mean colours
refined with the same physics and more steps.
"""

from __future__ import annotations

import csv
import functools
import math
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

import tsjax

from ._common import as_fit_accessory, as_material, as_target, per_image, rgb_weights, tabulated

__all__ = ["fit_orthoscopic_map", "OrientationMap", "Grains"]

_NOMINAL_UM = 30.0   # the generic crystal's thickness when the material is unknown
_GENERIC_N = 1.55
_REFERENCE_NM = 550.0
_CLIP = 1e-3         # the soft clip of the model's colours at 0 (as fitting's camera)


# ------------------------------------------------------------------------------------------
# Input


def _as_stack(images):
    """(N, H, W, 3) linear RGB as float64 numpy: float arrays are linear RGB in [0, 1];
    integer arrays and paths are sRGB-encoded files (`fitting.load_image`)."""
    if isinstance(images, (np.ndarray, jax.Array)) and np.ndim(images) == 4:
        images = list(np.asarray(images))
    if isinstance(images, str) or not isinstance(images, (list, tuple)) or not images:
        if isinstance(images, str):
            from ._image import load_stack
            return np.asarray(load_stack(images), float)
        raise ValueError("images must be an (N, H, W, 3) stack or a non-empty list of images")
    out = [as_target(img, f"images[{i}]", allow_constant=True) for i, img in enumerate(images)]
    shapes = {a.shape for a in out}
    if len(shapes) > 1:
        raise ValueError(f"images must all have one shape, got {sorted(shapes)}")
    return np.stack(out).astype(float)


def _register(stack, stage_deg):
    """Each image resampled (bilinear) into the stage-0 frame: the image at stage θ shows
    the specimen turned by θ about the field's centre (counter-clockwise, +y up), as
    `tsjax.Microscope` renders it. Returns the stack and its validity (N, H, W): pixels
    whose source lies outside an image are invalid there."""
    n, h, w, _ = stack.shape
    rows, cols = np.mgrid[0:h, 0:w].astype(float)
    x, y = cols + 0.5 - w / 2, h / 2 - rows - 0.5  # from the centre, pixel units, y up
    out = np.empty_like(stack)
    valid = np.empty((n, h, w), bool)
    for i, theta in enumerate(np.deg2rad(stage_deg)):
        c, s = np.cos(theta), np.sin(theta)
        xs, ys = c * x - s * y, s * x + c * y  # where the stage-0 point is seen
        cc, rr = xs + w / 2 - 0.5, h / 2 - ys - 0.5
        ok = (cc >= 0) & (cc <= w - 1) & (rr >= 0) & (rr <= h - 1)
        c0 = np.clip(np.floor(cc).astype(int), 0, max(w - 2, 0))
        r0 = np.clip(np.floor(rr).astype(int), 0, max(h - 2, 0))
        fc, fr = np.clip(cc - c0, 0, 1)[..., None], np.clip(rr - r0, 0, 1)[..., None]
        c1, r1 = np.minimum(c0 + 1, w - 1), np.minimum(r0 + 1, h - 1)
        img = stack[i]
        out[i] = ((1 - fr) * ((1 - fc) * img[r0, c0] + fc * img[r0, c1])
                  + fr * ((1 - fc) * img[r1, c0] + fc * img[r1, c1]))
        valid[i] = ok
    return out, valid


# ------------------------------------------------------------------------------------------
# The physics of one target (a pixel or a grain's mean colours)


@dataclass(frozen=True)
class _Setup:
    """Static description of a stack: hashable, it keys the compiled programs."""

    mode: str                 # "axis" (material and thickness), "thickness", "generic"
    normal: tuple             # indices of the normal-incidence images
    oblique: tuple            # indices of the oblique-beam images
    crossed: tuple            # normal incidence, no plate: the harmonic's images
    n_images: int
    n_orders: int
    n_az: int
    n_dip: int
    steps: int


def _crystal(u, data, mode):
    """(material, thickness µm, tilt°, azimuth°) of the parameters ``u`` (2,).

    axis: u = tan(t/2)(cos φ, sin φ), the stereographic c-axis (smooth through the
    normal; |u| > 1 is the same line dipping the other way); otherwise u = (ln Γ, φ)."""
    if mode == "axis":
        r2 = u[0] * u[0] + u[1] * u[1]
        safe = r2 > 1e-20
        r = jnp.sqrt(jnp.where(safe, r2, 1.0))
        tilt = jnp.where(safe, 2 * jnp.arctan(r), 0.0)
        az = jnp.arctan2(jnp.where(safe, u[1], 0.0), jnp.where(safe, u[0], 1.0))
        return data["material"], data["thickness_um"], jnp.rad2deg(tilt), jnp.rad2deg(az)
    gamma = jnp.exp(u[0])
    slow = jnp.rad2deg(u[1])
    if mode == "thickness":
        m = data["material"]
        dn = m.n_e(_REFERENCE_NM) - m.n_o(_REFERENCE_NM)
        d = gamma / (1e3 * jnp.abs(dn))
        return m, d, 90.0, slow + jnp.where(dn > 0, 0.0, 90.0)
    dn = gamma / (1e3 * _NOMINAL_UM)
    tab = data["table_nm"]
    m = tsjax.UniaxialMaterial(
        n_o=data["generic_n_o"],
        n_e=type(data["generic_n_o"])(tab, _GENERIC_N + dn * data["relative_dispersion"]))
    return m, _NOMINAL_UM, 90.0, slow


def _images(u, data, setup: _Setup, which):
    """Model linear RGB (n, 3) of the images ``which`` (``"normal"`` or ``"oblique"``)."""
    material, d, tilt, az = _crystal(u, data, setup.mode)
    idx = setup.normal if which == "normal" else setup.oblique
    if not idx:
        return jnp.zeros((0, 3))
    sel = np.asarray(idx)
    plate = data["plate"]

    def one(stage, pol, has_plate, k):
        acc = None if plate is None else tsjax.RetarderPlate(
            plate.retardation_550_nm * has_plate, plate.slow_axis_deg, plate.dispersion)
        kwargs = {} if which == "normal" else {"illumination": k}
        scope = tsjax.Microscope(
            tsjax.Plate(material, d, tilt, az), stage_deg=stage, polarizer_deg=pol,
            analyzer_deg=pol + data["analyzer_offset_deg"], accessory=acc,
            mounting=data["mounting"], **kwargs)
        return tsjax.wave_transmittance(scope, data["lam"]) @ data["rgb_weights"]

    return jax.vmap(one)(data["stage_deg"][sel], data["polarizer_deg"][sel],
                         data["has_plate"][sel], data["illumination"][sel])


def _model(u, data, setup: _Setup):
    """(N, 3) model colours of the whole stack, in image order, softly clipped at 0."""
    parts = [_images(u, data, setup, "normal"), _images(u, data, setup, "oblique")]
    order = np.argsort(np.asarray(setup.normal + setup.oblique))
    x = jnp.concatenate(parts)[order]
    return 0.5 * (x + jnp.sqrt(x * x + _CLIP**2))


def _residual(u, target, weight, gains, data, setup):
    r = (_model(u, data, setup) * gains[None, :] - target) * jnp.sqrt(weight)[:, None]
    return r.reshape(-1)


_FD_STEP = 1e-3  # in the parameters: tan(t/2) (0.1° of tilt) or ln Γ and radians


def _gauss_newton(u, target, weight, gains, data, setup, steps):
    """``steps`` damped Gauss–Newton (Levenberg) steps, each kept only if it lowers the
    cost: ``(u, cost, JᵀJ)``, the normal matrix from the last linearisation (at the result
    when the last step was refused; else one step before it, which is what the standard
    errors need to first order)."""
    res = functools.partial(_residual, target=target, weight=weight, gains=gains, data=data,
                            setup=setup)

    def lin(u):
        # central differences: through the oblique Fresnel solution jacfwd costs 11
        # evaluations of the model, central differences 4 (O(h²) ≈ 1e-6 relative; the
        # residual is exact, so the optimum is not moved, only the path to it)
        e = _FD_STEP * jnp.eye(2, dtype=u.dtype)
        rs = jax.vmap(res)(jnp.concatenate([u[None] + e, u[None] - e, u[None]]))
        return ((rs[:2] - rs[2:4]) / (2 * _FD_STEP)).T, rs[4]

    def step(carry, _):
        u, lam, cost, _ = carry
        jac, r = lin(u)
        a = jac.T @ jac
        g = jac.T @ r
        damp = a + lam * (jnp.diag(jnp.diag(a)) + 1e-9 * jnp.eye(2))
        du = -jnp.linalg.solve(damp, g)
        r_new = res(u + du)
        c_new = jnp.sum(r_new * r_new)
        better = c_new < jnp.sum(r * r)
        return (jnp.where(better, u + du, u), jnp.where(better, lam * 0.3, lam * 10.0),
                jnp.where(better, c_new, jnp.sum(r * r)), a), None

    if steps == 0:
        jac, r = lin(u)
        return u, jnp.sum(r * r), jac.T @ jac
    init = (u, jnp.asarray(1e-3, u.dtype), jnp.asarray(0.0, u.dtype), jnp.zeros((2, 2), u.dtype))
    (u, _, cost, ata), _ = jax.lax.scan(step, init, None, length=steps)
    return u, cost, ata


def _mirror(u, setup):
    """The same extinction, retardation and tilt with the c-axis dipping the other way."""
    return -u if setup.mode == "axis" else u


def _harmonic(target, weight, data, setup):
    """The extinction direction mod 90° (radians, in the stage-0 frame) and the colour at
    45° (3,) from the crossed normal-incidence images: I_c = K_c sin² 2(φ + θ − P)."""
    sel = np.asarray(setup.crossed)
    alpha = jnp.deg2rad(data["stage_deg"][sel] - data["polarizer_deg"][sel])
    t, w = target[sel], weight[sel]
    lum = t.sum(-1)
    a = jnp.stack([jnp.ones_like(alpha), jnp.cos(4 * alpha), jnp.sin(4 * alpha)], -1)
    aw = a * w[:, None]
    coef = jnp.linalg.solve(aw.T @ a + 1e-12 * jnp.eye(3), aw.T @ lum)
    phi = jnp.arctan2(coef[2], -coef[1]) / 4  # sin²2x = (1 − cos 4x)/2, x = φ + α
    s = jnp.sin(2 * (phi + alpha)) ** 2
    k = (s * w) @ t / jnp.maximum((s * s * w).sum(), 1e-12)
    return jnp.mod(phi, jnp.pi / 2), k


def _best_two(cost, gap):
    """Indices of the best minimum of ``cost`` (G,) and of the best one at least ``gap``
    grid steps away from it."""
    i1 = jnp.argmin(cost)
    far = jnp.abs(jnp.arange(cost.shape[0]) - i1) >= gap
    i2 = jnp.argmin(jnp.where(far, cost, jnp.inf))
    return jnp.stack([i1, i2])


def _params_of(grid_value, phi, dip, setup):
    """Parameters u from a curve value (tilt rad or ln Γ), an azimuth (rad) and a dip."""
    if setup.mode == "axis":
        r = jnp.tan(grid_value / 2)
        a = phi + jnp.where(dip > 0, 0.0, jnp.pi)
        return jnp.stack([r * jnp.cos(a), r * jnp.sin(a)])
    return jnp.stack([grid_value, phi])


def _fit_one(target, weight, extra, gains, data, setup: _Setup, refine_alternative):
    """The whole per-target pipeline: ``(u, cost, JᵀJ, alternative cost ratio)``.

    The order from the colour curve (two candidates, scored on the normal-incidence
    images), then the slow/fast and dip choices scored on the whole stack, with the
    ``extra`` starts (E, 2) (a grain's pixels' consensus), then Gauss–Newton. The
    alternative is the fit's dip mirror refined alike (``refine_alternative``; else with
    half the steps): their cost ratio is the dip's evidence."""
    phi0, k = _harmonic(target, weight, data, setup)
    curve, values = data["curve"], data["curve_values"]  # (G, 3) at 45°, (G,)
    cost = jnp.sum((curve * gains[None, :] - k[None, :]) ** 2, axis=-1)
    orders = _best_two(cost, data["curve_gap"])[: setup.n_orders]
    res = lambda u: _residual(u, target, weight, gains, data, setup)
    score = lambda u: jnp.sum(res(u) ** 2)
    if setup.n_orders > 1:  # the order by the normal-incidence images (cheap physics)
        sel = np.asarray(setup.normal)

        def normal_cost(u):
            x = _images(u, data, setup, "normal")
            x = 0.5 * (x + jnp.sqrt(x * x + _CLIP**2))
            return jnp.sum(weight[sel][:, None] * (x * gains[None, :] - target[sel]) ** 2)

        order_costs = jnp.stack([
            normal_cost(_params_of(values[o], phi0 + j * jnp.pi / 2, jnp.asarray(1.0), setup))
            for o in orders for j in range(setup.n_az)]).reshape(setup.n_orders, setup.n_az)
        best_order = orders[jnp.argmin(jnp.min(order_costs, axis=1))]
    else:
        best_order = orders[0]
    # the c-axis (or slow direction) lies along the extinction direction φ0 or φ0 + 90°
    cands = jnp.stack([_params_of(values[best_order], phi0 + j * jnp.pi / 2,
                                  jnp.asarray(dip), setup)
                       for j in range(setup.n_az) for dip in (1.0, -1.0)[: setup.n_dip]])
    cands = jnp.concatenate([cands, extra.astype(cands.dtype)])
    costs = jax.vmap(score)(cands) if cands.shape[0] > 1 else jnp.zeros(1)
    u, c, ata = _gauss_newton(cands[jnp.argmin(costs)], target, weight, gains, data, setup,
                              setup.steps)
    if setup.n_dip > 1:  # the same fit dipping the other way, refined: the dip's evidence
        alt_steps = setup.steps if refine_alternative else max(1, setup.steps // 2)
        u_alt, c_alt, ata_alt = _gauss_newton(_mirror(u, setup), target, weight, gains,
                                              data, setup, alt_steps)
        swap = c_alt < c
        u, c, c_alt, ata = (jnp.where(swap, u_alt, u), jnp.where(swap, c_alt, c),
                            jnp.where(swap, c, c_alt), jnp.where(swap, ata_alt, ata))
    else:
        c_alt = jnp.asarray(jnp.inf, c.dtype)
    return u, c, ata, c_alt / jnp.maximum(c, 1e-30)


@functools.cache
def _compiled(setup: _Setup, refine_alternative: bool):
    def batch(target, weight, extra, gains, data):
        return jax.vmap(_fit_one, in_axes=(0, 0, 0, None, None, None, None))(
            target, weight, extra, gains, data, setup, refine_alternative)
    return jax.jit(batch)


def _run_tiled(setup, target, weight, gains, data, tile, devices, progress=False,
               refine_alternative=False, extra=None):
    """`_fit_one` over (P, N, 3) targets, in host tiles of ``tile`` pixels per device,
    each tile sharded over ``devices``: memory is bounded by the tile, whatever P."""
    n_dev = len(devices)
    fn = _compiled(setup, refine_alternative)
    mesh = Mesh(np.asarray(devices), ("p",))
    shard = NamedSharding(mesh, PartitionSpec("p"))
    repl = NamedSharding(mesh, PartitionSpec())
    data_r = jax.device_put(data, repl)
    gains_r = jax.device_put(gains, repl)
    p = target.shape[0]
    if extra is None:
        extra = np.zeros((p, 0, 2))
    # batches of a power of two of pixels (at least 256 a device, at most the tile): a
    # few compiled programs serve every map size
    block = n_dev * min(tile, max(256, 1 << (max(math.ceil(p / n_dev), 1) - 1).bit_length()))
    outs = []
    dtype = jnp.result_type(float)
    starts = range(0, p, block)
    if progress:
        from tqdm import tqdm
        starts = tqdm(starts, desc="fit_orthoscopic_map", unit="tile")
    for s in starts:
        t, w, e = target[s:s + block], weight[s:s + block], extra[s:s + block]
        pad = block - t.shape[0]
        if pad:
            t, w, e = (np.concatenate([a, np.zeros((pad,) + a.shape[1:])]) for a in (t, w, e))
        out = fn(*(jax.device_put(jnp.asarray(a, dtype), shard) for a in (t, w, e)),
                 gains_r, data_r)
        outs.append([np.asarray(o)[: len(t) - pad] for o in out])
    return [np.concatenate([o[k] for o in outs]) for k in range(4)]


# ------------------------------------------------------------------------------------------
# Results


def _lower_c_axis(tilt_deg, az_deg):
    """The c-axis line as a lower-hemisphere unit vector (x right, y up, z to the
    observer): the end of the axis (sin t cos φ, sin t sin φ, cos t) that points down."""
    t, a = np.deg2rad(tilt_deg), np.deg2rad(az_deg)
    c = np.stack([np.sin(t) * np.cos(a), np.sin(t) * np.sin(a), np.cos(t)], -1)
    return np.where(c[..., 2:3] > 0, -c, c)


def _derived(u, mode, material):
    """API values from parameters u (..., 2): a dict of arrays."""
    if mode == "axis":
        r = np.hypot(u[..., 0], u[..., 1])
        tilt = np.rad2deg(2 * np.arctan(r))
        az = np.rad2deg(np.arctan2(u[..., 1], u[..., 0]))
        # |u| > 1 is the same line as tilt 180 − t, azimuth + 180
        flip = tilt > 90
        tilt = np.where(flip, 180 - tilt, tilt)
        az = np.mod(np.where(flip, az + 180, az), 360.0)
        n_o, n_e = float(material.n_o(_REFERENCE_NM)), float(material.n_e(_REFERENCE_NM))
        return dict(tilt_deg=tilt, azimuth_deg=az, slow_axis_deg=np.mod(
            az + (0.0 if n_e > n_o else 90.0), 180.0))
    gamma = np.exp(u[..., 0])
    slow = np.mod(np.rad2deg(u[..., 1]), 180.0)
    out = dict(retardation_nm=gamma, slow_axis_deg=slow)
    if mode == "thickness":
        dn = float(material.birefringence(_REFERENCE_NM))
        out["azimuth_deg"] = np.mod(slow + (0.0 if dn > 0 else 90.0), 180.0)
    return out


def _axis_sigma_deg(u, ata, cost, dof):
    """The angular standard error (degrees) of the c-axis (or slow direction) from the
    Gauss–Newton normal matrix: s² (JᵀJ)⁻¹ propagated to the unit vector."""
    s2 = cost / max(dof, 1)
    det = ata[..., 0, 0] * ata[..., 1, 1] - ata[..., 0, 1] ** 2
    det = np.where(np.abs(det) > 1e-30, det, np.inf)
    cov = np.stack([np.stack([ata[..., 1, 1], -ata[..., 0, 1]], -1),
                    np.stack([-ata[..., 1, 0], ata[..., 0, 0]], -1)], -2) / det[..., None, None]
    cov = cov * s2[..., None, None]
    if u is None:  # (ln Γ, φ): the angle is the second parameter
        return np.rad2deg(np.sqrt(np.maximum(cov[..., 1, 1], 0)))
    # c = (2u, 1 − |u|²)/(1 + |u|²): |dc| = 2|du|/(1 + |u|²), isotropic
    scale = 2.0 / (1.0 + np.sum(u * u, -1))
    return np.rad2deg(scale * np.sqrt(np.maximum(cov[..., 0, 0] + cov[..., 1, 1], 0)))


@dataclass(frozen=True, eq=False)
class Grains:
    """The grains of an `OrientationMap` (`OrientationMap.segment`), each fitted from its
    mean colours.

    Attributes (G grains; a grain is labelled 0 … G − 1):
        labels: (H, W) grain of each pixel, −1 outside the mask.
        c_axis: (G, 3) lower-hemisphere unit c-axes in the stage-0 frame (x right, y up,
            z to the observer); None when the material or thickness is unknown.
        tilt_deg, azimuth_deg: (G,) the c-axis' angle to the section normal and its
            azimuth (counter-clockwise from +x) in degrees, of the upward end.
        trend_deg, plunge_deg: (G,) of the lower end: trend clockwise from image up (+y),
            plunge below the section plane (stereonet convention).
        retardation_nm, slow_axis_deg: (G,).
        uncertainty_deg: (G,) angular standard error of the c-axis (or slow direction).
        dip_resolved: (G,) whether the stack told which way the axis dips.
        size_px: (G,) pixels; centroid_um: (G, 2) x, y of each grain's centre in µm.
        quality: (G,) RMS residual of the grain's mean colours (linear RGB).
    """

    labels: np.ndarray
    c_axis: np.ndarray | None
    tilt_deg: np.ndarray | None
    azimuth_deg: np.ndarray | None
    trend_deg: np.ndarray | None
    plunge_deg: np.ndarray | None
    retardation_nm: np.ndarray
    slow_axis_deg: np.ndarray
    uncertainty_deg: np.ndarray
    dip_resolved: np.ndarray
    size_px: np.ndarray
    centroid_um: np.ndarray
    quality: np.ndarray

    def __len__(self):
        return len(self.size_px)

    def _need_axes(self):
        if self.c_axis is None:
            raise ValueError("c-axes need the material and thickness_um of the fit")

    def fabric(self, weights="area"):
        """The orientation tensor of the grains' c-axes (`fitting.orientation_tensor`),
        weighted by ``"area"`` (pixels), ``None`` (each grain once) or (G,) weights."""
        from ._fabric import orientation_tensor

        self._need_axes()
        w = self.size_px.astype(float) if isinstance(weights, str) and weights == "area" \
            else weights
        return orientation_tensor(self.c_axis, weights=w)

    def plot_pole_figure(self, ax=None, **kwargs):
        """Lower-hemisphere equal-area pole figure of the grains' c-axes, with density
        contours (`fitting.plot_pole_figure`)."""
        from ._fabric import plot_pole_figure

        self._need_axes()
        return plot_pole_figure(self.c_axis, weights=self.size_px.astype(float), ax=ax,
                                **kwargs)

    def to_csv(self, path):
        """A CSV table, one row per grain: grain, x_um, y_um, trend_deg, plunge_deg,
        uncertainty_deg, tilt_deg, azimuth_deg, retardation_nm, slow_axis_deg,
        dip_resolved, size_px, quality — trend and plunge as stereonet programs read
        them."""
        cols = dict(grain=np.arange(len(self)), x_um=self.centroid_um[:, 0],
                    y_um=self.centroid_um[:, 1])
        if self.c_axis is not None:
            cols.update(trend_deg=self.trend_deg, plunge_deg=self.plunge_deg)
        cols.update(uncertainty_deg=self.uncertainty_deg)
        if self.c_axis is not None:
            cols.update(tilt_deg=self.tilt_deg, azimuth_deg=self.azimuth_deg)
        cols.update(retardation_nm=self.retardation_nm, slow_axis_deg=self.slow_axis_deg,
                    dip_resolved=self.dip_resolved.astype(int), size_px=self.size_px,
                    quality=self.quality)
        _write_csv(path, cols)
        return path


def _write_csv(path, cols):
    names = list(cols)
    n = len(next(iter(cols.values())))
    with open(path, "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(names)
        for i in range(n):
            row = []
            for k in names:
                v = cols[k][i]
                row.append(int(v) if np.issubdtype(np.asarray(v).dtype, np.integer)
                           else f"{float(v):.6g}")
            wr.writerow(row)


@dataclass(frozen=True, eq=False)
class OrientationMap:
    """Per-pixel orientation of a section (`fit_orthoscopic_map`), in the stage-0 frame.

    Attributes ((H, W) maps; NaN outside ``mask``):
        retardation_nm: Γ at 550 nm.
        slow_axis_deg: the slow vibration direction, counter-clockwise from +x, mod 180
            (mod 90 when the stack cannot tell slow from fast: no plate, no oblique beam).
        azimuth_deg: the c-axis azimuth of its upward end, counter-clockwise from +x,
            0–360 (the best fit; where ``dip_resolved`` is false, azimuth + 180° fits as
            well); None without the optic sign.
        tilt_deg: the c-axis' angle to the section normal, 0–90°; None unless material
            and thickness are known.
        c_axis: (H, W, 3) lower-hemisphere unit vectors (x right, y up, z towards the
            observer); None unless material and thickness are known.
        dip_resolved: (H, W) bool, where oblique images told which way the axis dips
            (their residuals differ by more than the noise).
        uncertainty_deg: angular standard error of the c-axis (or of the slow direction).
        quality: RMS residual over the stack, linear RGB.
        mask: (H, W) bool, the pixels fitted.
        gains: (3,) the camera's per-channel gains.
        pixel_um: the pixel size in µm (1 when not given: x, y in pixels).
    """

    retardation_nm: np.ndarray
    slow_axis_deg: np.ndarray
    azimuth_deg: np.ndarray | None
    tilt_deg: np.ndarray | None
    c_axis: np.ndarray | None
    dip_resolved: np.ndarray
    uncertainty_deg: np.ndarray
    quality: np.ndarray
    mask: np.ndarray
    gains: np.ndarray
    pixel_um: float
    _problem: dict = field(repr=False)

    @property
    def shape(self):
        return self.mask.shape

    def segment(self, threshold_deg=3.0, min_size_px=20, steps=10) -> Grains:
        """Grains: a watershed (scikit-image) of the misorientation between neighbouring
        pixels, seeded where it stays below ``threshold_deg`` over at least
        ``min_size_px`` connected pixels (CIP's grain detection on the orientation image);
        each grain's mean colours are then fitted again with ``steps`` Gauss–Newton
        steps, and neighbouring grains whose c-axes (or slow directions and retardations)
        then agree within ``threshold_deg`` are merged and fitted again (region merging).
        Neighbours whose colours agree over the whole stack within 3 times the images'
        noise (estimated from all neighbour pairs) count as uniform whatever their fitted
        orientations: the stack cannot tell them apart (a grain near extinction, whose
        azimuth is noise; a near-horizontal axis, whose tilt the retardation pins least).

        Returns:
            `Grains`.
        """
        from skimage.measure import label
        from skimage.morphology import remove_small_objects
        from skimage.segmentation import watershed

        if not (threshold_deg > 0 and math.isfinite(threshold_deg)):
            raise ValueError(f"threshold_deg must be positive, got {threshold_deg}")
        if int(min_size_px) != min_size_px or min_size_px < 1:
            raise ValueError(f"min_size_px must be a positive integer, got {min_size_px}")
        edge = _misorientation_edges(self, threshold_deg)
        seeds = (edge < threshold_deg) & self.mask
        seeds = remove_small_objects(seeds, max_size=int(min_size_px) - 1) \
            if int(min_size_px) > 1 else seeds
        markers = label(seeds, connectivity=1)
        if markers.max() == 0:
            raise ValueError("segment: no region of the map is uniform to threshold_deg; "
                             "raise threshold_deg or lower min_size_px")
        labels = watershed(np.where(np.isfinite(edge), edge, 180.0), markers,
                           mask=self.mask) - 1
        grains = _fit_grains(self, labels, int(steps))
        # region merging: neighbours whose fitted grains agree within threshold_deg were
        # one grain split by noisy pixels (near-horizontal axes, whose tilt the
        # retardation pins least)
        merged = _merge_neighbours(grains, threshold_deg)
        if merged is None:
            return grains
        return _fit_grains(self, merged, int(steps))

    def fabric(self, weights=None):
        """The orientation tensor of the pixels' c-axes (`fitting.orientation_tensor`)."""
        from ._fabric import orientation_tensor

        self._need_axes()
        return orientation_tensor(self.c_axis[self.mask], weights=weights)

    def _need_axes(self):
        if self.c_axis is None:
            raise ValueError("c-axes need the material and thickness_um of the fit")

    def plot(self, ax=None, **kwargs):
        """The c-axis map in CIP-style colours with its legend (`fitting.plot_c_axis_map`)."""
        from ._fabric import plot_c_axis_map

        self._need_axes()
        h, w = self.shape
        return plot_c_axis_map(np.where(self.mask[..., None], self.c_axis, 0.0),
                               mask=self.mask, dip_resolved=self.dip_resolved, ax=ax,
                               extent_um=(0, w * self.pixel_um, 0, h * self.pixel_um),
                               **kwargs)

    def plot_pole_figure(self, ax=None, max_points=5000, **kwargs):
        """Lower-hemisphere equal-area pole figure of the pixels' c-axes (a random
        ``max_points`` of them), with density contours."""
        from ._fabric import plot_pole_figure

        self._need_axes()
        c = self.c_axis[self.mask]
        if len(c) > max_points:
            c = c[np.random.default_rng(0).choice(len(c), max_points, replace=False)]
        return plot_pole_figure(c, ax=ax, **kwargs)

    def to_csv(self, path, step=1):
        """A CSV table, one row per fitted pixel (every ``step``-th row and column): x_um,
        y_um (pixel centres, y up), trend_deg, plunge_deg, uncertainty_deg, tilt_deg,
        azimuth_deg, retardation_nm, slow_axis_deg, dip_resolved, quality."""
        from ._fabric import trend_plunge

        h, w = self.shape
        rows, cols = np.mgrid[0:h:step, 0:w:step]
        keep = self.mask[rows, cols]
        r, c = rows[keep], cols[keep]
        out = dict(x_um=(c + 0.5) * self.pixel_um, y_um=(h - r - 0.5) * self.pixel_um)
        if self.c_axis is not None:
            trend, plunge = trend_plunge(self.c_axis[r, c])
            out.update(trend_deg=trend, plunge_deg=plunge)
        out.update(uncertainty_deg=self.uncertainty_deg[r, c])
        if self.c_axis is not None:
            out.update(tilt_deg=self.tilt_deg[r, c], azimuth_deg=self.azimuth_deg[r, c])
        out.update(retardation_nm=self.retardation_nm[r, c],
                   slow_axis_deg=self.slow_axis_deg[r, c],
                   dip_resolved=self.dip_resolved[r, c].astype(int),
                   quality=self.quality[r, c])
        _write_csv(path, out)
        return path


def _colour_differences(omap, pairs):
    """For each neighbour direction, (H, W−1) or (H−1, W): the RMS colour difference of
    two neighbours over the stack in units of the images' noise at their brightness. The
    noise (camera and photon noise grow with the signal) is the median difference of all
    neighbour pairs of like brightness (16 quantile bins), which are mostly inside
    grains."""
    h, w = omap.shape
    prob = omap._problem
    t = prob["target"].reshape(h, w, -1)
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

    from ._fabric import trend_plunge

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
    target, valid = prob["target"], prob["valid"]  # (P, N, 3), (P, N)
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
                  quality=np.sqrt(cost / n_obs))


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


def _retardation(material, thickness_um, tilt_deg):
    n_o, n_e = float(material.n_o(_REFERENCE_NM)), float(material.n_e(_REFERENCE_NM))
    t = np.deg2rad(tilt_deg)
    n_t = n_o * n_e / np.sqrt((n_e * np.cos(t)) ** 2 + (n_o * np.sin(t)) ** 2)
    return 1e3 * thickness_um * np.abs(n_t - n_o)


_DIP_RATIO = 9.0  # the other dip's cost must exceed the best by 9/dof (3σ of a χ² ratio)


def _dip_resolved(ratio, setup, n_obs):
    if setup.n_dip < 2:
        return np.zeros(ratio.shape, bool)
    return ratio > 1.0 + _DIP_RATIO / np.maximum(n_obs - 2, 1)


# ------------------------------------------------------------------------------------------
# fit_orthoscopic_map


def _curve(data, setup, max_retardation_nm):
    """The crystal's colour at 45° to crossed polars (no plate, normal incidence) over a
    grid of tilts (material and thickness known) or retardations: ``(values, (G, 3),
    gap)``, ``gap`` the grid steps that separate two orders."""
    if setup.mode == "axis":
        values = np.deg2rad(np.linspace(0.0, 90.0, 361))
        us = np.stack([np.tan(values / 2), np.zeros_like(values)], -1)
        gap = 20
    else:
        values = np.log(np.geomspace(5.0, max_retardation_nm, 600))
        us = np.stack([values, np.zeros_like(values)], -1)
        gap = 30
    one = _Setup(mode=setup.mode, normal=(0,), oblique=(), crossed=(0,), n_images=1,
                 n_orders=1, n_az=1, n_dip=1, steps=0)
    # one image: the slow or c-axis direction turned to 45° from the polariser at 0
    d1 = dict(data, stage_deg=jnp.asarray([45.0]), polarizer_deg=jnp.zeros(1),
              has_plate=jnp.zeros(1), illumination=jnp.zeros((1, 2)))
    f = jax.jit(jax.vmap(lambda u: _model(u, d1, one)[0]))
    return jnp.asarray(values), f(jnp.asarray(us)), gap


def _gain_terms(u, target, weight, gains, data, setup):
    """One pixel's share of the Gauss–Newton step on the gains with its own parameters
    eliminated (Schur complement): ``(S (3, 3), v (3,))``, the step being −(ΣS)⁻¹ Σv."""
    res = functools.partial(_residual, target=target, weight=weight, gains=gains, data=data,
                            setup=setup)
    e = _FD_STEP * jnp.eye(2, dtype=u.dtype)
    rs = jax.vmap(res)(jnp.concatenate([u[None] + e, u[None] - e, u[None]]))
    ju, r = ((rs[:2] - rs[2:4]) / (2 * _FD_STEP)).T, rs[4]
    m = _model(u, data, setup) * jnp.sqrt(weight)[:, None]  # ∂r/∂g_c, channel by channel
    jg = (m[:, :, None] * jnp.eye(3)[None]).reshape(-1, 3)
    a = ju.T @ ju + 1e-12 * jnp.eye(2)
    b = ju.T @ jg
    s = jg.T @ jg - b.T @ jnp.linalg.solve(a, b)
    v = jg.T @ r - b.T @ jnp.linalg.solve(a, ju.T @ r)
    return s, v


# one program per stack setup (static) and sample shape
_batched_gain_terms = jax.jit(jax.vmap(_gain_terms, in_axes=(0, 0, 0, None, None, None)),
                              static_argnums=5)


def _solve_gains(setup, flat, vflat, pick, data, tile, devices, n_sample, iterations):
    """The camera's per-channel gains, common to the stack, on a sample of pixels: each
    round fits the pixels, then takes the Gauss–Newton step of the joint problem in the
    gains with every pixel's parameters eliminated. (Alternating closed-form gains and
    pixel fits crawls here: a first-order grey's brightness trades gain against
    retardation.)"""
    gains = np.ones(3)
    rng = np.random.default_rng(0)
    sample = pick if pick.size <= n_sample else rng.choice(pick, n_sample, False)
    setup_s = _Setup(**{**setup.__dict__, "steps": max(setup.steps, 2)})
    t, w = flat[sample], vflat[sample]
    dtype = jnp.result_type(float)
    for _ in range(int(iterations)):
        g = jnp.asarray(gains, dtype)
        u, _, _, _ = _run_tiled(setup_s, t, w, g, data, tile, devices)
        s, v = _batched_gain_terms(jnp.asarray(u, dtype), jnp.asarray(t, dtype),
                                   jnp.asarray(w, dtype), g, data, setup)
        step = -np.linalg.solve(np.asarray(s).sum(0) + 1e-12 * np.eye(3),
                                np.asarray(v).sum(0))
        gains = np.maximum(gains + step, 1e-3 * np.max(gains))
        if np.max(np.abs(step)) < 1e-4 * np.max(gains):
            break
    return gains


def fit_orthoscopic_map(images, *, stage_deg=None, polarizer_deg=None, accessory=None,
                        illumination=None, material=None, thickness_um=None, mask=None,
                        analyzer_offset_deg=90.0, mounting="standard", registered=False,
                        pixel_um=None, illuminant="D65", wavelength_bins=None, steps=1,
                        max_retardation_nm=3000.0, tile_pixels=2**11, devices=None,
                        gain_samples=2048, gain_iterations=6,
                        progress=None) -> OrientationMap:
    """Fit the orientation of every pixel of a section from a stack of orthoscopic images.

    Arguments:
        images: an (N, H, W, 3) stack or a list of N images of one section (float arrays:
            linear RGB in [0, 1]; integer arrays or paths: sRGB-encoded files).
        stage_deg: the stage angle of each image in degrees (N,), or None (all 0). Images
            taken with the stage turned show the specimen turned: they are registered back
            to the stage-0 frame (about the image centre) unless ``registered=True``.
        polarizer_deg: the polariser of each image, degrees (N,) or one value (default 0);
            the analyser is at ``polarizer_deg + analyzer_offset_deg`` (crossed: 90).
            Turning the crossed polars together with the stage fixed keeps the images
            registered.
        accessory: None, ``"gypsum"`` or a `tsjax.RetarderPlate`, one value or one per
            image (None for the images without it); one plate for the stack, at its nominal
            retardation.
        illumination: None, or one ``(kx, ky)`` per image (None or (0, 0) for normal
            incidence): oblique parallel beams as in `tsjax.Microscope`, which tell the
            dip of the c-axis.
        material: a mineral name or `tsjax.UniaxialMaterial`: gives the optic sign (the
            c-axis azimuth) and, with ``thickness_um``, the tilt and the c-axis.
        thickness_um: the section's thickness in µm.
        mask: (H, W) bool, the pixels to fit (default all).
        analyzer_offset_deg, mounting, illuminant: as in `tsjax.Microscope` and
            `tsjax.render` (mounting default: ``"standard"``, a covered thin section;
            None for a bare crystal).
        pixel_um: the pixel size in µm, for coordinates in exports (default 1: pixels).
        wavelength_bins: wavelength samples of the physics over 380–780 nm (default: 12,
            or one per 75 nm of the largest retardation possible, up to 64).
        steps: Gauss–Newton steps per pixel (`OrientationMap.segment` refits grains with
            more).
        max_retardation_nm: the largest retardation searched (material unknown).
        tile_pixels: pixels per device per compiled call (memory is bounded by it; 2¹¹ is
            as fast as larger tiles here, and larger ones stalled XLA's CPU runtime with
            several forced host devices).
        devices: the JAX devices to shard the pixels over (default all of the default
            backend's).
        gain_samples, gain_iterations: pixels and rounds used to solve the camera's gains
            first.
        progress: show a progress bar over tiles (None: for maps of more than 2¹⁸ pixels).

    Returns:
        An `OrientationMap`.
    """
    stack = _as_stack(images)
    n, h, w, _ = stack.shape
    if n < 3:
        raise ValueError(f"images: at least three images are needed, got {n}")
    stage = np.asarray(per_image(stage_deg, n, "stage_deg", 0.0), float)
    pol = np.asarray(per_image(polarizer_deg, n, "polarizer_deg", 0.0), float)
    for name, v in (("stage_deg", stage), ("polarizer_deg", pol)):
        if v.shape != (n,) or not np.all(np.isfinite(v)):
            raise ValueError(f"{name} must hold one finite angle per image ({n})")
    if not math.isfinite(float(analyzer_offset_deg)):
        raise ValueError(f"analyzer_offset_deg must be finite, got {analyzer_offset_deg}")
    accs = [as_fit_accessory(a, f"accessory[{i}]") for i, a in
            enumerate(per_image(accessory, n, "accessory", None))]
    plates = [a for a in accs if a is not None]
    if len({(float(a.retardation_550_nm), float(a.slow_axis_deg)) for a in plates}) > 1:
        raise ValueError("accessory: the images must share one plate (or none)")
    illum = []
    if illumination is not None and not isinstance(illumination, (list, tuple, np.ndarray)):
        raise ValueError("illumination must be None or one (kx, ky) or None per image")
    for i, k in enumerate([None] * n if illumination is None else
                          per_image(illumination, n, "illumination", None)):
        k = (0.0, 0.0) if k is None else k
        k = np.asarray(k, float)
        if k.shape != (2,) or not np.all(np.isfinite(k)):
            raise ValueError(f"illumination[{i}] must be None or a finite (kx, ky), got {k}")
        illum.append(k)
    illum = np.stack(illum)
    material = as_material(material)
    if thickness_um is not None and not (math.isfinite(thickness_um) and thickness_um > 0):
        raise ValueError(f"thickness_um must be positive, got {thickness_um}")
    if mask is None:
        mask = np.ones((h, w), bool)
    mask = np.asarray(mask)
    if mask.shape != (h, w):
        raise ValueError(f"mask must have the images' shape {(h, w)}, got {mask.shape}")
    mask = mask.astype(bool)
    if not mask.any():
        raise ValueError("mask selects no pixel")
    if pixel_um is not None and not (math.isfinite(pixel_um) and pixel_um > 0):
        raise ValueError(f"pixel_um must be positive, got {pixel_um}")
    if int(steps) != steps or steps < 0:
        raise ValueError(f"steps must be a non-negative integer, got {steps}")
    oblique = tuple(i for i in range(n) if np.any(illum[i] != 0))
    normal = tuple(i for i in range(n) if i not in oblique)
    crossed = tuple(i for i in normal if accs[i] is None)
    rel = np.mod(stage[list(crossed)] - pol[list(crossed)], 90.0) if crossed else []
    if len(np.unique(np.round(rel, 3))) < 3:
        raise ValueError("images: at least three crossed-polar images at normal incidence, "
                         "without the plate, at distinct stage − polariser angles mod 90°, "
                         "are needed (the extinction's closed form)")
    if oblique and material is None:
        raise ValueError("illumination: oblique beams tell the dip of a c-axis, which "
                         "needs material (and thickness_um)")

    if not registered and np.any(stage != 0):
        stack, valid = _register(stack, stage)
    else:
        valid = np.ones((n, h, w), bool)
    mode = "generic" if material is None else ("axis" if thickness_um is not None
                                                else "thickness")
    if wavelength_bins is None:  # the spectrum's fringes are λ²/Γ apart: sample them
        top = max_retardation_nm if mode != "axis" else 1e3 * thickness_um * abs(
            float(material.birefringence(_REFERENCE_NM)))
        wavelength_bins = int(np.clip(np.ceil(top / 75.0), 12, 64))
    if int(wavelength_bins) != wavelength_bins or wavelength_bins < 4:
        raise ValueError(f"wavelength_bins must be an integer of at least 4, got "
                         f"{wavelength_bins}")
    lam, rgb_w = rgb_weights(int(wavelength_bins), illuminant)
    table = np.unique(np.concatenate([lam, [550.0, 589.3]]))
    q = tsjax.mineral("quartz")
    rel_disp = np.asarray(q.birefringence(table)) / float(q.birefringence(_REFERENCE_NM))
    from ._common import _Tabulated

    plate = plates[0] if plates else None
    if plate is not None:
        disp = plate.dispersion
        if isinstance(disp, tsjax.UniaxialMaterial):
            disp = tabulated(disp, lam)
        plate = tsjax.RetarderPlate(float(plate.retardation_550_nm),
                                    float(plate.slow_axis_deg), disp)
    data = dict(
        lam=jnp.asarray(lam, float), rgb_weights=jnp.asarray(rgb_w, float),
        stage_deg=jnp.asarray(stage, float), polarizer_deg=jnp.asarray(pol, float),
        has_plate=jnp.asarray([a is not None for a in accs], float),
        illumination=jnp.asarray(illum, float),
        analyzer_offset_deg=jnp.asarray(float(analyzer_offset_deg)),
        mounting=tsjax.Microscope(tsjax.Plate(q, 1.0), mounting=mounting).mounting,
        material=None if material is None else tabulated(material, lam),
        thickness_um=jnp.asarray(float(thickness_um or _NOMINAL_UM)),
        table_nm=jnp.asarray(table, float),
        relative_dispersion=jnp.asarray(rel_disp, float),
        generic_n_o=_Tabulated(jnp.asarray(table, float), jnp.full(len(table), _GENERIC_N)),
        plate=plate,
    )
    # which choices the stack can tell: slow from fast (the plate or an oblique beam),
    # the dip (oblique beams, the c-axis known), the order (anything but crossed images)
    tellable = bool(plate is not None or oblique)
    setup = _Setup(mode=mode, normal=normal, oblique=oblique, crossed=crossed, n_images=n,
                   n_orders=2 if (tellable or len(normal) > len(crossed)) else 1,
                   n_az=2 if tellable else 1, n_dip=2 if (oblique and mode == "axis") else 1,
                   steps=int(steps))
    values, curve, gap = _curve(data, setup, max_retardation_nm)
    data.update(curve=curve, curve_values=values, curve_gap=gap)

    devices = list(jax.devices()) if devices is None else list(devices)
    if not devices:
        raise ValueError("devices must name at least one JAX device")
    flat = np.moveaxis(stack, 0, 2).reshape(h * w, n, 3)
    vflat = np.moveaxis(valid, 0, 2).reshape(h * w, n).astype(float)
    pick = np.flatnonzero(mask.reshape(-1) & (vflat.sum(1) >= 3))
    if pick.size == 0:
        raise ValueError("mask: no pixel is seen in enough images once registered")
    tile = int(tile_pixels)
    if tile < 1:
        raise ValueError(f"tile_pixels must be positive, got {tile_pixels}")

    gains = _solve_gains(setup, flat, vflat, pick, data, tile, devices, gain_samples,
                         gain_iterations)
    show = pick.size > 2**18 if progress is None else bool(progress)
    u, cost, ata, ratio = _run_tiled(setup, flat[pick], vflat[pick], jnp.asarray(gains, float),
                                     data, tile, devices, progress=show)
    out = _derived(u, mode, material)
    n_obs = 3 * vflat[pick].sum(1)
    sigma = _axis_sigma_deg(u if mode == "axis" else None, ata, cost, int(3 * n) - 2)
    resolved = _dip_resolved(ratio, setup, n_obs)

    def full(v, fill=np.nan):
        a = np.full(h * w, fill, dtype=np.asarray(v).dtype if fill is not np.nan else float)
        a[pick] = v
        return a.reshape(h, w)

    fitted = full(np.ones(pick.size, bool), False).astype(bool)
    c_axis = tilt = az = None
    if mode == "axis":
        tilt, az = out["tilt_deg"], out["azimuth_deg"]
        c = np.zeros((h * w, 3))
        c[pick] = _lower_c_axis(tilt, az)
        c_axis = c.reshape(h, w, 3)
        gamma = _retardation(material, thickness_um, tilt)
        tilt, az = full(tilt), full(az)
    else:
        gamma = out["retardation_nm"]
        az = full(out["azimuth_deg"]) if "azimuth_deg" in out else None
    problem = dict(target=flat, valid=vflat, gains=jnp.asarray(gains, float), data=data,
                   setup=setup, tile=tile, devices=devices, material=material,
                   thickness_um=thickness_um)
    return OrientationMap(
        retardation_nm=full(gamma), slow_axis_deg=full(out["slow_axis_deg"]),
        azimuth_deg=az, tilt_deg=tilt, c_axis=c_axis,
        dip_resolved=full(resolved, False).astype(bool),
        uncertainty_deg=full(sigma), quality=full(np.sqrt(cost / np.maximum(n_obs, 1))),
        mask=fitted, gains=np.asarray(gains), pixel_um=float(pixel_um or 1.0),
        _problem=problem)
