"""The Monte Carlo standard error of a render (`render(..., stderr=True)`): it predicts the
spread between renders with other keys, shrinks as 1/sqrt(n_rays), propagates to the
colours, and leaves the image itself unchanged."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tsjax

CALCITE = tsjax.mineral("calcite")
SHAPE, BINS = (3, 4), 8
N_RENDERS = 12


def _scopes():
    plate = tsjax.Plate(CALCITE, 30.0, 40.0, 20.0)
    return {
        "orthoscopic": tsjax.Microscope(plate),
        "conoscopic": tsjax.Microscope(plate, mode="conoscopic", na=0.6, accessory="gypsum"),
    }


def _renders(scope, per_stratum, sampler=None, n=N_RENDERS):
    n_rays = SHAPE[0] * SHAPE[1] * BINS * per_stratum
    return [tsjax.render(scope, shape=SHAPE, n_rays=n_rays, key=jax.random.key(100 + k),
                         wavelength_bins=BINS, stderr=True,
                         sampler=sampler or tsjax.MonteCarlo())
            for k in range(n)]


def _ratio(spread, stderr):
    """RMS of the spread between renders over the RMS of the reported errors."""
    ok = np.isfinite(stderr) & (stderr > 0)
    return float(np.sqrt(np.mean(spread[ok] ** 2) / np.mean(stderr[ok] ** 2)))


@pytest.mark.parametrize("mode", ["orthoscopic", "conoscopic"])
def test_stderr_predicts_the_spread_between_keys(mode):
    """12 renders with different keys: the standard deviation of each pixel and bin across
    them, and of each colour, against the mean reported standard error (within 25 %)."""
    images = _renders(_scopes()[mode], 32)
    spectra = np.stack([np.asarray(i.spectrum) for i in images])
    errors = np.stack([np.asarray(i.spectrum_stderr) for i in images])
    assert errors.shape == spectra.shape and np.all(np.isfinite(errors))
    assert 0.75 < _ratio(spectra.std(0, ddof=1), errors.mean(0)) < 1.25
    for colour in ("xyz", "linear_rgb", "lab"):
        values = np.stack([np.asarray(getattr(i, colour)) for i in images])
        reported = np.stack([np.asarray(getattr(i, colour + "_stderr")) for i in images])
        assert reported.shape == values.shape
        assert 0.75 < _ratio(values.std(0, ddof=1), reported.mean(0)) < 1.25, colour
    cov = np.asarray(images[0].xyz_covariance)
    # two programs compute these: agreement to a few ulps of the dtype, never bit for bit
    # (XLA's CPU code differs across instruction sets)
    rtol = 8 * np.finfo(cov.dtype).eps
    np.testing.assert_allclose(np.sqrt(np.einsum("hwii->hwi", cov)), images[0].xyz_stderr,
                               rtol=rtol)


def test_stderr_of_the_unstratified_sampler():
    """The paper's i.i.d. loop: rays land in random bins; the error of each bin's mean is
    still predicted (bins with fewer than 2 rays would be NaN; none here)."""
    images = _renders(_scopes()["orthoscopic"], 32, tsjax.MonteCarlo(stratified=False))
    spectra = np.stack([np.asarray(i.spectrum) for i in images])
    errors = np.stack([np.asarray(i.spectrum_stderr) for i in images])
    assert 0.75 < _ratio(spectra.std(0, ddof=1), errors.mean(0)) < 1.25


def test_stderr_shrinks_as_one_over_sqrt_n():
    scope = _scopes()["orthoscopic"]
    few, many = (np.asarray(_renders(scope, k, n=1)[0].spectrum_stderr) for k in (16, 256))
    np.testing.assert_allclose(np.sqrt(np.mean(few**2) / np.mean(many**2)), 4.0, rtol=0.1)


def test_stderr_leaves_the_image_unchanged():
    scope = _scopes()["orthoscopic"]
    kw = dict(shape=SHAPE, wavelength_bins=BINS, key=jax.random.key(7))
    plain, with_error = tsjax.render(scope, **kw), tsjax.render(scope, stderr=True, **kw)
    np.testing.assert_array_equal(plain.spectrum, with_error.spectrum)
    assert plain.spectrum_stderr is None
    assert with_error.spectrum_stderr.dtype == jnp.float32  # the render's dtype
    assert with_error.map_nbytes == 2 * plain.map_nbytes  # Σt² beside Σt
    with pytest.raises(ValueError, match="stderr=True"):
        plain.xyz_stderr  # noqa: B018


def test_a_uniform_field_has_no_spread():
    """Every ray of a bin that carries the same light (parallel polars, no specimen, no
    losses, monochromatic lines) has the same transmittance: the error is 0, not NaN."""
    scope = tsjax.Microscope(tsjax.Plate(CALCITE, 0.0), analyzer_deg=0.0, model="projection")
    img = tsjax.render(scope, shape=(2, 2), wavelengths_nm=[500.0, 600.0], n_rays=64,
                       stderr=True, dtype=jnp.float64)
    np.testing.assert_allclose(img.spectrum, 1.0, atol=1e-12)
    np.testing.assert_allclose(img.spectrum_stderr, 0.0, atol=1e-12)


def test_stderr_needs_random_rays_and_the_intensity_map():
    scope = _scopes()["orthoscopic"]
    with pytest.raises(ValueError, match="stderr: the standard error is that of random"):
        tsjax.render(scope, shape=(2, 2), sampler="quadrature", stderr=True)
    with pytest.raises(ValueError, match="stderr: available with the intensity map"):
        tsjax.render(scope, shape=(2, 2), interference_map="paper", stderr=True)
    with pytest.raises(ValueError, match="stderr must be True or False"):
        tsjax.render(scope, shape=(2, 2), stderr="yes")
    one = tsjax.render(scope, shape=(2, 2), n_rays=2 * 2 * 40, stderr=True)  # 1 ray a bin
    assert np.all(np.isnan(np.asarray(one.spectrum_stderr)))
