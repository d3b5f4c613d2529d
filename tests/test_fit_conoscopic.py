"""Conoscopic fits (`fitting.fit_conoscopic`): they recover known parameters from Monte
Carlo figures (not the fits' quadrature) through a synthetic camera, report what they
cannot tell, differentiate correctly and refuse bad input."""

from __future__ import annotations

import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from fit_helpers import (
    CALCITE,
    CONOSCOPIC_TOL,
    DETECT_TOL,
    FRAME,
    NA,
    UNKNOWN_MATERIAL_TOL,
    angle_error,
    bad,
    capture_problem,
    check_derivatives,
    conoscopic_target,
    make_problem,
    residual_of,
    retardation_nm,
)
from matplotlib.figure import Figure

import fitting
import tsjax
from fitting.conoscopic import _detect
from fitting.conoscopic import _fit as _conoscopic
from fitting.core import _engine, _params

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


def test_conoscopic_jacobian_matches_finite_differences(tiny_conoscopic_problem):
    # forward mode only: the reverse mode of the conoscopic render is tested in
    # test_render.py (jacfwd against grad); the orthoscopic test below runs both
    _, residual, x0, names = tiny_conoscopic_problem
    assert x0.dtype == jnp.float64
    check_derivatives(residual, x0, names, reverse=False)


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
# bad input


@pytest.fixture(scope="module")
def noise_image():
    return np.random.default_rng(0).random((48, 48, 3)).astype(np.float32)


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
