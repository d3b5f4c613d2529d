"""Conoscopic fits of photographs as they come (issue 13): targets made by another path than
the fit's model (tests/photographs.py: Monte Carlo renders, cropped, resized in sRGB space to
another pixel aspect, S-curve, saturation, sharpening, JPEG), the rim detector, the
isochromes' centre, the honest errors, and the quality verdict.

What each target has that the fit's model lacks is listed in tests/photographs.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from photographs import conoscopic_photograph
from scipy.ndimage import gaussian_filter

import fitting
import tsjax
from fitting.conoscopic import _detect, _working
from fitting.core import _quality

# the photographs' minerals include some tabulated at 589.3 nm only (beryl, dolomite)
pytestmark = pytest.mark.filterwarnings("ignore::tsjax.ValidRangeWarning")


def _melatope_px(truth):
    """Where the truth puts the melatope in the photograph (K = n_o sin t)."""
    n_o = float(tsjax.mineral(truth["name"]).n_o(550.0))
    k = n_o * math.sin(math.radians(truth["tilt_deg"])) / 0.85
    a = math.radians(truth["azimuth_deg"])
    sx = truth["radius_px"] * math.sqrt(truth["aspect"])
    sy = truth["radius_px"] / math.sqrt(truth["aspect"])
    return truth["centre_x"] + k * sx * math.cos(a), truth["centre_y"] - k * sy * math.sin(a)


@pytest.fixture(scope="module")
def outside():
    return [conoscopic_photograph("outside", s, orders=(6.0, 9.0)) for s in (0, 1)]


# ---------------------------------------------------------------------------- the camera


def test_degrade_s_curve_is_monotone_and_steepens_the_mid_tones():
    x = np.linspace(0, 1, 256)[None, :, None].repeat(3, axis=2).repeat(2, axis=0)
    y = fitting.degrade(x, s_curve=0.5)[0, :, 0]
    assert np.all(np.diff(y) >= 0)
    enc = np.asarray(tsjax.srgb_encode(y))
    mid = np.argmin(np.abs(np.asarray(tsjax.srgb_encode(x[0, :, 0])) - 0.5))
    slope = (enc[mid + 5] - enc[mid - 5]) / (np.asarray(tsjax.srgb_encode(x[0, mid + 5, 0]))
                                             - np.asarray(tsjax.srgb_encode(x[0, mid - 5, 0])))
    assert 1.3 < slope < 1.6  # 1 + s_curve in encoded values
    np.testing.assert_allclose(fitting.degrade(x, s_curve=0.0), x, atol=1e-6)


def test_degrade_resizes_in_encoded_space_and_saturates():
    rng = np.random.default_rng(0)
    img = rng.uniform(0.1, 0.9, (40, 50, 3))
    out = fitting.degrade(img, resize=(30, 70))
    assert out.shape == (30, 70, 3)
    grey = np.full((8, 8, 3), 0.3)
    np.testing.assert_allclose(fitting.degrade(grey, saturation=2.0), grey, atol=1e-6)
    col = np.broadcast_to([0.5, 0.2, 0.1], (8, 8, 3))
    spread = np.ptp(fitting.degrade(col, saturation=1.5)[0, 0])
    assert spread > np.ptp(col[0, 0])
    for bad in (dict(s_curve=1.0), dict(resize=(0, 4)), dict(resize=(2.5, 4)),
                dict(sharpen=-1), dict(encoded_blur_px=np.nan)):
        with pytest.raises(ValueError, match=next(iter(bad))):
            fitting.degrade(img, **bad)


# ---------------------------------------------------------------------------- detection


def test_rim_detector_tells_whole_clipped_and_outside():
    for seed in (0, 1):
        img, truth = conoscopic_photograph("outside", seed, orders=(6.0, 9.0))
        assert _detect.detect_rim(img)[0] == "none"
        img, truth = conoscopic_photograph("whole", seed)
        kind, (cx, cy, r) = _detect.detect_rim(img)
        assert kind == "whole"
        assert math.hypot(cx - truth["centre_x"], cy - truth["centre_y"]) < 3
        assert abs(r / truth["radius_px"] - 1) < 0.05
    img, truth = conoscopic_photograph("clipped", 0)
    kind, (cx, cy, r) = _detect.detect_rim(img)
    assert kind == "clipped"
    assert math.hypot(cx - truth["centre_x"], cy - truth["centre_y"]) < 0.1 * r


def test_isochromes_centre_finds_the_melatope(outside):
    for img, truth in outside:
        mx, my = _melatope_px(truth)
        rx, ry = _detect.ring_centre(img)
        assert math.hypot(rx - mx, ry - my) < 0.02 * max(img.shape)


def test_working_grid_averages_areas_exactly():
    rng = np.random.default_rng(1)
    img = rng.uniform(size=(37, 53, 3))
    g = _working.to_grid(img, np.ones((37, 53)), 8)
    np.testing.assert_allclose(g.image.mean((0, 1)), img.mean((0, 1)), rtol=1e-12)
    assert g.cell == pytest.approx((37 / 8, 53 / 8))
    assert g.x[0, 0] == pytest.approx(53 / 16) and g.y[-1, 0] == pytest.approx(37 - 37 / 16)
    whole = _working.to_grid(img, np.ones((37, 53)), 1, window=(10, 5, 20, 15))
    np.testing.assert_allclose(whole.image[0, 0], img[5:15, 10:20].mean((0, 1)), rtol=1e-12)


# ---------------------------------------------------------------------------- honest errors


def test_sandwich_covariance_allows_for_correlated_residuals():
    """A linear model on an image with blurred noise: the delta method is far too
    confident, the sandwich within a factor ~1.5 of the true scatter (oscillatory
    columns, as the figure's Jacobians are); for white noise the two agree."""
    h = w = 40
    yy, xx = np.mgrid[0:h, 0:w]
    rr = np.hypot(yy - 17.0, xx - 22.0)
    jac = np.stack([np.repeat(np.sin(0.8 * rr).ravel(), 3),
                    np.repeat((np.cos(0.5 * rr) * xx / w).ravel(), 3)], 1)
    rng = np.random.default_rng(0)
    for blur, lo, hi in ((0.0, 0.7, 1.4), (1.5, 0.6, 1.5)):
        est, sand, naive = [], [], []
        for _ in range(120):
            noise = rng.normal(size=(h, w, 3))
            e = (gaussian_filter(noise, (blur, blur, 0)) if blur else noise).reshape(-1)
            beta, *_ = np.linalg.lstsq(jac, e, rcond=None)
            r = e - jac @ beta
            est.append(beta)
            corr = _quality.correlation_length(r.reshape(h, w, 3), np.ones((h, w)))
            sand.append(np.diag(_quality.sandwich_covariance(jac, r, (h, w),
                                                             max(2.0, 4 * corr))))
            naive.append(np.diag(r @ r / (r.size - 2) * np.linalg.inv(jac.T @ jac)))
        var = np.var(est, axis=0)
        assert np.all((lo < np.mean(sand, 0) / var) & (np.mean(sand, 0) / var < hi)), blur
        if blur:
            assert np.all(np.mean(naive, 0) / var < 0.3)


def test_image_noise_is_read_off_the_image():
    rng = np.random.default_rng(2)
    yy, xx = np.mgrid[0:80, 0:80]
    clean = np.stack([0.5 + 0.3 * np.sin(xx / 6.0 + yy / 9.0)] * 3, -1)
    for sd in (0.005, 0.02):
        got = _quality.image_noise(clean + rng.normal(0, sd, clean.shape))
        assert got == pytest.approx(sd, rel=0.15)


# ---------------------------------------------------------------------------- fits


@pytest.fixture(scope="module")
def outside_fits(outside):
    return [(fitting.fit_conoscopic(img, material=t["name"], thickness_um=t["thickness_um"]),
             t) for img, t in outside]


def test_fit_with_the_aperture_outside_the_frame(outside_fits):
    for fit, truth in outside_fits:
        assert fit.geometry["rim"] == "none"
        assert fit.success, fit.message
        err = abs(fit.tilt_deg - truth["tilt_deg"])
        assert err < 0.5, (fit.tilt_deg, truth["tilt_deg"])
        assert err < 3 * fit.uncertainty["tilt_deg"] + 0.05
        assert abs(fit.params["aspect"] / truth["aspect"] - 1) < 0.01
        assert fit.quality.r2 > 0.9 and fit.quality.verdict in ("good", "fair")
        assert any("frame's centre" in n for n in fit.notes)


def test_fit_of_a_clipped_rim_with_the_melatope_near_it():
    img, truth = conoscopic_photograph("clipped", 2)
    fit = fitting.fit_conoscopic(img, material=truth["name"])
    assert abs(fit.tilt_deg - truth["tilt_deg"]) < 2.0
    da = (fit.azimuth_deg - truth["azimuth_deg"] + 180) % 360 - 180
    assert abs(da) < 2.0
    assert fit.quality.r2 > 0.9


def test_a_figure_the_model_cannot_explain_is_not_believed(outside):
    """Noise with a few blobs is no interference figure: the fit says so."""
    rng = np.random.default_rng(3)
    img = np.clip(gaussian_filter(rng.uniform(size=(90, 100, 3)), (4, 4, 0)) * 2 - 0.5, 0, 1)
    fit = fitting.fit_conoscopic(img.astype(np.float32), material="calcite",
                                 aperture="outside")
    assert not fit.success
    assert fit.quality.verdict == "poor"
    assert "not believable" in fit.message
    assert "NOT BELIEVED" in str(fit)


def test_fit_conoscopic_refuses_bad_photograph_options(outside):
    img = outside[0][0]
    for kwargs, match in ((dict(aperture="inside"), "aperture"), (dict(camera="vivid"), "camera"),
                          (dict(grid=50), "grid"), (dict(aspect=2.0), "aspect"),
                          (dict(shear=float("nan")), "shear")):
        with pytest.raises(ValueError, match=match):
            fitting.fit_conoscopic(img, material="calcite", **kwargs)
    with pytest.raises(ValueError, match="no aperture rim"):
        fitting.fit_conoscopic(img, material="calcite", aperture="visible")


def test_the_host_order_map_uses_the_fit_s_affine_pupil():
    """`_orders` (numpy, picks the grid and the order mask) and `_pupil` (the traced model)
    map pixels to the pupil alike: the order at the melatope is 0, and ρ agrees."""
    from fitting.conoscopic import _model as _conoscopic

    p = dict(centre_x=40.0, centre_y=30.0, radius_px=55.0, aspect=1.15, shear=0.05,
             tilt_deg=0.0, azimuth_deg=0.0, birefringence_thickness_nm=5000.0)
    ys, xs = np.mgrid[0:60, 0:80] + 0.5
    m, rho = _conoscopic._orders(p, 0.85, 1.6, xs, ys)
    u, v = _conoscopic._pupil(dict(p, radius=p["radius_px"]), dict(x=xs, y=ys))
    np.testing.assert_allclose(rho, np.hypot(np.asarray(u), np.asarray(v)), rtol=1e-5)
    assert m[30, 40] < 1e-3 and m.max() > 1
