"""`fit_orthoscopic`: retardation, slow direction and (with the material and thickness)
the optic axis of one grain from a series of orthoscopic images."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

import tsjax

from ..core._common import (
    Bound,
    as_fit_accessory,
    as_material,
    as_target,
    check_mask,
    per_image,
    rgb_weights,
    tabulated,
)
from ..core._engine import PRE_GAINS, Camera, result_message, solve, successful
from ..core._params import Param
from ..core._result import FitResult
from ._model import (
    _NOMINAL_UM,
    _PRIOR_WEIGHT,
    _REFERENCE_NM,
    _derive,
    _model,
    _quartz_relative_dispersion,
)

__all__ = ["fit_orthoscopic"]

_PLATE_RANGE = (480.0, 620.0)   # a first-order red plate's retardation, nm (makers: 530–560)
# the rich camera's look: its bounds (an S-curve from none to strong, saturation from a
# little less to a vivid boost, the lamp from bluer than daylight to tungsten's 2850 K
# when the illuminant given is D65) and the looks every start is tried with
_LED_SHARE = ("bounded", -0.25, 1.25)  # a share: 0 and 1 are natural (not demoted)
_RICH_BOUNDS = {"tone": ("bounded", -0.2, 0.8), "saturation": ("bounded", 0.8, 1.8),
                "lamp_mired": ("bounded", -250.0, 450.0)}
_LOOK_NAMES = ("tone", "saturation", "lamp_mired", "lamp_led")
_LOOKS = ((0.0, 1.0, 0.0, 0.0), (0.35, 1.3, 0.0, 0.0), (0.35, 1.3, 200.0, 0.0),
          (0.35, 1.3, 0.0, 1.0))
_LED = "LED-B3"         # a white LED (blue pump and phosphor, 4100 K): the lamp's other part
_SIMPLE_RMS = 0.015     # camera="auto": the simple camera's rms residual, over the mean
                        # colour, past which the rich camera is tried (a plain stack's
                        # noise and Monte Carlo scatter leave 0.2–1.3 %; a vivid look or
                        # an unknown lamp 1.3–30 %)
_RICH_GAIN = 0.5        # and the cost factor by which it must do better to be kept


def _as_images(images, mask):
    """(N, 3) mean linear RGB of the grain in each image, and its (N,) weights."""
    if isinstance(images, np.ndarray) and images.ndim == 2 and images.shape[-1] == 3:
        colours = np.asarray(images, float)  # already mean colours
        if not np.all(np.isfinite(colours)):
            raise ValueError("images must be finite")
        return colours
    if isinstance(images, (np.ndarray, jax.Array)) and np.ndim(images) == 4:
        images = list(images)
    if not isinstance(images, (list, tuple)) or not images:
        raise ValueError("images must be a non-empty list of images, an (N, H, W, 3) stack "
                         "or (N, 3) mean colours")
    out = []
    for i, img in enumerate(images):
        a = as_target(img, f"images[{i}]", allow_constant=True)
        m = mask[i] if isinstance(mask, (list, tuple)) or (mask is not None and
                                                          np.ndim(mask) == 3) else mask
        w = check_mask(m, a.shape[:2], f"mask[{i}]" if m is not mask else "mask")
        out.append((a * w[..., None]).sum(axis=(0, 1)) / w.sum())
    return np.stack(out)


def _stage_harmonic(colours, stage_deg, polarizer_deg):
    """The extinction direction mod 90° (degrees) from the 4θ harmonic of the crossed
    images' brightness: I(θ) ∝ sin² 2(φ + θ − P), in closed form (least squares over
    the images); None when fewer than 3 distinct angles mod 90°."""
    theta = np.deg2rad(np.asarray(stage_deg, float))
    if len(np.unique(np.round(np.mod(stage_deg, 90.0), 3))) < 3:
        return None
    lum = colours.sum(axis=-1)
    a = np.stack([np.ones_like(theta), np.cos(4 * theta), np.sin(4 * theta)], axis=-1)
    (_, b, c), *_ = np.linalg.lstsq(a, lum, rcond=None)
    psi = np.arctan2(c, -b) / 4  # φ − P
    return float(np.rad2deg(psi) + polarizer_deg) % 90.0


def _on_bound(values, spec, margin=0.02):
    """Whether a bounded value sits on its bound: an implausible camera, lamp or dispersion
    that a wrong order hides behind."""
    for name, p in spec.items():
        if p.free and isinstance(p.kind, tuple) and name != "lamp_led":
            _, lo, hi = p.kind
            if min(values[name] - lo, hi - values[name]) < margin * (hi - lo):
                return True
    return False


def _demote_on_bounds(best, spec, bounds=True):
    """The solutions reordered: those the solver did not converge on after the others, then
    (``bounds``) those with a value on its bound."""
    order = sorted(range(len(best.costs)),
                   key=lambda i: (not successful(best.results[i]),
                                  bounds and _on_bound(best.values[i], spec),
                                  float(best.costs[i])))
    pick = lambda xs: [xs[i] for i in order]
    return best._replace(values=pick(best.values), derived=pick(best.derived),
                         sigma=pick(best.sigma), costs=best.costs[order],
                         results=pick(best.results), steps=best.steps[order],
                         fitted=pick(best.fitted))


def _inside(value, param, margin=1e-3):
    """A start strictly inside a bounded parameter's range."""
    if isinstance(param.kind, tuple):
        _, lo, hi = param.kind
        return float(np.clip(value, lo + margin * (hi - lo), hi - margin * (hi - lo)))
    return value


def _with_priors(fit, best, spec, data):
    """Every solution refined again with the priors at their proper weight.

    The first passes weigh the priors as 1e-3 residuals, which lets values that the colours
    barely see (a low order's dispersion, a lamp that a look can mimic) wander. Here each
    prior row is the residual's own scale s (s² = the best cost / dof) times the value's
    distance from its plain one in prior spreads: the cost becomes s² times −2 log of the
    posterior, and the orders compete on it. Where the colours cannot tell two orders
    apart, a lamp, look or dispersion far from plain ones is what tells them.
    """
    s = math.sqrt(max(float(best.costs.min()), 1e-30) / best.dof)
    free = [k for k, p in spec.items() if p.free]
    starts = {k: np.array([_inside(v[k], spec[k]) for v in best.values]) for k in free}
    return fit(spec, starts, np.arange(len(best.values)),
               {**data, "prior_weight": jnp.asarray(s)}, len(best.values))


def _merged(a, b):
    """Two sets of solutions as one, best first."""
    order = np.argsort(np.concatenate([a.costs, b.costs]), kind="stable")
    pick = lambda xs, ys: [(list(xs) + list(ys))[i] for i in order]
    costs = np.concatenate([a.costs, b.costs])[order]
    return a._replace(values=pick(a.values, b.values), derived=pick(a.derived, b.derived),
                      sigma=pick(a.sigma, b.sigma), costs=costs,
                      results=pick(a.results, b.results),
                      steps=np.concatenate([a.steps, b.steps])[order],
                      fitted=pick(a.fitted, b.fitted))


def fit_orthoscopic(images, *, stage_deg, accessory=None, material=None, thickness_um=None,
                    sign=None, polarizer_deg=0.0, analyzer_deg=90.0, n_in=1.0, n_out=1.0,
                    mounting=None, mask=None, solver=None, colour="gains", illuminant="D65",
                    fit_plate=True, stray_light=True, wavelength_bins=80, max_steps=200,
                    n_refine=None, max_retardation_nm=8000.0, camera="auto") -> FitResult:
    """Fit one grain seen in several orthoscopic images (stage turned, plate in or out).

    Arguments:
        images: the grain in each image: a list of images (paths, 8/16-bit sRGB-encoded
            arrays or float (H, W, 3) linear-RGB arrays; ``mask`` picks the grain), an
            (N, H, W, 3) stack, or (N, 3) mean linear-RGB colours.
        stage_deg: the stage angle of each image, degrees (N,).
        accessory: None or ``"gypsum"`` / a `tsjax.RetarderPlate`, one value or one per
            image (e.g. 4 images without the plate and 4 with it). The plate's retardation
            (within 480–620 nm) and its dispersion (a multiple of quartz's) are fitted.
        material: a mineral name or `tsjax.UniaxialMaterial`; its optic sign turns the slow
            direction into the c-axis azimuth, and with ``thickness_um`` the retardation
            into the tilt. A `tsjax.BiaxialMaterial` (or a biaxial mineral's name): the
            section is fitted as an unknown crystal's (retardation, slow direction, its
            birefringence dispersion), and with ``thickness_um`` its birefringence Γ/d is
            reported against the material's n_γ − n_α (``birefringence_fraction``; a
            section more birefringent than the mineral is not believed); the indicatrix
            orientation is not fixed by orthoscopy, and a note says so.
        thickness_um: the section's thickness in µm.
        sign: ``"+"`` or ``"-"``: the optic sign when the material is not given.
        polarizer_deg, analyzer_deg, n_in, n_out, mounting: as in `tsjax.Microscope`
            (default: bare crystal, no mounting — pass ``"standard"`` for a mounted one).
        mask: (H, W) or one per image: the grain's pixels.
        solver: any optimistix least-squares solver (default Levenberg–Marquardt).
        colour: ``"gains"`` or ``"matrix"``, the camera's colour model (closed form).
        illuminant: the lamp, as in `tsjax.render`.
        fit_plate: fit the plate's retardation and dispersion (else its nominal values).
        stray_light: fit unpolarised stray light (a fraction of the open white).
        wavelength_bins: wavelength samples over 380–780 nm.
        n_refine: how many of the global stage's basins are refined (default 4 with the
            simple camera, 24 with the rich one).
        max_retardation_nm: the largest retardation searched.
        camera: ``"simple"``: the colour model after the physics, nothing else (a plain
            camera, a known lamp). ``"rich"``: a camera as photographs come from, its
            look fitted too: gains before a tone curve (``log_gain_r/g/b``), an S-shaped
            ``tone`` (−0.2 to 0.8) and a ``saturation`` boost (0.8–1.8) on the encoded
            values, and the lamp's spectrum relative to ``illuminant``: tilted as a black
            body's by ``lamp_mired`` (−250 to 450 mired; tungsten is ~+200 from D65) after
            a share ``lamp_led`` (−0.25 to 1.25) of it is a white LED's. Each has a prior
            at the plain camera, weak in the search; in a last pass every solution is
            refined with the priors weighted by the residual's own scale (the cost is then
            −2 log of the posterior, up to that scale), which is how orders that the colours
            cannot tell apart are ranked. ``"auto"`` (default): the simple camera, then the
            rich one when the simple leaves more than 1.5 % of the colours unexplained
            (rms over the mean colour), kept if it halves the cost; a note says so.

    Returns:
        A `FitResult` with ``retardation_nm``, ``slow_axis_deg`` (the slow direction at
        stage 0, mod 180; without a plate it cannot be told from the fast one, and is given
        mod 90), ``azimuth_deg`` (the c-axis azimuth mod 180, when the sign is known),
        ``tilt_deg`` (material and thickness known; t and 180° − t look the same),
        ``apparent_birefringence`` (thickness known: Γ/d = |n_e(t) − n_o|, a lower bound
        of the birefringence), and ``high_order`` when the colours cannot pin the order:
        then ``retardation_nm`` is a lower bound. With the rich camera, orders that fit
        alike with another look are not a lower bound but an ambiguity: the best is
        reported, a note lists the others, and the uncertainties of ``retardation_nm``
        (and of the tilt and thickness) cover them.
    """
    colours = _as_images(images, mask)
    n = len(colours)
    stage = np.asarray(stage_deg, float).reshape(-1)
    if stage.shape != (n,) or not np.all(np.isfinite(stage)):
        raise ValueError(f"stage_deg must hold one finite angle per image ({n}), got "
                         f"{stage_deg!r}")
    accs = [as_fit_accessory(a) for a in per_image(accessory, n, "accessory")]
    plates = [a for a in accs if a is not None]
    if len({(float(a.retardation_550_nm), float(a.slow_axis_deg)) for a in plates}) > 1:
        raise ValueError("accessory: the images must share one plate (or none)")
    plate = plates[0] if plates else None
    material = as_material(material, biaxial=True)
    if sign not in (None, "+", "-"):
        raise ValueError(f"sign must be None, '+' or '-', got {sign!r}")
    biaxial = isinstance(material, tsjax.BiaxialMaterial)
    if biaxial:
        # a biaxial section at normal incidence is a linear retarder: its retardation,
        # slow direction and birefringence dispersion are fitted as an unknown crystal's;
        # the material's birefringence is checked against the result (`_biaxial_report`)
        if sign is not None:
            raise ValueError("sign: a biaxial material's slow direction is not its "
                             "optic axis' (give sign for uniaxial grains only)")
        # (the whole range is searched, so that a section more birefringent than the
        # mineral can tell a wrong material)
        biaxial_material, material = material, None
    if material is not None:
        msign = "+" if float(material.birefringence(_REFERENCE_NM)) > 0 else "-"
        if sign is not None and sign != msign:
            raise ValueError(f"sign {sign!r} contradicts the material's sign {msign!r}")
        sign = msign
    if thickness_um is not None and not (math.isfinite(thickness_um) and thickness_um > 0):
        raise ValueError(f"thickness_um must be positive, got {thickness_um}")
    for name, v in (("polarizer_deg", polarizer_deg), ("analyzer_deg", analyzer_deg)):
        try:
            finite = math.isfinite(float(v))
        except (TypeError, ValueError):
            finite = False
        if not finite:
            raise ValueError(f"{name} must be finite (an angle in degrees), got {v!r}")
    if colour not in ("gains", "matrix"):
        raise ValueError(f"colour must be 'gains' or 'matrix', got {colour!r}")
    if n < 2:
        raise ValueError("images: at least two images (stage angles) are needed")

    mode = "generic" if material is None else ("axis" if thickness_um is not None
                                                else "thickness")
    lam, rgb_w = rgb_weights(wavelength_bins, illuminant)
    table = np.unique(np.concatenate([lam, [550.0, 589.3]]))
    data = dict(
        lam=jnp.asarray(lam, float), rgb_weights=jnp.asarray(rgb_w, float),
        stage_deg=jnp.asarray(stage, float),
        has_plate=jnp.asarray([a is not None for a in accs], float),
        plate_slow_deg=jnp.asarray(float(plate.slow_axis_deg) if plate else 45.0),
        plate_dispersion=jnp.asarray(_quartz_relative_dispersion(table), float),
        table_nm=jnp.asarray(table, float),
        polarizer_deg=jnp.asarray(float(polarizer_deg)),
        analyzer_deg=jnp.asarray(float(analyzer_deg)),
        n_in=jnp.asarray(float(n_in)), n_out=jnp.asarray(float(n_out)),
        mounting=tsjax.Microscope(tsjax.Plate(tsjax.mineral("quartz"), 1.0),
                                  mounting=mounting).mounting,
        material=None if material is None else tabulated(material, lam),
        thickness_um=jnp.asarray(float(thickness_um or _NOMINAL_UM)),
        white=jnp.asarray(rgb_w.sum(axis=0) / 2, float),  # unpolarised white after one polar
    )
    data["sign"] = jnp.asarray(-1.0 if sign == "-" else 1.0)
    data["prior_weight"] = jnp.asarray(_PRIOR_WEIGHT)
    static = (("mode", mode), ("sign_known", sign is not None),
              ("thickness_known", thickness_um is not None))

    # --- parameters and the global stage ------------------------------------------
    spec = {}
    crossed = [i for i, a in enumerate(accs) if a is None]
    phi0 = _stage_harmonic(colours[crossed], stage[crossed], polarizer_deg) \
        if len(crossed) >= 3 else None
    phis = ([phi0, phi0 + 90.0] if phi0 is not None else list(np.arange(0.0, 180.0, 7.5)))
    if mode == "axis":
        spec["tilt_deg"] = Param(45.0, True, ("bounded", 0.0, 90.0))
        spec["azimuth_deg"] = Param(0.0, True, "angle")
        tilts = np.linspace(0.5, 89.5, 120)
        n_o, n_e = float(material.n_o(550.0)), float(material.n_e(550.0))
        t = np.deg2rad(tilts)
        gam = 1e3 * thickness_um * np.abs(
            n_o * n_e / np.sqrt((n_e * np.cos(t)) ** 2 + (n_o * np.sin(t)) ** 2) - n_o)
        off = 0.0 if sign == "+" else 90.0
        grid = [(tt, (p - off) % 180.0, g) for p in phis
                for tt, g in zip(tilts, gam, strict=True)]
        starts = {"tilt_deg": np.array([g[0] for g in grid]),
                  "azimuth_deg": np.array([g[1] for g in grid])}
        gammas = np.array([g[2] for g in grid])
        slow_of = np.array([g[1] + off for g in grid])
    else:
        spec["retardation_nm"] = Param(500.0, True, "log")
        spec["slow_axis_deg"] = Param(0.0, True, "angle")
        if mode == "generic":
            # the grain's birefringence dispersion as a multiple k of quartz's relative one,
            # Δn(λ)/Δn(550) = 1 + k (D_quartz(λ) − 1): calcite k ≈ 1.4, corundum 0.9. A
            # second shape term let the order slip by the plate's 550 nm in the benchmark;
            # rutile (k ≈ 6, steepening towards its absorption edge) is not matched: give
            # its material.
            spec["dispersion"] = Param(1.0, True, ("bounded", -1.0, 6.0))
        gam = np.geomspace(20.0, max_retardation_nm, 500)
        grid = [(p, g) for p in phis for g in gam]
        starts = {"slow_axis_deg": np.array([g[0] for g in grid]),
                  "retardation_nm": np.array([g[1] for g in grid])}
        gammas = np.array([g[1] for g in grid])
        slow_of = np.array([g[0] for g in grid])
    if plate is not None:
        g0 = float(plate.retardation_550_nm)
        g0 = min(max(g0, _PLATE_RANGE[0] + 1), _PLATE_RANGE[1] - 1)
        spec["plate_retardation_nm"] = Param(g0, fit_plate, ("bounded", *_PLATE_RANGE))
        spec["plate_dispersion"] = Param(1.0, fit_plate, ("bounded", -1.0, 4.0))
    if stray_light:
        spec["stray_light"] = Param(0.003, True, "square")
    if camera not in ("auto", "simple", "rich"):
        raise ValueError(f"camera must be 'auto', 'simple' or 'rich', got {camera!r}")
    rich_spec = {**spec, **{k: Param(0.0, True, "real") for k in PRE_GAINS},
                 "tone": Param(0.0, True, _RICH_BOUNDS["tone"]),
                 "saturation": Param(1.0, True, _RICH_BOUNDS["saturation"]),
                 "lamp_mired": Param(0.0, True, _RICH_BOUNDS["lamp_mired"]),
                 "lamp_led": Param(0.0, True, _LED_SHARE)}
    data["led_weights"] = jnp.asarray(rgb_weights(wavelength_bins, _LED)[1], float)
    # a basin is an order (a quarter of 550 nm of retardation) and a slow/fast choice
    basins = np.floor(gammas / 137.5).astype(int) * 4 + \
        np.round(np.mod(slow_of, 180.0) / 90.0).astype(int) % 2
    model = Bound(_model, static)
    derive = Bound(_derive, static)
    target = jnp.asarray(colours, float)
    weight = jnp.ones(n)
    fit = lambda spec, starts, basins, data=data, k=None: solve(
        model, derive, spec, data, target, weight, starts,
        camera=Camera(colour, background=False), solver=solver, max_steps=max_steps,
        n_refine=k or n_refine or (4 if spec is not rich_spec else 24), basins=basins)
    notes = []
    used = spec
    if camera != "rich":
        # a solution the solver did not converge on ranks after the others (one on a bound
        # need not: rutile's dispersion is at the generic model's limit)
        best = _demote_on_bounds(fit(spec, starts, basins), spec, bounds=False)
        rms = math.sqrt(float(best.costs[0]) / target.size) / max(float(target.mean()), 1e-6)
    if camera == "rich" or (camera == "auto" and rms > _SIMPLE_RMS):
        # Every start at a plain look, vivid ones and tungsten or LED light, each look its
        # own basin: a refinement does not find a look's basin from the plain one. Then
        # every order again from the best solution's camera (one camera took every image).
        k = len(_LOOKS)
        looks = {name: np.tile(np.array(_LOOKS)[:, j], len(gammas))
                 for j, name in enumerate(_LOOK_NAMES)}
        first = _demote_on_bounds(fit(
            rich_spec, {**{n: np.repeat(v, k) for n, v in starts.items()}, **looks},
            np.repeat(basins, k) * k + np.tile(np.arange(k), len(gammas))), rich_spec)
        # (a value that rounding put on its bound moved just inside: a start must be)
        cam = {n: _inside(first.values[0][n], rich_spec[n])
               for n in (*PRE_GAINS, *_LOOK_NAMES, "stray_light") if n in first.values[0]}
        rich = _merged(first, fit(rich_spec, {**starts, **cam}, basins))
        rich = _demote_on_bounds(_with_priors(fit, rich, rich_spec, data), rich_spec)
        if camera == "rich" or rich.costs[0] < _RICH_GAIN * best.costs[0]:
            if camera == "auto":
                notes.append(f"the simple camera left {100 * rms:.1f} % of the colours "
                             "unexplained: fitted with the rich camera (a tone curve, "
                             "saturation and the lamp's spectrum)")
            best, used = rich, rich_spec

    params = dict(best.derived[0])
    sigma = dict(best.sigma[0])
    alternatives = []
    indistinct = 1.0 + 9.0 / best.dof  # a cost ratio the residual noise cannot resolve
    high_order = False
    lower = params["retardation_nm"]
    ambiguous = []
    seen = [params]
    for i in range(1, len(best.costs)):
        a = best.derived[i]
        ratio = float(best.costs[i] / max(best.costs[0], 1e-30))
        if any(abs(a["retardation_nm"] / b["retardation_nm"] - 1) < 0.02 and
               abs((a["slow_axis_deg"] - b["slow_axis_deg"] + 90) % 180 - 90) < 1.0
               for b in seen):
            continue  # a basin reached twice
        seen.append(a)
        alternatives.append(dict(params=a, cost_ratio=ratio))
        # with the simple camera, a solution the solver did not converge on is no rival
        # order (the rich camera's are: behind an implausible camera a wrong order hides,
        # and its uncertainty covers them)
        implausible = used is spec and not successful(best.results[i])
        if abs(a["retardation_nm"] / params["retardation_nm"] - 1) > 0.1 and \
                ratio < indistinct and not implausible:
            ambiguous.append(a)
            lower = min(lower, a["retardation_nm"])
    if ambiguous and used is spec:
        # a plain camera: orders that fit alike are the whites of high order
        high_order = True
        params["retardation_nm"] = lower
        if "apparent_birefringence" in params:  # a lower bound too
            params["apparent_birefringence"] = lower / (1e3 * float(thickness_um))
        notes.append("high order: the colours do not pin the order; retardation_nm is a "
                     "lower bound")
    elif ambiguous:
        # a free camera can make other orders' colours: the order is not pinned, and the
        # uncertainty covers the alternatives
        for name in ("retardation_nm", "tilt_deg", "thickness_um", "apparent_birefringence"):
            if name in params:
                spread = max(abs(a[name] - params[name]) for a in ambiguous)
                sigma[name] = max(sigma[name], spread / 2)
        others = ", ".join(f"{a['retardation_nm']:.0f}" for a in ambiguous)
        notes.append(f"order ambiguous: retardations {others} nm fit as well with another "
                     "camera; the uncertainty covers them (give the lamp and camera, or "
                     "fewer unknowns, to pin the order)")
    if plate is None:
        notes.append("without the plate the slow direction cannot be told from the fast "
                     "one: slow_axis_deg is known mod 90")
    if mode == "axis":
        notes.append("the c-axis may dip either way (tilt t and 180° − t look the same at "
                     "normal incidence)")
    success_reason = None
    if biaxial:
        success_reason = _biaxial_report(biaxial_material, params, sigma, thickness_um,
                                         notes, high_order)
    elif sign is None:
        notes.append("optic sign unknown: no c-axis azimuth (give material or sign)")
    return FitResult(
        kind="orthoscopic", params=params, uncertainty=sigma,
        fitted=tuple(k for k, p in used.items() if p.free), rendered=best.fitted[0],
        target=np.asarray(colours), weight=np.ones(n), cost=float(best.costs[0]),
        success=successful(best.results[0]) and success_reason is None,
        message=success_reason or result_message(best.results[0]),
        steps=int(best.steps[0]), alternatives=alternatives, sign=sign,
        high_order=high_order, notes=tuple(notes),
    )


def _biaxial_report(material, params, sigma, thickness_um, notes, high_order=False):
    """What a biaxial grain's stack says of its section: with the thickness, the section's
    birefringence Γ/d against the material's n_γ − n_α, as ``birefringence_fraction`` (= sin
    θ₁ sin θ₂ to first order, θ the wave normal's angles to the two optic axes: 0 looking
    down an optic axis, 1 in a section holding X and Z); and what it cannot fix. Returns a
    reason not to believe the fit, or None."""
    notes.append(f"biaxial ({material.name}): retardation_nm and slow_axis_deg are the "
                 "section's (n_slow − n_fast of the indicatrix section normal to the light); "
                 "an orthoscopic stack does not fix the indicatrix orientation (three "
                 "angles): the section's birefringence leaves a curve of wave normals and "
                 "the extinction a turn about each, so give a conoscopic figure "
                 "(fit_conoscopic) for the orientation, 2V and the sign")
    if material.absorbing:
        notes.append(f"{material.name}'s absorption is not modelled here: the section is "
                     "fitted as a clear retarder, its body colour left to the camera's "
                     "gains")
    if thickness_um is None:
        return None
    top = float(material.birefringence(_REFERENCE_NM))
    fraction = params["apparent_birefringence"] / top
    params["birefringence_fraction"] = fraction
    sigma["birefringence_fraction"] = sigma.get("apparent_birefringence", 0.0) / top
    excess = params["apparent_birefringence"] - top
    allowed = 3.0 * sigma.get("apparent_birefringence", 0.0) + 0.05 * top
    if excess > allowed and not high_order:  # (a high order's is a lower bound)
        return (f"the section's birefringence {params['apparent_birefringence']:.4f} exceeds "
                f"{material.name}'s largest, n_γ − n_α = {top:.4f}: another mineral, a "
                "thicker section or a wrong order")
    return None
