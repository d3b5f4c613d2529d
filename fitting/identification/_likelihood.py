"""The likelihoods behind `identify`: each mineral of `tsjax.data.MINERALS` and
`tsjax.data.BIAXIAL_MINERALS` on fixed grids of composition and orientation, and the
log-likelihood of each kind of evidence against it, plus the support test behind
`Identification.no_good_match`.

The likelihood of mineral m (all in numpy, on fixed grids; `identify` states it in full):

- An apparent retardation Γ ± σ at normal incidence of a grain in random orientation:
  ``∫ N(Γ; d·δ_m(t), σ) sin t dt`` over t ∈ [0°, 90°], with δ(t) = |n_e(t) − n_o| and
  1/n_e(t)² = cos²t/n_o² + sin²t/n_e² (the c-axis uniform on the sphere), averaged over a
  uniform distribution of the birefringence across the mineral's composition range (n_o
  moving linearly across its own range with it), and over the thickness d ~ N(d₀, σ_d).
- A lower bound Γ > Γ₀ (high-order white): ``P(d·δ_m(t) + ε > Γ₀)``, the same average.
- A true birefringence, a birefringence·thickness product, a mean index: a Gaussian of the
  measurement against a uniform distribution over the mineral's range.
- A measured optic sign: 1 where it agrees (or the mineral's sign varies), 0.02 where it
  does not (a sign read wrongly one time in fifty), 0.02 for isotropic minerals.
- A measured acute 2V: a Gaussian against the mineral's 2V range widened by 3° (uniaxial
  minerals 0–3°); isotropic minerals 0.02 / 90°.

A biaxial mineral's apparent birefringence δ(k) is n_slow − n_fast of the indicatrix's
section normal to the wave normal k; its quantiles over wave normals uniform on the sphere
take the place of the uniaxial closed form's orientation segments.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass

import numpy as np
from scipy.special import log_ndtr, logsumexp

from tsjax.data import BIAXIAL_MINERALS, MINERALS

from ._evidence import Evidence

SIGMA_FLOOR_NM = 1.0
"""Every retardation-like measurement (nm) gets at least this much noise, added in
quadrature: exact evidence (σ = 0) stays finite and smooth."""
BIREFRINGENCE_FLOOR = 1e-4
"""The same floor for a measured birefringence."""
DATA_TOLERANCE = 5e-4
"""Each mineral's birefringence range is widened by this on both sides (half the last
digit of a three-decimal handbook value), and a mean index is compared with a tolerance
of twice it."""
SIGN_FLOOR = 0.02
"""The likelihood of a measured sign that contradicts the mineral's."""
TWO_V_TOLERANCE_DEG = 3.0
"""Each mineral's acute 2V range is widened by this on both sides (handbook ranges are
rounded, and strained uniaxial crystals open to a few degrees)."""
TWO_V_FLOOR_DEG = 2.0
"""Every measured 2V gets at least this much noise (degrees), added in quadrature."""
TWO_E_TOLERANCE_DEG = 5.0
"""Each mineral's 2E range (from its 2V and n_β ranges) is widened by this on both sides
(the 2V tolerance, opened by dE/dV ≈ n_β cos V / cos E)."""

_S = 12  # composition nodes (uniform across the birefringence range)
_Q = 32  # equal-probability orientation segments (cos t uniform)
_DIRECTIONS = 4096  # wave normals over the hemisphere for a biaxial mineral's quantiles


def entry(name):
    """The data entry of a candidate: `tsjax.data.MINERALS` (uniaxial, isotropic) or
    `tsjax.data.BIAXIAL_MINERALS`."""
    return MINERALS[name] if name in MINERALS else BIAXIAL_MINERALS[name]

# ------------------------------------------------------------------------------------------
# The minerals on grids


def _apparent(n_o, n_e, cos_t):
    """|n_e(t) − n_o| for a wave normal at angle t from the optic axis (cos t given)."""
    c2 = cos_t * cos_t
    n_t = n_o * n_e / np.sqrt(n_e * n_e * c2 + n_o * n_o * (1.0 - c2))
    return np.abs(n_t - n_o)


@dataclass(frozen=True)
class _Row:
    """One mineral on the grids (all birefringences dimensionless)."""

    isotropic: bool
    sign: int  # +1, -1, 0 (isotropic)
    varies: bool
    delta_lo: float  # widened birefringence range
    delta_hi: float
    delta_edges: np.ndarray  # (S+1,) composition edges
    n_o_edges: np.ndarray  # (S+1,)
    app: np.ndarray  # (S, Q+1) apparent birefringence at orientation quantiles, ascending
    n_mean_lo: float
    n_mean_hi: float
    biaxial: bool = False
    two_v_lo: float = 0.0  # the acute 2V's range, degrees (uniaxial 0, isotropic NaN)
    two_v_hi: float = 0.0
    two_e_lo: float = 0.0  # 2E in air, degrees (180: the optic axes do not leave into air)
    two_e_hi: float = 0.0


@functools.cache
def _directions():
    """Wave normals uniform over the upper hemisphere (a Fibonacci lattice: equal areas),
    (N, 3)."""
    i = np.arange(_DIRECTIONS) + 0.5
    z = 1.0 - i / _DIRECTIONS
    phi = i * math.pi * (3.0 - math.sqrt(5.0))
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)


def _biaxial_apparent(n_alpha, n_beta, n_gamma, k):
    """``n_slow − n_fast`` (S, N) of wave normals ``k`` (N, 3), given in the indicatrix
    frame, for indices (S,): the semi-axes of the indicatrix's central section normal to
    k, from the 2 × 2 eigenvalues of the impermeability ``diag(1/n²)`` on that section."""
    helper = np.where(np.abs(k[:, 2:]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    u = np.cross(k, helper)
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    v = np.cross(k, u)
    inv = 1.0 / np.stack([n_alpha, n_beta, n_gamma], -1) ** 2  # (S, 3)
    m11, m22, m12 = (inv @ (a * b).T for a, b in ((u, u), (v, v), (u, v)))  # (S, N)
    mean, rad = 0.5 * (m11 + m22), np.hypot(0.5 * (m11 - m22), m12)
    return 1.0 / np.sqrt(mean - rad) - 1.0 / np.sqrt(mean + rad)


def _biaxial_row(entry) -> _Row:
    """A biaxial mineral on the grids: at each composition node n_α and n_β move linearly
    across their ranges, n_γ = n_α + δ (δ across the widened birefringence range), and the
    apparent birefringence's quantiles over wave normals uniform on the sphere stand for
    the uniaxial closed form's (equal-probability segments alike)."""
    sign = 1 if entry.sign == "+" else -1
    lo, hi = entry.birefringence_bounds()
    lo, hi = max(lo - DATA_TOLERANCE, 1e-6), hi + DATA_TOLERANCE
    r = entry.index_ranges()
    s = np.linspace(0.0, 1.0, _S + 1)
    s_mid = 0.5 * (s[:-1] + s[1:])
    (a_lo, a_hi), (b_lo, b_hi) = r["n_alpha"], r["n_beta"]
    n_a = a_lo + s_mid * (a_hi - a_lo)
    n_g = n_a + lo + s_mid * (hi - lo)
    n_b = np.clip(b_lo + s_mid * (b_hi - b_lo), n_a, n_g)
    app = np.quantile(_biaxial_apparent(n_a, n_b, n_g, _directions()), np.arange(_Q + 1) / _Q,
                      axis=-1).T  # (S, Q+1), ascending
    (g_lo, g_hi) = r["n_gamma"]
    v_lo, v_hi = sorted(float(v) for v in entry.two_v_handbook_deg)
    return _Row(False, sign, bool(entry.sign_varies), lo, hi, lo + s * (hi - lo),
                a_lo + s * (a_hi - a_lo), app, 0.5 * (a_lo + g_lo), 0.5 * (a_hi + g_hi),
                True, v_lo, v_hi, two_e_deg(v_lo, min(b_lo, b_hi)),
                two_e_deg(v_hi, max(b_lo, b_hi)))


def two_e_deg(two_v_deg, n_beta):
    """The apparent optic angle in air, 2E = 2 asin(n_β sin V) (Mallard), degrees; 180
    where n_β sin V ≥ 1 (the optic axes do not leave the crystal into air). Increasing in
    both, so that a mineral's 2V and n_β ranges bound its 2E."""
    s = n_beta * math.sin(math.radians(two_v_deg) / 2)
    return 2 * math.degrees(math.asin(s)) if s < 1 else 180.0


def _row(entry) -> _Row:
    if entry.optic_class == "biaxial":
        return _biaxial_row(entry)
    iso = entry.optic_class == "isotropic"
    sign = 0 if iso else (1 if entry.sign == "+" else -1)
    lo, hi = entry.birefringence_bounds()
    lo, hi = (0.0, 0.0) if iso else (max(lo - DATA_TOLERANCE, 0.0), hi + DATA_TOLERANCE)
    r = entry.index_ranges()
    (no_lo, no_hi), (ne_lo, ne_hi) = r["n_o"], r["n_e"]
    s = np.linspace(0.0, 1.0, _S + 1)
    s_mid = 0.5 * (s[:-1] + s[1:])
    d_mid = lo + s_mid * (hi - lo)
    no_mid = no_lo + s_mid * (no_hi - no_lo)
    ne_mid = no_mid + (sign or 1) * d_mid
    cos_t = 1.0 - np.arange(_Q + 1) / _Q  # equal-probability steps from the axis outwards
    app = _apparent(no_mid[:, None], ne_mid[:, None], cos_t[None, :])
    return _Row(iso, sign, bool(entry.sign_varies), lo, hi, lo + s * (hi - lo),
                no_lo + s * (no_hi - no_lo), app, 0.5 * (no_lo + ne_lo), 0.5 * (no_hi + ne_hi),
                False, np.nan if iso else 0.0, np.nan if iso else 0.0,
                np.nan if iso else 0.0, np.nan if iso else 0.0)


@functools.lru_cache(maxsize=512)
def _cached_row(name, entry_id):
    return _row(entry(name))


@dataclass(frozen=True)
class _Table:
    names: tuple
    rows: tuple
    isotropic: np.ndarray
    sign: np.ndarray
    varies: np.ndarray
    delta_lo: np.ndarray
    delta_hi: np.ndarray
    delta_edges: np.ndarray  # (M, S+1)
    seg_lo: np.ndarray  # (M, K) apparent birefringence segments, K = S·Q
    seg_hi: np.ndarray
    app_max: np.ndarray  # (M,)
    n_mean_lo: np.ndarray
    n_mean_hi: np.ndarray
    biaxial: np.ndarray
    two_v_lo: np.ndarray
    two_v_hi: np.ndarray
    two_e_lo: np.ndarray
    two_e_hi: np.ndarray


@functools.lru_cache(maxsize=64)
def _table(key) -> _Table:
    names = tuple(n for n, _ in key)
    rows = tuple(_cached_row(n, i) for n, i in key)
    app = np.stack([r.app for r in rows])  # (M, S, Q+1)
    m = len(rows)
    return _Table(
        names, rows,
        np.array([r.isotropic for r in rows]), np.array([r.sign for r in rows]),
        np.array([r.varies for r in rows]), np.array([r.delta_lo for r in rows]),
        np.array([r.delta_hi for r in rows]), np.stack([r.delta_edges for r in rows]),
        app[:, :, :-1].reshape(m, -1), app[:, :, 1:].reshape(m, -1), app.max(axis=(1, 2)),
        np.array([r.n_mean_lo for r in rows]), np.array([r.n_mean_hi for r in rows]),
        np.array([r.biaxial for r in rows]), np.array([r.two_v_lo for r in rows]),
        np.array([r.two_v_hi for r in rows]), np.array([r.two_e_lo for r in rows]),
        np.array([r.two_e_hi for r in rows]),
    )


# ------------------------------------------------------------------------------------------
# Kernels: log of a Gaussian measurement against a piecewise-uniform model


_LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


def _log_box_gauss(x, lo, hi, sigma):
    """``log[(1/(hi − lo)) ∫_lo^hi N(x; y, σ) dy]`` elementwise (``log N(x; lo, σ)`` where
    ``hi == lo``), stable far in the tails."""
    a, b = (lo - x) / sigma, (hi - x) / sigma
    flip = a > 0  # both ends above x: use the mirrored, lower tail
    p, q = np.where(flip, -b, a), np.where(flip, -a, b)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lq = log_ndtr(q)
        wide = lq + np.log(-np.expm1(log_ndtr(p) - lq)) - np.log(hi - lo)
    mid = 0.5 * (a + b)
    narrow = -0.5 * mid * mid - _LOG_SQRT_2PI - np.log(sigma)
    return np.where(b - a > 1e-6, wide, narrow)


def _log_box_tail(x0, lo, hi, sigma):
    """``log`` of the mean over y uniform in [lo, hi] of ``P(y + ε > x0)``, ε ~ N(0, σ)
    (Simpson's rule, in logs)."""
    a, b = (lo - x0) / sigma, (hi - x0) / sigma
    terms = np.stack([log_ndtr(a), log_ndtr(0.5 * (a + b)), log_ndtr(b)])
    w = np.log(np.array([1.0, 4.0, 1.0]) / 6.0).reshape((3,) + (1,) * a.ndim)
    return logsumexp(terms + w, axis=0)


def _mean_log(logs, axis=-1):
    return logsumexp(logs, axis=axis) - math.log(logs.shape[axis])


# ------------------------------------------------------------------------------------------
# The likelihoods


@dataclass(frozen=True)
class _Item:
    ev: Evidence
    d: float  # thickness, µm
    sd: float  # its standard error, µm


def _sigma(*parts):
    return np.sqrt(sum(np.square(p) for p in parts))


def _retardation_terms(items, tab, field):
    """The measured ``field`` of each item (N, 1, 1), and each mineral's band of apparent
    retardations over random orientations, (lo, hi, σ) (N, M, S)."""
    x = np.array([getattr(it.ev, field) for it in items])[:, None, None]
    s = np.array([it.ev.retardation_sigma_nm or 0.0 for it in items])[:, None, None]
    d = np.array([it.d for it in items])[:, None, None] * 1e3
    sd = np.array([it.sd for it in items])[:, None, None] * 1e3
    lo, hi = d * tab.seg_lo[None], d * tab.seg_hi[None]
    sig = _sigma(s, SIGMA_FLOOR_NM, sd * 0.5 * (tab.seg_lo + tab.seg_hi)[None])
    return x, lo, hi, sig


def _retardation_logl(items, tab):
    """(N, M) log-likelihoods of apparent retardations over random orientations."""
    return _mean_log(_log_box_gauss(*_retardation_terms(items, tab, "retardation_nm")))


def _bound_logl(items, tab):
    """(N, M) log-probabilities that the retardation exceeds each lower bound."""
    return _mean_log(_log_box_tail(*_retardation_terms(items, tab, "lower_bound_nm")))


def _tilted(it, tab):
    """(S+1) apparent birefringences at the item's tilt per composition edge, for each
    mineral, and their derivative in the tilt (per radian): (M, S+1) each."""
    t = math.radians(min(it.ev.tilt_deg, 180.0 - it.ev.tilt_deg))
    h = 1e-4
    out, der = [], []
    for r in tab.rows:
        ne = r.n_o_edges + (r.sign or 1) * r.delta_edges
        y = _apparent(r.n_o_edges, ne, math.cos(t))
        y1 = _apparent(r.n_o_edges, ne, math.cos(min(t + h, math.pi / 2)))
        y0 = _apparent(r.n_o_edges, ne, math.cos(max(t - h, 0.0)))
        out.append(y)
        der.append((y1 - y0) / (min(t + h, math.pi / 2) - max(t - h, 0.0)))
    return np.stack(out), np.stack(der)


def _tilt_logl(it, tab):
    """(M,) log-likelihood of a retardation measured at a known tilt of a uniaxial optic
    axis (for biaxial minerals, which have no one axis, over random orientations)."""
    y, dy = _tilted(it, tab)
    lo, hi = np.minimum(y[:, :-1], y[:, 1:]), np.maximum(y[:, :-1], y[:, 1:])
    ym, dym = 0.5 * (lo + hi), 0.5 * np.abs(dy[:, :-1] + dy[:, 1:])
    d, sd = it.d * 1e3, it.sd * 1e3
    sig = _sigma(it.ev.retardation_sigma_nm or 0.0, SIGMA_FLOOR_NM, sd * ym,
                 d * dym * math.radians(it.ev.tilt_sigma_deg or 0.0))
    at_tilt = _mean_log(_log_box_gauss(it.ev.retardation_nm, d * lo, d * hi, sig))
    if not tab.biaxial.any():
        return at_tilt
    return np.where(tab.biaxial, _retardation_logl([it], tab)[0], at_tilt)


def _birefringence_logl(ev, tab):
    sig = _sigma(ev.birefringence_sigma or 0.0, BIREFRINGENCE_FLOOR)
    return _log_box_gauss(ev.birefringence, tab.delta_lo, tab.delta_hi, sig)


def _product_logl(it, tab):
    e = tab.delta_edges
    lo, hi = e[:, :-1], e[:, 1:]
    d, sd = it.d * 1e3, it.sd * 1e3
    sig = _sigma(it.ev.birefringence_thickness_sigma_nm or 0.0, SIGMA_FLOOR_NM,
                 sd * 0.5 * (lo + hi))
    return _mean_log(_log_box_gauss(it.ev.birefringence_thickness_nm, d * lo, d * hi, sig))


def _n_mean_logl(ev, tab):
    sig = _sigma(ev.n_mean_sigma or 0.0, 2 * DATA_TOLERANCE)
    return _log_box_gauss(ev.n_mean, tab.n_mean_lo, tab.n_mean_hi, sig)


def _two_v_range(tab):
    """Each mineral's acute 2V range widened by `TWO_V_TOLERANCE_DEG`, within [0°, 90°]
    (NaN for isotropic minerals)."""
    return (np.maximum(tab.two_v_lo - TWO_V_TOLERANCE_DEG, 0.0),
            np.minimum(tab.two_v_hi + TWO_V_TOLERANCE_DEG, 90.0))


def _two_v_logl(two_v, sigma, tab):
    """(M,) log-likelihood of a measured acute 2V (degrees): a Gaussian against the
    mineral's (widened) range; an isotropic mineral, which shows no figure, `SIGN_FLOOR`
    times a flat density over 0–90°."""
    lo, hi = _two_v_range(tab)
    sig = _sigma(sigma or 0.0, TWO_V_FLOOR_DEG)
    with np.errstate(invalid="ignore"):
        logl = _log_box_gauss(two_v, np.nan_to_num(lo), np.nan_to_num(hi), sig)
    return np.where(tab.isotropic, math.log(SIGN_FLOOR / 90.0), logl)


def _two_e_range(tab):
    """Each mineral's 2E range widened by `TWO_E_TOLERANCE_DEG`, within [0°, 180°] (NaN
    for isotropic minerals)."""
    return (np.maximum(tab.two_e_lo - TWO_E_TOLERANCE_DEG, 0.0),
            np.minimum(tab.two_e_hi + TWO_E_TOLERANCE_DEG, 180.0))


def _two_e_logl(two_e, sigma, tab):
    """(M,) log-likelihood of a measured 2E in air (degrees), as `_two_v_logl` is of a 2V:
    a Gaussian against the mineral's (widened) range of 2 asin(n_β sin V)."""
    lo, hi = _two_e_range(tab)
    sig = _sigma(sigma or 0.0, TWO_V_FLOOR_DEG)
    with np.errstate(invalid="ignore"):
        logl = _log_box_gauss(two_e, np.nan_to_num(lo), np.nan_to_num(hi), sig)
    return np.where(tab.isotropic, math.log(SIGN_FLOOR / 180.0), logl)


# How often a grain of a mineral is seen to change colour in plane-polarised light as the
# stage turns, by the strength the handbooks give its pleochroism (the words of the data's
# ``pleochroism``): never (none), in some grains (none to weak, or only in coloured
# varieties), often (weak), nearly always (moderate, strong; not in sections normal to an
# optic axis, which show one colour).
PLEOCHROIC_P = {"none": 0.03, "variable": 0.3, "weak": 0.6, "moderate": 0.85,
                "strong": 0.9}


def pleochroism_class(text: str) -> str:
    """The class of `PLEOCHROIC_P` of a mineral's ``pleochroism`` description."""
    t = (text or "").strip().lower()
    head = re.split(r"[:;,(]", t, maxsplit=1)[0].strip()
    if head in ("", "none") or head.startswith("none in"):
        return "none"
    if head.startswith("none") or " in " in f" {head} " or head.startswith("very weak"):
        return "variable"
    if "strong" in head:
        return "strong" if head == "strong" else "moderate"
    if "moderate" in head:
        return "moderate"
    return "weak"


@functools.lru_cache(maxsize=64)
def pleochroic_p(names) -> np.ndarray:
    """Each candidate's `PLEOCHROIC_P` (isotropic minerals: never)."""
    out = []
    for n in names:
        e = entry(n)
        iso = getattr(e, "optic_class", "") == "isotropic"
        out.append(PLEOCHROIC_P["none" if iso else pleochroism_class(e.pleochroism)])
    return np.asarray(out)


def _pleochroic_logl(seen: bool, names):
    p = pleochroic_p(tuple(names))
    return np.log(p if seen else 1.0 - p)


def _sign_logl(sign, tab):
    agree = (tab.sign == (1 if sign == "+" else -1)) | (tab.varies & ~tab.isotropic)
    return np.where(agree, 0.0, math.log(SIGN_FLOOR))


# ------------------------------------------------------------------------------------------
# The support test behind `no_good_match`


def _distance(x, lo, hi):
    return max(lo - x, 0.0, x - hi)


def _support_chi2(items, signs, tab, b, two_vs=(), two_es=()):
    """Σ z² over the evidence for mineral index ``b`` (z: the distance from each
    measurement to the nearest value the mineral can give, in standard errors), the
    number of terms, and whether a measured sign (or a 2V, for an isotropic mineral)
    contradicts it. ``two_vs``: the measured ``(2V, σ)`` pairs, degrees."""
    r = tab.rows[b]
    z2, k = 0.0, 0
    v_lo, v_hi = (float(v[b]) for v in _two_v_range(tab))
    for x, s in two_vs:
        if not r.isotropic:
            z2 += (_distance(x, v_lo, v_hi) / float(_sigma(s or 0.0, TWO_V_FLOOR_DEG))) ** 2
            k += 1
    e_lo, e_hi = (float(v[b]) for v in _two_e_range(tab))
    for x, s in two_es:
        if not r.isotropic:
            z2 += (_distance(x, e_lo, e_hi) / float(_sigma(s or 0.0, TWO_V_FLOOR_DEG))) ** 2
            k += 1
    for it in items:
        ev, d, sd = it.ev, it.d * 1e3, it.sd * 1e3
        if ev.retardation_nm is not None or ev.lower_bound_nm is not None:
            if (ev.retardation_nm is not None and ev.tilt_deg is not None
                    and not r.biaxial):
                y, dy = _tilted(it, tab)
                lo, hi = d * y[b].min(), d * y[b].max()
                ym, dym = y[b].max(), np.abs(dy[b]).max()
                extra = d * dym * math.radians(ev.tilt_sigma_deg or 0.0)
            else:
                lo, hi, ym, extra = 0.0, d * tab.app_max[b], tab.app_max[b], 0.0
            x = ev.retardation_nm if ev.retardation_nm is not None else ev.lower_bound_nm
            dist = _distance(x, lo, hi) if ev.retardation_nm is not None else max(x - hi, 0)
            sig = float(_sigma(ev.retardation_sigma_nm or 0.0, SIGMA_FLOOR_NM, sd * ym, extra))
            z2, k = z2 + (dist / sig) ** 2, k + 1
        if ev.birefringence is not None:
            sig = float(_sigma(ev.birefringence_sigma or 0.0, BIREFRINGENCE_FLOOR))
            z2 += (_distance(ev.birefringence, r.delta_lo, r.delta_hi) / sig) ** 2
            k += 1
        if ev.birefringence_thickness_nm is not None:
            x = ev.birefringence_thickness_nm
            near = min(max(x / max(d, 1e-300), r.delta_lo), r.delta_hi)
            sig = float(_sigma(ev.birefringence_thickness_sigma_nm or 0.0, SIGMA_FLOOR_NM,
                               sd * near))
            z2 += (_distance(x, d * r.delta_lo, d * r.delta_hi) / sig) ** 2
            k += 1
        if ev.n_mean is not None:
            sig = float(_sigma(ev.n_mean_sigma or 0.0, 2 * DATA_TOLERANCE))
            z2 += (_distance(ev.n_mean, r.n_mean_lo, r.n_mean_hi) / sig) ** 2
            k += 1
    contradicted = any(
        s is not None and (r.isotropic or (not r.varies and r.sign != (1 if s == "+" else -1)))
        for s in signs
    ) or (r.isotropic and bool(two_vs or two_es))
    return z2, k, contradicted
