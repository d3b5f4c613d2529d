"""How well a fit explains its image, and standard errors that allow for correlated
residuals.

- `image_noise`: the noise of an image estimated from the image itself (Immerkær's
  operator with a robust spread): what a perfect model would leave.
- `goodness`: R² (in linear RGB, against the weighted mean colour), the reduced χ² against
  that noise, the residual's correlation length, and a verdict.
- `sandwich_covariance`: the spatial heteroscedasticity-and-autocorrelation-consistent
  (HAC, Conley 1999) sandwich ``H⁻¹ M H⁻¹`` for a least-squares fit to an image, with
  ``H = JᵀJ`` and ``M = Σ_ij k(i − j) g_i g_jᵀ`` over the per-pixel scores
  ``g_i = Σ_c J_ic r_ic`` (a Bartlett kernel ``k`` whose width follows the residual's own
  correlation length). Independent pixels give back the delta method ``s² (JᵀJ)⁻¹``;
  blur, resampling and JPEG, which make neighbouring residuals move together, and model
  error, which leaves structured residuals, widen it as they should.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["image_noise", "Quality", "goodness", "correlation_length", "sandwich_covariance"]


def image_noise(image, weight=None) -> float:
    """The noise standard deviation of an (H, W, 3) linear-RGB image, per channel value,
    estimated from the image itself: Immerkær's (1996) operator
    ``[[1, −2, 1], [−2, 4, −2], [1, −2, 1]]`` (blind to planes and to smooth curvature, 6σ
    on white noise) with a robust spread, 1.4826 × the median absolute value / 6, over the
    weighted pixels and the channels. Structure finer than a few pixels counts as noise
    too (an upper bound where the image holds such detail); correlated noise (blur, JPEG),
    which has little power at the finest scale, is underestimated."""
    img = np.asarray(image, float)
    if img.shape[0] < 3 or img.shape[1] < 3:
        return 0.0
    k = np.array([[1.0, -2.0, 1.0], [-2.0, 4.0, -2.0], [1.0, -2.0, 1.0]])
    h, w = img.shape[:2]
    resp = sum(k[i, j] * img[i:h - 2 + i, j:w - 2 + j] for i in range(3) for j in range(3))
    if weight is not None:
        wt = np.asarray(weight) > 0
        ok = np.ones((h - 2, w - 2), bool)
        for i in range(3):
            for j in range(3):
                ok &= wt[i:h - 2 + i, j:w - 2 + j]
        resp = resp[ok]
    if resp.size == 0:
        return 0.0
    return float(1.4826 * np.median(np.abs(resp)) / 6.0)


def correlation_length(residual, weight) -> float:
    """The residual's correlation length in pixels: the smallest lag at which its
    normalised autocorrelation (averaged over the channels and over directions) falls
    below 1/e, interpolated; 0 for white noise."""
    r = np.asarray(residual, float) * (np.asarray(weight) > 0)[..., None]
    h, w = r.shape[:2]
    f = np.fft.rfft2(r - r.mean((0, 1)), s=(2 * h, 2 * w), axes=(0, 1))
    ac = np.fft.irfft2(np.abs(f) ** 2, s=(2 * h, 2 * w), axes=(0, 1)).sum(-1)
    if ac[0, 0] <= 0:
        return 0.0
    ac = ac / ac[0, 0]
    n = max(2, min(h, w) // 2)
    lags = np.arange(1, n)
    # the mean over the four axis directions (±x, ±y) at each lag
    prof = 0.25 * (ac[lags, 0] + ac[0, lags] + ac[-lags, 0] + ac[0, -lags])
    below = np.nonzero(prof < np.exp(-1))[0]
    if below.size == 0:
        return float(n)
    j = below[0]
    if j == 0:
        return float(max(0.0, (1 - np.exp(-1)) / max(1 - prof[0], 1e-9)))
    a, b = prof[j - 1], prof[j]
    return float(lags[j - 1] + (a - np.exp(-1)) / max(a - b, 1e-12))


class Quality(NamedTuple):
    """How well a fit explains its target.

    Attributes:
        r2: 1 − Σw r² / Σw (t − t̄)², in linear RGB over the weighted pixels.
        chi2_reduced: Σw r² / (dof · σ²) with σ the image's own noise (`image_noise`):
            ≈ 1 when the model explains the image to its noise, ≫ 1 with structured
            residuals (model or camera error).
        noise: σ, the image's noise estimate (linear RGB).
        rms: the weighted RMS residual (linear RGB).
        correlation_px: the residual's correlation length, pixels of the fitted image.
        n_effective: the effective number of independent pixels: the count divided by
            the correlation area (≥ 1).
        verdict: ``"good"``, ``"fair"`` or ``"poor"``.
        reasons: why the verdict is not good, or why the fit is not believable, in words.
    """

    r2: float
    chi2_reduced: float
    noise: float
    rms: float
    correlation_px: float
    n_effective: float
    verdict: str
    reasons: tuple = ()

    def to_dict(self):
        return dict(self._asdict(), reasons=list(self.reasons))


R2_GOOD = 0.9   # below: "fair"
R2_POOR = 0.6   # below: "poor", and the fit is not believed


def goodness(target, fitted, weight, n_params, noise=None, reasons=()) -> Quality:
    """The `Quality` of a fit of ``fitted`` to ``target`` ((..., 3) arrays, an image
    (H, W, 3) for the correlation length) with per-sample ``weight``."""
    t = np.asarray(target, float).reshape(-1, 3)
    f = np.asarray(fitted, float).reshape(-1, 3)
    w = np.asarray(weight, float).reshape(-1)
    sel = w > 0
    wt = w[sel, None]
    mean = (wt * t[sel]).sum(0) / wt.sum()
    ss_res = float((wt * (f[sel] - t[sel]) ** 2).sum())
    ss_tot = float((wt * (t[sel] - mean) ** 2).sum())
    r2 = 1.0 - ss_res / max(ss_tot, 1e-300)
    m = 3 * int(sel.sum())
    dof = max(m - n_params, 1)
    rms = float(np.sqrt(ss_res / max(wt.sum() * 3, 1e-300)))
    if noise is None:
        noise = image_noise(np.asarray(target, float), weight) if np.ndim(target) == 3 else rms
    chi2 = ss_res / dof / max(noise, 1e-6) ** 2
    if np.ndim(target) == 3:
        corr = correlation_length(np.asarray(fitted) - np.asarray(target), weight)
        n_eff = max(1.0, sel.sum() / max(1.0, np.pi * corr**2))
    else:
        corr, n_eff = 0.0, float(sel.sum())
    reasons = list(reasons)
    if r2 < R2_POOR:
        verdict = "poor"
        reasons.insert(0, f"the model does not explain the image (R² = {r2:.2f}): a biaxial "
                          "or strained crystal, the wrong material or a camera the model "
                          "lacks")
    elif r2 < R2_GOOD:
        verdict = "fair"
        reasons.insert(0, f"structured residuals (R² = {r2:.2f}, χ² = {chi2:.3g} × the "
                          "image's noise)")
    else:
        verdict = "good" if not reasons else "fair"
    return Quality(r2, float(chi2), float(noise), rms, float(corr), float(n_eff), verdict,
                   tuple(reasons))


def _bartlett(length):
    """A 2-D Bartlett (triangular) kernel of half-width ``length`` (>= 1) pixels, whose
    Fourier transform is non-negative (so the meat stays positive semi-definite)."""
    k = np.arange(-length, length + 1)
    tri = 1.0 - np.abs(k) / (length + 1)
    return np.outer(tri, tri)


def sandwich_covariance(jac, residual, shape, bandwidth, prior_variance=0.0):
    """The HAC sandwich covariance of a least-squares fit to an image.

    Arguments:
        jac: (R, p) Jacobian of the residual vector; its first ``3 H W`` rows are the
            pixels' (row-major, RGB interleaved), any rows after them are priors
            (pseudo-observations, independent).
        residual: (R,) the residual vector at the optimum, the same layout.
        shape: (H, W) of the image.
        bandwidth: the kernel's half-width in pixels (0: independent pixels, White's
            heteroscedasticity-consistent sandwich).
        prior_variance: the variance of a prior row's pseudo-observation (its scale
            squared: a prior residual ``z · scale`` with z a standard score).

    Returns:
        (p, p) covariance of the fitted (unconstrained) parameters.
    """
    h, w = shape
    jac = np.asarray(jac, float)
    r = np.asarray(residual, float)
    n = 3 * h * w
    jp, rp = jac[:n], r[:n]
    jq = jac[n:]
    bread = jac.T @ jac
    g = (jp * rp[:, None]).reshape(h, w, 3, -1).sum(2)  # (H, W, p) per-pixel scores
    L = int(round(bandwidth))
    if L >= 1:
        k = _bartlett(L)
        s = (h + 2 * L, w + 2 * L)
        fk = np.fft.rfft2(k, s=s)
        fg = np.fft.rfft2(g, s=s, axes=(0, 1))
        conv = np.fft.irfft2(fg * fk[..., None], s=s, axes=(0, 1))[L:L + h, L:L + w]
        meat = np.einsum("hwa,hwb->ab", g, conv)
        meat = 0.5 * (meat + meat.T)
    else:
        meat = np.einsum("hwa,hwb->ab", g, g)
    if jq.shape[0]:
        # a prior's pseudo-observation is independent of the pixels and of the others
        meat = meat + prior_variance * (jq.T @ jq)
    # the meat of a fit to noise must be PSD: drop what the FFT's rounding made negative
    vals, vecs = np.linalg.eigh(meat)
    meat = (vecs * np.maximum(vals, 0.0)) @ vecs.T
    hinv = np.linalg.pinv(bread)
    return hinv @ meat @ hinv
