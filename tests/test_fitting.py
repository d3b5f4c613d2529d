"""The inverse layer (`fitting`): fits recover known parameters from targets their own
model did not make (Monte Carlo renders, degraded by a synthetic camera), report what
they cannot tell, differentiate correctly, run in float32, and refuse bad input.

Every fit compiles once per (case, parameter structure, target shape): the conoscopic
targets share one frame shape and the orthoscopic ones one stack layout, and each target
and fit is made once per module (fixtures), so that the file stays fast.
"""

from __future__ import annotations

import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
import pytest
from helpers import FD_RTOL
from matplotlib.figure import Figure

import fitting
import tsjax
from fitting.conoscopic import _detect
from fitting.conoscopic import _fit as _conoscopic
from fitting.core import _engine, _params
from fitting.core._params import Param
from fitting.orthoscopic import _fit as _orthoscopic

NA = 0.85
FRAME = (136, 160)   # every conoscopic target: one shape, one compiled fit per structure
FIGURE_PX = 112      # the rendered square figure, pasted into the frame off-centre
CORNER = (9, 30)     # (row, column) of the figure's top-left corner in the frame
GAINS = (1.1, 0.95, 0.85)  # the camera's white balance
STAGES = (0.0, 22.5, 45.0, 67.5)
CROSSED_AND_PLATE = dict(stage_deg=STAGES * 2, accessory=[None] * 4 + ["gypsum"] * 4)

# tolerances, named
CONOSCOPIC_TOL = dict(tilt_deg=0.3, azimuth_deg=1.0, thickness=0.02, polarizer_deg=0.5,
                      px=1.0)
# the material unknown: d·|Δn| and the mean index trade against each other a little
UNKNOWN_MATERIAL_TOL = dict(product=0.05, n_mean=0.03, tilt_deg=0.5, azimuth_deg=1.5,
                            polarizer_deg=1.0)
ORTHOSCOPIC_TOL = dict(retardation=0.005, slow_axis_deg=0.3, tilt_deg=0.5)
DETECT_TOL = dict(px=1.0, polarizer_deg=2.0, melatope=0.05)
FLOAT32_RTOL = 1e-3   # a float32 fit against the float64 one (retardation), and its cost
FLOAT32_ATOL = 1e-4   # the model's colours in float32 (README: thin sections within 1e-4)

QUARTZ = tsjax.mineral("quartz")
CALCITE = tsjax.mineral("calcite")


def angle_error(a, b, period=360.0):
    """|a − b| modulo ``period``, in [0, period/2]."""
    return abs((a - b + period / 2) % period - period / 2)


def retardation_nm(material, thickness_um, tilt_deg, wavelength_nm=550.0):
    """d·|n_e(t) − n_o| at normal incidence."""
    n_o, n_e = float(material.n_o(wavelength_nm)), float(material.n_e(wavelength_nm))
    t = math.radians(tilt_deg)
    n_t = n_o * n_e / math.sqrt((n_e * math.cos(t)) ** 2 + (n_o * math.sin(t)) ** 2)
    return 1e3 * thickness_um * abs(n_t - n_o)


def conoscopic_target(material, thickness_um, tilt_deg, azimuth_deg, polarizer_deg, *,
                      accessory=None, seed=0, noise=0.015):
    """A Monte Carlo figure (not the fits' quadrature) in a black frame, off-centre,
    through a camera (white balance, blur, noise, JPEG): the target and the true
    aperture in the frame's pixels."""
    scope = tsjax.Microscope(tsjax.Plate(material, thickness_um, tilt_deg, azimuth_deg),
                             mode="conoscopic", na=NA, polarizer_deg=polarizer_deg,
                             analyzer_deg=polarizer_deg + 90.0, accessory=accessory)
    img = tsjax.render(scope, shape=(FIGURE_PX, FIGURE_PX), n_rays=FIGURE_PX**2 * 160,
                       sampler="mc", key=jax.random.key(seed))
    rgb = np.clip(np.asarray(tsjax.xyz_to_linear_srgb(img.xyz), float), 0.0, 1.0)
    frame = np.zeros((*FRAME, 3))
    r0, c0 = CORNER
    frame[r0:r0 + FIGURE_PX, c0:c0 + FIGURE_PX] = rgb
    target = fitting.degrade(frame, seed=seed, gains=GAINS, blur_px=0.7, noise=noise,
                             jpeg_quality=85)
    aperture = dict(centre_x=c0 + FIGURE_PX / 2, centre_y=r0 + FIGURE_PX / 2,
                    radius_px=FIGURE_PX / 2)
    return target, aperture


def orthoscopic_colours(material, thickness_um, tilt_deg, azimuth_deg, stage_deg,
                        accessory, *, seed=0, noise=0.0):
    """Mean linear-RGB colours (N, 3) of small Monte Carlo renders of one grain, one per
    (stage angle, accessory), through a camera with white-balance gains and noise."""
    rng = np.random.default_rng(seed)
    out = []
    for i, (s, a) in enumerate(zip(stage_deg, accessory, strict=True)):
        scope = tsjax.Microscope(tsjax.Plate(material, thickness_um, tilt_deg, azimuth_deg),
                                 stage_deg=s, accessory=a, mounting=None)
        img = tsjax.render(scope, shape=(4, 4), n_rays=4 * 4 * 40 * 64, sampler="mc",
                           key=jax.random.key(1000 * seed + i))
        out.append(np.asarray(tsjax.xyz_to_linear_srgb(img.xyz), float).mean(axis=(0, 1)))
    colours = np.array(out) * np.array(GAINS)
    return colours + noise * rng.standard_normal(colours.shape)


class _Captured(Exception):
    pass


def capture_problem(monkeypatch, module, fit, *args, **kwargs):
    """What ``fit`` hands the engine (model, derive, spec, data, target, weight, starts,
    options), without solving: ``module.solve`` is replaced by a recorder."""
    seen = {}

    def recorder(model, derive, spec, data, target, weight, starts, **options):
        seen.update(model=model, derive=derive, spec=spec, data=dict(data), target=target,
                    weight=weight, starts=starts, options=options)
        raise _Captured

    monkeypatch.setattr(module, "solve", recorder)
    with pytest.raises(_Captured):
        fit(*args, **kwargs)
    monkeypatch.undo()
    return seen


def make_problem(seen):
    """The engine's static `Problem` for what a fit handed it."""
    return _engine.Problem(model=seen["model"], derive=seen["derive"],
                           spec=_params.structure(seen["spec"]),
                           camera=seen["options"].get("camera") or _engine.Camera())


def residual_of(seen):
    """The engine's flat residual r(x) of the free parameters' unconstrained vector x,
    and a point x0 (the spec's start values)."""
    spec = seen["spec"]
    names = [n for n, p in spec.items() if p.free]
    residual = _engine._residual_fn(make_problem(seen))
    args = (seen["data"], jnp.asarray(seen["target"]), jnp.asarray(seen["weight"]),
            _params.fixed_values(spec))
    y0 = _params.to_unconstrained(spec)
    x0 = jnp.stack([y0[n] for n in names])
    return (lambda x: residual({n: x[i] for i, n in enumerate(names)}, args)), x0, names


# --------------------------------------------------------------------------------------
# conoscopic fits


@pytest.fixture(scope="module")
def calcite_figure():
    """30 µm of calcite, axis tilted 10° towards azimuth 35°, polars turned by 20°."""
    target, aperture = conoscopic_target(CALCITE, 30.0, 10.0, 35.0, 20.0, seed=0)
    truth = dict(thickness_um=30.0, tilt_deg=10.0, azimuth_deg=35.0, polarizer_deg=20.0,
                 **aperture)
    return target, truth


@pytest.fixture(scope="module")
def calcite_fit(calcite_figure):
    return fitting.fit_conoscopic(calcite_figure[0], material="calcite")


def test_conoscopic_fit_recovers_a_tilted_calcite_section(calcite_figure, calcite_fit):
    truth, r, tol = calcite_figure[1], calcite_fit, CONOSCOPIC_TOL
    assert r.success, r.message
    assert abs(r.tilt_deg - truth["tilt_deg"]) < tol["tilt_deg"], r.params
    assert angle_error(r.azimuth_deg, truth["azimuth_deg"]) < tol["azimuth_deg"], r.params
    assert abs(r.thickness_um / truth["thickness_um"] - 1) < tol["thickness"], r.params
    assert angle_error(r.polarizer_deg, truth["polarizer_deg"], 90.0) < tol["polarizer_deg"]
    for k in ("centre_x", "centre_y", "radius_px"):
        assert abs(r.params[k] - truth[k]) < tol["px"], (k, r.params[k], truth[k])
    assert r.sign == "-"  # from the material: stated as not measured
    assert any("not measured" in n for n in r.notes)
    # the reported retardation is the orthoscopic one at the fitted tilt
    np.testing.assert_allclose(r.retardation_nm,
                               retardation_nm(CALCITE, r.thickness_um, r.tilt_deg), rtol=1e-3)


def test_conoscopic_fit_without_material_or_plate_leaves_the_sign_open(calcite_figure):
    r = fitting.fit_conoscopic(calcite_figure[0])
    assert r.sign is None and r.sign_evidence is None
    assert any("sign not claimed" in n for n in r.notes)
    assert "n_mean" in r.fitted and "birefringence_thickness_nm" in r.params
    assert "thickness_um" not in r.params and "birefringence" not in r.params
    assert angle_error(r.azimuth_deg, 35.0) < 2.0, r.params
    # both signs are fitted and the figure cannot tell them apart: the tilt is reported
    # midway between their index models (n_o = n ∓ |Δn|/2 in K = n_o sin t), with half the
    # spread in its error, which then covers the truth
    assert any("midway between the two optic signs" in n for n in r.notes)
    assert abs(r.tilt_deg - 10.0) < 1.0, r.params
    assert 0.2 < r.uncertainty["tilt_deg"] < 1.0
    assert abs(r.tilt_deg - 10.0) < 3 * r.uncertainty["tilt_deg"]
    dn = abs(float(CALCITE.birefringence(550.0)))
    g, sg = r.params["birefringence_thickness_nm"], r.uncertainty["birefringence_thickness_nm"]
    assert abs(g / (30e3 * dn) - 1) < 0.12, r.params
    assert abs(g - 30e3 * dn) < 3 * sg


@pytest.fixture(scope="module", params=[("quartz", 30.0, "+"), ("calcite", 30.0, "-")],
                ids=["quartz", "calcite"])
def gypsum_fit(request):
    """30 µm sections, axis tilted 5° towards azimuth 35°, polars turned by 10°, the
    gypsum plate in; fitted without the material."""
    name, thickness, sign = request.param
    material = tsjax.mineral(name)
    target, _ = conoscopic_target(material, thickness, 5.0, 35.0, 10.0, accessory="gypsum",
                                  seed=1)
    return fitting.fit_conoscopic(target, accessory="gypsum"), material, sign


def test_conoscopic_fit_of_an_unknown_material_with_the_gypsum_plate(gypsum_fit):
    r, material, sign = gypsum_fit
    assert r.success, r.message
    assert r.sign == sign, (r.sign, r.sign_evidence, r.params)
    assert r.sign_evidence > 1.5, r.sign_evidence
    # what the figure gives without the material: d·|Δn|, a mean index, the axis
    tol = UNKNOWN_MATERIAL_TOL
    product = 30e3 * abs(float(material.birefringence(550.0)))
    g, sg = r.params["birefringence_thickness_nm"], r.uncertainty["birefringence_thickness_nm"]
    assert abs(g / product - 1) < tol["product"] or abs(g - product) < 3 * sg, (g, sg)
    n_mean = float(material.n_o(550.0) + material.n_e(550.0)) / 2
    assert abs(r.params["n_mean"] - n_mean) < tol["n_mean"], r.params
    assert abs(r.tilt_deg - 5.0) < tol["tilt_deg"], r.params
    assert angle_error(r.azimuth_deg, 35.0) < tol["azimuth_deg"], r.params
    # with the plate the polariser is known mod 180
    assert angle_error(r.polarizer_deg, 10.0, 180.0) < tol["polarizer_deg"], r.params


def test_conoscopic_known_material_and_thickness_holds_the_thickness(monkeypatch,
                                                                    calcite_figure):
    seen = capture_problem(monkeypatch, _conoscopic, fitting.fit_conoscopic,
                           calcite_figure[0], material="calcite", thickness_um=30.0)
    p = seen["spec"]["thickness_um"]
    assert not p.free and p.value == 30.0
    assert np.all(np.asarray(seen["starts"].get("thickness_um", 30.0)) == 30.0)


def test_conoscopic_result_object(calcite_fit, tmp_path):
    r = calcite_fit
    assert r.kind == "conoscopic"
    g = r.geometry["grid"]  # the last working grid, chosen by the ring density
    assert g in fitting.conoscopic._working.GRIDS
    assert r.geometry["frame"] == FRAME and r.geometry["rim"] == "whole"
    assert r.geometry["cell_px"] == pytest.approx((FRAME[0] / g, FRAME[1] / g))
    assert r.rendered.shape == r.target.shape == r.residual.shape == (g, g, 3)
    assert r.weight.shape == (g, g)
    assert r.quality.verdict == "good" and r.quality.r2 > 0.95
    assert np.all(r.residual[r.weight == 0] == 0)
    for name in ("tilt_deg", "azimuth_deg", "retardation_nm", "thickness_um",
                 "polarizer_deg", "birefringence"):
        assert getattr(r, name) == r.params[name]
    assert set(r.uncertainty) == set(r.params)
    sigma = np.array(list(r.uncertainty.values()))
    assert np.all(np.isfinite(sigma)) and np.all(sigma >= 0)
    assert 0 < r.uncertainty["tilt_deg"] < CONOSCOPIC_TOL["tilt_deg"]
    d = json.loads(json.dumps(r.to_dict()))
    assert d["kind"] == "conoscopic" and d["params"]["tilt_deg"] == pytest.approx(r.tilt_deg)
    assert isinstance(str(r), str) and "tilt_deg" in str(r)
    fig = r.plot(tmp_path / "fit.png")
    assert isinstance(fig, Figure) and (tmp_path / "fit.png").exists()


# --------------------------------------------------------------------------------------
# aperture and isogyre-cross detection


def test_detect_aperture_and_cross_on_a_rendered_figure(calcite_figure):
    target, truth = calcite_figure
    cx, cy, radius = _detect.detect_aperture(target)
    assert abs(cx - truth["centre_x"]) < DETECT_TOL["px"]
    assert abs(cy - truth["centre_y"]) < DETECT_TOL["px"]
    assert abs(radius - truth["radius_px"]) < DETECT_TOL["px"]
    p, (u, v) = _detect.detect_cross(target, (cx, cy), radius)
    assert -45.0 < p <= 45.0
    assert angle_error(p, truth["polarizer_deg"], 90.0) < DETECT_TOL["polarizer_deg"]
    k = float(CALCITE.n_o(550.0)) * math.sin(math.radians(truth["tilt_deg"])) / NA
    a = math.radians(truth["azimuth_deg"])
    assert math.hypot(u - k * math.cos(a), v - k * math.sin(a)) < DETECT_TOL["melatope"]


def test_detect_aperture_refuses_a_dark_image():
    with pytest.raises(ValueError, match="no lit aperture"):
        _detect.detect_aperture(np.zeros((32, 32, 3)))


# --------------------------------------------------------------------------------------
# orthoscopic fits


@pytest.fixture(scope="module")
def quartz_stack():
    """30 µm of quartz, c-axis tilted 60° at azimuth 20°: 4 stage angles crossed and 4
    with the gypsum plate."""
    return orthoscopic_colours(QUARTZ, 30.0, 60.0, 20.0, **CROSSED_AND_PLATE)


@pytest.fixture(scope="module")
def quartz_fit(quartz_stack):
    return fitting.fit_orthoscopic(quartz_stack, **CROSSED_AND_PLATE)


def test_orthoscopic_fit_recovers_retardation_and_slow_direction(quartz_fit):
    r, tol = quartz_fit, ORTHOSCOPIC_TOL
    assert r.success, r.message
    assert abs(r.retardation_nm / retardation_nm(QUARTZ, 30.0, 60.0) - 1) < tol["retardation"]
    # quartz is positive: the slow direction is the c-axis' trace
    assert angle_error(r.slow_axis_deg, 20.0, 180.0) < tol["slow_axis_deg"]
    assert not r.high_order and r.sign is None and r.azimuth_deg is None
    assert any("sign unknown" in n for n in r.notes)
    for a in r.alternatives:
        assert a["cost_ratio"] >= 1.0


@pytest.mark.parametrize("material, thickness, tilt, azimuth",
                         [(QUARTZ, 30.0, 60.0, 20.0), (CALCITE, 2.0, 75.0, 130.0)],
                         ids=["quartz", "calcite"])
def test_orthoscopic_fit_with_the_material_gives_the_c_axis_azimuth(quartz_stack, material,
                                                                     thickness, tilt, azimuth):
    colours = quartz_stack if material is QUARTZ else orthoscopic_colours(
        material, thickness, tilt, azimuth, seed=3, **CROSSED_AND_PLATE)
    r = fitting.fit_orthoscopic(colours, material=material, **CROSSED_AND_PLATE)
    truth = retardation_nm(material, thickness, tilt)
    assert abs(r.retardation_nm / truth - 1) < ORTHOSCOPIC_TOL["retardation"], r.params
    assert angle_error(r.azimuth_deg, azimuth, 180.0) < ORTHOSCOPIC_TOL["slow_axis_deg"]
    # calcite is negative: its slow direction is across the c-axis
    slow = azimuth + (0.0 if material is QUARTZ else 90.0)
    assert angle_error(r.slow_axis_deg, slow, 180.0) < ORTHOSCOPIC_TOL["slow_axis_deg"]
    assert r.sign == ("+" if material is QUARTZ else "-")


@pytest.fixture(scope="module")
def quartz_axis_fit(quartz_stack):
    return fitting.fit_orthoscopic(quartz_stack, material="quartz", thickness_um=30.0,
                                   **CROSSED_AND_PLATE)


def test_orthoscopic_fit_with_material_and_thickness_gives_the_tilt(quartz_axis_fit):
    r = quartz_axis_fit
    assert r.success, r.message
    assert abs(r.tilt_deg - 60.0) < ORTHOSCOPIC_TOL["tilt_deg"], r.params
    assert angle_error(r.azimuth_deg, 20.0, 180.0) < ORTHOSCOPIC_TOL["slow_axis_deg"]
    assert r.params["apparent_birefringence"] == pytest.approx(r.retardation_nm / 30e3)
    assert any("dip either way" in n for n in r.notes)


def test_orthoscopic_uncertainty_grows_with_noise(quartz_stack, quartz_axis_fit):
    rng = np.random.default_rng(4)
    noisy_stack = quartz_stack + 0.02 * rng.standard_normal(quartz_stack.shape)
    quiet = quartz_axis_fit
    noisy = fitting.fit_orthoscopic(noisy_stack, material="quartz", thickness_um=30.0,
                                    **CROSSED_AND_PLATE)
    assert set(noisy.uncertainty) == set(noisy.params)
    assert all(math.isfinite(s) and s >= 0 for s in noisy.uncertainty.values())
    for k in ("tilt_deg", "retardation_nm"):
        assert noisy.uncertainty[k] > 3 * quiet.uncertainty[k] > 0, k
    # ... and the noisy estimates lie within a few of their standard errors
    assert abs(noisy.tilt_deg - 60.0) < 4 * noisy.uncertainty["tilt_deg"]
    assert abs(noisy.retardation_nm - retardation_nm(QUARTZ, 30.0, 60.0)) < \
        4 * noisy.uncertainty["retardation_nm"]


def test_orthoscopic_crossed_only_reports_the_slow_fast_twin(quartz_stack):
    r = fitting.fit_orthoscopic(quartz_stack[:4], stage_deg=STAGES)
    # the extinction direction is found; which of the two is slow is not
    assert angle_error(r.slow_axis_deg, 20.0, 90.0) < ORTHOSCOPIC_TOL["slow_axis_deg"]
    assert any("mod 90" in n for n in r.notes)
    assert all(a["cost_ratio"] >= 1.0 for a in r.alternatives)
    twins = [a for a in r.alternatives
             if angle_error(a["params"]["slow_axis_deg"], r.slow_axis_deg, 180.0) > 89.0]
    assert twins and twins[0]["cost_ratio"] < 1.01, r.alternatives


def test_orthoscopic_high_order_grain_gives_a_lower_bound():
    truth = retardation_nm(CALCITE, 30.0, 70.0)
    assert truth > 4000.0
    # a camera's 1 % noise: the orders of high-order white cannot be told apart
    colours = orthoscopic_colours(CALCITE, 30.0, 70.0, 50.0, seed=5, noise=0.01,
                                  **CROSSED_AND_PLATE)
    r = fitting.fit_orthoscopic(colours, **CROSSED_AND_PLATE)
    assert r.high_order is True
    assert r.retardation_nm <= truth * 1.01, (r.retardation_nm, truth)
    assert any("lower bound" in n for n in r.notes)
    assert r.alternatives and all(a["cost_ratio"] >= 1.0 for a in r.alternatives)
    assert r.to_dict()["high_order"] is True


def test_orthoscopic_result_object(quartz_fit, tmp_path):
    r = quartz_fit
    assert r.kind == "orthoscopic"
    assert r.rendered.shape == r.target.shape == r.residual.shape == (8, 3)
    assert r.weight.shape == (8,)
    assert set(r.uncertainty) == set(r.params)
    assert all(math.isfinite(s) and s >= 0 for s in r.uncertainty.values())
    assert r.uncertainty["retardation_nm"] > 0
    assert r.retardation_nm == r.params["retardation_nm"]
    assert r.tilt_deg is None and r.thickness_um is None and r.polarizer_deg is None
    d = json.loads(json.dumps(r.to_dict()))
    assert d["params"]["retardation_nm"] == pytest.approx(r.retardation_nm)
    assert isinstance(r.plot(), Figure)


def test_identify_a_quartz_grain_from_its_fit(quartz_fit):
    """One grain's retardation, the sign and a uniaxial figure (2V = 0): among the
    uniaxial positive minerals of like birefringence (without the 2V, plagioclase, gypsum
    and topaz give that colour as well)."""
    ranked = fitting.identify(quartz_fit, thickness_um=30.0, sign="+", two_v_deg=(0.0, 2.0))
    assert "quartz" in [name for name, _ in ranked.ranking[:3]], ranked.table(5)


# --------------------------------------------------------------------------------------
# the default float32 path


def test_orthoscopic_fit_in_float32_agrees_with_float64(quartz_stack, quartz_fit):
    with jax.enable_x64(False):
        r32 = fitting.fit_orthoscopic(quartz_stack, **CROSSED_AND_PLATE)
    assert r32.rendered.dtype == np.float32
    assert abs(r32.retardation_nm / quartz_fit.retardation_nm - 1) < FLOAT32_RTOL
    assert angle_error(r32.slow_axis_deg, quartz_fit.slow_axis_deg, 180.0) < 0.05


def test_orthoscopic_model_in_float32_agrees_with_float64(monkeypatch, quartz_stack):
    def model_and_cost():
        seen = capture_problem(monkeypatch, _orthoscopic, fitting.fit_orthoscopic,
                               quartz_stack, **CROSSED_AND_PLATE)
        spec = seen["spec"]
        values = _params.from_unconstrained(spec, _params.to_unconstrained(spec),
                                            _params.fixed_values(spec))
        rgb = jax.jit(seen["model"])(values, seen["data"]).rgb
        residual, x0, _ = residual_of(seen)
        return np.asarray(rgb), float(jax.jit(lambda x: jnp.sum(residual(x) ** 2))(x0))

    rgb64, cost64 = model_and_cost()
    with jax.enable_x64(False):
        rgb32, cost32 = model_and_cost()
    assert rgb32.dtype == np.float32 and rgb64.dtype == np.float64
    np.testing.assert_allclose(rgb32, rgb64, atol=FLOAT32_ATOL)
    assert cost32 == pytest.approx(cost64, rel=FLOAT32_RTOL)


# --------------------------------------------------------------------------------------
# gradients against float64 finite differences


@pytest.fixture(scope="module")
def tiny_conoscopic_problem():
    """A small conoscopic problem (a lit 20-pixel disk with a dark cross and coloured
    quadrants, 8 wavelengths) as the fit hands it to the engine, its residual r(x),
    jitted, and a point x0 away from the start (the axis off the normal, some blur)."""
    yy, xx = np.mgrid[0:24, 0:24] + 0.5
    u, v = (xx - 13.0) / 10.0, (12.0 - yy) / 10.0
    quadrant = np.sign(u * v)
    rgb = np.stack([0.5 + 0.3 * quadrant, np.full_like(u, 0.6), 0.5 - 0.3 * quadrant], -1)
    lit = (1 - 0.8 * np.exp(-np.minimum(u * u, v * v) / 0.01)) * (u * u + v * v < 1)
    frame = (rgb * lit[..., None]).astype(np.float32)
    with pytest.MonkeyPatch.context() as mp:
        seen = capture_problem(mp, _conoscopic, fitting.fit_conoscopic, frame,
                               material="calcite", wavelength_bins=8)
    residual, x0, names = residual_of(seen)
    x0 = x0 + jnp.asarray([0.05 * (i % 3) - 0.04 for i in range(len(names))])
    return seen, jax.jit(residual), x0, names


def check_derivatives(residual, x0, names, reverse=True, h=1e-6):
    """The forward-mode Jacobian of the residual (what Levenberg–Marquardt uses) and, with
    ``reverse``, the reverse-mode gradient of the cost |r|² against central differences."""
    jac = np.asarray(jax.jit(jax.jacfwd(residual))(x0))
    r0 = np.asarray(residual(x0))
    grad = np.asarray(jax.jit(jax.grad(lambda x: jnp.sum(residual(x) ** 2)))(x0)) \
        if reverse else None
    for i, name in enumerate(names):
        e = jnp.zeros_like(x0).at[i].set(h)
        up, down = np.asarray(residual(x0 + e)), np.asarray(residual(x0 - e))
        np.testing.assert_allclose(jac[:, i], (up - down) / (2 * h), rtol=FD_RTOL,
                                   atol=FD_RTOL * np.max(np.abs(jac)), err_msg=name)
        if reverse:
            fd = (np.sum(up**2) - np.sum(down**2)) / (2 * h)
            scale = max(np.max(np.abs(grad)), 1e-12)
            assert abs(grad[i] - fd) <= FD_RTOL * scale, (name, grad[i], fd)
    assert np.all(np.isfinite(jac)) and np.ptp(r0) > 0


def test_conoscopic_jacobian_matches_finite_differences(tiny_conoscopic_problem):
    # forward mode only: the reverse mode of the conoscopic render is tested in
    # test_render.py (jacfwd against grad); the orthoscopic test below runs both
    _, residual, x0, names = tiny_conoscopic_problem
    assert x0.dtype == jnp.float64
    check_derivatives(residual, x0, names, reverse=False)


def test_orthoscopic_loss_gradient_matches_finite_differences(monkeypatch, quartz_stack):
    seen = capture_problem(monkeypatch, _orthoscopic, fitting.fit_orthoscopic, quartz_stack,
                           wavelength_bins=16, **CROSSED_AND_PLATE)
    residual, x0, names = residual_of(seen)
    x0 = x0 + jnp.asarray([0.1 * (i % 2) + 0.02 for i in range(len(names))])
    check_derivatives(jax.jit(residual), x0, names)


def test_batched_start_costs_equal_single_costs(tiny_conoscopic_problem):
    """The global stage's vmapped costs equal the costs of each start alone. (Compiled
    with ``xla_cpu_prefer_vector_width=512``, XLA's CPU backend in jax 0.10 gets these
    batched costs tens of per cent wrong, from 32 starts on this problem.)"""
    seen, residual, x0, names = tiny_conoscopic_problem
    spec = seen["spec"]
    costs_fn, _ = _engine._compiled(make_problem(seen), tuple(names))
    rng = np.random.default_rng(0)
    starts = x0[None, :] + jnp.asarray(0.05 * rng.standard_normal((96, len(names))))
    batched = np.asarray(costs_fn(starts, seen["data"], jnp.asarray(seen["target"]),
                                  jnp.asarray(seen["weight"]), _params.fixed_values(spec)))
    alone = np.array([np.sum(np.asarray(residual(s)) ** 2) for s in starts])
    np.testing.assert_allclose(batched, alone, rtol=1e-8)
    assert np.ptp(alone) > 1e-3 * np.mean(alone)  # the starts do differ


# --------------------------------------------------------------------------------------
# the engine on its own, from perturbed starts


def _toy_model(values, data):
    x = data["x"]
    rgb = jnp.stack([values["scale"] * jnp.exp(-values["decay"] * x),
                     0.5 + 0.4 * jnp.cos(6.0 * x + jnp.deg2rad(values["phase_deg"])),
                     values["offset"] + 0.1 * x], axis=-1)
    return _engine.Prediction(rgb)


def _toy_derive(values, data):
    return dict(values)


TOY_SPEC = {"decay": Param(2.0, True, "log"), "phase_deg": Param(40.0, True, "angle"),
            "offset": Param(0.3, True, "square"),
            "scale": Param(1.2, True, ("bounded", 0.0, 2.0))}
TOY_START = {"decay": 2.6, "phase_deg": 65.0, "offset": 0.6, "scale": 0.7}


def _toy_target(values, x):
    """The model's colours as the engine's camera sees them (clipped at 0, smoothly)."""
    camera = _engine.Camera("none", False)
    return _engine.camera_response(_toy_model(values, {"x": x}), values, None, None, camera)[0]


def _toy_solve(target, starts=TOY_START, solver=None, max_steps=80):
    x = jnp.linspace(0.0, 1.0, 200)
    return _engine.solve(_toy_model, _toy_derive, TOY_SPEC, {"x": x}, target,
                         jnp.ones(200), starts, camera=_engine.Camera("none", False),
                         solver=solver, max_steps=max_steps)


# the default for a few colours (optimistix's, compiled) and for images (the host's loop)
SOLVERS = [None, _engine.HostLevenbergMarquardt()]


@pytest.mark.parametrize("solver", SOLVERS, ids=["optimistix", "host"])
def test_engine_recovers_parameters_from_a_perturbed_start(solver):
    x = jnp.linspace(0.0, 1.0, 200)
    truth = {k: p.value for k, p in TOY_SPEC.items()}
    out = _toy_solve(_toy_target(truth, x), solver=solver)
    assert _engine.successful(out.results[0]), _engine.result_message(out.results[0])
    for k, v in truth.items():
        assert out.values[0][k] == pytest.approx(v, rel=1e-6, abs=1e-6), k
    assert out.costs[0] < 1e-12
    assert out.dof == 200 * 3 - len(TOY_SPEC)


def test_engine_uncertainties_match_the_scatter_of_noisy_fits():
    x = jnp.linspace(0.0, 1.0, 200)
    truth = {k: p.value for k, p in TOY_SPEC.items()}
    clean = np.asarray(_toy_target(truth, x))
    rng = np.random.default_rng(0)
    fits = [_toy_solve(clean + 0.01 * rng.standard_normal(clean.shape)) for _ in range(40)]
    for k in ("decay", "phase_deg", "scale"):
        estimates = np.array([f.derived[0][k] for f in fits])
        sigma = np.mean([f.sigma[0][k] for f in fits])
        assert 0.7 < np.std(estimates) / sigma < 1.4, (k, np.std(estimates), sigma)
        assert abs(np.mean(estimates) - truth[k]) < 4 * sigma / math.sqrt(len(fits))


def test_host_solver_agrees_with_optimistix_within_a_tenth_of_the_errors():
    """On noisy data the host's Levenberg–Marquardt stops once a full Gauss–Newton step
    is below 0.1 standard errors: it lands where optimistix's (run to its strict Cauchy
    test) does, well within the errors, and each stops on its own test."""
    x = jnp.linspace(0.0, 1.0, 200)
    truth = {k: p.value for k, p in TOY_SPEC.items()}
    rng = np.random.default_rng(3)
    target = np.asarray(_toy_target(truth, x)) + 0.01 * rng.standard_normal((200, 3))
    host = _toy_solve(target, solver=_engine.HostLevenbergMarquardt())
    ref = _toy_solve(target, solver=optx.LevenbergMarquardt(rtol=1e-8, atol=1e-10),
                     max_steps=500)
    assert _engine.successful(host.results[0]) and _engine.successful(ref.results[0])
    for k in ("decay", "phase_deg", "scale", "offset"):
        assert abs(host.derived[0][k] - ref.derived[0][k]) < 0.15 * ref.sigma[0][k], k
    assert host.costs[0] <= ref.costs[0] * (1 + 0.01 * 4 / host.dof) + 1e-12
    assert host.damping[0] is not None and ref.damping[0] is None
    # out of steps: said so, and the last accepted point (not a trial) comes back
    short = _toy_solve(target, solver=_engine.HostLevenbergMarquardt(sigma_tol=None),
                       max_steps=5)
    assert not _engine.successful(short.results[0]) and short.steps[0] == 5
    start = _toy_solve(target, solver=_engine.HostLevenbergMarquardt(), max_steps=1)
    assert short.costs[0] < start.costs[0]


def test_engine_keeps_the_best_start_of_each_basin():
    x = jnp.linspace(0.0, 1.0, 200)
    truth = {k: p.value for k, p in TOY_SPEC.items()}
    target = _toy_target(truth, x)
    # three starts: two in the right basin (phase near 40°), one half a turn away
    starts = {"decay": 2.0, "offset": 0.3, "scale": 1.2,
              "phase_deg": np.array([45.0, 50.0, 220.0])}
    out = _engine.solve(_toy_model, _toy_derive, TOY_SPEC, {"x": x}, target, jnp.ones(200),
                        starts, camera=_engine.Camera("none", False), n_refine=3,
                        basins=np.array([0, 0, 1]))
    assert len(out.costs) == 2 and out.costs[0] <= out.costs[1]
    assert angle_error(out.values[0]["phase_deg"], 40.0) < 1e-4
    assert out.start_costs.shape == (3,)


def test_engine_refuses_a_solver_that_is_not_optimistix():
    with pytest.raises(ValueError, match="solver must be an optimistix"):
        _engine.solve(_toy_model, _toy_derive, TOY_SPEC, {"x": jnp.zeros(3)}, jnp.zeros((3, 3)),
                      jnp.ones(3), TOY_START, solver="LM")


# --------------------------------------------------------------------------------------
# parameters in unconstrained coordinates

KINDS = [("real", [-3.5, 0.0, 12.0]), ("log", [1e-3, 1.0, 250.0]),
         ("square", [0.0, 0.04, 9.0]), ("angle", [-170.0, 0.0, 400.0]),
         (("bounded", 1.3, 2.6), [1.31, 1.6, 2.59])]


@pytest.mark.parametrize("kind, values", KINDS, ids=[str(k) for k, _ in KINDS])
def test_params_round_trip(kind, values):
    for v in values:
        spec = {"a": _params.free(v, kind), "b": _params.fixed(7.0, kind="real")}
        y = _params.to_unconstrained(spec)
        assert set(y) == {"a"}  # fixed values are not the solver's
        back = _params.from_unconstrained(spec, y, _params.fixed_values(spec))
        assert float(back["a"]) == pytest.approx(v, rel=1e-12, abs=1e-12)
        assert float(back["b"]) == 7.0
        # and from given values rather than the spec's
        y2 = _params.to_unconstrained(spec, {"a": v})
        assert float(y2["a"]) == float(y["a"])
    assert _params.structure({"a": _params.free(1.0, kind)}) == (("a", kind, True),)


def test_params_map_the_whole_real_line_into_the_domain():
    u = jnp.linspace(-30.0, 30.0, 61)
    assert jnp.all(_params._inverse("log", u) > 0)
    assert jnp.all(_params._inverse("square", u) >= 0)
    b = _params._inverse(("bounded", 1.3, 2.6), u)
    assert jnp.all((b >= 1.3) & (b <= 2.6))


def test_params_check_kind():
    for kind, v in [("real", -1e9), ("angle", 720.0), ("log", 1e-9), ("square", 0.0),
                    (("bounded", 0.0, 1.0), 0.5)]:
        _params.check_kind("x", kind, v)
    for kind, v, match in [("log", 0.0, "> 0"), ("log", -1.0, "> 0"),
                           ("square", -0.1, ">= 0"), (("bounded", 0.0, 1.0), 1.0, r"\(0.0"),
                           ("cubic", 1.0, "unknown parameter kind"),
                           (("bounded", 0.0), 0.5, "unknown parameter kind")]:
        with pytest.raises(ValueError, match=match):
            _params.check_kind("x", kind, v)


def test_params_refuse_non_finite_starts():
    with pytest.raises(ValueError, match="a: the start value must be finite"):
        _params.to_unconstrained({"a": _params.free(math.nan)})
    with pytest.raises(ValueError, match="b: the start value"):
        _params.to_unconstrained({"b": _params.free(1.0)}, {"b": math.inf})


@pytest.mark.parametrize("kind, value", [("log", -1.0), (("bounded", 0.0, 1.0), 2.0),
                                         ("cubic", 1.0)])
def test_params_refuse_starts_outside_their_domain(kind, value):
    with pytest.raises(ValueError, match=r"^x( must|:)"):
        _params.to_unconstrained({"x": _params.free(value, kind)})
    with pytest.raises(ValueError, match=r"^x( must|:)"):  # one of several starts
        _params.to_unconstrained({"x": _params.free(0.5, kind)}, {"x": np.array([0.5, value])})


def test_engine_refuses_starts_outside_their_domain():
    with pytest.raises(ValueError, match="decay must be > 0"):
        _toy_solve(jnp.zeros((200, 3)), {**TOY_START, "decay": np.array([1.0, -1.0])})


# --------------------------------------------------------------------------------------
# bad input


@pytest.fixture(scope="module")
def noise_image():
    return np.random.default_rng(0).random((48, 48, 3)).astype(np.float32)


def bad(name, match, **kwargs):
    """A row of a bad-input table: the arguments and the words the error must contain."""
    return pytest.param(kwargs, match, id=name)


@pytest.mark.parametrize("kwargs, match", [
    bad("mask-shape", r"mask must have the image's shape \(48, 48\)", mask=np.ones((5, 5))),
    bad("mask-empty", "mask selects no pixel", mask=np.zeros((48, 48), bool)),
    bad("unknown-mineral", "unknown mineral 'unobtainium'", material="unobtainium"),
    bad("material-type", "material must be", material=3.0),
    bad("unknown-keyword", r"unknown keyword arguments \['foo'\]", foo=1.0),
    bad("tilt-alone", "tilt_deg and azimuth_deg are fixed together", tilt_deg=10.0),
    bad("na-zero", "na must be", na=0.0),
    bad("na-negative", "na must be", na=-0.5),
    bad("na-above-the-media", "na must be", na=1.2),
    bad("negative-thickness", "thickness_um must be positive", thickness_um=-30.0),
    bad("colour", "colour must be", colour="foo"),
    bad("robust", "robust must be", robust="l1"),
    bad("quartz-wedge-name", "accessory: fits take", accessory="quartz_wedge"),
    bad("quartz-wedge", "accessory: fits take", accessory=tsjax.QuartzWedge(insertion=0.5)),
    bad("unknown-accessory", "accessory must be", accessory="selenite"),
])
def test_fit_conoscopic_bad_input(noise_image, kwargs, match):
    with pytest.raises(ValueError, match=match):
        fitting.fit_conoscopic(noise_image, **kwargs)


def test_fit_conoscopic_reads_grey_and_refuses_other_shapes(noise_image):
    grey = noise_image[..., 0]
    # a grey (H, W) image is read as neutral RGB: the fit gets as far as the mask check
    with pytest.raises(ValueError, match=r"shape \(48, 48\)"):
        fitting.fit_conoscopic(grey, mask=np.ones((4, 4)))
    with pytest.raises(ValueError, match="path_or_array"):
        fitting.fit_conoscopic(noise_image[..., :2])
    with pytest.raises(ValueError, match="path_or_array"):
        fitting.fit_conoscopic(np.full((48, 48, 3), np.nan, np.float32))


@pytest.fixture(scope="module")
def two_colours():
    return np.array([[0.2, 0.2, 0.2], [0.1, 0.1, 0.1]])


@pytest.mark.parametrize("kwargs, match", [
    bad("stage-length", "stage_deg must hold one finite angle per image",
        stage_deg=[0.0, 45.0, 90.0]),
    bad("stage-nan", "stage_deg must hold one finite angle", stage_deg=[0.0, math.nan]),
    bad("sign", "sign must be None", sign="x"),
    bad("sign-contradicts", "contradicts the material's sign", material="quartz", sign="-"),
    bad("different-plates", "accessory: the images must share one plate",
        accessory=["gypsum", "mica"]),
    bad("accessory-length", r"accessory: one value per image \(2\)", accessory=["gypsum"] * 3),
    bad("quartz-wedge", "accessory: fits take", accessory="quartz_wedge"),
    bad("solver", "solver must be an optimistix", solver="LM"),
    bad("negative-thickness", "thickness_um must be positive", thickness_um=-1.0),
    bad("colour", "colour must be", colour="foo"),
    bad("polarizer-inf", "polarizer_deg must be finite", polarizer_deg=math.inf),
])
def test_fit_orthoscopic_bad_input(two_colours, kwargs, match):
    kwargs = {"stage_deg": [0.0, 45.0], **kwargs}
    with pytest.raises(ValueError, match=match):
        fitting.fit_orthoscopic(two_colours, **kwargs)


def test_fit_orthoscopic_bad_images(two_colours):
    with pytest.raises(ValueError, match="images must be finite"):
        fitting.fit_orthoscopic(np.array([[0.2, math.nan, 0.2], [0.1] * 3]), stage_deg=[0, 45])
    images = [np.full((4, 4, 3), 0.2), np.full((4, 4, 3), math.nan)]
    with pytest.raises(ValueError, match=r"images\[1\] holds NaN"):
        fitting.fit_orthoscopic(images, stage_deg=[0, 45])
    with pytest.raises(ValueError, match="at least two images"):
        fitting.fit_orthoscopic(two_colours[:1], stage_deg=[0.0])
    with pytest.raises(ValueError, match="non-empty list"):
        fitting.fit_orthoscopic([], stage_deg=[])
    with pytest.raises(ValueError, match=r"images\[0\] must be an \(H, W, 3\)"):
        fitting.fit_orthoscopic([np.zeros((4, 4)), np.zeros((4, 4))], stage_deg=[0, 45])
    with pytest.raises(ValueError, match=r"mask\[0\]"):
        fitting.fit_orthoscopic([np.full((4, 4, 3), 0.2)] * 2, stage_deg=[0, 45],
                                mask=[np.ones((3, 3)), np.ones((4, 4))])
