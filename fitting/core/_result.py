"""`FitResult`: what a fit returns."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["FitResult"]


def _jsonable(v):
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (np.floating, float)):
        return None if not math.isfinite(float(v)) else float(v)
    if isinstance(v, (np.integer, int)) and not isinstance(v, bool):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


@dataclass(frozen=True)
class FitResult:
    """The result of a fit.

    Attributes:
        kind: ``"conoscopic"`` or ``"orthoscopic"``.
        params: every value, fitted or fixed, in API units (degrees, nm, µm, pixels).
        uncertainty: standard errors under the same keys, from the Jacobian at the
            optimum scaled by the residual variance, ``s² (JᵀJ)⁻¹`` with
            ``s² = |r|²/(m − p)`` (0 for fixed values). Neighbouring pixels of a blurred
            or JPEG-compressed photograph are correlated, so these are optimistic there.
        fitted: the names of the fitted parameters.
        rendered: the best-fit image as the camera sees it, linear RGB — (H, W, 3) for a
            conoscopic fit (at its working resolution), (N, 3) mean colours for an
            orthoscopic stack.
        target: the target the fit saw, the same shape (after any downsampling).
        weight: the weight of each sample (the mask), (H, W) or (N,).
        cost: the sum of squared (weighted) residuals at the optimum.
        success: whether the solver converged.
        message: the solver's words.
        steps: the solver's steps in the best basin.
        alternatives: the runner-up basins, best first: dicts with ``params`` and
            ``cost_ratio`` (cost / best cost; near 1 means the image cannot tell them
            apart).
        sign: the optic sign ``"+"``/``"-"`` where the fit could tell it, else None.
        sign_evidence: the cost ratio of the best fit with the other sign (> 1: the other
            sign fits worse by that factor), where measured.
        high_order: True where the retardation is past what the colours pin down: then
            ``retardation_nm`` is a lower bound.
        notes: what the fit could not tell (ambiguities), in words.
        quality: how well the fit explains its target (`fitting.core._quality.Quality`: R²,
            χ² against the image's own noise, the residual's correlation length, the
            effective number of independent pixels, a verdict ``"good"``/``"fair"``/
            ``"poor"`` and its reasons), where measured.
        geometry: the photograph's geometry as the fit saw it (conoscopic: ``rim`` —
            ``"whole"``, ``"clipped"``, ``"none"`` or ``"given"`` —, the working ``grid``,
            its ``cell_px`` (rows, columns) and the ``frame`` (H, W)), where measured.
        orientation: a biaxial conoscopic fit's indicatrix, a (3, 3) rotation whose
            columns are X, Y, Z (the α, β, γ vibration directions) in the image frame of
            the fit's azimuths (x right, y up, z towards the observer), the acute
            bisectrix pointing up; the indicatrix is symmetric under turns of 180° about
            its axes, so the columns' signs are conventional. None otherwise.
        crystal_evidence: with ``fit_conoscopic(..., crystal="auto")``, the χ² of the
            crystal class not chosen over the chosen one's (`choose_crystal`); else None.
    """

    kind: str
    params: dict
    uncertainty: dict
    fitted: tuple
    rendered: np.ndarray
    target: np.ndarray
    weight: np.ndarray
    cost: float
    success: bool
    message: str
    steps: int
    alternatives: list = field(default_factory=list)
    sign: str | None = None
    sign_evidence: float | None = None
    high_order: bool = False
    notes: tuple = ()
    quality: object = None
    geometry: dict | None = None
    orientation: np.ndarray | None = None
    crystal_evidence: float | None = None

    def _get(self, name):
        return self.params.get(name)

    @property
    def tilt_deg(self):
        """The optic axis' tilt from the section normal, degrees (None if not fitted)."""
        return self._get("tilt_deg")

    @property
    def azimuth_deg(self):
        """The optic axis' azimuth, degrees from +x towards +y (None if not known)."""
        return self._get("azimuth_deg")

    @property
    def retardation_nm(self):
        """The retardation d·|n_e(t) − n_o| at normal incidence, nm (a lower bound when
        `high_order`)."""
        return self._get("retardation_nm")

    @property
    def thickness_um(self):
        return self._get("thickness_um")

    @property
    def polarizer_deg(self):
        """The polariser's direction in the image, degrees (mod 90 without an accessory)."""
        return self._get("polarizer_deg")

    @property
    def slow_axis_deg(self):
        """The slow vibration direction at stage 0, degrees mod 180 (orthoscopic)."""
        return self._get("slow_axis_deg")

    @property
    def two_v_deg(self):
        """The acute 2V in degrees (a biaxial fit: fitted, or the material's), else None."""
        return self._get("two_v_deg")

    @property
    def crystal(self):
        """A conoscopic fit's crystal class, ``"uniaxial"`` or ``"biaxial"`` (None for
        orthoscopy); with ``crystal="auto"``, ``crystal_evidence`` is the other class'
        χ² over this one's."""
        if self.kind != "conoscopic":
            return None
        return "uniaxial" if self.orientation is None else "biaxial"

    @property
    def optic_sign(self):
        """``"+"``/``"-"`` where the fit could tell it (as `sign`), else None."""
        return self.sign

    @property
    def birefringence(self):
        return self._get("birefringence")

    @property
    def residual(self) -> np.ndarray:
        """``rendered − target``, where the weight is non-zero (0 elsewhere)."""
        w = self.weight[..., None] > 0
        return np.where(w, self.rendered - self.target, 0.0)

    def to_dict(self) -> dict:
        """A JSON-ready summary (no images)."""
        return _jsonable(dict(
            kind=self.kind, params=self.params, uncertainty=self.uncertainty,
            fitted=list(self.fitted), cost=self.cost, success=self.success,
            message=self.message, steps=self.steps, alternatives=self.alternatives,
            sign=self.sign, sign_evidence=self.sign_evidence, high_order=self.high_order,
            notes=list(self.notes),
            quality=None if self.quality is None else self.quality.to_dict(),
            geometry=self.geometry,
            orientation=None if self.orientation is None else self.orientation.tolist(),
            crystal=self.crystal, crystal_evidence=self.crystal_evidence,
        ))

    def __str__(self):
        lines = [f"{self.kind} fit: {'converged' if self.success else 'NOT BELIEVED'} "
                 f"({self.steps} steps, cost {self.cost:.4g})"]
        if not self.success:
            lines.append(f"  {self.message}")
        if self.quality is not None:
            q = self.quality
            lines.append(f"  quality {q.verdict}: R² {q.r2:.3f}, χ² {q.chi2_reduced:.3g} × the "
                         f"image's noise ({q.noise:.2g}), residuals correlated over "
                         f"{q.correlation_px:.2g} px")
        for k in self.fitted_api_keys():
            v, s = self.params[k], self.uncertainty.get(k, 0.0)
            if v is not None:
                lines.append(f"  {k:28s} {v:12.5g} ± {s:.2g}")
        if self.sign is not None:
            evidence = ("" if self.sign_evidence is None
                        else f" (other sign: cost × {self.sign_evidence:.3g})")
            lines.append(f"  optic sign {self.sign}{evidence}")
        if self.high_order:
            lines.append("  high order: retardation_nm is a lower bound")
        for a in self.alternatives[:2]:
            lines.append(f"  runner-up basin: cost × {a['cost_ratio']:.3g}")
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)

    def fitted_api_keys(self):
        return [k for k in self.params if self.uncertainty.get(k, 0.0) > 0 or k in self.fitted]

    def plot(self, path=None):
        """Target, fit and residual side by side (a matplotlib Figure; saved if ``path``)."""
        from matplotlib.figure import Figure

        from tsjax import srgb_encode

        def show(img):
            return np.asarray(srgb_encode(np.clip(np.asarray(img, float), 0.0, 1.0)))

        t, r = self.target, self.rendered
        if t.ndim == 2:  # a stack of mean colours: one swatch per image
            t, r = t[None], r[None]
        res = np.abs(np.where(self.weight[..., None] > 0, r - t, 0.0)) if self.weight.ndim == \
            t.ndim - 1 else np.abs(r - t)
        scale = max(float(np.max(res)), 1e-6)
        fig = Figure(figsize=(10, 3.6))
        for i, (img, title) in enumerate([(show(t), "target"), (show(r), "fit"),
                                          (res / scale, f"|residual| (× {1 / scale:.3g})")]):
            ax = fig.add_subplot(1, 3, i + 1)
            # a working grid's cells are the photograph's rectangles: show its aspect
            cell = (self.geometry or {}).get("cell_px", (1.0, 1.0))
            ax.imshow(np.clip(img, 0, 1), interpolation="nearest", aspect="auto" if
                      self.kind == "orthoscopic" else cell[0] / cell[1])
            ax.set_title(title)
            ax.set_xticks([])
            ax.set_yticks([])
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=100)
        return fig
