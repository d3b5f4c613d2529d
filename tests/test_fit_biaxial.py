"""`fit_conoscopic` on biaxial figures (issue 15 §6): the indicatrix orientation, the
thickness and, with the material unknown, the acute 2V and (with a plate) the optic sign,
fitted to Monte Carlo figures (not the fit's quadrature) through a degrading camera, from
the fit's own starts."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from fit_helpers import angle_error, conoscopic_target

import fitting
import tsjax
from fitting.conoscopic import _model

MUSCOVITE = tsjax.BiaxialMaterial(n_alpha=1.560, n_beta=1.594, n_gamma=1.599)  # −, 2V_x 41°
BIAXIAL_TOL = dict(misorientation_deg=1.0, thickness=0.02, polarizer_deg=0.5, two_v_deg=2.0)


def misorientation_deg(r1, r2):
    """The least angle (degrees) between two indicatrix orientations, modulo the
    indicatrix's own symmetry (turns of 180° about X, Y or Z)."""
    best = 180.0
    for flips in ((1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)):
        c = (np.trace(np.asarray(r1).T @ (np.asarray(r2) * np.array(flips)[None, :])) - 1) / 2
        best = min(best, math.degrees(math.acos(min(1.0, max(-1.0, c)))))
    return best


def indicatrix(material, tilt_deg, azimuth_deg, plane_deg):
    """R (columns X, Y, Z) with the acute bisectrix tilted ``tilt_deg`` towards
    ``azimuth_deg`` (independently of the fit's own frame: built from the bisectrix)."""
    t, a = math.radians(tilt_deg), math.radians(azimuth_deg)
    bxa = np.array([math.sin(t) * math.cos(a), math.sin(t) * math.sin(a), math.cos(t)])
    p = math.radians(plane_deg)
    trial = np.array([math.cos(p), math.sin(p), 0.0])
    bxo = trial - (trial @ bxa) * bxa
    bxo /= np.linalg.norm(bxo)
    x, z = (bxo, bxa) if material.optic_sign == "+" else (bxa, bxo)  # the acute one
    return np.stack([x, np.cross(z, x), z], axis=1)


@pytest.mark.usefixtures("float32")  # the default precision, as users fit
@pytest.mark.parametrize("seed", [0])
def test_biaxial_figure_gives_the_indicatrix_orientation_and_thickness(seed):
    # a muscovite acute-bisectrix figure, the bisectrix 8° off the normal, the optic plane
    # oblique to the polars (hyperbolic isogyres), off-centre in the frame, degraded
    r_true = indicatrix(MUSCOVITE, 8.0, 35.0, 55.0)
    target, aperture = conoscopic_target(MUSCOVITE, 40.0, 0.0, 0.0, 10.0, seed=seed,
                                         orientation=r_true)
    fit = fitting.fit_conoscopic(target, material=MUSCOVITE)
    assert fit.success, fit.message
    assert fit.orientation.shape == (3, 3)
    np.testing.assert_allclose(fit.orientation.T @ fit.orientation, np.eye(3), atol=1e-6)
    assert np.linalg.det(fit.orientation) > 0
    assert misorientation_deg(fit.orientation, r_true) < BIAXIAL_TOL["misorientation_deg"]
    assert fit.thickness_um == pytest.approx(40.0, rel=BIAXIAL_TOL["thickness"])
    assert angle_error(fit.polarizer_deg, 10.0, 90.0) < BIAXIAL_TOL["polarizer_deg"]
    assert fit.tilt_deg == pytest.approx(8.0, abs=1.0)  # the acute bisectrix's
    assert angle_error(fit.azimuth_deg, 35.0) < 5.0
    assert fit.two_v_deg == pytest.approx(float(MUSCOVITE.acute_two_v_deg()), abs=1e-4)
    assert fit.optic_sign == "-"
    for k in ("centre_x", "centre_y", "radius_px"):
        assert fit.params[k] == pytest.approx(aperture[k], abs=1.0)
    # the reported errors are finite and the orientation's keys stay out of the values
    assert all(math.isfinite(v) for v in fit.uncertainty.values())
    assert not any(k.startswith("R") and k[1:].isdigit() for k in fit.params)


def test_biaxial_fit_arguments_are_checked():
    img = np.random.default_rng(0).uniform(0.1, 0.9, (40, 40, 3))
    with pytest.raises(ValueError, match="crystal"):
        fitting.fit_conoscopic(img, crystal="triclinic")
    with pytest.raises(ValueError, match="crystal"):
        fitting.fit_conoscopic(img, material=MUSCOVITE, crystal="uniaxial")
    with pytest.raises(ValueError, match="crystal"):
        fitting.fit_conoscopic(img, material="quartz", crystal="biaxial")
    with pytest.raises(ValueError, match="tilt_deg"):
        fitting.fit_conoscopic(img, material=MUSCOVITE, tilt_deg=3.0, azimuth_deg=0.0)
    with pytest.raises(ValueError, match="material"):
        fitting.fit_conoscopic(img, material="unobtainium")
    with pytest.raises(ValueError, match="crystal: 'auto'"):
        fitting.fit_conoscopic(img, material="quartz", crystal="auto")


def _stand_in(chi2, success, two_v=None):
    """A conoscopic FitResult with only what `choose_crystal` reads."""
    from fitting.core._quality import Quality
    from fitting.core._result import FitResult

    q = Quality(r2=0.95, chi2_reduced=chi2, noise=0.01, rms=0.01, correlation_px=1.0,
                n_effective=100.0, verdict="good" if success else "poor", reasons=())
    params = {"tilt_deg": 1.0} if two_v is None else {"tilt_deg": 1.0, "two_v_deg": two_v}
    return FitResult(kind="conoscopic", params=params, uncertainty={}, fitted=(),
                     rendered=np.zeros((2, 2, 3)), target=np.zeros((2, 2, 3)),
                     weight=np.ones((2, 2)), cost=chi2, success=success, message="",
                     steps=1, notes=("a note",), quality=q,
                     orientation=None if two_v is None else np.eye(3))


@pytest.mark.parametrize("uni, bi, expected", [
    ((2.0, True), (1.2, True, 40.0), "biaxial"),    # biaxial explains it better
    ((2.0, True), (1.9, True, 40.0), "uniaxial"),   # two more parameters: no evidence
    ((2.0, True), (1.0, True, 1.5), "uniaxial"),    # 2V within the uniaxial limit
    ((9.0, False), (3.0, True, 25.0), "biaxial"),   # the uniaxial fit not believed
    ((2.0, True), (1.0, False, 40.0), "uniaxial"),  # the biaxial fit not believed
    ((9.0, False), (12.0, False, 40.0), "uniaxial"),  # neither: the better, not believed
])
def test_choose_crystal_weighs_the_two_fits(uni, bi, expected):
    from fitting.conoscopic._fit import choose_crystal

    fit = choose_crystal(_stand_in(*uni), _stand_in(*bi))
    assert fit.crystal == expected
    assert fit.notes[0].startswith(f"crystal {expected}") and fit.notes[1] == "a note"
    chosen, other = (bi, uni) if expected == "biaxial" else (uni, bi)
    assert fit.crystal_evidence == pytest.approx(other[0] / chosen[0])
    assert fit.success == chosen[1]
    assert fit.to_dict()["crystal"] == expected


def test_biaxial_mineral_names_are_materials():
    from fitting.core._common import as_material

    m = as_material("muscovite", biaxial=True)
    assert isinstance(m, tsjax.BiaxialMaterial)
    assert isinstance(as_material("quartz", biaxial=True), tsjax.UniaxialMaterial)
    with pytest.raises(ValueError, match="material"):
        as_material("muscovite")  # the uniaxial-only fits name the argument


def test_figure_frame_rotations_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(20):
        t, a, p = rng.uniform(0, 90), rng.uniform(0, 360), rng.uniform(0, 180)
        q = _model.figure_frame(t, a, p)
        np.testing.assert_allclose(q.T @ q, np.eye(3), atol=1e-12)
        bxa = q[:, 2]
        assert math.degrees(math.acos(bxa[2])) == pytest.approx(t, abs=1e-9)
        s = _model.mrp_of(q)
        assert np.linalg.norm(s) <= 1 + 1e-12
        back = np.asarray(_model._mrp_rotation(jnp.asarray(s, jnp.float64)))
        np.testing.assert_allclose(back, q, atol=1e-6 if back.dtype == np.float32 else 1e-12)


def _derive_inputs(q, material=MUSCOVITE):
    """The values and data `_model._derive` takes for the figure frame ``q`` (3, 3)."""
    s = _model.mrp_of(q)
    values = dict(orient_1=s[0], orient_2=s[1], orient_3=s[2], polarizer_deg=0.0,
                  thickness_um=30.0, centre_x=0.0, centre_y=0.0, radius=1.0, blur_px=0.0,
                  aspect=1.0, shear=0.0)
    data = dict(material=material, sign=jnp.asarray(-1.0), p_period=90.0,
                thickness_known=False, nominal_um=30.0)
    return values, data


def test_derived_orientation_is_the_plates():
    # the reported R is the rendered plate's indicatrix up to the axes' signs, its
    # bisectrix up; the optic axes' tilts match the indices' 2V
    q = _model.figure_frame(20.0, 110.0, 40.0)
    values, data = _derive_inputs(q)
    out = jax.tree.map(float, _model._derive(values, data))
    r = np.array([[out[f"R{i}{j}"] for j in range(3)] for i in range(3)])
    assert misorientation_deg(r, q @ _model._SWAP_XZ) < 1e-4
    assert out["tilt_deg"] == pytest.approx(20.0, abs=1e-4)
    assert out["azimuth_deg"] == pytest.approx(110.0, abs=1e-4)
    assert r[2, 0] > 0  # X (the acute bisectrix of a negative crystal) points up
    v = math.radians(float(MUSCOVITE.acute_two_v_deg())) / 2
    bxa, bxo = r[:, 0], r[:, 2]
    tilts = sorted(math.degrees(math.acos(abs((math.cos(v) * bxa + k * math.sin(v) * bxo)[2])))
                   for k in (1, -1))
    assert sorted([out["optic_axis_1_tilt_deg"], out["optic_axis_2_tilt_deg"]]) == \
        pytest.approx(tilts, abs=1e-4)


@pytest.mark.parametrize("accessory", [None, "gypsum"])
def test_tabulated_figure_is_the_model_at_every_thickness(accessory):
    # the global stage's tables (each orientation's physics once, `path_table`) render
    # the same colours as the model's own physics at other thicknesses
    q = _model.figure_frame(12.0, 70.0, 25.0)
    s = _model.mrp_of(q)
    rng = np.random.default_rng(1)
    n = 30
    values = {k: jnp.asarray(v) for k, v in dict(
        orient_1=s[0], orient_2=s[1], orient_3=s[2], polarizer_deg=20.0, thickness_um=30.0,
        centre_x=0.0, centre_y=0.0, radius=1.0, aspect=1.1, shear=0.05).items()}
    lam = jnp.asarray([430.0, 520.0, 610.0, 690.0])
    data = dict(x=jnp.asarray(rng.uniform(-0.9, 0.9, n)),
                y=jnp.asarray(rng.uniform(-0.9, 0.9, n)), lam=lam,
                rgb_weights=jnp.asarray(rng.uniform(0, 1, (4, 3))), material=MUSCOVITE,
                accessory=None if accessory is None else tsjax.ACCESSORIES[accessory],
                sign=jnp.asarray(-1.0), na=jnp.asarray(0.85), n_in=jnp.asarray(1.0),
                n_out=jnp.asarray(1.0), mounting=None, nominal_um=jnp.asarray(30.0))
    table = _model.path_table(values, data)
    for d in (5.0, 30.0, 57.0):
        v = dict(values, thickness_um=jnp.asarray(d))
        kx, ky, _, _ = _model._directions(v, data)
        want = _model._colours(v, data, kx, ky)
        got = _model._colours(v, dict(data, **table), kx, ky)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
        assert float(jnp.ptp(want)) > 0.05


def test_derived_two_e_is_mallards():
    """2E in air from the fitted 2V and n_β (sin E = n_β sin V), with its derivative."""
    q = _model.figure_frame(5.0, 10.0, 20.0)
    values, data = _derive_inputs(q)
    out = jax.tree.map(float, _model._derive(values, data))
    v = math.radians(out["two_v_deg"]) / 2
    assert out["two_e_deg"] == pytest.approx(
        2 * math.degrees(math.asin(out["n_beta"] * math.sin(v))), abs=1e-6)
    assert out["two_e_deg"] > out["two_v_deg"]  # 2E opens wider than 2V in air
    # a wide 2V whose optic axes cannot leave the crystal into air: no 2E (180, dropped)
    wide = tsjax.BiaxialMaterial(n_alpha=1.60, n_beta=1.65, n_gamma=1.70)  # 2V ~ 88°
    out = jax.tree.map(float, _model._derive(values, dict(data, material=wide)))
    assert out["two_e_deg"] == 180.0


@pytest.mark.parametrize("two_v, sigma, told", [
    (40.0, 1.0, True), (85.0, 1.0, True), (87.0, 1.0, False), (88.0, 0.1, False),
    (80.0, 4.5, False), (80.0, 3.5, True)])
def test_the_sign_is_not_claimed_within_its_error_of_2v_90(two_v, sigma, told):
    from fitting.conoscopic._fit import sign_told_by_two_v

    assert sign_told_by_two_v(two_v, sigma) == told
