"""`fitting.fit_orthoscopic_map`: c-axis maps of whole sections from image stacks.

The targets are Monte Carlo renders through the standard mounting, degraded by a camera
(gains, noise, mis-registration): not what the fit's own quadrature physics makes."""

import csv
import os
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import fitting
import tsjax
from fitting.map import _physics, _results, _solve

SIZE = 40
POLARS = [0.0, 22.5, 45.0, 67.5, 22.5, 67.5, 22.5, 67.5]
BEAMS = [None] * 4 + [(0.15, 0.0), (0.0, 0.15), (-0.15, 0.0), (0.0, -0.15)]
# grains' c-axes (tilt, azimuth of the upward end), one of each kind of orientation
TILTS = np.array([8.0, 25.0, 40.0, 55.0, 70.0, 85.0])
AZIMUTHS = np.array([30.0, -120.0, 75.0, 160.0, -40.0, 110.0])
# the camera: white balance, stray light (10 × the 8° grain's light) and corners 30 % darker
GAINS, BACKGROUND, VIGNETTING = (0.9, 1.0, 1.1), (0.012, 0.008, 0.016), -0.3


def _lower(tilt, az):
    return _results._lower_c_axis(np.asarray(tilt), np.asarray(az))


@pytest.fixture(scope="module")
def section():
    return tsjax.voronoi_section(tsjax.mineral("quartz"), len(TILTS), 10.0 * SIZE,
                                 jax.random.key(4), (SIZE, SIZE), 30.0,
                                 c_axes=(TILTS, AZIMUTHS))


def _stack(section, stage=None, seed=0):
    """The 8-image fabric-analyser stack, MC-rendered and degraded (float32 renders): the
    camera's gains, background and vignetting, noise and mis-registration."""
    rng = np.random.default_rng(seed)
    images = []
    for i, (p, k) in enumerate(zip(POLARS, BEAMS, strict=True)):
        kw = {} if k is None else {"illumination": k}
        scope = tsjax.Microscope(section, field_of_view_um=10.0 * SIZE, polarizer_deg=p,
                                 analyzer_deg=p + 90.0, stage_deg=0.0 if stage is None
                                 else stage[i], **kw)
        img = tsjax.render(scope, shape=(SIZE, SIZE), n_rays=SIZE * SIZE * 40 * 8,
                           key=jax.random.key(10 * seed + i))
        images.append(fitting.degrade(np.asarray(img.linear_rgb), seed=seed + i,
                                      gains=GAINS, background=BACKGROUND,
                                      vignetting=VIGNETTING, noise=0.01,
                                      shift_px=tuple(rng.uniform(-0.2, 0.2, 2))))
    return np.stack(images)


@pytest.fixture(scope="module")
def stack(section):
    return _stack(section)


@pytest.fixture(scope="module")
def omap(stack):
    return fitting.fit_orthoscopic_map(stack, polarizer_deg=POLARS, illumination=BEAMS,
                                       material="quartz", thickness_um=30.0, pixel_um=10.0,
                                       background=True)


def _grain_errors(grains, section):
    """Per true grain: the axial angle of the fitted grain covering most of it, and
    whether the dip is resolved and right."""
    truth = np.asarray(section.labels)
    errors, dips = [], []
    for g in range(len(TILTS)):
        lab = grains.labels[truth == g]
        k = np.bincount(lab[lab >= 0]).argmax()
        c, want = grains.c_axis[k], _lower(TILTS[g], AZIMUTHS[g])
        mirror = want * np.array([-1.0, -1.0, 1.0])
        ang = lambda a, b: np.rad2deg(np.arccos(min(abs(float(a @ b)), 1.0)))
        errors.append(ang(c, want))
        dips.append(bool(grains.dip_resolved[k]) and ang(c, want) < ang(c, mirror))
    return np.array(errors), np.array(dips)


def test_closed_form_extinction_start():
    """The 4θ harmonic of I = K sin² 2(φ + θ − P) gives φ mod 90° and K exactly."""
    setup = _physics._Setup(mode="generic", normal=(0, 1, 2, 3), oblique=(), crossed=(0, 1, 2, 3),
                        n_images=4, n_orders=1, n_az=1, n_dip=1, steps=0)
    stage = jnp.array([0.0, 10.0, 35.0, 70.0])
    pol = jnp.array([0.0, 5.0, 0.0, 20.0])
    k = jnp.array([0.3, 0.5, 0.2])
    for phi in (0.0, 12.0, 47.0, 89.0):
        s = jnp.sin(2 * jnp.deg2rad(phi + stage - pol)) ** 2
        target = s[:, None] * k[None, :]
        got_phi, got_k = _solve._harmonic(target, jnp.ones(4), dict(stage_deg=stage,
                                                                polarizer_deg=pol), setup)
        assert abs((np.rad2deg(float(got_phi)) - phi + 45) % 90 - 45) < 1e-9
        np.testing.assert_allclose(got_k, k, atol=1e-12)


def test_map_recovers_the_c_axes_and_the_dip(omap, section):
    truth = np.asarray(section.labels)
    want = _lower(TILTS[truth], AZIMUTHS[truth])
    cos = np.abs(np.sum(omap.c_axis * want, -1))
    pixel_error = np.rad2deg(np.arccos(np.clip(cos, 0, 1)))
    assert np.median(pixel_error) < 1.5, np.median(pixel_error)
    assert omap.c_axis.shape == (SIZE, SIZE, 3) and np.all(omap.c_axis[..., 2] <= 0)
    assert np.all(np.isfinite(omap.uncertainty_deg)) and np.all(omap.uncertainty_deg > 0)
    # the camera, common to the stack (without it: median 3.1°, the quality 2.4 × the noise)
    np.testing.assert_allclose(omap.gains / omap.gains[1], GAINS, rtol=0.03)
    np.testing.assert_allclose(omap.background, BACKGROUND, atol=0.003)
    assert abs(omap.vignetting - VIGNETTING) < 0.03, omap.vignetting
    assert np.nanmedian(omap.quality) < 1.2 * 0.01  # the noise
    grains = omap.segment()
    sizes = np.bincount(np.asarray(section.labels).reshape(-1))
    big = sizes >= 100  # the 49-px grain is all boundary at this resolution
    assert len(grains) >= big.sum()
    errors, dips = _grain_errors(grains, section)
    sure = big & (TILTS >= 10)
    assert np.median(errors[sure]) < 0.7 and errors[sure].max() < 2.0, errors
    # the 8° grain is near extinction (Γ ≈ 5 nm: 1e-3 of the light, the images' noise):
    # near vertical, its dip unknown (the mirror is 16° away)
    assert errors[0] < 2 * TILTS[0] + 1.0
    # the dip in grains of tilt 10–80° (the 8° grain's mirror is only 16° away)
    assert dips[big & (TILTS >= 10) & (TILTS <= 80)].all(), dips
    # the retardation and slow direction follow from the c-axis
    largest = np.argmax(grains.size_px)
    assert 0 < grains.retardation_nm[largest] < 30e3 * 0.0092


def test_stage_rotation_stack_is_registered(section):
    """The same stack taken by turning the stage (the specimen turns in the images) and
    registered back by the fit gives the same grains as turning the polars."""
    stage = [0.0, -22.5, -45.0, -67.5, 0.0, 0.0, 0.0, 0.0]
    pol = [0.0] * 4 + POLARS[4:]
    rng = np.random.default_rng(1)
    images = []
    for i, (p, k) in enumerate(zip(pol, BEAMS, strict=True)):
        kw = {} if k is None else {"illumination": k}
        scope = tsjax.Microscope(section, field_of_view_um=10.0 * SIZE, polarizer_deg=p,
                                 analyzer_deg=p + 90.0, stage_deg=stage[i], **kw)
        img = tsjax.render(scope, shape=(SIZE, SIZE), sampler=tsjax.Quadrature(1, 2))
        images.append(fitting.degrade(np.asarray(img.linear_rgb), seed=i, noise=0.005,
                                      shift_px=tuple(rng.uniform(-0.2, 0.2, 2))))
    omap = fitting.fit_orthoscopic_map(np.stack(images), stage_deg=stage, polarizer_deg=pol,
                                       illumination=BEAMS, material="quartz",
                                       thickness_um=30.0)
    errors, _ = _grain_errors(omap.segment(), section)
    assert np.median(errors) < 1.0, errors  # the corners that turned out of view are lost


def test_pixel_uncertainties_cover_the_errors(omap, section):
    """Per-pixel standard errors against the truth, on the grains' interiors (two pixels
    from a boundary; tilt ≥ 10°, away from extinction): ≥ 80 % of the c-axis errors
    within 3 σ (measured 89 and 96 % on two noise seeds), and not inflated either (a
    third or more beyond 1 σ)."""
    from scipy import ndimage

    truth = np.asarray(section.labels)
    edge = np.zeros(truth.shape, bool)
    for ax in (0, 1):
        d = np.diff(truth, axis=ax) != 0
        lo = [slice(None)] * 2
        hi = [slice(None)] * 2
        lo[ax], hi[ax] = slice(None, -1), slice(1, None)
        edge[tuple(lo)] |= d
        edge[tuple(hi)] |= d
    inside = ~ndimage.binary_dilation(edge, iterations=2) & (TILTS[truth] >= 10)
    want = _lower(TILTS[truth], AZIMUTHS[truth])
    err = np.rad2deg(np.arccos(np.clip(np.abs(np.sum(omap.c_axis * want, -1)), 0, 1)))
    z = err[inside] / omap.uncertainty_deg[inside]
    assert inside.sum() > 500
    assert np.mean(z <= 3) >= 0.8, np.mean(z <= 3)
    assert np.mean(z > 1) >= 0.3, np.mean(z > 1)


def test_a_wrong_nominal_thickness_is_fitted_away(stack, section):
    """Told 33 µm for a 30 µm section, the map fits the common thickness that the oblique
    beams pin, and the c-axes come back; without the fit, every tilt moves."""
    truth = np.asarray(section.labels)
    want = _lower(TILTS[truth], AZIMUTHS[truth])
    err = lambda m: np.median(np.rad2deg(np.arccos(np.clip(np.abs(np.sum(
        m.c_axis * want, -1)), 0, 1))))
    kw = dict(polarizer_deg=POLARS, illumination=BEAMS, material="quartz", thickness_um=33.0,
              background=True)
    wrong = fitting.fit_orthoscopic_map(stack, **kw)
    fitted = fitting.fit_orthoscopic_map(stack, **kw, fit_thickness=True)
    assert wrong.thickness_um == 33.0 and wrong.thickness_sigma_um is None
    d, s = fitted.thickness_um, fitted.thickness_sigma_um
    # the Monte Carlo renders through the mounting leave the fit ~1–2 % thick, at 2–3 σ
    assert abs(d - 30.0) < 3 * s + 0.3 and 0.02 < s < 1.0, (d, s)
    assert err(wrong) > 1.5 and err(fitted) < 0.8, (err(wrong), err(fitted))
    with pytest.raises(ValueError, match="fit_thickness"):
        fitting.fit_orthoscopic_map(stack, polarizer_deg=POLARS, material="quartz",
                                    thickness_um=30.0, fit_thickness=True)
    with pytest.warns(UserWarning, match="end of the range"):  # told 2 × the thickness
        fitting.fit_orthoscopic_map(stack, **{**kw, "thickness_um": 60.0}, fit_thickness=True)


PLATE_STACK_POLARS = [0.0, 22.5, 45.0, 67.5, 0.0, 22.5]
PLATE_STACK_PLATES = [None] * 4 + ["gypsum"] * 2


def _plate_stack(section):
    """Polars turned together, the gypsum plate in the last two: ``(polarizer_deg,
    accessory, (N, H, W, 3) degraded Monte Carlo renders)``."""
    images = []
    for i, (p, acc) in enumerate(zip(PLATE_STACK_POLARS, PLATE_STACK_PLATES, strict=True)):
        scope = tsjax.Microscope(section, field_of_view_um=10.0 * SIZE, polarizer_deg=p,
                                 analyzer_deg=p + 90.0, accessory=acc)
        img = tsjax.render(scope, shape=(SIZE, SIZE), n_rays=SIZE * SIZE * 40 * 8,
                           key=jax.random.key(i))
        images.append(fitting.degrade(np.asarray(img.linear_rgb), seed=i, noise=0.01))
    return PLATE_STACK_POLARS, PLATE_STACK_PLATES, np.stack(images)


def test_retardation_map_without_the_material(section):
    """Material unknown, the gypsum plate in two images: retardation and slow direction."""
    pol, plate, images = _plate_stack(section)
    omap = fitting.fit_orthoscopic_map(images, polarizer_deg=pol, accessory=plate)
    assert omap.c_axis is None and omap.tilt_deg is None and omap.azimuth_deg is None
    truth = np.asarray(section.labels)
    q = tsjax.mineral("quartz")
    n_o, n_e = float(q.n_o(550.0)), float(q.n_e(550.0))
    t = np.deg2rad(TILTS)
    gamma = 30e3 * (n_o * n_e / np.sqrt((n_e * np.cos(t)) ** 2 + (n_o * np.sin(t)) ** 2)
                    - n_o)
    grains = omap.segment()
    for g in np.flatnonzero(TILTS > 20):  # the 8° grain is a near-black grey
        lab = grains.labels[truth == g]
        k = np.bincount(lab[lab >= 0]).argmax()
        assert abs(grains.retardation_nm[k] / gamma[g] - 1) < 0.05, (g, grains.retardation_nm[k])
        slow = (grains.slow_axis_deg[k] - AZIMUTHS[g] + 90) % 180 - 90  # quartz: slow ∥ c
        assert abs(slow) < 1.5, (g, grains.slow_axis_deg[k], AZIMUTHS[g])


@pytest.mark.filterwarnings("ignore::tsjax.ValidRangeWarning")  # the data's constant indices
def test_a_biaxial_phase_gives_retardation_and_extinction_maps():
    """A forsterite section, its material given: the retardation and slow direction of each
    grain's section (the indicatrix section normal to the light, not the fit's model),
    and a note that the stack fixes no c-axis. The same setup as the generic map above,
    so that it reuses that program."""
    forsterite = tsjax.biaxial_mineral("forsterite")
    section = tsjax.voronoi_section(forsterite, 6, 10.0 * SIZE, jax.random.key(7),
                                    (SIZE, SIZE), 30.0)
    pol, plate, images = _plate_stack(section)
    omap = fitting.fit_orthoscopic_map(images, polarizer_deg=pol, accessory=plate,
                                       material="forsterite", thickness_um=30.0)
    assert omap.c_axis is None and omap.tilt_deg is None and omap.azimuth_deg is None
    assert any("biaxial" in n and "c-axis" in n for n in omap.notes)
    n_a, n_b, n_g = (float(v) for v in forsterite.indices(550.0))
    truth = np.asarray(section.labels)
    checked = 0
    for g, r in enumerate(np.asarray(section.orientation)):
        inv = r @ np.diag([1 / n_a**2, 1 / n_b**2, 1 / n_g**2]) @ r.T
        w, v = np.linalg.eigh(inv[:2, :2])  # w[0]: the slow wave's 1/n²
        gamma = 30e3 * (1 / np.sqrt(w[0]) - 1 / np.sqrt(w[1]))
        if gamma < 150.0 or np.sum(truth == g) < 50:  # a near-black grey, or barely in view
            continue
        # the grain's pixels' medians (the segmentation of so few grains of distinct
        # brightness takes grain boundaries for noise: not what is tested here)
        got = np.nanmedian(omap.retardation_nm[truth == g])
        assert abs(got / gamma - 1) < 0.05, (g, got, gamma)
        slow = np.degrees(np.arctan2(v[1, 0], v[0, 0]))
        d = (omap.slow_axis_deg[truth == g] - slow + 90) % 180 - 90
        assert abs(np.nanmedian(d)) < 1.5, (g, np.nanmedian(d))
        checked += 1
    assert checked >= 4
    with pytest.raises(ValueError, match="biaxial"):
        fitting.fit_orthoscopic_map(images, polarizer_deg=pol, accessory=plate,
                                    material="forsterite", illumination=[(0.1, 0.0)] + [None] * 5)


def test_exports_and_fabric(omap, tmp_path):
    grains = omap.segment()
    path = grains.to_csv(tmp_path / "grains.csv")
    with open(path) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(grains)
    for key in ("x_um", "y_um", "trend_deg", "plunge_deg", "uncertainty_deg", "grain",
                "chi2_reduced"):
        assert key in rows[0]
    trend, plunge = fitting.trend_plunge(grains.c_axis)
    np.testing.assert_allclose([float(r["plunge_deg"]) for r in rows], plunge, atol=1e-4)
    pix = omap.to_csv(tmp_path / "pixels.csv", step=4)
    with open(pix) as f:
        prows = list(csv.DictReader(f))
    assert len(prows) == (SIZE // 4) ** 2
    got = np.sort([float(r["chi2_reduced"]) for r in prows])
    np.testing.assert_allclose(got, np.sort(omap.chi2_reduced[::4, ::4].ravel()), rtol=1e-3,
                               atol=1e-4)  # the table's 4-5 significant digits
    assert sum(int(r["believed"]) for r in prows) == omap.believed[::4, ::4].sum()
    fab = grains.fabric()
    assert np.isclose(fab.eigenvalues.sum(), 1.0) and np.all(np.diff(fab.eigenvalues) <= 0)
    assert omap.plot() is not None and grains.plot_pole_figure() is not None


def test_bad_inputs_are_refused(stack):
    kw = dict(polarizer_deg=POLARS, illumination=BEAMS, material="quartz", thickness_um=30.0)
    with pytest.raises(ValueError, match="images"):
        fitting.fit_orthoscopic_map(stack[:2], polarizer_deg=POLARS[:2])
    with pytest.raises(ValueError, match="polarizer_deg"):
        fitting.fit_orthoscopic_map(stack, polarizer_deg=POLARS[:3])
    with pytest.raises(ValueError, match="stage_deg"):
        fitting.fit_orthoscopic_map(stack, stage_deg=[0.0] * 7 + [float("nan")],
                                    **{k: v for k, v in kw.items()})
    with pytest.raises(ValueError, match="thickness_um"):
        fitting.fit_orthoscopic_map(stack, **{**kw, "thickness_um": -1.0})
    with pytest.raises(ValueError, match="material"):
        fitting.fit_orthoscopic_map(stack, **{**kw, "material": "unobtainium"})
    with pytest.raises(ValueError, match="illumination"):
        fitting.fit_orthoscopic_map(stack, polarizer_deg=POLARS, illumination=BEAMS)
    with pytest.raises(ValueError, match=r"illumination\[4\]"):
        fitting.fit_orthoscopic_map(stack, **{**kw, "illumination": BEAMS[:4] + [(0.1,)] * 4})
    with pytest.raises(ValueError, match="mask"):
        fitting.fit_orthoscopic_map(stack, **kw, mask=np.ones((3, 3), bool))
    with pytest.raises(ValueError, match="three crossed-polar images"):
        fitting.fit_orthoscopic_map(stack, **{**kw, "polarizer_deg": [0.0] * 8})
    with pytest.raises(ValueError, match="images"):
        fitting.fit_orthoscopic_map(np.ones((8, 4, 4, 2)), **kw)


def test_sharded_over_devices_equals_one_device_in_float32():
    """Four host CPU devices (a fresh process, float32 as users run it) give the map one
    device gives."""
    code = textwrap.dedent("""
        import jax, numpy as np, tsjax, fitting
        assert len(jax.devices()) == 4, jax.devices()
        sec = tsjax.voronoi_section(tsjax.mineral("quartz"), 4, 240.0, jax.random.key(2),
                                    (24, 24), 30.0)
        pol = [0.0, 22.5, 45.0, 67.5, 22.5, 67.5]
        beams = [None] * 4 + [(0.15, 0.0), (0.0, 0.15)]
        imgs = []
        for p, k in zip(pol, beams):
            kw = {} if k is None else {"illumination": k}
            scope = tsjax.Microscope(sec, field_of_view_um=240.0, polarizer_deg=p,
                                     analyzer_deg=p + 90.0, **kw)
            imgs.append(np.asarray(tsjax.render(scope, shape=(24, 24),
                                                sampler=tsjax.Quadrature(1, 1)).linear_rgb))
        imgs = np.clip(np.stack(imgs), 0, 1)
        kw = dict(polarizer_deg=pol, illumination=beams, material="quartz", thickness_um=30.0)
        many = fitting.fit_orthoscopic_map(imgs, **kw, tile_pixels=64)
        one = fitting.fit_orthoscopic_map(imgs, **kw, tile_pixels=256,
                                          devices=jax.devices()[:1])
        assert not jax.config.jax_enable_x64  # the default float32 path
        np.testing.assert_allclose(many.c_axis, one.c_axis, atol=2e-5)
        # (a floor of 1e-4 of the largest: a near-extinct pixel, Γ ≈ 5 nm, is ill-conditioned)
        np.testing.assert_allclose(many.retardation_nm, one.retardation_nm, rtol=1e-4,
                                   atol=1e-4 * np.nanmax(one.retardation_nm))
        assert (many.dip_resolved == one.dip_resolved).all()
        truth = np.asarray(sec.labels)
        t, a = np.asarray(sec.tilt_deg)[truth], np.asarray(sec.azimuth_deg)[truth]
        err = np.abs(np.sum(fitting.map._results._lower_c_axis(t, a) * many.c_axis, -1))
        assert np.median(np.rad2deg(np.arccos(np.clip(err, 0, 1)))) < 0.5
        print("ok")
    """)
    flags = os.environ.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=4"
    env = dict(os.environ, XLA_FLAGS=flags.strip(), JAX_PLATFORMS="cpu")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr[-3000:]


def test_pixels_the_model_cannot_explain_are_not_believed(omap, stack, section):
    """Goodness of fit against the stack's own noise: about 1 inside the grains, far
    above it on a patch of colours no quartz makes (no extinction at any polariser
    angle), which also must not pull the camera fitted for the rest."""
    from skimage.segmentation import find_boundaries

    interior = ~find_boundaries(np.asarray(section.labels), mode="thick")
    assert 0.008 < omap.noise < 0.014, omap.noise  # 0.01 of the camera, and the renders'
    assert 0.5 < np.median(omap.chi2_reduced[interior]) < 1.5
    assert omap.believed[interior].mean() > 0.98
    assert np.median(omap.chi2_reduced[~interior]) > 2.0  # boundaries' mixed pixels
    bad = stack.copy()
    rng = np.random.default_rng(0)
    bad[:, 5:15, 5:15] = np.array([0.3, 0.5, 0.2]) + 0.01 * rng.standard_normal((8, 10, 10, 3))
    odd = fitting.fit_orthoscopic_map(bad, polarizer_deg=POLARS, illumination=BEAMS,
                                      material="quartz", thickness_um=30.0, background=True)
    assert not odd.believed[5:15, 5:15].any()
    assert np.median(odd.chi2_reduced[5:15, 5:15]) > 50
    rest = interior.copy()
    rest[:20, :20] = False
    assert odd.believed[rest].mean() > 0.98
    np.testing.assert_allclose(odd.background, omap.background, atol=0.002)
    # a grain is judged by its pixels: the patch's grain is not believed, the others are
    grains = odd.segment()
    patch = np.bincount(grains.labels[7:13, 7:13].reshape(-1)).argmax()
    assert not grains.believed[patch]
    others = np.setdiff1d(np.unique(grains.labels[rest]), [patch])
    big = others[grains.size_px[others] >= 100]
    assert grains.believed[big].all(), grains.chi2_reduced[big]
