"""`fit_conoscopic`: the optic axis, the retardation scale and a photograph's geometry from
one interference figure.

The aperture's rim (K = NA, the pupil's edge; the geometry and the forward model are
`fitting.conoscopic._model`'s) may be whole, clipped by the frame, or outside it: with no
rim in view, the frame's centre is taken as the axis (a prior of 3 % of the frame, which
the standard errors carry) and the scale comes from the rings.

The photograph is averaged onto a fixed working grid (`fitting.conoscopic._working`): a
coarse one for the global search, then a finer one chosen by the ring density for the last
steps, so the compiled programs depend on the grids, never on the photograph's size.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

import tsjax
from tsjax.internal import kernel_options

from ..core import _quality
from ..core._common import (
    Bound,
    as_fit_accessory,
    as_material,
    as_target,
    check_mask,
    rgb_weights,
    tabulated,
)
from ..core._engine import Camera, HostLevenbergMarquardt, result_message, solve, successful
from ..core._params import Param
from ..core._result import FitResult
from . import _detect, _working
from . import _model as _model_mod
from ._model import _PRIOR_SCALE, _blur, _derive, _model, _orders

__all__ = ["fit_conoscopic"]

_CENTRE_PRIOR = 0.03   # with no rim in view: the axis at the frame's centre, ± 3 % of it
_FINE_STEPS = 12       # Levenberg–Marquardt steps on the fine grid
_TONE_STARTS = (0.0, 0.35)  # the rich camera's trial: a plain and a vivid S-curve
_SQUARE_FLOOR = 0.01   # px: the least start of a free blur (see `_inside`)
_CAMERA_SPREAD_MAX = 10.0  # the two cameras' half-difference counted up to this many σ
_EXTRA_ROUNDS = 3      # more last-step rounds where the solver ran out of steps
_STRUCTURED_CHI2 = 4.0  # residuals this many times the image's noise: try the rich camera
_RANK_GRID = 48        # the global stage ranks its starts on this grid ...
_RANK_BINS = 12        # ... with this many wavelengths
_COARSE_BINS = 16      # the coarse stage's wavelengths (the fine stage has them all)
_MAX_ORDER = 12        # pixels past this order are not fitted (white: no information)
_VISIBLE_ORDERS = 8    # fringes past this order wash out in white light: not resolved
# the global stage's d·|Δn| in nm, 4 % apart: coarser steps misplace the outer rings
# enough that a washed-out high-order start scores better than the right one
# (up to 200 µm: a thick plate photographed with ~10 orders in view)
_RETARDATION_GRID_NM = np.geomspace(40.0, 200000.0, 218)
_SIGN_EVIDENCE = 1.05  # the cost ratio of the other sign needed to claim the optic sign
_RANK_BLUR_PX = 1.0    # the blur (working cells) at which the global stage ranks starts
_PRERANK_GRID = 48     # a biaxial figure's starts are first scored on this grid ...
_PRERANK_BINS = 8      # ... with this many wavelengths, and the starts of the ...
_PRERANK_KEEP = 64     # ... best basins ranked on `_RANK_GRID` (× polariser offsets)

def fit_conoscopic(image, *, material=None, thickness_um=None, na=0.85, polarizer_deg=None,
                   accessory=None, mask=None, solver=None, colour="gains", gamma=False,
                   background=True, vignetting=True, robust=None, illuminant="D65",
                   wavelength_bins=30, max_steps=50, n_refine=2, aperture="auto",
                   camera="auto", grid=None, crystal=None, **known) -> FitResult:
    """Fit a conoscopic interference figure: optic-axis tilt and azimuth, the retardation
    scale, and the geometry of the photograph.

    Arguments:
        image: a path (PNG, JPEG, TIFF: `load_image` decodes it), an 8/16-bit array
            (sRGB-encoded, as a file holds it) or a float (H, W, 3) linear-RGB array.
        material: a mineral name (uniaxial or biaxial: `tsjax.minerals()`,
            `tsjax.biaxial_minerals()`), a `tsjax.UniaxialMaterial` or a
            `tsjax.BiaxialMaterial`; then the thickness is fitted. None: the
            birefringence–thickness product d·|Δn| and a mean index are fitted (with a
            weak prior, 1.6 ± 0.3, on the mean index: the rings determine it only weakly:
            ring radii go as d·|Δn|/n²).
        thickness_um: the section's thickness in µm if known: held fixed with a known
            material; with ``material=None`` it turns d·|Δn| into the birefringence.
        na: the conoscope's numerical aperture, the aperture circle's edge.
        polarizer_deg: the polariser's direction in the image (degrees from +x towards +y,
            the image's +y up) if known; else fitted, mod 90 in (−45°, 45°] (mod 180 with
            an accessory: the frame is taken as the standard one — polariser E–W, the
            plate's slow direction NE–SW — turned by at most ±45°).
        accessory: None, ``"gypsum"``, ``"mica"`` or a `tsjax.RetarderPlate` (its slow
            direction relative to the polariser); with one and ``material=None``, the
            optic sign is decided by fitting both signs.
        mask: (H, W) boolean or weights: the region of interest.
        solver: any optimistix least-squares solver, run compiled (default: the engine's
            Levenberg–Marquardt, run from Python on the compiled Jacobian,
            `fitting.core._engine.HostLevenbergMarquardt`).
        colour: the camera's colour model, ``"gains"`` (per channel) or ``"matrix"``
            (3 × 3), solved in closed form.
        gamma: fit a tone curve ``pred^γ`` (for photographs whose decoding is not sRGB).
        background: fit a per-channel background level (stray light).
        vignetting: fit a radial fall-off ``1 + v ρ²`` per channel.
        robust: None, ``"huber"`` or ``"cauchy"`` loss.
        illuminant: the lamp, as in `tsjax.render` (``"D65"``, ``"A"``, a CIE LED).
        wavelength_bins: wavelength samples over 380–780 nm (midpoints of equal bins).
        aperture: where the aperture's rim is: ``"auto"`` (detected: whole, clipped by the
            frame, or not in view), ``"visible"`` (it must be found) or ``"outside"`` (no
            rim in view: the axis is taken at the frame's centre, ± 3 %, and the angular
            scale comes from the rings — degenerate with the thickness unless the
            thickness or ``radius_px`` is given).
        camera: ``"auto"`` (the simple camera — ``colour``, blur in linear light and in
            encoded space — and, where it leaves structured residuals, a richer one: a
            colour matrix, a power-law and an S-shaped tone curve, kept if it explains the
            image better, said in ``notes``), ``"simple"`` or ``"rich"``.
        grid: the working grid's cells a side for the last steps (one of
            `fitting.conoscopic._working.GRIDS`); default by the ring density (≥ 3 cells a fringe).
        crystal: ``"uniaxial"`` or ``"biaxial"``: the model fitted; default (None) the
            material's kind, uniaxial with ``material=None``. ``"auto"`` (the crystal
            class unknown): both are fitted and the figure decides (`_fit.choose_crystal`:
            biaxial where its fit is believed, its 2V past the uniaxial limit of 3° and
            its χ² below 0.8 × the uniaxial one's, or the uniaxial fit is not believed);
            the evidence is in ``notes`` and ``crystal_evidence``. A biaxial fit with the
            material unknown fits the acute 2V too (``two_v_deg``), with n_α, n_γ = n̄ ∓
            d·(n_γ − n_α)/(2d) and n_β from 2V; its optic sign (which of X and Z is the
            acute bisectrix) needs a plate, as a uniaxial one's does.
        **known: values to hold fixed instead of fitting: ``centre_x``, ``centre_y``,
            ``radius_px`` (pixels), ``blur_px``, ``blur_encoded_px``, ``aspect``,
            ``shear``, ``tilt_deg`` with ``azimuth_deg``, ``n_mean``; also ``n_in``,
            ``n_out`` and ``mounting`` (as in `tsjax.Microscope`; default the standard
            mounted section).

    Returns:
        A `FitResult` with ``tilt_deg``, ``azimuth_deg`` (image frame: +x right, +y up),
        ``retardation_nm`` (d·|n_e(t) − n_o| at 550 nm, what orthoscopy would show),
        ``birefringence_thickness_nm``, ``thickness_um`` (known material), ``n_mean``
        (unknown material), ``polarizer_deg``, the pupil (``centre_x``, ``centre_y``,
        ``radius_px``: where K = 0 and K = NA lie, ``aspect``: the horizontal over the
        vertical scale, ``shear``), ``blur_px`` (linear light) and ``blur_encoded_px``
        (encoded) in the input's pixels, ``sign`` with an accessory, ``quality`` (R²,
        χ² against the image's own noise, a verdict) and ``geometry`` (the rim in view,
        the working grid). A biaxial fit gives ``orientation`` (R, columns the indicatrix
        X, Y, Z in the image frame, z towards the observer), ``tilt_deg`` and
        ``azimuth_deg`` of the acute bisectrix (pointing up), ``optic_plane_deg`` (the
        optic plane's trace, mod 180), ``two_v_deg`` (acute), ``optic_axis_1_tilt_deg``
        and ``optic_axis_2_tilt_deg``, ``n_beta``, ``two_e_deg`` (the apparent 2E in air,
        sin E = n_β sin V: with the material unknown the figure measures it, while 2V
        rests on the mean index; absent where n_β sin V ≥ 1) and ``optic_sign`` (not
        claimed, with the material unknown, where 2V is within 2σ + 2° of 90°, where the
        sign turns); it is believed only
        with R² ≥ 0.9, at most half the image past the orders the wavelength samples
        resolve, and fringes in the image no finer than half the solution's finest (a
        thick plate's rings aliased on the working grid). ``success`` is False, with the
        reason in ``message``, where the solver failed or the answer is not believable.
        Standard errors are the sandwich of `fitting.core._quality` (correlated
        residuals), never below the delta method's, and, where the rich camera was tried,
        with half the difference between the two cameras' coarse solutions in quadrature
        (the camera's model error; not counted above 10 σ, where the simple camera sits in
        another basin; the notes say which).
    """
    img = as_target(image)
    h0, w0 = img.shape[:2]
    weight0 = check_mask(mask, (h0, w0))
    material = as_material(material, biaxial=True)
    if crystal not in (None, "uniaxial", "biaxial", "auto"):
        raise ValueError(f"crystal must be None, 'uniaxial', 'biaxial' or 'auto', got "
                         f"{crystal!r}")
    if crystal == "auto" and material is not None:
        raise ValueError("crystal: 'auto' decides the crystal class of an unknown material; "
                         "a known material has its own (pass crystal=None)")
    if crystal == "auto":
        args = dict(material=None, thickness_um=thickness_um, na=na,
                    polarizer_deg=polarizer_deg, accessory=accessory, mask=mask,
                    solver=solver, colour=colour, gamma=gamma, background=background,
                    vignetting=vignetting, robust=robust, illuminant=illuminant,
                    wavelength_bins=wavelength_bins, max_steps=max_steps, n_refine=n_refine,
                    aperture=aperture, camera=camera, grid=grid, **known)
        uniaxial = fit_conoscopic(img, crystal="uniaxial", **args)
        return choose_crystal(uniaxial, fit_conoscopic(img, crystal="biaxial", **args))
    biaxial = isinstance(material, tsjax.BiaxialMaterial) or crystal == "biaxial"
    if crystal == "uniaxial" and biaxial:
        raise ValueError("crystal: 'uniaxial' with a BiaxialMaterial; pass crystal=None or "
                         "'biaxial'")
    if crystal == "biaxial" and isinstance(material, tsjax.UniaxialMaterial):
        raise ValueError("crystal: 'biaxial' with a UniaxialMaterial; pass a BiaxialMaterial "
                         "(or material=None)")
    if biaxial and ({"tilt_deg", "azimuth_deg"} & set(known)):
        raise ValueError("tilt_deg/azimuth_deg: a biaxial fit's orientation is a rotation "
                         "and cannot be held by an optic axis' tilt and azimuth")
    acc = as_fit_accessory(accessory)
    n_in = float(known.pop("n_in", 1.0))
    n_out = float(known.pop("n_out", 1.0))
    mounting = known.pop("mounting", "standard")
    allowed = {"centre_x", "centre_y", "radius_px", "blur_px", "blur_encoded_px", "aspect",
               "shear", "tilt_deg", "azimuth_deg", "n_mean"}
    unknown = set(known) - allowed
    if unknown:
        raise ValueError(f"unknown keyword arguments {sorted(unknown)}; fixed values may be "
                         f"{sorted(allowed)}")
    if ("tilt_deg" in known) != ("azimuth_deg" in known):
        raise ValueError("tilt_deg and azimuth_deg are fixed together")
    for k, v in known.items():
        if not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise ValueError(f"{k} must be a finite number, got {v!r}")
    if not (isinstance(na, (int, float)) and 0 < na < min(n_in, n_out)):
        raise ValueError(f"na must be positive and below n_in and n_out ({min(n_in, n_out)}),"
                         f" got {na}")
    if thickness_um is not None and not (math.isfinite(thickness_um) and thickness_um > 0):
        raise ValueError(f"thickness_um must be positive, got {thickness_um}")
    if colour not in ("gains", "matrix"):
        raise ValueError(f"colour must be 'gains' or 'matrix', got {colour!r}")
    if robust not in (None, "huber", "cauchy"):
        raise ValueError(f"robust must be None, 'huber' or 'cauchy', got {robust!r}")
    if aperture not in ("auto", "visible", "outside"):
        raise ValueError(f"aperture must be 'auto', 'visible' or 'outside', got {aperture!r}")
    if camera not in ("auto", "simple", "rich"):
        raise ValueError(f"camera must be 'auto', 'simple' or 'rich', got {camera!r}")
    if grid is not None and grid not in _working.GRIDS:
        raise ValueError(f"grid must be None or one of {_working.GRIDS}, got {grid!r}")
    for k, lo, hi in (("aspect", 0.6, 1.6), ("shear", -0.3, 0.3)):
        if k in known and not lo < known[k] < hi:
            raise ValueError(f"{k} must lie in ({lo}, {hi}), got {known[k]}")

    # --- the photograph's geometry: the rim, the polariser frame, the melatope ---------
    notes = []
    given_circle = {"centre_x", "centre_y", "radius_px"} <= set(known)
    if given_circle:
        rim, circle = "given", (known["centre_x"], known["centre_y"], known["radius_px"])
    elif aperture == "outside":
        rim, circle = "none", None
    else:
        rim, circle = _detect.detect_rim(img, weight0 > 0)
        if rim == "none" and aperture == "visible":
            raise ValueError("image: no aperture rim found (aperture='visible'); pass "
                             "aperture='auto' or 'outside', or the circle's centre_x, "
                             "centre_y and radius_px")
    frame_centre = (w0 / 2, h0 / 2)
    half_diagonal = 0.5 * math.hypot(w0, h0)
    if circle is None:  # no rim in view: the axis at the frame's centre, the rim beyond it
        cx0, cy0 = frame_centre
        r0 = 1.2 * half_diagonal
    else:
        cx0, cy0, r0 = circle
    cx0 = known.get("centre_x", cx0)
    cy0 = known.get("centre_y", cy0)
    r0 = known.get("radius_px", r0)
    if not r0 > 4:
        raise ValueError(f"image: the aperture circle found is too small ({r0:.1f} px)")
    p_period = 180.0 if acc is not None else 90.0
    # the isogyre cross, searched within the rim (or the frame), and the isochromes' centre
    cross_r = r0 if circle is not None else half_diagonal
    p0, (mu, mv) = _detect.detect_cross(img, (cx0, cy0), cross_r, weight0 > 0, polarizer_deg)
    rx, ry = _detect.ring_centre(img, weight0 > 0,
                                 start=(cx0 + mu * cross_r, cy0 - mv * cross_r))
    melatopes = [(mu * cross_r / r0, mv * cross_r / r0),
                 ((rx - cx0) / r0, (cy0 - ry) / r0)]
    if math.hypot(*melatopes[0]) > 0.6:  # the melatope may lie beyond the rim
        melatopes.append((1.4 * melatopes[0][0], 1.4 * melatopes[0][1]))

    coarse = _working.GRIDS[0]
    # the global search's window: the whole frame, or, where the rings the photograph
    # resolves are too fine for the coarse grid, a square about the isochromes' centre,
    # small enough that its rings are not (fringes narrow as 1/ρ away from the melatope:
    # a half-side ρ_w ≤ sqrt(G/(2·3) · period · ρ_edge) keeps 3 cells a fringe)
    spectrum_window = None
    if circle is not None:
        q = 0.7 * r0
        spectrum_window = (max(cx0 - q, 0), max(cy0 - q, 0), min(cx0 + q, w0),
                           min(cy0 + q, h0))
    period = _working.fringe_period_px(img, weight0, spectrum_window)
    measured_period = period
    window = None
    if _working.CELLS_PER_FRINGE * max(h0, w0) / period > coarse:
        mx = min(max(rx, 0.0), w0)
        my = min(max(ry, 0.0), h0)
        rho_e = max(math.hypot(mx - x, my - y) for x in (0, w0) for y in (0, h0))
        if circle is not None:
            rho_e = min(rho_e, 2 * r0)
        half = math.sqrt(coarse / (2 * _working.CELLS_PER_FRINGE) * period * rho_e)
        half = min(max(half, 0.15 * max(h0, w0)), 0.5 * max(h0, w0))
        x0, x1 = max(mx - half, 0.0), min(mx + half, float(w0))
        y0, y1 = max(my - half, 0.0), min(my + half, float(h0))
        if (x1 - x0) * (y1 - y0) < 0.8 * h0 * w0:
            window = (x0, y0, x1, y1)

    # --- the model's data ---------------------------------------------------------
    def _wavelength_data(bins):
        lam_, rgb_ = rgb_weights(bins, illuminant)
        return dict(lam=jnp.asarray(lam_, float), rgb_weights=jnp.asarray(rgb_, float),
                    material=None if material is None else tabulated(material, lam_))

    lam, rgb_w = rgb_weights(wavelength_bins, illuminant)
    nominal = float(thickness_um) if thickness_um is not None else 30.0
    axis_prior = circle is None and not {"centre_x", "centre_y"} <= set(known)
    scale_prior = (circle is None and "radius_px" not in known
                   and (thickness_um is None or material is None))
    base = dict(
        lam=jnp.asarray(lam, float), rgb_weights=jnp.asarray(rgb_w, float),
        material=None if material is None else tabulated(material, lam), accessory=acc,
        sign=jnp.asarray(-1.0 if biaxial and material is not None
                         and material.optic_sign == "-" else 1.0),
        na=jnp.asarray(float(na)), n_in=jnp.asarray(n_in), n_out=jnp.asarray(n_out),
        nominal_um=jnp.asarray(nominal),
        frame_centre=jnp.asarray(frame_centre, float),
        centre_sd=jnp.asarray((_CENTRE_PRIOR * w0, _CENTRE_PRIOR * h0), float),
        radius_guess=jnp.asarray(1.2 * half_diagonal, float),
    )
    base["mounting"] = tsjax.Microscope(tsjax.Plate(tsjax.mineral("quartz"), 1.0),
                                        mounting=mounting).mounting

    def grid_data(g, window=None):
        gr = _working.to_grid(img, weight0, g, window)
        d = dict(base, x=jnp.asarray(gr.x.ravel(), float), y=jnp.asarray(gr.y.ravel(), float),
                 cell=jnp.asarray(gr.cell, float))
        static = (("shape", g), ("vignetting", bool(vignetting)), ("axis_prior", axis_prior),
                  ("scale_prior", scale_prior))
        return gr, d, static

    dstatic = (("p_period", p_period), ("thickness_known", thickness_um is not None))

    # --- parameters ---------------------------------------------------------------
    spec = {
        "axis_sx": Param(0.0, "tilt_deg" not in known, "real"),
        "axis_sy": Param(0.0, "tilt_deg" not in known, "real"),
        "polarizer_deg": Param(float(p0), polarizer_deg is None, "real"),
        "centre_x": Param(cx0, "centre_x" not in known, "real"),
        "centre_y": Param(cy0, "centre_y" not in known, "real"),
        "radius": Param(r0, "radius_px" not in known, "log"),
        "aspect": Param(float(known.get("aspect", 1.0)), "aspect" not in known,
                        ("bounded", 0.6, 1.6)),
        "shear": Param(float(known.get("shear", 0.0)), "shear" not in known,
                       ("bounded", -0.3, 0.3)),
        "blur_px": Param(known.get("blur_px", 0.5 * h0 / coarse), "blur_px" not in known,
                         "square"),
        "blur_encoded_px": Param(known.get("blur_encoded_px", 0.0),
                                 "blur_encoded_px" not in known, "square"),
    }
    if material is None:
        spec["birefringence_thickness_nm"] = Param(1000.0, True, "log")
        spec["n_mean"] = Param(float(known.get("n_mean", 1.6)), "n_mean" not in known,
                               ("bounded", 1.3, 2.6))
        n_ref, scale = spec["n_mean"].value, "birefringence_thickness_nm"
        ret_grid = _RETARDATION_GRID_NM
    else:
        # a known thickness with a known material is held: the rings then fix the tilt alone
        spec["thickness_um"] = Param(nominal, thickness_um is None, "log")
        n_ref = float(material.n_beta(589.3) if biaxial else material.n_o(589.3))
        scale = "thickness_um"
        dn = abs(float(material.birefringence(550.0)))
        ret_grid = (_RETARDATION_GRID_NM / (1e3 * max(dn, 1e-4)) if thickness_um is None
                    else np.array([nominal]))
    if gamma:
        spec["gamma"] = Param(1.0, True, "log")
    if biaxial:
        del spec["axis_sx"], spec["axis_sy"]
        for k in _model_mod._ORIENT:
            spec[k] = Param(0.0, True, "real")
        if material is None:
            spec["two_v_deg"] = Param(40.0, True, ("bounded", 0.0, 90.0))
    if "tilt_deg" in known:
        t = math.tan(math.radians(known["tilt_deg"]) / 2)
        a = math.radians(known["azimuth_deg"])
        spec["axis_sx"] = Param(t * math.cos(a), False)
        spec["axis_sy"] = Param(t * math.sin(a), False)

    # global stage: melatope candidates × retardation scale
    sx, sy, sc, basins = [], [], [], []
    for j, (mu, mv) in enumerate([] if biaxial else melatopes):
        k = min(float(na) * math.hypot(mu, mv), 0.98 * n_ref)
        t = math.asin(k / n_ref)
        a = math.atan2(mv, mu)
        for k, g in enumerate(ret_grid):
            basins.append(j * len(ret_grid) + k // 4)  # a melatope, ±8 % in d·|Δn|
            sx.append(math.tan(t / 2) * math.cos(a))
            sy.append(math.tan(t / 2) * math.sin(a))
            sc.append(g)
    starts = {"axis_sx": np.array(sx), "axis_sy": np.array(sy), scale: np.array(sc)}
    if biaxial:
        # a known, clear crystal's thicknesses are tabulated per orientation (below)
        thicknesses_tabulated = material is not None and not material.absorbing
        starts, basins = _biaxial_starts(melatopes, float(na), n_ref, ret_grid, scale,
                                         None if material is None else float(
                                             material.acute_two_v_deg(589.3)),
                                         _BIAXIAL_RET_STEP[thicknesses_tabulated])
    cam = Camera(colour, bool(background), robust)
    derive = Bound(_derive, dstatic)
    # the coarse grid's cells are larger than an image program's blur: held there, freed
    # for the last steps
    coarse_spec = dict(spec, blur_encoded_px=Param(spec["blur_encoded_px"].value, False,
                                                   "square"))

    # fewer wavelengths on the coarse grid, except where both optic signs are compared
    # there (a material unknown): the sign's evidence is in the rings' colours
    coarse_bins = _COARSE_BINS if material is not None else wavelength_bins
    gr, data, static = grid_data(coarse, window)
    data.update(_wavelength_data(coarse_bins))
    model = Bound(_model, static)
    target = jnp.asarray(gr.image.reshape(-1, 3), float)
    wt = jnp.asarray(gr.weight.reshape(-1), float)
    # starts are ranked on a coarser grid with fewer wavelengths, against a blurred copy
    # (and rendered with the same blur): a start whose melatope is a fraction of a pixel
    # off misplaces the outer rings of a thick section, which the sharp image punishes
    # more than a washed-out wrong order
    gr_rank, data_rank, static_rank = grid_data(_RANK_GRID, window)
    data_rank.update(_wavelength_data(_RANK_BINS))
    rank_blur_px = _RANK_BLUR_PX * math.sqrt(gr_rank.cell[0] * gr_rank.cell[1])
    ranking_target = _blur(jnp.asarray(gr_rank.image, float), _RANK_BLUR_PX**2 - 0.5**2
                           ).reshape(-1, 3)

    # a biaxial figure's starts (its orientation has a dimension more, its 2V another) are
    # first scored on a coarser grid still, and only the best basins ranked as above
    prerank = None
    if biaxial:
        # on the colours' chromaticity (blind to the polariser, which the isogyre cross
        # finds poorly in a biaxial figure); the kept basins then go on × polariser
        # offsets 22.5° apart, which the Levenberg–Marquardt steps finish
        gr_pre, data_pre, static_pre = grid_data(_PRERANK_GRID, window)
        data_pre.update(_wavelength_data(_PRERANK_BINS))
        pre_target = _blur(jnp.asarray(gr_pre.image, float), (_RANK_BLUR_PX**2 - 0.5**2)
                           * (_RANK_GRID / _PRERANK_GRID) ** 2).reshape(-1, 3)
        data_pre["brightness"] = pre_target.sum(axis=-1)
        offsets = (np.arange(0.0, p_period, 22.5) if polarizer_deg is None else [0.0])
        static_pre += (("chroma", True),)
        if thicknesses_tabulated and np.size(starts["thickness_um"]) > 1:
            # each crystal orientation's physics once, for its whole grid of thicknesses
            # (an absorbing crystal's amplitudes decay with it: not tabulated)
            data_pre = _tabulated(coarse_spec, starts, data_pre, static_pre)
        prerank = (Bound(_model, static_pre), data_pre, gr_pre.weight.reshape(-1),
                   pre_target, _PRERANK_KEEP, {"polarizer_deg": offsets})

    # with the material unknown both signs are fitted: with a plate the better one is the
    # optic sign; without, the figure barely tells them apart, but the index model (n_o =
    # n ∓ |Δn|/2, and so the tilt from K = n_o sin t) still depends on it
    signs = [1.0, -1.0] if material is None else [float(base["sign"])]
    runs = []
    for sgn in signs:
        data["sign"] = data_rank["sign"] = jnp.asarray(sgn)
        if prerank is not None and isinstance(prerank[1], dict):  # (a table: one sign)
            prerank[1]["sign"] = jnp.asarray(sgn)
        runs.append((sgn, solve(model, derive, coarse_spec, data, target, wt, starts,
                                camera=cam,
                                solver=solver, max_steps=max_steps, n_refine=n_refine,
                                rank_target=ranking_target, basins=np.array(basins),
                                rank_starts={"blur_px": rank_blur_px},
                                rank=(Bound(_model, static_rank), data_rank,
                                      gr_rank.weight.reshape(-1)),
                                prerank=prerank,
                                image_shape=(coarse, coarse),
                                prior_variance=_PRIOR_SCALE**2)))
    runs.sort(key=lambda r: r[1].costs[0])
    best_sign, best = runs[0]
    base["sign"] = jnp.asarray(best_sign)
    other = float(runs[1][1].costs[0] / max(best.costs[0], 1e-30)) if len(runs) == 2 else None

    # --- the camera the photograph needs, then the fine grid ---------------------------
    def refine(solved, g, camera_, spec_, steps, window_=None, bins=None, solver_=solver,
               starts_=None):
        gr_, d_, st_ = grid_data(g, window_)
        if bins is not None:
            d_.update(_wavelength_data(bins))
        # the orders past what the wavelength samples resolve (high-order white, whose
        # sampled spectrum would alias into false fringes) are left out, by the orders
        # the solution so far puts there
        m, _ = _orders(solved.derived[0], float(na), solved.derived[0].get("n_mean", n_ref),
                       gr_.x, gr_.y)
        top = min(_MAX_ORDER, _resolved_orders(bins or wavelength_bins))
        gr_ = gr_._replace(weight=gr_.weight * np.clip(top + 1.0 - m, 0.0, 1.0))
        sp = {n: Param(_inside(p.kind, solved.values[0].get(n, p.value), p.free), p.free,
                       p.kind) for n, p in spec_.items()}
        n = max([np.size(v) for v in (starts_ or {}).values()] + [1])
        sol = solve(Bound(_model, st_), derive, sp, d_, jnp.asarray(gr_.image.reshape(-1, 3),
                    float), jnp.asarray(gr_.weight.reshape(-1), float), starts_ or {},
                    camera=camera_, solver=solver_, max_steps=steps, n_refine=n,
                    image_shape=(g, g),
                    prior_variance=_PRIOR_SCALE**2)
        return gr_, sol, sp

    def quality_of(gr_, sol, sp):
        g = gr_.image.shape[0]
        return _quality.goodness(gr_.image, sol.fitted[0].reshape(g, g, 3), gr_.weight,
                                 sum(p.free for p in sp.values()))

    quality = quality_of(gr, best, coarse_spec)
    structured = quality.verdict != "good" or quality.chi2_reduced > _STRUCTURED_CHI2
    fine_cam, fine_spec, fine_start = cam, spec, best
    rich = None
    if camera == "rich" or (camera == "auto" and structured):
        # on the coarse grid (cheap): does a colour matrix with tone curves explain it?
        rich_cam = Camera("matrix", bool(background), robust)
        rich_spec = dict(coarse_spec)
        rich_spec.setdefault("gamma", Param(1.0, True, "log"))
        rich_spec["tone"] = Param(0.0, True, ("bounded", -0.9, 0.9))
        if "n_mean" in rich_spec:
            # the mean index (material unknown) is barely fixed by a figure; a camera
            # with a colour matrix and a tone curve can trade against it and walk it to its
            # bound: the camera is tried with the crystal's index as the plain fit has it
            rich_spec["n_mean"] = rich_spec["n_mean"]._replace(free=False)
        # from a plain and a vivid look (the tone curve's basins: a local solver from the
        # plain one can settle in a flatter S with the gains and matrix making up for it)
        _, rich, rich_spec = refine(best, coarse, rich_cam, rich_spec, max_steps, window,
                                    coarse_bins, starts_={"tone": np.array(_TONE_STARTS)})
        ratio = float(rich.costs[0] / max(best.costs[0], 1e-30))
        if camera == "rich" or ratio < 0.9:
            fine_cam, fine_start = rich_cam, rich
            fine_spec = dict(rich_spec, blur_encoded_px=spec["blur_encoded_px"])
            if "n_mean" in spec:
                fine_spec["n_mean"] = spec["n_mean"]
            if camera == "auto":
                notes.append(f"camera: the simple model left structured residuals (χ² "
                             f"{quality.chi2_reduced:.3g} × the noise); a colour matrix and "
                             f"tone curves explain the image better (cost × {ratio:.3g}) "
                             "and were used")
        else:
            notes.append(f"camera: a colour matrix and tone curves did not explain the image "
                         f"better (cost × {ratio:.3g}); the simple camera was kept")
    if grid is None:  # by the ring density the coarse solution predicts
        n_ref_fit = best.derived[0].get("n_mean", n_ref)
        period = _fringe_period_px(best.derived[0], float(na), n_ref_fit, (h0, w0))
        grid = _working.grid_for((h0, w0), period)
    # the last steps: the whole frame on the fine grid, with every wavelength bin; where
    # they end on their step budget, more of them (the same program) until the cost stops
    # falling (by 1e-4 relative): the solution is then converged in the sense that counts
    # (from a converged coarse solution: a parameter step of 1e-3 of its value is far
    # below its error, and the fine grid's steps are the fit's dearest)
    fine_solver = solver if solver is not None else HostLevenbergMarquardt(rtol=1e-3,
                                                                           atol=1e-5)
    # the budget in steps of the dearest grid's cost: a small grid's steps are cheap
    fine_steps = max(_FINE_STEPS, int(_FINE_STEPS * (_working.GRIDS[-1] / grid) ** 2))
    gr_final, final, spec_final = refine(fine_start, grid, fine_cam, fine_spec, fine_steps,
                                         solver_=fine_solver)
    for _ in range(_EXTRA_ROUNDS):
        if successful(final.results[0]):
            break
        # a round goes on from where the last one stopped, its damping too
        again_solver = (fine_solver._replace(damping=final.damping[0])
                        if isinstance(fine_solver, HostLevenbergMarquardt) else fine_solver)
        _, again, _ = refine(final, grid, fine_cam, spec_final, fine_steps,
                             solver_=again_solver)
        stalled = again.costs[0] >= final.costs[0] * (1 - 1e-4)
        if again.costs[0] <= final.costs[0]:
            final = again
        if stalled:
            final = final._replace(results=[optx.RESULTS.successful])
            notes.append("converged: the cost stopped falling (the solver's own test "
                         "had not yet passed)")
            break
    fitted_names = [n for n, p in spec_final.items() if p.free]
    quality = quality_of(gr_final, final, spec_final)

    params = dict(final.derived[0])
    sigma = dict(final.sigma[0])
    if rich is not None:
        # the camera's model is itself uncertain: where both were fitted (on the coarse
        # grid, from the same start), half the two cameras' difference is in the errors —
        # unless it is many times the errors: then the simple camera sits in another
        # basin, which the rich one's better fit has already rejected
        apart = abs(rich.derived[0]["tilt_deg"] - best.derived[0]["tilt_deg"])
        counted = 0.5 * apart <= _CAMERA_SPREAD_MAX * sigma.get("tilt_deg", 0.0)
        for k, v_rich in rich.derived[0].items():
            if counted and k in sigma and k in best.derived[0] and k != "polarizer_deg":
                d = v_rich - best.derived[0][k]
                if k == "azimuth_deg":
                    d = (d + 180.0) % 360.0 - 180.0
                sigma[k] = math.hypot(sigma[k], 0.5 * d)
        notes.append(f"errors: {'with' if counted else 'without'} half the difference "
                     "between the simple and the rich camera's solutions on the coarse "
                     f"grid (tilt {apart:.2g}° apart"
                     f"{'' if counted else ': another basin, not a camera-model error'})")
    alternatives, seen = [], [final.derived[0]]
    for i in range(1, len(best.costs)):
        if all(_distinct(b, best.derived[i]) for b in seen):
            seen.append(best.derived[i])
            alternatives.append(dict(params=best.derived[i],
                                     cost_ratio=float(best.costs[i] / max(best.costs[0], 1e-30))))
    sign = sign_evidence = None
    if len(runs) == 2 and not (acc is not None and other >= _SIGN_EVIDENCE):
        # the sign undetermined: the index model (n_o = n ∓ |Δn|/2: the tilt from
        # K = n_o sin t, d·|Δn| from the rings' n_o²-scaled radii) is either; every value
        # is reported midway between the two, with half their spread in its error
        spread = {}
        for k, v_other in runs[1][1].derived[0].items():
            half = 0.5 * (v_other - best.derived[0].get(k, v_other))
            if (k in params and k not in ("azimuth_deg", "polarizer_deg", "optic_plane_deg")
                    and not _is_rotation_key(k) and half != 0):
                params[k] += half
                sigma[k] = math.hypot(sigma.get(k, 0.0), half)
                spread[k] = abs(2 * half)
        notes.append("values midway between the two optic signs' index models, half their "
                     "spread in the errors (tilt "
                     f"{spread.get('tilt_deg', 0.0):.2g}° apart, d·|Δn| "
                     f"{spread.get('birefringence_thickness_nm', 0.0):.3g} nm apart)")
    if len(runs) == 2 and acc is not None and other >= _SIGN_EVIDENCE:
        sign, sign_evidence = ("+" if best_sign > 0 else "-"), other
    elif len(runs) == 2 and acc is not None:
        notes.append(f"optic sign undetermined: the other sign fits almost as well (cost × "
                     f"{other:.3g})")
    elif material is not None:
        sign = (material.optic_sign if biaxial
                else "+" if float(material.birefringence(550.0)) > 0 else "-")
        notes.append(f"optic sign {sign} from the material, not measured")
    else:
        notes.append(f"optic sign not claimed without an accessory plate (the index model "
                     f"used the better-fitting sign, {'+' if best_sign > 0 else '-'}; the "
                     f"other fits × {other:.3g})")
    if biaxial and sign is not None and material is None:
        # the optic sign turns where the acute 2V reaches 90°: within its error of that,
        # the acute and obtuse bisectrices are not told apart and neither is the sign
        if not sign_told_by_two_v(params["two_v_deg"], sigma.get("two_v_deg", 0.0)):
            notes.append(f"optic sign undetermined: 2V {params['two_v_deg']:.3g}° ± "
                         f"{sigma.get('two_v_deg', 0.0):.2g}° is within its error of 90°, "
                         f"where the sign turns (the plate's evidence, cost × "
                         f"{sign_evidence:.3g}, is not enough there)")
            sign = sign_evidence = None
    if biaxial:
        if params.get("two_e_deg", 180.0) >= 180.0:
            params.pop("two_e_deg", None)
            sigma.pop("two_e_deg", None)
            notes.append("2E: the optic axes emerge past the critical angle (n_β sin V ≥ 1); "
                         "no apparent angle in air")
        elif material is None:
            notes.append(f"2V {params['two_v_deg']:.3g}° rests on the mean index (n̄ "
                         f"{params.get('n_mean', float('nan')):.3g}); the figure itself "
                         f"measures 2E {params['two_e_deg']:.3g}° ± "
                         f"{sigma.get('two_e_deg', 0.0):.2g}° (sin E = n_β sin V)")
    if polarizer_deg is None:
        notes.append(f"polariser direction fitted mod {p_period:.0f}°")
    if circle is None and not given_circle:
        notes.append("no aperture rim in view: the microscope's axis taken at the frame's "
                     f"centre (± {100 * _CENTRE_PRIOR:.0f} % of the frame, in the errors)")
        if scale_prior:
            notes.append("no rim in view and the thickness unknown: the angular scale "
                         "(radius_px) and the thickness are degenerate to first order; "
                         "radius_px has a weak prior (the rim ~1.2 × the frame's "
                         "half-diagonal, ×/÷ 1.5) — give thickness_um or radius_px to fix "
                         "it")

    reasons = list(quality.reasons)
    believable = True
    if quality.verdict == "poor":
        believable = False
    if params["blur_px"] > 0.1 * params["radius_px"] or params.get(
            "blur_encoded_px", 0.0) > 0.1 * params["radius_px"]:
        believable = False
        reasons.append(f"the blur ran away ({params['blur_px']:.3g} px linear, "
                       f"{params.get('blur_encoded_px', 0.0):.3g} px encoded, against a "
                       f"{params['radius_px']:.3g} px aperture): the model blurred the "
                       "figure away instead of fitting it")
    if biaxial:
        # a biaxial figure's search can settle in a wrong orientation and order whose
        # colours explain the figure's brightness but not its fringes, or that puts most
        # of the aperture past the orders it fits: neither is believed
        if quality.r2 < _quality.R2_GOOD:
            believable = False
            reasons.append(f"a biaxial fit needs R² ≥ {_quality.R2_GOOD} to be believed "
                           f"(got {quality.r2:.2f})")
        finest = _fringe_period_px(params, float(na), params.get("n_mean", n_ref), (h0, w0))
        if measured_period < _FRINGES_MISSED * finest:
            believable = False
            reasons.append(f"the photograph shows fringes {measured_period:.3g} px apart, the "
                           f"solution none finer than {finest:.3g} px")
        lit = float(_working.to_grid(img, weight0, gr_final.image.shape[0]).weight.sum())
        left = 1.0 - float(gr_final.weight.sum()) / max(lit, 1e-12)
        if left > _BIAXIAL_MASKED_MAX:
            believable = False
            reasons.append(f"the solution puts {100 * left:.0f} % of the image past the "
                           "orders it can fit")
    for n, p in spec_final.items():
        if p.free and isinstance(p.kind, tuple) and p.kind[0] == "bounded":
            lo, hi = p.kind[1], p.kind[2]
            if n == "two_v_deg":  # 0 is the uniaxial limit, 90° where the sign turns:
                continue           # both are answers, not a runaway
            v = final.values[0][n]
            if min(v - lo, hi - v) < 1e-3 * (hi - lo):
                believable = False
                reasons.append(f"{n} sits on its bound ({v:.4g} in ({lo}, {hi}))")
    quality = quality._replace(reasons=tuple(reasons),
                               verdict="poor" if not believable else quality.verdict)
    converged = successful(final.results[0])
    message = result_message(final.results[0])
    if not believable:
        message = "not believable: " + "; ".join(reasons)
    orientation = None
    if biaxial:  # the indicatrix's columns X, Y, Z; the values' keys R00 … R22 leave
        orientation = np.array([[params.pop(f"R{i}{j}") for j in range(3)] for i in range(3)])
        for k in [k for k in sigma if _is_rotation_key(k)]:
            del sigma[k]
        for a in alternatives:
            a["params"] = {k: v for k, v in a["params"].items() if not _is_rotation_key(k)}
        if params["two_v_deg"] < UNIAXIAL_LIMIT_2V_DEG and material is None:
            notes.append(f"2V {params['two_v_deg']:.2g}° is within the uniaxial limit: the "
                         "figure does not tell a uniaxial crystal from a biaxial one of "
                         "small 2V")
    g_final = gr_final.image.shape[0]
    geometry = dict(rim=rim, grid=g_final, cell_px=tuple(float(c) for c in gr_final.cell),
                    frame=(h0, w0), search_window=window)
    return FitResult(
        kind="conoscopic", params=params, uncertainty=sigma,
        fitted=tuple(fitted_names),
        rendered=np.asarray(final.fitted[0]).reshape(g_final, g_final, 3),
        target=np.asarray(gr_final.image), weight=np.asarray(gr_final.weight),
        cost=float(final.costs[0]), success=bool(converged and believable), message=message,
        steps=int(final.steps[0]), alternatives=alternatives, sign=sign,
        sign_evidence=sign_evidence, high_order=False, notes=tuple(notes), quality=quality,
        geometry=geometry, orientation=orientation,
    )


def choose_crystal(uniaxial: FitResult, biaxial: FitResult) -> FitResult:
    """The crystal class a figure shows, from its uniaxial and its biaxial fit.

    Biaxial where the biaxial fit is believed, its acute 2V is past the uniaxial limit
    (`UNIAXIAL_LIMIT_2V_DEG`: a figure hardly tells a smaller 2V from 0) and either the
    uniaxial fit is not believed or the biaxial one explains the figure better by a
    margin (χ² against the image's own noise below `CRYSTAL_EVIDENCE` × the uniaxial
    one's: two more parameters always lower it a little). Else uniaxial. The result is
    the chosen fit, with ``crystal_evidence`` (the other fit's χ² over the chosen one's)
    and a note giving both fits' χ², R² and the 2V.
    """
    def chi2(fit):
        return float(fit.quality.chi2_reduced) if fit.quality is not None else math.inf

    c_uni, c_bi = chi2(uniaxial), chi2(biaxial)
    two_v = float(biaxial.two_v_deg)
    is_biaxial = (biaxial.success and two_v >= UNIAXIAL_LIMIT_2V_DEG
                  and (not uniaxial.success or c_bi < CRYSTAL_EVIDENCE * c_uni))
    if not uniaxial.success and not biaxial.success:
        is_biaxial = c_bi < c_uni  # neither believed: the better one, not believed
    chosen, other = (biaxial, uniaxial) if is_biaxial else (uniaxial, biaxial)
    ratio = chi2(other) / max(chi2(chosen), 1e-30)

    def said(fit, name):
        r2 = fit.quality.r2 if fit.quality is not None else math.nan
        return (f"the {name} fit χ² {chi2(fit):.3g}, R² {r2:.3f}"
                f"{'' if fit.success else ' (not believed)'}")

    why = (f"crystal {'biaxial' if is_biaxial else 'uniaxial'} (crystal='auto'): "
           f"{said(uniaxial, 'uniaxial')}; {said(biaxial, 'biaxial')}, 2V {two_v:.3g}°")
    if not is_biaxial and biaxial.success and two_v < UNIAXIAL_LIMIT_2V_DEG:
        why += f" (within the uniaxial limit, {UNIAXIAL_LIMIT_2V_DEG:g}°)"
    return dataclasses.replace(chosen, notes=(why, *chosen.notes), crystal_evidence=ratio)


UNIAXIAL_LIMIT_2V_DEG = 3.0  # a fitted 2V below this is the uniaxial limit
CRYSTAL_EVIDENCE = 0.8  # the χ² ratio by which a biaxial fit must beat a uniaxial one
_BIAXIAL_MASKED_MAX = 0.5  # a biaxial solution may leave out this share of the image
_FRINGES_MISSED = 0.5  # ... and predict fringes no coarser than 1/this × the image's
_PLANE_STARTS = (0.0, 30.0, 60.0, 90.0, 120.0, 150.0)  # the optic plane's trace, degrees
_SIGN_2V_MARGIN_DEG = 2.0  # a measured sign needs the acute 2V this far (+ 2σ) below 90°
_TWO_V_STARTS = (15.0, 40.0, 65.0, 85.0)  # the acute 2V's starts, material unknown
# the acute bisectrix is also started at the pupil's centre and on two rings about it,
# 0.35 and 0.65 of the aperture out (~11° and ~20° in the crystal), staggered by 30° (a
# petrographer picks a grain whose bisectrix is near the normal; the melatopes that the
# uniaxial detectors find are often an isogyre's arm)
_BISECTRIX_CANDIDATES = ((0.0, 0.0),) + tuple(
    (rho * math.cos(math.radians(a)), rho * math.sin(math.radians(a)))
    for rho, first in ((0.35, 0), (0.65, 30)) for a in range(first, 360, 60))
# a biaxial figure's starts take every d·|Δn| of the uniaxial grid (4 % apart) where the
# material is known (each orientation's thicknesses are tabulated: one evaluation of its
# physics for them all; 8 % apart missed thick figures, an anhydrite of 118 µm fitted as
# 36 µm, benchmarks/fitting.py --biaxial 12 --seed 200), every other one (8 %) where it
# is not (each start its own render)
_BIAXIAL_RET_STEP = {True: 1, False: 2}


def sign_told_by_two_v(two_v_deg: float, sigma_deg: float) -> bool:
    """Whether a measured acute 2V (degrees, with its standard error) is far enough below
    90° — 2σ + `_SIGN_2V_MARGIN_DEG` — for a biaxial figure to tell its optic sign: at 90°
    the acute and obtuse bisectrices swap and the sign turns."""
    return 90.0 - two_v_deg >= 2.0 * sigma_deg + _SIGN_2V_MARGIN_DEG


def _biaxial_starts(melatopes, na, n_ref, ret_grid, scale, two_v=None, step=2):
    """The global stage's starts for a biaxial figure: each melatope candidate taken as
    the acute bisectrix and as an optic axis, × the optic plane's trace, × the acute 2V
    (``two_v`` when the material gives it), × the retardation scale; the basins are
    (candidate, hypothesis, plane, 2V, two neighbouring d·|Δn|); ``step``: every how many
    values of ``ret_grid`` are taken."""
    ret = np.asarray(ret_grid)[::step] if np.size(ret_grid) > 1 else np.asarray(ret_grid)
    vs = (two_v,) if two_v is not None else _TWO_V_STARTS
    cols = {k: [] for k in (*_model_mod._ORIENT, scale, "two_v_deg")}
    basins = []
    label = 0
    candidates = [(m, ("bisectrix", "axis")) for m in melatopes] + [
        (m, ("bisectrix",)) for m in _BISECTRIX_CANDIDATES]
    for (mu, mv), hypotheses in candidates:
        k = min(na * math.hypot(mu, mv), 0.98 * n_ref)
        t = math.degrees(math.asin(k / n_ref))
        a = math.degrees(math.atan2(mv, mu))
        for centred in hypotheses:
            for plane in _PLANE_STARTS:
                for v in vs:
                    q = _model_mod.figure_frame(t, a, plane)
                    if centred == "axis":  # an optic axis at the candidate: Q ẑ' = axis
                        h = math.radians(v) / 2
                        ry = np.array([[math.cos(h), 0, math.sin(h)], [0, 1.0, 0],
                                       [-math.sin(h), 0, math.cos(h)]])
                        q = q @ ry.T
                    m = _model_mod.mrp_of(q)
                    for i, g in enumerate(ret):
                        for c, x in zip(_model_mod._ORIENT, m, strict=True):
                            cols[c].append(x)
                        cols[scale].append(g)
                        cols["two_v_deg"].append(v)
                        basins.append(label + i // 2)
                    label += (len(ret) + 1) // 2
    starts = {k: np.array(v) for k, v in cols.items()}
    if two_v is not None:
        del starts["two_v_deg"]
    return starts, np.array(basins)


@functools.cache
def _table_program(static):
    # physics as the render's trace is, with XLA's new fusion emitters (`kernel_options`;
    # the muscovite test figure of tests/test_fit_biaxial.py fitted in 38 against 42 s)
    return jax.jit(Bound(_model_mod.path_table, static),
                   compiler_options=kernel_options(fusion_emitters=True))


def _tabulated(spec, starts, data, static):
    """The biaxial pre-ranking's data, one group per crystal orientation among the starts
    (a known material): `_model.path_table`'s descendants at the group's first thickness
    (every other value at its start), with which the model renders each of the group's
    thicknesses for the cost of a sum. Yields ``(data, indices)`` (the engine's grouped
    ``prerank`` data), one table in memory at a time."""
    orient = np.stack([np.asarray(starts[k], float) for k in _model_mod._ORIENT], axis=-1)
    _, first, group = np.unique(orient, axis=0, return_index=True, return_inverse=True)
    group = group.reshape(-1)
    values = {n: jnp.asarray(p.value, float) for n, p in spec.items()}
    table = _table_program(static)
    for g, i in enumerate(first):
        v = dict(values, **{k: jnp.asarray(starts[k][i], float)
                            for k in (*_model_mod._ORIENT, "thickness_um")})
        yield dict(data, **table(v, data)), np.flatnonzero(group == g)


def _is_rotation_key(k):
    return len(k) == 3 and k[0] == "R" and k[1:].isdigit()


def _inside(kind, value, free=True):
    """A solution's value as a start: a bounded one that rounding put on its bound moved
    just inside it, a positive one kept positive, and a free square one (a blur) kept off
    0, where its derivative (of ``u²`` in ``u``) vanishes and no solver could move it."""
    if isinstance(kind, tuple) and kind[0] == "bounded":
        eps = 1e-5 * (kind[2] - kind[1])
        return min(max(value, kind[1] + eps), kind[2] - eps)
    if kind == "log":
        return max(value, 1e-30)
    if kind == "square":
        return max(value, _SQUARE_FLOOR if free else 0.0)
    return value


def _fringe_period_px(p, na, n, shape, samples=96):
    """The finest fringe period (pixels) that the solution ``p`` puts in the frame, among
    the orders white light still shows (≤ `_VISIBLE_ORDERS`) inside the aperture: the
    largest gradient of `_orders` on a grid over the frame."""
    h, w = shape
    ys, xs = np.meshgrid(np.linspace(0, h, samples), np.linspace(0, w, samples),
                         indexing="ij")
    m, rho = _orders(p, na, n, xs, ys)
    gy, gx = np.gradient(m, h / (samples - 1), w / (samples - 1))
    grad = np.hypot(gx, gy)
    ok = (m <= _VISIBLE_ORDERS) & (rho < 1.0)
    if not ok.any() or not grad[ok].max() > 0:
        return float("inf")
    return float(1.0 / grad[ok].max())


def _resolved_orders(bins):
    """The highest order whose spectral fringes (period λ/m) the wavelength samples still
    resolve, 2.5 samples a period at the violet end (380 nm)."""
    step = 400.0 / bins
    return 380.0 / (2.5 * step)



def _distinct(a, b):
    """Whether two solutions lie in different basins (orientation or retardation)."""
    dt = abs(a["tilt_deg"] - b["tilt_deg"])
    da = abs((a["azimuth_deg"] - b["azimuth_deg"] + 180) % 360 - 180)
    dr = abs(a["retardation_nm"] - b["retardation_nm"]) / max(a["retardation_nm"], 1e-9)
    db = abs(a["birefringence_thickness_nm"] - b["birefringence_thickness_nm"]) / max(
        a["birefringence_thickness_nm"], 1e-9)
    return dt > 0.5 or (da > 1.0 and a["tilt_deg"] > 2) or dr > 0.02 or db > 0.02
