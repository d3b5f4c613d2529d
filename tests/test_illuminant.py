"""The illuminant as a render parameter: D65 by default, CIE A, the CIE LED illuminants,
any colour-science distribution; XYZ normalised to Y = 1 for the open microscope under it,
CIELAB relative to its white."""

import colour
import jax.numpy as jnp
import numpy as np
import pytest

import tsjax
from tsjax.colour import _cie as _colour

OBSERVER = "CIE 1931 2 Degree Standard Observer"
QUARTZ = tsjax.mineral("quartz")
EMPTY = tsjax.Plate(tsjax.UniaxialMaterial(n_o=1.5, n_e=1.5), 0.0)
OPEN = tsjax.Microscope(EMPTY, analyzer_deg=0.0, model="projection")
KW = dict(shape=(2, 2), sampler="quadrature", wavelength_bins=20, dtype=jnp.float64)


def xy(xyz):
    xyz = np.asarray(xyz)
    return xyz[:2] / xyz.sum()


@pytest.mark.parametrize("name", ["D65", "A", "LED-B3", "LED-RGB1", "FL2"])
def test_white_has_unit_y_and_colour_sciences_chromaticity(name):
    white = tsjax.white_xyz(name)
    assert white[1] == pytest.approx(1.0, abs=1e-14)
    # colour-science's white points are integrated over 360–830 nm at 1 nm or 5 nm; ours
    # over 380–780 nm, where the CMFs hold all but ~1e-4 of the light
    np.testing.assert_allclose(xy(white), colour.CCS_ILLUMINANTS[OBSERVER][name], atol=1e-3)


def test_default_is_d65_and_unchanged():
    np.testing.assert_array_equal(tsjax.white_xyz(), tsjax.white_xyz("D65"))
    edges = _colour.bin_edges(8)
    np.testing.assert_array_equal(_colour.bin_weights(edges), _colour.bin_weights(edges, "D65"))
    scope = tsjax.Microscope(tsjax.Plate(QUARTZ, 30.0, 90.0, 45.0))
    a = tsjax.render(scope, **KW)
    b = tsjax.render(scope, illuminant="D65", **KW)
    np.testing.assert_array_equal(a.xyz, b.xyz)
    assert a.illuminant == "D65"


def test_a_and_d65_colour_the_same_spectrum_differently():
    scope = tsjax.Microscope(tsjax.Plate(QUARTZ, 30.0, 90.0, 45.0))
    d65 = tsjax.render(scope, **KW)
    a = tsjax.render(scope, illuminant="A", **KW)
    np.testing.assert_array_equal(a.spectrum, d65.spectrum)  # a transmittance
    assert np.max(np.abs(np.asarray(a.xyz) - np.asarray(d65.xyz))) > 0.02
    assert a.illuminant == "A"


@pytest.mark.parametrize("name", ["A", "LED-B1"])
def test_open_microscope_is_the_illuminants_white(name):
    img = tsjax.render(OPEN, illuminant=name, **KW)
    white = tsjax.white_xyz(name)
    np.testing.assert_allclose(img.xyz, np.broadcast_to(white, (2, 2, 3)), atol=1e-12)
    np.testing.assert_allclose(img.lab, np.broadcast_to([100.0, 0, 0], (2, 2, 3)), atol=1e-9)
    # no chromatic adaptation: linear RGB is the illuminant's own colour
    rgb = np.asarray(img.linear_rgb)
    np.testing.assert_allclose(rgb, np.broadcast_to(
        np.asarray(tsjax.xyz_to_linear_srgb(jnp.asarray(white))), (2, 2, 3)), atol=1e-12)
    if name == "A":  # a tungsten-lit field in a daylight-balanced picture is orange
        r, g, b = rgb[0, 0]
        assert r > g > b and b < 0.5


def test_d65_open_microscope_is_rgb_white():
    img = tsjax.render(OPEN, **KW)
    np.testing.assert_allclose(img.linear_rgb, 1.0, atol=1e-3)


def test_monochromatic_light_under_an_illuminant():
    img = tsjax.render(OPEN, illuminant="A", shape=(1, 1), sampler="quadrature",
                       wavelengths_nm=[450.0, 550.0, 650.0], dtype=jnp.float64)
    assert float(img.xyz[0, 0, 1]) == pytest.approx(1.0, abs=1e-12)
    w = _colour.sample_weights([450.0, 550.0, 650.0], "A")
    w65 = _colour.sample_weights([450.0, 550.0, 650.0])
    # A has relatively more red than D65
    assert w[2, 1] / w[0, 1] > w65[2, 1] / w65[0, 1]


def test_user_distribution():
    sd = colour.sd_blackbody(2856, colour.SpectralShape(360, 830, 5))
    np.testing.assert_allclose(xy(tsjax.white_xyz(sd)), xy(tsjax.white_xyz("A")), atol=2e-4)
    img = tsjax.render(OPEN, illuminant=sd, **KW)
    assert img.illuminant == sd.name
    np.testing.assert_allclose(img.lab[..., 0], 100.0, atol=1e-9)


def test_tables_cached_per_illuminant():
    _colour.bin_weights(_colour.bin_edges(4), "LED-V1")
    assert ("name", "LED-V1") in _colour._TABLES
    first = _colour._fine_tables("LED-V1")
    assert _colour._fine_tables("LED-V1") is first


def test_bad_illuminants():
    with pytest.raises(ValueError, match="illuminant"):
        tsjax.render(OPEN, illuminant="D66", **KW)
    with pytest.raises(ValueError, match="illuminant"):
        tsjax.white_xyz("tungsten")
    with pytest.raises(ValueError, match="illuminant"):
        tsjax.render(OPEN, illuminant=6500, **KW)
    with pytest.raises(ValueError, match="illuminant.*380"):  # tabulated 350–690 nm only
        tsjax.white_xyz("ISO 7589 Studio Tungsten")
    negative = colour.SpectralDistribution(dict.fromkeys(range(380, 781, 5), -1.0), name="neg")
    with pytest.raises(ValueError, match="illuminant"):
        tsjax.white_xyz(negative)
