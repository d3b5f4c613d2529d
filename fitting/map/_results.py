"""What a map returns: `OrientationMap` (per pixel) and `Grains` (after
`OrientationMap.segment`), the API values and standard errors derived from the
parameters, and their CSV tables."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field

import numpy as np

from ._physics import _REFERENCE_NM

# a pixel's reduced χ² against the stack's noise, past which the model does not explain its
# colours (another mineral, a biaxial or strained grain, a boundary's mixed pixels)
BELIEVED_CHI2 = 4.0

__all__ = ["OrientationMap", "Grains"]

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
        chi2_reduced: (G,) the median of the grain's pixels' reduced χ² against the
            stack's noise (`OrientationMap.chi2_reduced`); believed: (G,) bool, below 4.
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
    chi2_reduced: np.ndarray | None = None
    believed: np.ndarray | None = None

    def __len__(self):
        return len(self.size_px)

    def _need_axes(self):
        if self.c_axis is None:
            raise ValueError("c-axes need the material and thickness_um of the fit")

    def fabric(self, weights="area"):
        """The orientation tensor of the grains' c-axes (`fitting.orientation_tensor`),
        weighted by ``"area"`` (pixels), ``None`` (each grain once) or (G,) weights."""
        from ..fabric._statistics import orientation_tensor

        self._need_axes()
        w = self.size_px.astype(float) if isinstance(weights, str) and weights == "area" \
            else weights
        return orientation_tensor(self.c_axis, weights=w)

    def plot_pole_figure(self, ax=None, **kwargs):
        """Lower-hemisphere equal-area pole figure of the grains' c-axes, with density
        contours (`fitting.plot_pole_figure`)."""
        from ..fabric._plot import plot_pole_figure

        self._need_axes()
        return plot_pole_figure(self.c_axis, weights=self.size_px.astype(float), ax=ax,
                                **kwargs)

    def to_csv(self, path):
        """A CSV table, one row per grain: grain, x_um, y_um, trend_deg, plunge_deg,
        uncertainty_deg, tilt_deg, azimuth_deg, retardation_nm, slow_axis_deg,
        dip_resolved, size_px, quality, chi2_reduced — trend and plunge as stereonet
        programs read them."""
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
        if self.chi2_reduced is not None:
            cols.update(chi2_reduced=self.chi2_reduced)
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
        thickness_um: the section's thickness the tilts follow from: the one given, or
            the fitted one (``fit_thickness=True``); None when not given.
        thickness_sigma_um: the fitted thickness' standard error (None unless fitted).
        background: (3,) the camera's per-channel background, common to the stack, in
            units of full scale (0 with ``background=False``).
        vignetting: the camera's radial fall-off: it sees ``1 + vignetting · ρ²`` times
            the light, ρ the distance from the frame's centre over its half-diagonal (0
            with ``vignetting=False``).
        noise: the noise of one colour value (linear RGB), estimated from the stack
            itself (neighbouring pixels' differences; at least 0.002).
        chi2_reduced: (H, W) each pixel's residual over its degrees of freedom, in units
            of ``noise²``: about 1 where the model explains the colours.
        believed: (H, W) bool, ``chi2_reduced`` below 4: False where the model does not
            explain the colours (another mineral, a biaxial or strained grain, a
            boundary's mixed pixels, a wrong material or thickness).
        notes: what the map could not do and why (a biaxial phase: no c-axis map).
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
    thickness_um: float | None = None
    thickness_sigma_um: float | None = None
    background: np.ndarray = field(default_factory=lambda: np.zeros(3))
    vignetting: float = 0.0
    noise: float = float("nan")
    chi2_reduced: np.ndarray | None = None
    believed: np.ndarray | None = None
    notes: tuple = ()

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

        from ._segment import _fit_grains, _merge_neighbours, _misorientation_edges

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
        from ..fabric._statistics import orientation_tensor

        self._need_axes()
        return orientation_tensor(self.c_axis[self.mask], weights=weights)

    def _need_axes(self):
        if self.c_axis is None:
            raise ValueError("c-axes need the material and thickness_um of the fit")

    def plot(self, ax=None, **kwargs):
        """The c-axis map in CIP-style colours with its legend (`fitting.plot_c_axis_map`)."""
        from ..fabric._plot import plot_c_axis_map

        self._need_axes()
        h, w = self.shape
        return plot_c_axis_map(np.where(self.mask[..., None], self.c_axis, 0.0),
                               mask=self.mask, dip_resolved=self.dip_resolved, ax=ax,
                               extent_um=(0, w * self.pixel_um, 0, h * self.pixel_um),
                               **kwargs)

    def plot_pole_figure(self, ax=None, max_points=5000, **kwargs):
        """Lower-hemisphere equal-area pole figure of the pixels' c-axes (a random
        ``max_points`` of them), with density contours."""
        from ..fabric._plot import plot_pole_figure

        self._need_axes()
        c = self.c_axis[self.mask]
        if len(c) > max_points:
            c = c[np.random.default_rng(0).choice(len(c), max_points, replace=False)]
        return plot_pole_figure(c, ax=ax, **kwargs)

    def to_csv(self, path, step=1):
        """A CSV table, one row per fitted pixel (every ``step``-th row and column): x_um,
        y_um (pixel centres, y up), trend_deg, plunge_deg, uncertainty_deg, tilt_deg,
        azimuth_deg, retardation_nm, slow_axis_deg, dip_resolved, quality, chi2_reduced,
        believed."""
        from ..fabric._statistics import trend_plunge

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
        if self.chi2_reduced is not None:
            out.update(chi2_reduced=self.chi2_reduced[r, c],
                       believed=self.believed[r, c].astype(int))
        _write_csv(path, out)
        return path
