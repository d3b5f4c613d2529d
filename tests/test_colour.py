"""Spectrum → XYZ → sRGB / CIELAB, checked against colour-science's own implementations."""

import colour
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tsjax
from tsjax.colour._cie import bin_edges, bin_weights, sample_weights

CMFS = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
KNEE = (6 / 29) ** 3

# The functions under test, each compiled once per input shape (run eagerly, JAX compiles
# every small op on its own, which would dominate the run time of this file).
srgb_encode = jax.jit(tsjax.srgb_encode)
xyz_to_lab = jax.jit(tsjax.xyz_to_lab)
xyz_to_linear_srgb = jax.jit(tsjax.xyz_to_linear_srgb)
xyz_to_srgb = jax.jit(tsjax.xyz_to_srgb)
spectrum_to_xyz = jax.jit(tsjax.spectrum_to_xyz)


def white():
    return np.asarray(tsjax.white_xyz())


# ------------------------------------------------------------------------------------------
# sRGB transfer function


def test_srgb_encode_matches_colour():
    bp = 0.0031308
    x = np.concatenate([
        np.linspace(0.0, 1.0, 201),
        np.linspace(0.0, 0.01, 101),
        [bp, np.nextafter(bp, 0), np.nextafter(bp, 1), bp * 0.5, bp * 2, 1e-12],
    ])
    got = np.asarray(srgb_encode(jnp.asarray(x)))
    ref = colour.cctf_encoding(x, function="sRGB")
    np.testing.assert_allclose(got, ref, atol=1e-6, rtol=0)
    assert got.shape == x.shape


def test_srgb_encode_is_continuous_at_the_breakpoint():
    bp = 0.0031308
    lo = float(srgb_encode(jnp.asarray(np.nextafter(bp, 0))))
    hi = float(srgb_encode(jnp.asarray(np.nextafter(bp, 1))))
    assert abs(hi - lo) < 1e-6
    assert float(srgb_encode(jnp.asarray(1.0))) == pytest.approx(1.0, abs=1e-12)


def test_srgb_encode_gradient():
    g = jax.jit(jax.grad(tsjax.srgb_encode))
    assert float(g(0.0)) == pytest.approx(12.92)
    # above the breakpoint: d/dx (1.055 x^(1/2.4)) = 1.055/2.4 x^(1/2.4 − 1)
    assert float(g(0.5)) == pytest.approx(1.055 / 2.4 * 0.5 ** (1 / 2.4 - 1), rel=1e-12)
    gv = jax.jit(jax.vmap(g))(jnp.linspace(0.0, 1.0, 11))
    assert np.all(np.isfinite(gv)) and np.all(np.asarray(gv) > 0)


# ------------------------------------------------------------------------------------------
# CIELAB


def _random_xyz(shape, seed=0):
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(0.0, 1.1, shape)
    flat = xyz.reshape(-1, 3)
    flat[0] *= 1e-4  # very dark: below the (6/29)³ knee in every channel
    flat[1, 1] = KNEE * 0.5  # one channel below the knee, the others above
    flat[2] = 0.0
    return xyz


def test_xyz_to_lab_matches_colour_nd():
    xyz = _random_xyz((2, 3, 3))
    assert np.all(xyz.reshape(-1, 3)[0] < KNEE)
    got = xyz_to_lab(jnp.asarray(xyz))
    assert got.shape == (2, 3, 3)
    ref = colour.XYZ_to_Lab(xyz, illuminant=colour.XYZ_to_xy(white()))
    np.testing.assert_allclose(got, ref, atol=1e-9, rtol=1e-9)


def test_xyz_to_lab_many_random_against_colour():
    xyz = np.random.default_rng(1).uniform(0.0, 0.02, (500, 3))  # straddles the knee
    ref = colour.XYZ_to_Lab(xyz, illuminant=colour.XYZ_to_xy(white()))
    np.testing.assert_allclose(xyz_to_lab(jnp.asarray(xyz)), ref, atol=1e-9, rtol=1e-9)


def test_xyz_to_lab_explicit_white():
    w = np.array([0.9642, 1.0, 0.8251])  # D50
    xyz = np.random.default_rng(2).uniform(0.0, 1.0, (4, 3))
    ref = colour.XYZ_to_Lab(xyz, illuminant=colour.XYZ_to_xy(w))
    np.testing.assert_allclose(xyz_to_lab(jnp.asarray(xyz), white=w), ref, atol=1e-9)
    np.testing.assert_allclose(xyz_to_lab(jnp.asarray(w), white=w), [100, 0, 0],
                               atol=1e-10)


def test_xyz_to_lab_gradient_finite_at_black():
    jac = jax.jit(jax.jacobian(tsjax.xyz_to_lab))(jnp.zeros(3))
    assert jac.shape == (3, 3)
    assert np.all(np.isfinite(jac))
    # the linear segment: dL/dY = 116 / (3 (6/29)² Y_n)
    assert float(jac[0, 1]) == pytest.approx(116 / (3 * (6 / 29) ** 2 * white()[1]), rel=1e-12)


def test_white_point_lab_and_srgb():
    w = jnp.asarray(white())
    np.testing.assert_allclose(xyz_to_lab(w), [100.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(xyz_to_linear_srgb(w), [1.0, 1.0, 1.0], atol=1e-3)
    np.testing.assert_allclose(xyz_to_srgb(w), [1.0, 1.0, 1.0], atol=1e-3)
    assert white()[1] == pytest.approx(1.0, abs=1e-12)
    # D65's chromaticity (CIE 15: x = 0.31272, y = 0.32903), truncated to 380–780 nm
    xy = white()[:2] / white().sum()
    np.testing.assert_allclose(xy, [0.31272, 0.32903], atol=3e-4)


# ------------------------------------------------------------------------------------------
# Linear sRGB


def test_xyz_to_linear_srgb_matches_colour_matrix():
    m = np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB)
    xyz = np.random.default_rng(3).uniform(0.0, 1.0, (4, 5, 3))
    got = xyz_to_linear_srgb(jnp.asarray(xyz))
    assert got.shape == (4, 5, 3)
    np.testing.assert_allclose(got, xyz @ m.T, rtol=1e-12, atol=1e-14)


def test_xyz_to_srgb_is_clipped_encoded_linear():
    xyz = np.random.default_rng(4).uniform(0.0, 1.3, (50, 3))
    m = np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB)
    ref = colour.cctf_encoding(np.clip(xyz @ m.T, 0, 1), function="sRGB")
    got = np.asarray(xyz_to_srgb(jnp.asarray(xyz)))
    np.testing.assert_allclose(got, ref, atol=1e-6)
    assert got.min() >= 0.0 and got.max() <= 1.0


def test_colour_functions_keep_float32():
    xyz = jnp.asarray(np.random.default_rng(5).uniform(0, 1, (3, 3)), dtype=jnp.float32)
    for f in (xyz_to_linear_srgb, xyz_to_srgb, xyz_to_lab):
        assert f(xyz).dtype == jnp.float32, f.__name__


# ------------------------------------------------------------------------------------------
# Wavelength weights


@pytest.mark.parametrize("n_bins", [1, 7, 40, 400])
def test_bin_weights_sum_to_white(n_bins):
    w = bin_weights(bin_edges(n_bins))
    assert w.shape == (n_bins, 3)
    assert np.all(w >= -1e-18)  # colour-science's z̄ has ~1e-21 negative round-off
    np.testing.assert_allclose(w.sum(axis=0), white(), rtol=1e-12)


@pytest.mark.parametrize(("n_bins", "i"), [(7, 0), (7, 3), (40, 17), (400, 398)])
def test_bin_weights_are_additive(n_bins, i):
    edges = bin_edges(n_bins)
    w = bin_weights(edges)
    merged = bin_weights(np.delete(edges, i + 1))
    assert merged.shape == (n_bins - 1, 3)
    np.testing.assert_allclose(merged[i], w[i] + w[i + 1], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(np.delete(merged, i, axis=0), np.delete(w, [i, i + 1], axis=0),
                               rtol=1e-12, atol=0)


def test_bin_edges_rejects_bad_counts():
    for bad in (0, -3, 2.5):
        with pytest.raises(ValueError):
            bin_edges(bad)


def test_narrow_bin_at_550_lies_on_the_spectral_locus():
    w = bin_weights([549.5, 550.5])[0]
    xy = w[:2] / w.sum()
    cmf = CMFS[550]
    ref = cmf[:2] / cmf.sum()
    np.testing.assert_allclose(xy, ref, atol=2e-3)


@pytest.mark.parametrize("lam", [450.0, 500.0, 600.0])
def test_narrow_bins_lie_on_the_spectral_locus(lam):
    w = bin_weights([lam - 0.5, lam + 0.5])[0]
    cmf = CMFS[lam]
    np.testing.assert_allclose(w[:2] / w.sum(), cmf[:2] / cmf.sum(), atol=2e-3)


def test_sample_weights_normalised_and_proportional_to_d65_cmf():
    lam = np.array([450.0, 550.0, 600.0, 650.0])
    w = sample_weights(lam)
    assert w.shape == (4, 3)
    assert w[:, 1].sum() == pytest.approx(1.0, abs=1e-14)
    d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(colour.SpectralShape(360, 830, 1))
    ref = np.stack([d65[x] * CMFS[x] for x in lam])
    ref /= ref[:, 1].sum()
    np.testing.assert_allclose(w, ref, rtol=2e-3, atol=1e-6)


def test_sample_weights_single_and_edge_wavelengths():
    assert sample_weights([555.0])[0, 1] == pytest.approx(1.0)
    w = sample_weights([380.0, 780.0])
    assert np.all(np.isfinite(w)) and w[:, 1].sum() == pytest.approx(1.0)


@pytest.mark.parametrize("bad", [[379.9], [550.0, 781.0], [np.nan], [550.0, np.inf], []])
def test_sample_weights_rejects_bad_wavelengths(bad):
    with pytest.raises(ValueError, match="wavelengths_nm"):
        sample_weights(np.asarray(bad, dtype=float))


# ------------------------------------------------------------------------------------------
# NaN and inf


@pytest.mark.parametrize(("channel", "lab_nan"), [(0, (1,)), (1, (0, 1, 2)), (2, (2,))])
def test_nan_propagates_through_lab(channel, lab_nan):
    """A NaN channel makes exactly the Lab components that depend on it NaN: X → a*,
    Y → L*, a*, b*, Z → b*. None is silently replaced by a number."""
    xyz = np.array([0.3, 0.4, 0.5])
    xyz[channel] = np.nan
    lab = np.asarray(xyz_to_lab(jnp.asarray(xyz)))
    for k in range(3):
        assert np.isnan(lab[k]) == (k in lab_nan), (channel, lab)


@pytest.mark.parametrize("channel", [0, 1, 2])
def test_nan_propagates_through_srgb(channel):
    """The XYZ → RGB matrix has no zero entry, so one NaN channel makes every linear RGB
    channel NaN; `xyz_to_srgb` clips before encoding, and `jnp.clip` of NaN is NaN, so the
    encoded colour is NaN too (it is not clipped to 0 or 1)."""
    xyz = np.array([[0.3, 0.4, 0.5], [0.2, 0.2, 0.2]])
    xyz[0, channel] = np.nan
    lin = np.asarray(xyz_to_linear_srgb(jnp.asarray(xyz)))
    enc = np.asarray(xyz_to_srgb(jnp.asarray(xyz)))
    assert np.all(np.isnan(lin[0])) and np.all(np.isnan(enc[0]))
    assert np.all(np.isfinite(lin[1])) and np.all(np.isfinite(enc[1]))


def test_infinite_xyz():
    """+inf in X gives ±inf linear RGB (signs of the matrix column), which the clip turns
    into the gamut corners: documents the behaviour."""
    xyz = jnp.asarray([np.inf, 0.5, 0.5])
    lin = np.asarray(xyz_to_linear_srgb(xyz))
    np.testing.assert_array_equal(lin, [np.inf, -np.inf, np.inf])
    np.testing.assert_allclose(xyz_to_srgb(xyz), [1.0, 0.0, 1.0], atol=1e-12)
    lab = np.asarray(xyz_to_lab(xyz))
    assert np.isfinite(lab[0]) and lab[1] == np.inf and np.isfinite(lab[2])


# ------------------------------------------------------------------------------------------
# spectrum_to_xyz


def test_spectrum_to_xyz_broadcasts_over_leading_axes():
    n_bins = 12
    w = bin_weights(bin_edges(n_bins))
    spec = np.random.default_rng(6).uniform(0, 1, (4, 5, n_bins))
    xyz = spectrum_to_xyz(jnp.asarray(spec), w)
    assert xyz.shape == (4, 5, 3)
    np.testing.assert_allclose(xyz, np.einsum("abl,lk->abk", spec, w), rtol=1e-12)
    # and a flat unit spectrum is the white point
    np.testing.assert_allclose(spectrum_to_xyz(jnp.ones(n_bins), w), white(), rtol=1e-12)


def test_spectrum_to_xyz_float32():
    w = bin_weights(bin_edges(8))
    spec = jnp.full((2, 8), 0.5, dtype=jnp.float32)
    xyz = spectrum_to_xyz(spec, w)
    assert xyz.dtype == jnp.float32 and xyz.shape == (2, 3)
    np.testing.assert_allclose(xyz, np.broadcast_to(0.5 * white(), (2, 3)), rtol=1e-6)


def test_spectrum_to_xyz_gradient_is_the_weights():
    w = bin_weights(bin_edges(6))
    jac = jax.jit(jax.jacobian(lambda s: tsjax.spectrum_to_xyz(s, w)))(jnp.full(6, 0.3))
    np.testing.assert_allclose(jac, w.T, rtol=1e-14)
