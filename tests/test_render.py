"""The Monte Carlo tracer, the quadrature sampler, the interference maps and the image."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import cast

import tsjax
from tsjax.colour._cie import bin_edges

QUARTZ = tsjax.mineral("quartz")
CALCITE = tsjax.mineral("calcite")


def bin_average_reference(plate, n_bins=40, per_bin=64, **kw):
    """Mean transmittance per wavelength bin from `plane_wave_transmittance` (float64)."""
    edges = bin_edges(n_bins)
    frac = (np.arange(per_bin) + 0.5) / per_bin
    lam = edges[:-1, None] + (edges[1:] - edges[:-1])[:, None] * frac
    return np.asarray(tsjax.plane_wave_transmittance(plate, lam, **kw)).mean(axis=1)


@pytest.mark.parametrize(
    "sampler",
    [tsjax.MonteCarlo(), tsjax.MonteCarlo(stratified=False),
     tsjax.Quadrature(samples_per_bin=8)],
)
@pytest.mark.parametrize("model", ["fresnel", "projection"])
def test_samplers_agree_with_plane_wave_reference(sampler, model):
    plate = tsjax.Plate(QUARTZ, 40.0, 70.0, 30.0)
    scope = tsjax.Microscope(plate, polarizer_deg=5.0, analyzer_deg=100.0, model=model,
                             mounting=None)  # a bare plate, as the plane-wave reference
    img = tsjax.render(scope, shape=(3, 4), sampler=sampler,
                       n_rays=None if isinstance(sampler, tsjax.Quadrature) else 300_000)
    ref = bin_average_reference(plate, polarizer_deg=5.0, analyzer_deg=100.0, model=model)
    assert img.spectrum.shape == (3, 4, 40) and img.spectrum.dtype == jnp.float32
    tol = 2e-3 if isinstance(sampler, tsjax.Quadrature) else 1e-2
    np.testing.assert_allclose(img.spectrum, np.broadcast_to(ref, (3, 4, 40)), atol=tol)


def test_same_key_same_image_and_keys_differ():
    scope = tsjax.Microscope(tsjax.Plate(CALCITE, 30.0, 60.0, 20.0))
    a = tsjax.render(scope, shape=(4, 5), n_rays=20_000, key=jax.random.key(3))
    b = tsjax.render(scope, shape=(4, 5), n_rays=20_000, key=jax.random.key(3))
    c = tsjax.render(scope, shape=(4, 5), n_rays=20_000, key=jax.random.key(4))
    legacy = tsjax.render(scope, shape=(4, 5), n_rays=20_000, key=jax.random.PRNGKey(3))
    np.testing.assert_array_equal(a.spectrum, b.spectrum)
    assert not np.array_equal(a.spectrum, c.spectrum)
    assert np.all(np.isfinite(legacy.spectrum))
    # the image does not depend on how the rays are batched
    d = tsjax.render(scope, shape=(4, 5), n_rays=20_000, key=jax.random.key(3),
                     chunk_size=1024, batch_size=4096)
    np.testing.assert_allclose(d.spectrum, a.spectrum, rtol=1e-6)


def test_open_microscope_is_white_and_crossed_is_black():
    """No specimen (a plate of zero thickness, no losses): parallel polars give D65 with
    Y = 1, crossed polars black."""
    empty = tsjax.Plate(tsjax.UniaxialMaterial(n_o=1.5, n_e=1.5), 0.0)
    par = tsjax.render(tsjax.Microscope(empty, analyzer_deg=0.0, model="projection"),
                       shape=(2, 2), sampler="quadrature")
    np.testing.assert_allclose(par.xyz[..., 1], 1.0, atol=1e-5)
    np.testing.assert_allclose(par.xyz, np.broadcast_to(tsjax.white_xyz(), (2, 2, 3)),
                               atol=1e-5)
    np.testing.assert_allclose(par.lab[..., 0], 100.0, atol=1e-3)
    np.testing.assert_allclose(par.srgb, 1.0, atol=1e-3)
    cross = tsjax.render(tsjax.Microscope(tsjax.Plate(QUARTZ, 30.0, 0.0)), shape=(2, 2))
    np.testing.assert_allclose(cross.xyz, 0.0, atol=1e-12)


def test_extinction_every_90_degrees_of_stage():
    plate = tsjax.Plate(QUARTZ, 30.0, 90.0, 0.0)
    values = []
    for stage in (0.0, 45.0, 90.0, 135.0, 180.0, 270.0):
        img = tsjax.render(tsjax.Microscope(plate, stage_deg=stage), shape=(1, 1),
                           sampler="quadrature")
        values.append(float(img.xyz[0, 0, 1]))
    assert max(values[0], values[2], values[4], values[5]) < 1e-10
    assert values[1] > 0.5 and values[3] > 0.5


def test_paper_map_agrees_for_uniform_plate_and_discrete_wavelengths():
    """With wavelengths at the bin centres every ray in a cell carries the same phases,
    so the paper's map (formula 5 over phase bins) equals the intensity map."""
    scope = tsjax.Microscope(tsjax.Plate(CALCITE, 30.0, 80.0, 30.0))
    sampler = tsjax.MonteCarlo(stratified=False, continuous_wavelength=False)
    kw = dict(shape=(2, 3), n_rays=60_000, sampler=sampler, wavelength_bins=16)
    a = tsjax.render(scope, **kw)
    b = tsjax.render(scope, interference_map="paper", **kw)
    # phases are rounded to 0.01 rad: |error| ≤ a few 1e-3
    np.testing.assert_allclose(b.spectrum, a.spectrum, atol=5e-3)
    assert b.map_nbytes > 100 * a.map_nbytes


def test_paper_map_differs_when_phases_spread_inside_a_bin():
    """A thick plate with continuous wavelengths: the rays of one bin carry different
    phases, and the paper's map wrongly lets different rays interfere with each other."""
    plate = tsjax.Plate(CALCITE, 30.0, 90.0, 45.0)  # Γ ≈ 5 µm: phases spread over a bin
    scope = tsjax.Microscope(plate)
    kw = dict(shape=(2, 2), n_rays=80_000, wavelength_bins=16)
    a = tsjax.render(scope, **kw)
    b = tsjax.render(scope, interference_map="paper", **kw)
    ref = bin_average_reference(plate, n_bins=16)
    np.testing.assert_allclose(a.spectrum.mean(axis=(0, 1)), ref, atol=1.5e-2)
    assert np.max(np.abs(np.asarray(b.spectrum.mean(axis=(0, 1))) - ref)) > 0.1


def test_monte_carlo_error_falls_as_inverse_square_root():
    """Convergence order of the i.i.d. loop: RMS error ∝ N^(-1/2)."""
    plate = tsjax.Plate(CALCITE, 12.0, 90.0, 30.0)
    scope = tsjax.Microscope(plate)
    ref = tsjax.render(scope, shape=(2, 2), sampler=tsjax.Quadrature(samples_per_bin=32),
                       wavelength_bins=8).spectrum
    ns = np.array([4_000, 16_000, 64_000, 256_000])
    errs = []
    for n in ns:
        e = [np.sqrt(np.mean((tsjax.render(scope, shape=(2, 2), n_rays=int(n),
                                           key=jax.random.key(k), wavelength_bins=8,
                                           sampler=tsjax.MonteCarlo(stratified=False)).spectrum
                              - ref) ** 2)) for k in range(3)]
        errs.append(np.mean(e))
    slope = np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert -0.7 < slope < -0.3, (slope, errs)


@pytest.mark.parametrize("mode", ["orthoscopic", "conoscopic"])
def test_image_gradients_finite_and_match_finite_differences(mode):
    """d(image)/d(thickness, birefringence, tilt, azimuth), including the optic axis along
    the ray and zero birefringence, against float64 central differences."""

    def image(params):
        d, dn, tilt, azim = params
        m = tsjax.UniaxialMaterial(n_o=1.55, n_e=1.55 + dn)
        scope = tsjax.Microscope(tsjax.Plate(m, d, tilt, azim), mode=mode, na=0.6)
        img = tsjax.render(scope, shape=(3, 3), sampler=tsjax.Quadrature(samples_per_bin=1),
                           wavelength_bins=8, dtype=jnp.float64)
        return img.lab

    loss = lambda p: jnp.sum(image(p) ** 2) * 1e-4
    for p in ([30.0, 0.009, 40.0, 25.0], [30.0, 0.009, 0.0, 25.0], [30.0, 0.0, 40.0, 25.0]):
        p = jnp.array(p)
        g = jax.grad(loss)(p)
        assert np.all(np.isfinite(g)), (p, g)
        h = jnp.array([1e-5, 1e-8, 1e-5, 1e-5])
        fd = np.array([(loss(p.at[i].add(h[i])) - loss(p.at[i].add(-h[i]))) / (2 * h[i])
                       for i in range(4)])
        np.testing.assert_allclose(g, fd, rtol=2e-4, atol=1e-6)
        # forward mode (what Levenberg–Marquardt's jacfwd uses) agrees with reverse mode
        np.testing.assert_allclose(jax.jacfwd(loss)(p), g, rtol=1e-9, atol=1e-12)


def test_conoscopic_pixel_centres_match_plane_waves():
    plate = tsjax.Plate(CALCITE, 30.0, 15.0, 30.0)
    h, w, na = 6, 8, 0.7
    scope = tsjax.Microscope(plate, mode="conoscopic", na=na, mounting=None)
    img = tsjax.render(scope, shape=(h, w), sampler=tsjax.Quadrature(samples_per_bin=1),
                       wavelength_bins=8)
    i, j = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    u = (2 * j + 1 - w) / min(h, w)
    v = (h - 2 * i - 1) / min(h, w)
    inside = u**2 + v**2 <= 1
    lam = np.asarray(img.wavelengths_nm)
    ref = tsjax.plane_wave_transmittance(
        plate, lam, np.where(inside, na * u, 0)[..., None], np.where(inside, na * v, 0)[..., None]
    )
    ref = np.where(inside[..., None], ref, 0.0)
    np.testing.assert_allclose(img.spectrum, ref, atol=1e-4)
    assert np.all(np.asarray(img.spectrum)[~inside] == 0)


def test_two_lens_conoscope_pixel_centres_match_plane_waves():
    """The paper's converging/diverging lens pair: radius ∝ tan θ, with the aperture's
    edge (sin θ = na) on the unit circle."""
    plate = tsjax.Plate(CALCITE, 30.0, 15.0, 30.0)
    h, w, na = 6, 8, 0.7
    scope = tsjax.Microscope(plate, mode="conoscopic", na=na, mounting=None,
                             conoscope="two_lens")
    img = tsjax.render(scope, shape=(h, w), sampler=tsjax.Quadrature(samples_per_bin=1),
                       wavelength_bins=8)
    i, j = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    u = (2 * j + 1 - w) / min(h, w)
    v = (h - 2 * i - 1) / min(h, w)
    rho = np.hypot(u, v)
    inside = rho <= 1
    theta = np.arctan(rho * np.tan(np.arcsin(na)))  # tan θ = ρ tan θ_max
    beta = np.arctan2(v, u)
    kx, ky = (np.where(inside, np.sin(theta) * f(beta), 0)[..., None] for f in (np.cos, np.sin))
    ref = tsjax.plane_wave_transmittance(plate, np.asarray(img.wavelengths_nm), kx, ky)
    np.testing.assert_allclose(img.spectrum, np.where(inside[..., None], ref, 0.0), atol=1e-4)


@pytest.mark.parametrize("na,agree", [(0.05, True), (0.85, False)])
def test_two_lens_and_aplanatic_conoscopes_agree_at_low_na(na, agree):
    """Paraxially (NA 0.05) the two conoscopes give the same figure, to (1 − cos θ_max)
    ≈ 1e-3 in direction; at NA 0.85 the tan/sin mappings part (rings move by a tenth of
    the radius), though both are exact at the centre and on the rim's circle."""
    d = 3000.0 if agree else 30.0  # enough rings inside either aperture
    plate = tsjax.Plate(CALCITE, d, 0.0)
    kw = dict(shape=(16, 16), sampler=tsjax.Quadrature(samples_per_bin=1), wavelengths_nm=[589.0],
              dtype=jnp.float64)
    a, b = (tsjax.render(tsjax.Microscope(plate, mode="conoscopic", na=na, mounting=None,
                                          conoscope=c), **kw).spectrum
            for c in ("aplanatic", "two_lens"))
    diff = float(np.max(np.abs(np.asarray(a) - np.asarray(b))))
    assert (diff < 0.005) if agree else (diff > 0.2), diff


def test_float64_render_matches_float32():
    scope = tsjax.Microscope(tsjax.Plate(QUARTZ, 30.0, 90.0, 45.0))
    a = tsjax.render(scope, shape=(2, 2), sampler="quadrature")
    b = tsjax.render(scope, shape=(2, 2), sampler="quadrature", dtype=jnp.float64)
    assert b.spectrum.dtype == jnp.float64
    # float32's documented tolerance for a thin section (README, "Exact modes": the indices'
    # own rounding, ~3e-5 relative in Δn; 1.1e-5 seen where XLA's optimisations are off)
    np.testing.assert_allclose(a.spectrum, b.spectrum, atol=1e-4)
    c = tsjax.render(cast(scope, jnp.float32), shape=(2, 2), sampler="quadrature")
    np.testing.assert_allclose(c.spectrum, a.spectrum, atol=1e-6)


def test_image_colours_and_png(tmp_path):
    img = tsjax.render(tsjax.Microscope(tsjax.Plate(QUARTZ, 30.0, 90.0, 45.0)), shape=(3, 5),
                       n_rays=50_000)
    rgb = np.asarray(img.srgb)
    assert rgb.shape == (3, 5, 3) and rgb.min() >= 0 and rgb.max() <= 1
    assert img.wavelengths_nm.shape == (40,) and img.bin_edges_nm.shape == (41,)
    path = img.save(tmp_path / "plate.png", scale=2)
    from PIL import Image

    png = np.asarray(Image.open(path))
    assert png.shape == (6, 10, 3) and png.dtype == np.uint8
    # each pixel twice over, every value within half a level of the sRGB image
    np.testing.assert_array_equal(png[::2, ::2], png[1::2, 1::2])
    assert np.max(np.abs(png[::2, ::2] / 255.0 - rgb)) <= 0.5 / 255 + 1e-6
    with pytest.raises(ValueError, match="scale"):
        img.save(tmp_path / "bad.png", scale=0)


def test_bad_render_arguments():
    scope = tsjax.Microscope(tsjax.Plate(QUARTZ, 30.0, 90.0, 45.0))
    with pytest.raises(ValueError, match="shape"):
        tsjax.render(scope, shape=(0, 4))
    with pytest.raises(ValueError, match="shape"):
        tsjax.render(scope, shape=(4,))
    with pytest.raises(ValueError, match="sampler"):
        tsjax.render(scope, sampler="sobol")
    with pytest.raises(ValueError, match="interference_map"):
        tsjax.render(scope, interference_map="sparse")
    with pytest.raises(ValueError, match="n_rays"):
        tsjax.render(scope, n_rays=-5)
    with pytest.raises(ValueError, match="n_rays"):
        tsjax.render(scope, n_rays=100, sampler="quadrature")
    with pytest.raises(ValueError, match="key"):
        tsjax.render(scope, key=0)
    with pytest.raises(ValueError, match="dtype"):
        tsjax.render(scope, dtype=jnp.float16)
    with pytest.raises(ValueError, match="wavelength_bins"):
        tsjax.render(scope, wavelength_bins=0)
    with pytest.raises(ValueError, match="microscope"):
        tsjax.render(tsjax.Plate(QUARTZ, 30.0))
    with pytest.raises(ValueError, match="interference_map"):
        tsjax.render(tsjax.Microscope(tsjax.Plate(QUARTZ, 30.0), mode="conoscopic"),
                     interference_map="paper")


def test_bad_microscope_arguments():
    plate = tsjax.Plate(QUARTZ, 30.0)
    with pytest.raises(ValueError, match="conoscope"):
        tsjax.Microscope(tsjax.Plate(QUARTZ, 30.0), mode="conoscopic", conoscope="bertrand")
    with pytest.raises(ValueError, match="mode"):
        tsjax.Microscope(plate, mode="confocal")
    with pytest.raises(ValueError, match="model"):
        tsjax.Microscope(plate, model="jones")
    with pytest.raises(ValueError, match="field_of_view_um"):
        tsjax.Microscope(plate, field_of_view_um=-1.0)
    with pytest.raises(ValueError, match="na"):
        tsjax.Microscope(plate, mode="conoscopic", na=1.2)
    with pytest.raises(ValueError, match="polarizer_deg"):
        tsjax.Microscope(plate, polarizer_deg=float("nan"))
    with pytest.raises(ValueError, match="specimen"):
        tsjax.Microscope(QUARTZ)


def test_smallest_chunks_trace_every_ray():
    """A chunk is traced as two halves: chunk_size=1 would leave halves of no rays (a black
    image), so it is refused; 2 traces the same image as the default."""
    scope = tsjax.Microscope(tsjax.Plate(tsjax.mineral("quartz"), 30.0, 90.0, 45.0))
    with pytest.raises(ValueError, match="chunk_size must be a power of two from 2"):
        tsjax.render(scope, shape=(2, 2), sampler="quadrature", chunk_size=1)
    small = tsjax.render(scope, shape=(2, 2), sampler="quadrature", chunk_size=2)
    default = tsjax.render(scope, shape=(2, 2), sampler="quadrature")
    assert float(small.spectrum.min()) > 0.1
    np.testing.assert_allclose(small.spectrum, default.spectrum, atol=1e-4)  # float32 sums
