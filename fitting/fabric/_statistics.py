"""Fabric statistics of c-axes: trend and plunge, the checks of axes and weights, and the
orientation tensor (`Fabric`); the plots are in `fitting.fabric._plot`, which alone
imports matplotlib (when a plot is drawn).

Pure functions of arrays (NumPy, float64, on the host: this is post-processing of fitted
maps, not part of a differentiated model); JAX arrays are accepted.

Conventions
-----------
- **Frame.** The section frame has x to the right of the image, y up (towards the top
  row) and z towards the observer (the section normal). Image up is "north" and image
  right is "east" in every plot here, the legend and the pole figure included.
- **Axes are lines.** A c-axis ``c`` and ``-c`` are the same axis. Arrays of axes are
  ``(..., 3)``; they need be neither unit nor in the lower hemisphere on input: every
  function normalises them and takes the lower end (``z <= 0``), which is how they are
  returned. An axis with ``|z| <= 1e-12`` (after normalising) counts as horizontal, and
  of ``(x, y, 0)`` and ``(-x, -y, 0)`` the one with trend in ``[0, 180)`` is taken, so the
  two always give the same result.
- **Trend and plunge** (degrees): the trend is the azimuth of the lower end's horizontal
  projection, clockwise from +y (north), in ``[0, 360)``; the plunge is its angle below
  the section plane, in ``[0, 90]``. A vertical axis (plunge 90) has trend 0. These are
  the ``bearing`` and ``plunge`` of stereonet software (mplstereonet's ``ax.line(plunge,
  bearing)``), whose north is drawn up, so the pole figure has the map's orientation.
- **Equal-area (Lambert, Schmidt) projection** of the lower hemisphere, seen from above,
  scaled to the unit disk: ``(X, Y) = (x, y) / sqrt(1 - z)`` for a lower-hemisphere unit
  vector; the inverse is ``z = X² + Y² - 1``, ``(x, y) = (X, Y) sqrt(2 - X² - Y²)``.
- **Unresolved dip.** Normal-incidence images tell the c-axis only up to its mirror
  through the vertical plane of its trend: trend + 180° at the same plunge. Where an
  input has ``dip_resolved`` (a boolean per axis, ``(...)``; None means all resolved),
  False marks such an axis; see each function for what it does with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Fabric",
    "c_axis_from_trend_plunge",
    "orientation_tensor",
    "trend_plunge",
]

_HORIZONTAL_TOL = 1e-12  # |z| of a unit vector at or below which an axis is horizontal
_ZERO_LENGTH = 1e-12  # vectors shorter than this are refused


# --------------------------------------------------------------------------- checks


def _vectors(c_axis, name="c_axis", *, ndim=None):
    """``c_axis`` as float64 unit vectors ``(..., 3)``; ValueError naming ``name``."""
    try:
        c = np.asarray(c_axis, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name} must be an array of 3-vectors: {e}") from None
    if c.ndim < 1 or c.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got {c.shape}")
    if ndim is not None and c.ndim != ndim:
        want = {2: "(G, 3)", 3: "(H, W, 3)"}.get(ndim, f"{ndim} dimensions")
        raise ValueError(f"{name} must have shape {want}, got {c.shape}")
    if not np.all(np.isfinite(c)):
        raise ValueError(f"{name} has NaN or infinite entries")
    norm = np.linalg.norm(c, axis=-1, keepdims=True)
    if np.any(norm < _ZERO_LENGTH):
        raise ValueError(f"{name} has zero-length vectors (norm < {_ZERO_LENGTH:g})")
    return c / norm


def _lower_hemisphere(c):
    """Unit vectors ``(..., 3)`` → the same axes' lower ends, horizontal ones with trend
    in [0, 180) (see the module's conventions)."""
    c = np.array(c, dtype=np.float64)
    horizontal = np.abs(c[..., 2]) <= _HORIZONTAL_TOL
    c[..., 2] = np.where(horizontal, 0.0, c[..., 2])
    # A horizontal axis: trend = atan2(x, y) in [0, 180) means x > 0, or x == 0 and y > 0
    # (with round-off: sin 180° is 1.2e-16).
    x, y = c[..., 0], c[..., 1]
    east = (x > _HORIZONTAL_TOL) | ((np.abs(x) <= _HORIZONTAL_TOL) & (y > 0))
    flip = np.where(horizontal, ~east, c[..., 2] > 0)
    c = np.where(flip[..., None], -c, c)
    c[..., 2] = np.where(horizontal, 0.0, c[..., 2])  # no -0.0
    return c


def _weights(weights, n, name="weights"):
    """Weights ``(n,)``: finite, non-negative, not all zero (None: all ones)."""
    if weights is None:
        return np.ones(n)
    try:
        w = np.asarray(weights, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name} must be an array of numbers: {e}") from None
    if w.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), one per axis, got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError(f"{name} has NaN or infinite entries")
    if np.any(w < 0):
        raise ValueError(f"{name} must be non-negative")
    if not np.sum(w) > 0:
        raise ValueError(f"{name} sum to zero")
    return w


# ------------------------------------------------------------------ trend and plunge


def _trend_plunge(c):
    """Trend and plunge (degrees) of lower-hemisphere unit vectors ``(..., 3)``."""
    x, y, z = c[..., 0], c[..., 1], c[..., 2]
    h = np.hypot(x, y)
    plunge = np.degrees(np.arctan2(-z, h))
    trend = np.mod(np.degrees(np.arctan2(x, y)), 360.0)
    trend = np.where((trend >= 360.0 - 1e-9) | (h <= _HORIZONTAL_TOL), 0.0, trend)
    return trend, np.clip(plunge, 0.0, 90.0)


def trend_plunge(c_axis):
    """The trend and plunge of c-axes.

    Args:
        c_axis: axes ``(..., 3)`` in the section frame (any length but zero, either end).

    Returns:
        ``(trend_deg, plunge_deg)``, each ``(...)``, in degrees: the trend of the lower
        end clockwise from +y (image up) in ``[0, 360)``, the plunge below the section
        plane in ``[0, 90]``. Vertical axes have trend 0; horizontal ones trend in
        ``[0, 180)``.

    Raises:
        ValueError: ``c_axis`` of the wrong shape, with NaN, or with zero-length vectors.
    """
    c = _lower_hemisphere(_vectors(c_axis))
    return _trend_plunge(c)


def c_axis_from_trend_plunge(trend_deg, plunge_deg):
    """Lower-hemisphere unit c-axes from trend and plunge (the inverse of `trend_plunge`).

    Args:
        trend_deg: trend, degrees clockwise from +y (any finite value; taken mod 360).
        plunge_deg: plunge below the section plane, degrees in ``[0, 90]``. The two
            broadcast together to ``(...)``.

    Returns:
        ``(..., 3)`` unit vectors ``(cos p sin t, cos p cos t, -sin p)``, z <= 0. For
        plunge 0 this is the end at the trend given, whichever it is, so `trend_plunge`
        gives back ``trend mod 180`` there.

    Raises:
        ValueError: NaN or infinite values, a plunge outside ``[0, 90]``, or shapes that do
            not broadcast.
    """
    try:
        t = np.asarray(trend_deg, dtype=np.float64)
        p = np.asarray(plunge_deg, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"trend_deg and plunge_deg must be numbers: {e}") from None
    if not np.all(np.isfinite(t)):
        raise ValueError("trend_deg has NaN or infinite entries")
    if not np.all(np.isfinite(p)):
        raise ValueError("plunge_deg has NaN or infinite entries")
    if np.any((p < 0) | (p > 90)):
        raise ValueError("plunge_deg must lie in [0, 90] degrees")
    try:
        t, p = np.broadcast_arrays(t, p)
    except ValueError:
        raise ValueError(
            f"trend_deg {t.shape} and plunge_deg {p.shape} do not broadcast"
        ) from None
    t, p = np.radians(t), np.radians(p)
    return np.stack([np.cos(p) * np.sin(t), np.cos(p) * np.cos(t), -np.sin(p)], axis=-1)


# ------------------------------------------------------------------------- statistics


def _chi2_5_sf(x):
    """The survival function of χ² with 5 degrees of freedom (closed form for odd
    degrees): ``erfc(√(x/2)) + √(2/π) e^{−x/2} (√x + x^{3/2}/3)``."""
    if x <= 0:
        return 1.0
    r = math.sqrt(x)
    return math.erfc(r / math.sqrt(2.0)) + math.sqrt(2.0 / math.pi) * math.exp(-x / 2.0) * (
        r + r**3 / 3.0)


@dataclass(frozen=True, eq=False)
class Fabric:
    """The orientation tensor of a set of axes and the shape and strength of the fabric.

    Attributes:
        tensor: ``(3, 3)`` ``T = Σ wᵢ cᵢ cᵢᵀ / Σ wᵢ`` in the section frame (Scheidegger
            1965; Woodcock 1977); trace 1.
        eigenvalues: ``(3,)`` ``S1 >= S2 >= S3 >= 0``, summing to 1.
        eigenvectors: ``(3, 3)``; row i is the unit eigenvector of ``S(i+1)``, as a
            lower-hemisphere axis (the module's conventions). Where eigenvalues are equal
            (a girdle's S1 = S2) their eigenvectors are any orthonormal pair of that plane.
        trend_deg, plunge_deg: ``(3,)`` trend and plunge of the eigenvectors, degrees.
        woodcock_k: Woodcock's (1977) shape ``K = ln(S1/S2) / ln(S2/S3)``; > 1 cluster,
            < 1 girdle. ``inf`` where ``S2 = S3 < S1`` (a perfect point maximum), 0
            where ``S3 = 0 < S2`` (all axes in one plane), 1 where ``S1 = S2 = S3``
            (isotropic: undefined, 0/0; the shape is then "uniform"). Never NaN.
        strength_c: Woodcock's strength ``C = ln(S1/S3)`` (0 isotropic; ``inf`` where
            ``S3 = 0``).
        shape: ``"uniform"`` where Bingham's test does not reject uniformity at 5 %
            (``uniformity_p >= 0.05``), else ``"cluster"`` (K >= 1) or ``"girdle"``
            (K < 1).
        uniformity_p: the p-value of Bingham's (1974) test of uniformity for axes:
            ``(15 n / 2) Σ (Sᵢ − 1/3)²`` is asymptotically χ² with 5 degrees of freedom
            for uniformly distributed axes (Mardia & Jupp 2000, *Directional Statistics*,
            §10.7.1), with ``n`` the effective number below. It assumes independent
            axes: use grains (with area weights), not pixels of one grain.
        n: the number of axes.
        n_effective: Kish's effective sample size ``(Σ w)² / Σ w²`` (``n`` unweighted).
    """

    tensor: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    trend_deg: np.ndarray
    plunge_deg: np.ndarray
    woodcock_k: float
    strength_c: float
    shape: str
    uniformity_p: float
    n: int
    n_effective: float

    def __str__(self):
        s1, s2, s3 = self.eigenvalues
        lines = [
            f"Fabric of {self.n} axes (effective {self.n_effective:.1f}): {self.shape}",
            f"  eigenvalues S1={s1:.3f} S2={s2:.3f} S3={s3:.3f}",
            f"  Woodcock K={self.woodcock_k:.3g}  C={self.strength_c:.3g}  "
            f"(uniformity p={self.uniformity_p:.3g})",
        ]
        for i in range(3):
            lines.append(f"  e{i + 1}: trend {self.trend_deg[i]:6.1f}°, "
                         f"plunge {self.plunge_deg[i]:5.1f}°")
        return "\n".join(lines)


def _woodcock(s):
    """K and C of eigenvalues S1 >= S2 >= S3 >= 0 (see `Fabric`), without NaN."""
    s1, s2, s3 = (float(v) for v in s)
    strength = math.inf if s3 == 0.0 else math.log(s1 / s3)
    if s2 == 0.0:  # S2 = S3 = 0: every axis the same
        return math.inf, strength
    a = math.log(s1 / s2)
    if s3 == 0.0:  # all axes in one plane
        return 0.0, strength
    b = math.log(s2 / s3)
    if b <= 1e-12:
        return (1.0 if a <= 1e-12 else math.inf), strength
    return a / b, strength


def orientation_tensor(c_axis, weights=None):
    """The orientation tensor of c-axes and Woodcock's fabric shape and strength.

    ``T = Σ wᵢ cᵢ cᵢᵀ / Σ wᵢ`` (Scheidegger 1965; Woodcock 1977), of unit axes, so it does
    not depend on the sign of any axis. Its eigenvalues ``S1 >= S2 >= S3`` (summing to 1)
    are about (1, 0, 0) for a point maximum, (½, ½, 0) for a great-circle girdle and ⅓
    each for uniformly distributed axes; the eigenvector of S1 is the mean axis, that of
    S3 the pole to a girdle.

    Args:
        c_axis: ``(G, 3)`` axes in the section frame (any length but zero, either end).
        weights: optional non-negative ``(G,)`` weights (e.g. grain areas); only ratios
            matter. None: all equal.

    Returns:
        A `Fabric`. Eigenvalues within 1e-12 of 0 (round-off) are set to 0.

    Raises:
        ValueError: ``c_axis`` not ``(G, 3)`` with G >= 1, with NaN or zero-length
            vectors; ``weights`` of the wrong length, negative, NaN or all zero.
    """
    c = _vectors(c_axis, ndim=2)
    if c.shape[0] == 0:
        raise ValueError("c_axis is empty: (G, 3) with G >= 1 needed")
    w = _weights(weights, c.shape[0])
    t = np.einsum("g,gi,gj->ij", w, c, c) / np.sum(w)
    t = 0.5 * (t + t.T)
    vals, vecs = np.linalg.eigh(t)
    vals, vecs = vals[::-1], vecs[:, ::-1]
    vals = np.where(vals <= 1e-12, 0.0, vals)
    vals = vals / np.sum(vals)
    axes = _lower_hemisphere(vecs.T)
    trend, plunge = _trend_plunge(axes)
    k, strength = _woodcock(vals)
    n_eff = float(np.sum(w) ** 2 / np.sum(w * w))
    bingham = 7.5 * n_eff * float(np.sum((vals - 1.0 / 3.0) ** 2))
    p = min(1.0, max(0.0, _chi2_5_sf(bingham)))
    shape = "uniform" if p >= 0.05 else ("cluster" if k >= 1.0 else "girdle")
    for a in (t, vals, axes, trend, plunge):
        a.setflags(write=False)
    return Fabric(tensor=t, eigenvalues=vals, eigenvectors=axes, trend_deg=trend,
                  plunge_deg=plunge, woodcock_k=k, strength_c=strength, shape=shape,
                  uniformity_p=p, n=int(c.shape[0]), n_effective=n_eff)
