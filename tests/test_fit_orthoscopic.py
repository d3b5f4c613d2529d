"""Orthoscopic fits (`fitting.fit_orthoscopic`): retardation, slow direction and, with the
material, the c-axis from stacks of Monte Carlo renders; their float32 path, gradients
and bad input."""

from __future__ import annotations

import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from fit_helpers import (
    CALCITE,
    CROSSED_AND_PLATE,
    FLOAT32_ATOL,
    FLOAT32_RTOL,
    ORTHOSCOPIC_TOL,
    QUARTZ,
    STAGES,
    angle_error,
    bad,
    capture_problem,
    check_derivatives,
    orthoscopic_colours,
    residual_of,
    retardation_nm,
)
from matplotlib.figure import Figure
from scipy.spatial.transform import Rotation

import fitting
import tsjax
from fitting.core import _params
from fitting.orthoscopic import _fit as _orthoscopic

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


def test_orthoscopic_loss_gradient_matches_finite_differences(monkeypatch, quartz_stack):
    seen = capture_problem(monkeypatch, _orthoscopic, fitting.fit_orthoscopic, quartz_stack,
                           wavelength_bins=16, **CROSSED_AND_PLATE)
    residual, x0, names = residual_of(seen)
    x0 = x0 + jnp.asarray([0.1 * (i % 2) + 0.02 for i in range(len(names))])
    check_derivatives(jax.jit(residual), x0, names)


# --------------------------------------------------------------------------------------
# bad input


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


# --------------------------------------------------------------------------------------
# biaxial grains (issue 15 §6)


def _biaxial_section(material, euler_deg, thickness_um):
    """A biaxial grain's orientation and its section's retardation (nm, 550 nm) and slow
    direction (degrees mod 180), from the indicatrix section (not the fit's model)."""
    r = Rotation.from_euler("zxz", euler_deg, degrees=True).as_matrix()
    lam = jnp.asarray(550.0)
    n_a, n_b, n_g = (float(v) for v in material.indices(lam))
    # the section's two indices: the eigenvalues of the impermeability on the xy plane
    inv = r @ np.diag([1 / n_a**2, 1 / n_b**2, 1 / n_g**2]) @ r.T
    w, v = np.linalg.eigh(inv[:2, :2])  # ascending 1/n²: w[0] the slow wave's
    slow = math.degrees(math.atan2(v[1, 0], v[0, 0])) % 180.0
    return r, 1e3 * thickness_um * (1 / math.sqrt(w[0]) - 1 / math.sqrt(w[1])), slow


@pytest.mark.filterwarnings("ignore::tsjax.ValidRangeWarning")  # the data's constant indices
@pytest.mark.parametrize("name, euler", [("forsterite", (30.0, 50.0, 70.0)),
                                         ("augite", (10.0, 80.0, 45.0))])
def test_a_biaxial_grain_gives_its_section_retardation_and_slow_direction(name, euler):
    """Monte Carlo renders of a biaxial grain (the fit's model is a generic retarder):
    the section's retardation and slow direction, its birefringence against the mineral's,
    and the note that orthoscopy does not orient the indicatrix."""
    material = tsjax.biaxial_mineral(name)
    r, gamma, slow = _biaxial_section(material, euler, 30.0)
    colours = orthoscopic_colours(material, 30.0, 0.0, 0.0, seed=5, orientation=r,
                                  **CROSSED_AND_PLATE)
    fit = fitting.fit_orthoscopic(colours, material=name, thickness_um=30.0,
                                  **CROSSED_AND_PLATE)
    assert fit.success, fit.message
    assert abs(fit.retardation_nm / gamma - 1) < ORTHOSCOPIC_TOL["retardation"]
    assert angle_error(fit.slow_axis_deg, slow, 180.0) < ORTHOSCOPIC_TOL["slow_axis_deg"]
    top = float(material.birefringence(589.3))
    assert fit.params["birefringence_fraction"] == pytest.approx(gamma / 3e4 / top, rel=0.01)
    assert fit.sign is None and fit.azimuth_deg is None and fit.tilt_deg is None
    assert any("does not fix the indicatrix orientation" in n for n in fit.notes)


@pytest.mark.filterwarnings("ignore::tsjax.ValidRangeWarning")
def test_a_biaxial_grain_more_birefringent_than_the_mineral_is_not_believed():
    forsterite = tsjax.biaxial_mineral("forsterite")
    r = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # X, Z in the section
    colours = orthoscopic_colours(forsterite, 30.0, 0.0, 0.0, seed=5, orientation=r,
                                  **CROSSED_AND_PLATE)
    fit = fitting.fit_orthoscopic(colours, material="labradorite", thickness_um=30.0,
                                  **CROSSED_AND_PLATE)
    assert not fit.success and "exceeds" in fit.message and "labradorite" in fit.message
    with pytest.raises(ValueError, match="sign"):
        fitting.fit_orthoscopic(colours, material="forsterite", sign="+",
                                **CROSSED_AND_PLATE)
    with pytest.raises(ValueError, match="analyzer_deg"):
        fitting.fit_orthoscopic(colours, analyzer_deg=None, **CROSSED_AND_PLATE)
    with pytest.raises(ValueError, match="thickness_um"):
        fitting.fit_orthoscopic_map(np.ones((4, 8, 8, 3)) * 0.3,
                                    polarizer_deg=[0.0, 22.5, 45.0, 67.5],
                                    material="forsterite", thickness_um=-1.0)
