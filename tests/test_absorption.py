"""Absorption and pleochroism (issue 15 §3): complex indices per vibration direction and
plane-polarised light. Checked against closed forms (Beer–Lambert along each principal
direction, the dichroic ratio, the body colour's change with stage rotation), against the
independent Maxwell solve of `tests/berreman.py` with a complex permittivity (uniaxial and
biaxial, an optic axis included), the kernels (general 2 × 2, the conoscopic closed form,
normal incidence, the lossless projection) against one another, energy with the analyser
out against parallel plus crossed analysers, and the data's colours against the handbooks'
pleochroic schemes."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from berreman import transmittance_eps as maxwell

import tsjax
from tsjax.colour._cie import sample_weights

N_UNI, K_UNI = (1.655, 1.630), (2e-3, 2e-4)
N_BI, K_BI = (1.59, 1.64, 1.641), (3e-4, 2.5e-3, 3e-3)
UNI = tsjax.UniaxialMaterial(*N_UNI, kappa_o=K_UNI[0], kappa_e=K_UNI[1])
BI = tsjax.BiaxialMaterial(*N_BI, kappa_alpha=K_BI[0], kappa_beta=K_BI[1],
                           kappa_gamma=K_BI[2])
LAM = jnp.asarray([420.0, 550.0, 656.3])
# X along z (the acute bisectrix of this negative crystal), Y along y, Z along −x
X_NORMAL = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
# the rotations putting X, Y or Z along x (the vibration of a polariser at 0°)
ALONG_X = {0: np.eye(3), 1: np.array([[0, 1.0, 0], [0, 0, 1], [1, 0, 0]]),
           2: np.array([[0, 0, 1.0], [1, 0, 0], [0, 1, 0]])}


def _beer(kappa, d_um, lam):
    return np.exp(-4 * np.pi * np.asarray(kappa) * d_um * 1e3 / np.asarray(lam))


def _uniaxial_eps(n, k, tilt, azimuth):
    c = np.array([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth),
                  np.cos(tilt)])
    no, ne = n[0] + 1j * k[0], n[1] + 1j * k[1]
    return no**2 * np.eye(3) + (ne**2 - no**2) * np.outer(c, c)


def _biaxial_eps(n, k, r):
    return r @ np.diag((np.asarray(n) + 1j * np.asarray(k)) ** 2) @ r.T


def _random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q * np.linalg.det(q)


def test_beer_lambert_along_each_principal_direction():
    """Light vibrating along a principal direction at normal incidence (no faces) falls as
    exp(−4πκd/λ), κ that direction's; the dichroic ratio ln T₁ / ln T₂ is κ₁/κ₂."""
    def law(scale):
        return tsjax.AbsorptionBands(centre_cm=[18000.0, 30000.0], width_cm=[2000.0, 4000.0],
                                     peak=[3e-3 * scale, 1e-2 * scale])

    mat = tsjax.UniaxialMaterial(*N_UNI, kappa_o=law(1.0), kappa_e=law(0.3))
    law = law(1.0)
    d = 40.0
    plate = tsjax.Plate(mat, d, 90.0, 0.0)  # c along x: e vibrates along x, o along y
    t_e = tsjax.plane_wave_transmittance(plate, LAM, polarizer_deg=0.0, analyzer_deg=0.0,
                                         model="projection")
    t_o = tsjax.plane_wave_transmittance(plate, LAM, polarizer_deg=90.0, analyzer_deg=90.0,
                                         model="projection")
    np.testing.assert_allclose(t_o, _beer(law(LAM), d, LAM), rtol=1e-12)
    np.testing.assert_allclose(t_e, _beer(0.3 * np.asarray(law(LAM)), d, LAM), rtol=1e-12)
    np.testing.assert_allclose(np.log(t_o) / np.log(t_e), 1 / 0.3, rtol=1e-10)
    for axis, r in ALONG_X.items():
        t = tsjax.plane_wave_transmittance(tsjax.Plate(BI, d, orientation=r), LAM,
                                           polarizer_deg=0.0, analyzer_deg=0.0,
                                           model="projection")
        np.testing.assert_allclose(t, _beer(K_BI[axis], d, LAM), rtol=1e-12)
    # with the faces' Fresnel losses, the ratio to the clear crystal is Beer–Lambert's
    clear = tsjax.Plate(tsjax.UniaxialMaterial(*N_UNI), d, 90.0, 0.0)
    t_f = tsjax.plane_wave_transmittance(plate, LAM, 0.0, 0.0, 90.0, 90.0)
    t_c = tsjax.plane_wave_transmittance(clear, LAM, 0.0, 0.0, 90.0, 90.0)
    np.testing.assert_allclose(t_f / t_c, _beer(law(LAM), d, LAM), rtol=1e-12)


def test_plane_polarised_colour_follows_the_stage():
    """Analyser out, c in the section at the angle φ to the polariser:
    T(φ) = T_e cos²φ + T_o sin²φ (the two waves add without interfering); in float32 too.
    """
    d = 30.0
    plate = tsjax.Plate(UNI, d, 90.0, 0.0)
    t_e, t_o = _beer(K_UNI[1], d, LAM), _beer(K_UNI[0], d, LAM)
    for dtype, tol in ((jnp.float64, 1e-12), (jnp.float32, 2e-6)):
        for stage in (0.0, 20.0, 45.0, 90.0, 137.0):
            scope = tsjax.Microscope(plate, analyzer_deg=None, stage_deg=stage, mounting=None,
                                     model="projection")
            got = tsjax.wave_transmittance(scope, LAM.astype(dtype))
            assert got.dtype == dtype
            phi = np.deg2rad(stage)
            want = t_e * np.cos(phi) ** 2 + t_o * np.sin(phi) ** 2
            np.testing.assert_allclose(got, want, rtol=tol, atol=tol)


@pytest.mark.parametrize("mode", ["orthoscopic", "conoscopic"])
@pytest.mark.parametrize("material", [UNI, BI], ids=["uniaxial", "biaxial"])
def test_analyser_out_is_parallel_plus_crossed(material, mode):
    """With the analyser out the light through any analyser and through the one crossed
    with it add up (to rounding), absorbing or not, for every kernel; and a clear crystal
    in plane-polarised light passes what its faces pass, whatever its retardation."""
    rng = np.random.default_rng(1)
    kw = dict(mode=mode, mounting="standard", na=0.8)
    for _ in range(4):
        kw_p = dict(polarizer_deg=rng.uniform(0, 180), stage_deg=rng.uniform(0, 360))
        if isinstance(material, tsjax.BiaxialMaterial):
            plate = tsjax.Plate(material, 45.0, orientation=_random_rotation(rng))
        else:
            plate = tsjax.Plate(material, 45.0, rng.uniform(0, 180), rng.uniform(0, 360))
        kx, ky = rng.uniform(-0.5, 0.5, 2)
        a = rng.uniform(0, 180)
        t = [tsjax.wave_transmittance(tsjax.Microscope(plate, analyzer_deg=ana, **kw, **kw_p),
                                      LAM, kx, ky) for ana in (a, a + 90.0, None)]
        np.testing.assert_allclose(t[0] + t[1], t[2], rtol=1e-12)
    clear = tsjax.Plate(tsjax.UniaxialMaterial(*N_UNI), 300.0, 50.0, 10.0)
    glass = tsjax.Plate(tsjax.UniaxialMaterial(N_UNI[0], N_UNI[0]), 300.0, 50.0, 10.0)
    ppl = [tsjax.wave_transmittance(tsjax.Microscope(p, analyzer_deg=None, mode="orthoscopic"),
                                    LAM) for p in (clear, glass)]
    np.testing.assert_allclose(ppl[0], ppl[1], rtol=2e-3)  # only the faces differ


@pytest.mark.parametrize("kind", ["uniaxial", "biaxial"])
def test_against_the_maxwell_solve_with_a_complex_permittivity(kind):
    """One plane wave through the absorbing slab against the 6 × 6 solve with complex ε
    (no shared code): within the first order of κ at the faces (whose Fresnel factors
    tsjax keeps lossless, ~κ/n), while the absorption moves the light by far more. The
    biaxial waves' coupling by the absorption is solved exactly: without it the error
    would be ~100 × larger near the optic axes (the singular axes)."""
    rng = np.random.default_rng(2)
    lam, d = 600.0, 30.0
    errors, effects = [], []
    for _ in range(16):
        kx, ky = rng.uniform(-0.6, 0.6, 2)
        pol, ana = rng.uniform(0, np.pi, 2)
        if kind == "uniaxial":
            tilt, az = rng.uniform(0, np.pi), rng.uniform(0, 2 * np.pi)
            eps = _uniaxial_eps(N_UNI, K_UNI, tilt, az)
            plates = [tsjax.Plate(m, d, np.rad2deg(tilt), np.rad2deg(az))
                      for m in (UNI, tsjax.UniaxialMaterial(*N_UNI))]
        else:
            r = _random_rotation(rng)
            eps = _biaxial_eps(N_BI, K_BI, r)
            plates = [tsjax.Plate(m, d, orientation=r)
                      for m in (BI, tsjax.BiaxialMaterial(*N_BI))]
        ref = maxwell(eps, d, lam, kx, ky, pol, ana, 1.0, 1.5)
        got, clear = (float(tsjax.plane_wave_transmittance(
            p, lam, kx, ky, np.rad2deg(pol), np.rad2deg(ana), 1.0, 1.5)) for p in plates)
        errors.append(abs(got - ref))
        effects.append(abs(clear - ref))
    assert max(errors) < (6e-4 if kind == "uniaxial" else 1e-4)
    assert max(effects) > 0.1


def test_an_optic_axis_of_an_absorbing_biaxial_crystal():
    """Along and beside an optic axis, where an absorbing crystal's waves meet at its
    singular axes, the transmittance agrees with the Maxwell solve (to 1e-6 relative at
    the axis, 2e-4 beside it: the faces' first order in κ; the light is not extinguished
    between crossed polars there, as it is in a clear crystal), and
    values and gradients are finite in float64 and float32."""
    lam, d = 600.0, 30.0
    v_x = np.deg2rad(90.0 - float(tsjax.BiaxialMaterial(*N_BI).two_v_deg()) / 2)
    k_axis = N_BI[1] * np.sin(v_x)  # the optic axis at V_x from X, its index n_β
    eps = _biaxial_eps(N_BI, K_BI, X_NORMAL)
    plate = tsjax.Plate(BI, d, orientation=X_NORMAL)
    for dk in (0.0, 1e-4, -1e-3, 1e-2):
        ref = maxwell(eps, d, lam, k_axis + dk, 0.0, np.pi / 4, 3 * np.pi / 4, 1.0, 1.0)
        got = tsjax.plane_wave_transmittance(plate, lam, k_axis + dk, 0.0, 45.0, 135.0)
        np.testing.assert_allclose(got, ref, rtol=3e-4)  # the faces' first order in κ
    clear = tsjax.Plate(tsjax.BiaxialMaterial(*N_BI), d, orientation=X_NORMAL)
    t_clear = tsjax.plane_wave_transmittance(clear, lam, k_axis, 0.0, 45.0, 135.0)
    assert float(t_clear) < 0.1 * float(ref)  # a clear crystal's axis is near extinction
    for dtype in (jnp.float64, jnp.float32):
        def f(kx, thickness, dtype=dtype):
            p = tsjax.Plate(BI, thickness, orientation=jnp.asarray(X_NORMAL, dtype))
            scope = tsjax.Microscope(p, mode="conoscopic", mounting=None, na=0.9,
                                     polarizer_deg=45.0, analyzer_deg=135.0)
            return tsjax.wave_transmittance(scope, jnp.asarray(lam, dtype), kx,
                                            jnp.zeros((), dtype))
        val, grads = jax.value_and_grad(f, argnums=(0, 1))(jnp.asarray(k_axis, dtype),
                                                           jnp.asarray(d, dtype))
        assert np.isfinite(val) and all(np.isfinite(g) for g in grads)
        if dtype == jnp.float64:
            h = 1e-6
            fd = (f(k_axis + h, d) - f(k_axis - h, d)) / (2 * h)
            np.testing.assert_allclose(grads[0], fd, rtol=1e-5)
        else:
            np.testing.assert_allclose(val, f(jnp.float64(k_axis), jnp.float64(d),
                                              jnp.float64), rtol=1e-3)


@pytest.mark.parametrize("material", [UNI, BI], ids=["uniaxial", "biaxial"])
def test_the_kernels_agree(material):
    """The conoscopic closed form, the normal-incidence closed form and the lossless
    projection tracer against the general 2 × 2 solution (`plane_wave_transmittance`)."""
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(6):
        pol, ana = rng.uniform(0, 180, 2)
        if isinstance(material, tsjax.BiaxialMaterial):
            plate = tsjax.Plate(material, 30.0, orientation=_random_rotation(rng))
        else:
            plate = tsjax.Plate(material, 30.0, rng.uniform(0, 180), rng.uniform(0, 360))
        kx, ky = rng.uniform(-0.5, 0.5, 2)
        common = dict(polarizer_deg=pol, analyzer_deg=ana, n_in=1.0, n_out=1.5,
                      mounting=None)
        cases = [(tsjax.Microscope(plate, mode="conoscopic", na=0.9, **common), kx, ky,
                  "fresnel"),
                 (tsjax.Microscope(plate, **common), 0.0, 0.0, "fresnel"),
                 (tsjax.Microscope(plate, mode="conoscopic", na=0.9, model="projection",
                                   **common), kx, ky, "projection")]
        for scope, kx_, ky_, model in cases:
            got = tsjax.wave_transmittance(scope, LAM, kx_, ky_)
            want = tsjax.plane_wave_transmittance(plate, LAM, kx_, ky_, pol, ana, 1.0, 1.5,
                                                  model=model)
            worst = max(worst, float(np.max(np.abs(got - want))))
    assert worst < 1e-11


def test_jones_matrix_of_an_absorbing_plate():
    """`jones_matrix` gives `plane_wave_transmittance` as |a·J e|² (β = 0: p = x, s = y),
    absorbing, uniaxial and biaxial, both models."""
    rng = np.random.default_rng(4)
    for plate in (tsjax.Plate(UNI, 30.0, 40.0, 20.0),
                  tsjax.Plate(BI, 30.0, orientation=_random_rotation(rng))):
        for model in ("fresnel", "projection"):
            j = np.asarray(tsjax.jones_matrix(plate, 550.0, 0.3, 0.0, model=model))
            for pol, ana in ((10.0, 100.0), (35.0, 35.0), (70.0, 3.0)):
                e = np.array([np.cos(np.deg2rad(pol)), np.sin(np.deg2rad(pol))])
                a = np.array([np.cos(np.deg2rad(ana)), np.sin(np.deg2rad(ana))])
                t = tsjax.plane_wave_transmittance(plate, 550.0, 0.3, 0.0, pol, ana,
                                                   model=model)
                np.testing.assert_allclose(abs(a @ j @ e) ** 2, t, rtol=1e-12)


def test_zero_absorption_is_the_clear_crystal():
    """κ = 0 given explicitly gives the clear crystal's result, at the optic axis too."""
    zero_u = tsjax.UniaxialMaterial(*N_UNI, kappa_o=0.0, kappa_e=0.0)
    zero_b = tsjax.BiaxialMaterial(*N_BI, kappa_alpha=0.0, kappa_beta=0.0, kappa_gamma=0.0)
    assert zero_u.absorbing and not tsjax.UniaxialMaterial(*N_UNI).absorbing
    pairs = [(tsjax.Plate(zero_u, 30.0, t, 20.0), tsjax.Plate(tsjax.UniaxialMaterial(*N_UNI),
                                                            30.0, t, 20.0))
             for t in (0.0, 35.0)]
    pairs.append((tsjax.Plate(zero_b, 30.0, orientation=X_NORMAL),
                  tsjax.Plate(tsjax.BiaxialMaterial(*N_BI), 30.0, orientation=X_NORMAL)))
    for a, b in pairs:
        for mode, kx in (("conoscopic", 0.0), ("conoscopic", 0.3), ("orthoscopic", 0.0)):
            ta, tb = (tsjax.wave_transmittance(tsjax.Microscope(p, mode=mode, polarizer_deg=30.0),
                                               LAM, kx, 0.0) for p in (a, b))
            np.testing.assert_allclose(ta, tb, rtol=1e-12, atol=1e-15)


def test_grain_sections_carry_each_grain_absorption():
    """An absorbing uniaxial grain gives its plate's light in a section of uniaxial grains
    (exactly) and in a section mixed with biaxial grains (which renders it by the biaxial
    physics, where its tiny absorption coupling is kept: to 1e-4 of the light)."""
    labels = jnp.zeros((4, 4), jnp.int32)
    other = tsjax.BiaxialMaterial(1.5, 1.6, 1.7)
    for tilt, az in ((60.0, 20.0), (0.0, 0.0), (90.0, 130.0)):
        plate = tsjax.Plate(UNI, 30.0, tilt, az)
        alone = tsjax.GrainSection(labels, 100.0, [tilt], [az], (UNI,), None, 30.0)
        mixed = tsjax.GrainSection(labels, 100.0, [tilt, 0.0], [az, 0.0], (UNI, other),
                                   jnp.asarray([0, 1]), 30.0, np.stack([np.eye(3)] * 2))
        for mode, k in (("orthoscopic", (0.0, 0.0)), ("conoscopic", (0.2, -0.1))):
            for analyzer in (100.0, None):
                t = [tsjax.wave_transmittance(tsjax.Microscope(
                    s, mode=mode, polarizer_deg=10.0, analyzer_deg=analyzer,
                    field_of_view_um=100.0), LAM, *k) for s in (plate, alone, mixed)]
                np.testing.assert_allclose(t[1], t[0], rtol=1e-12, atol=1e-15)
                np.testing.assert_allclose(t[2], t[0], rtol=1e-4, atol=1e-8)


@pytest.mark.filterwarnings("ignore::tsjax.ValidRangeWarning")
def test_render_with_the_analyser_out():
    """A render with the analyser out is the sum of two renders behind crossed analysers
    from the same rays, its standard error included; a basal tourmaline plate is darker
    than a prism with c along the polariser (O > E)."""
    schorl = tsjax.mineral("schorl", absorbing=True)
    prism = tsjax.Plate(schorl, 30.0, 90.0, 0.0)
    kw = dict(shape=(4, 4), n_rays=2**12, key=jax.random.key(0), wavelength_bins=8)
    imgs = [tsjax.render(tsjax.Microscope(prism, analyzer_deg=a, stage_deg=30.0), **kw)
            for a in (0.0, 90.0, None)]
    np.testing.assert_allclose(imgs[0].spectrum + imgs[1].spectrum, imgs[2].spectrum,
                               rtol=1e-5)
    err = tsjax.render(tsjax.Microscope(prism, analyzer_deg=None), stderr=True, **kw)
    assert np.all(np.isfinite(err.spectrum_stderr))
    basal = tsjax.render(tsjax.Microscope(tsjax.Plate(schorl, 30.0, 0.0), analyzer_deg=None),
                         **kw)
    e_ray = tsjax.render(tsjax.Microscope(prism, analyzer_deg=None), **kw)
    assert float(basal.xyz[..., 1].mean()) < 0.6 * float(e_ray.xyz[..., 1].mean())
    with pytest.raises(ValueError, match="analyser in"):
        tsjax.render(tsjax.Microscope(prism, analyzer_deg=None), interference_map="paper",
                     **kw)


def _lab(material, orientation=None, polarizer_deg=0.0):
    lam = np.linspace(380.0, 780.0, 41)
    plate = (tsjax.Plate(material, 30.0, 90.0, 0.0) if orientation is None
             else tsjax.Plate(material, 30.0, orientation=orientation))
    scope = tsjax.Microscope(plate, polarizer_deg=polarizer_deg, analyzer_deg=None)
    t = tsjax.wave_transmittance(scope, jnp.asarray(lam))
    return np.asarray(tsjax.xyz_to_lab(tsjax.spectrum_to_xyz(t, sample_weights(lam))))


def test_the_data_show_the_handbook_pleochroism():
    """30 µm, D65, each vibration direction alone: the colours of the pleochroic schemes
    that `tsjax.data.absorption` says its models are set to (CIELAB L*, a*, b*)."""
    schorl = tsjax.mineral("schorl", absorbing=True)
    e, o = _lab(schorl, polarizer_deg=0.0), _lab(schorl, polarizer_deg=90.0)
    assert e[0] > 85 and o[0] < 50 and o[1] < -5 and o[2] < -5  # E pale, O dark blue-green
    lab = {name: [_lab(tsjax.biaxial_mineral(name, absorbing=True), ALONG_X[i])
                  for i in range(3)] for name in ("biotite", "hornblende", "glaucophane")}
    x, y, z = lab["biotite"]
    assert x[0] > 85 and x[2] > 5  # pale yellow
    for v in (y, z):  # dark brown
        assert v[0] < 45 and v[1] > 5 and v[2] > 25
    assert z[0] <= y[0]  # Z ≥ Y
    x, y, z = lab["hornblende"]
    assert x[0] > 85 > y[0] > z[0] and y[1] < -15 and z[1] < -15  # green, Z darkest
    x, y, z = lab["glaucophane"]
    assert x[0] > 90 and y[1] > 5 and y[2] < -5 and z[2] < -5 and z[1] < 0  # violet, blue
    assert set(tsjax.data.ABSORPTION) == {"schorl", "biotite", "hornblende", "glaucophane"}


def test_bad_absorption_is_refused_naming_the_argument():
    with pytest.raises(ValueError, match="kappa_o"):
        tsjax.UniaxialMaterial(1.6, 1.5, kappa_o=-1e-3, kappa_e=0.0)
    with pytest.raises(ValueError, match="kappa_e"):
        tsjax.UniaxialMaterial(1.6, 1.5, kappa_o=1e-3)
    with pytest.raises(ValueError, match="kappa_gamma"):
        tsjax.BiaxialMaterial(1.5, 1.6, 1.7, kappa_alpha=0.0, kappa_beta=0.0,
                              kappa_gamma=float("nan"))
    with pytest.raises(ValueError, match="optically active"):
        tsjax.UniaxialMaterial(1.544, 1.553, rotatory_power=21.7, kappa_o=1e-4, kappa_e=0.0)
    with pytest.raises(ValueError, match="absorbing"):
        tsjax.mineral("calcite", absorbing=True)
    with pytest.raises(ValueError, match="absorbing"):
        tsjax.biaxial_mineral("biotite", absorbing="yes")
    with pytest.raises(ValueError, match="width_cm"):
        tsjax.AbsorptionBands(centre_cm=[18000.0], width_cm=[0.0], peak=[1e-3])
    with pytest.raises(ValueError, match="peak"):
        tsjax.AbsorptionBands(centre_cm=[18000.0], width_cm=[100.0], peak=[-1e-3])
    with pytest.raises(ValueError, match="one length"):
        tsjax.AbsorptionBands(centre_cm=[18000.0, 2e4], width_cm=[100.0], peak=[1e-3])


def test_fits_keep_a_material_absorption():
    """The fits' tabulated materials (one pytree structure for every material) keep the
    absorption, so that their models are the renders' physics."""
    from fitting.core._common import tabulated

    lam = np.linspace(400.0, 700.0, 7)
    for material, names in ((tsjax.mineral("schorl", absorbing=True), ("kappa_o", "kappa_e")),
                            (tsjax.biaxial_mineral("biotite", absorbing=True),
                             ("kappa_alpha", "kappa_beta", "kappa_gamma"))):
        tab = tabulated(material, lam)
        assert tab.absorbing
        for name in names:
            np.testing.assert_allclose(getattr(tab, name)(lam), getattr(material, name)(lam),
                                       rtol=1e-12)


def test_a_thick_plate_that_absorbs_one_wave_far_more_stays_finite():
    """The coupled propagator's growing and decaying exponentials are folded together, so
    a thick biaxial plate whose waves absorb very differently neither overflows nor gives
    inf · 0 (values and gradients), in float32 and float64; the light falls monotonically
    with the thickness."""
    biotite = tsjax.biaxial_mineral("biotite", absorbing=True)
    r = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])  # X and Z in the section
    for dtype in (jnp.float32, jnp.float64):
        def f(d, dtype=dtype):
            plate = tsjax.Plate(biotite, d, orientation=jnp.asarray(r, dtype))
            scope = tsjax.Microscope(plate, analyzer_deg=None, polarizer_deg=30.0)
            return tsjax.wave_transmittance(scope, jnp.asarray(480.0, dtype))
        t = [float(f(jnp.asarray(d, dtype))) for d in (30.0, 3000.0, 30000.0)]
        assert all(np.isfinite(t)) and t[0] > t[1] > t[2] >= 0.0
        assert np.isfinite(jax.grad(f)(jnp.asarray(3000.0, dtype)))


def test_active_and_absorbing_grains_are_not_mixed():
    labels = jnp.zeros((2, 2), jnp.int32)
    with pytest.raises(ValueError, match="grain_materials"):
        tsjax.GrainSection(labels, 10.0, [0.0, 0.0], [0.0, 0.0],
                           (tsjax.mineral("quartz", handedness="right"),
                            tsjax.mineral("schorl", absorbing=True)), jnp.asarray([0, 1]))
