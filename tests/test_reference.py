"""tsjax against independent references, near the singular geometry, and the limits
found in review."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from berreman import transmittance as reference_transmittance

import tsjax
from tsjax.rendering._render import _trace_batch


def test_fresnel_model_matches_independent_maxwell_solve():
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(120):
        n_o = rng.uniform(1.45, 1.9)
        n_e = n_o + rng.uniform(-0.2, 0.2)
        tilt, azim = rng.uniform(0, np.pi), rng.uniform(-np.pi, np.pi)
        d, lam = rng.uniform(0.5, 60), rng.uniform(380, 780)
        n_in, n_out = rng.uniform(1, 1.6), rng.uniform(1, 1.6)
        k = 0.95 * min(n_in, n_out, n_o, n_e) * np.sqrt(rng.uniform())
        b = rng.uniform(-np.pi, np.pi)
        kx, ky = k * np.cos(b), k * np.sin(b)
        pol, ana = rng.uniform(-np.pi, np.pi, 2)
        ref = reference_transmittance(n_o, n_e, tilt, azim, d, lam, kx, ky, pol, ana, n_in,
                                      n_out)
        plate = tsjax.Plate(tsjax.UniaxialMaterial(n_o=n_o, n_e=n_e), d, np.rad2deg(tilt),
                            np.rad2deg(azim))
        got = tsjax.plane_wave_transmittance(plate, lam, kx, ky, np.rad2deg(pol),
                                             np.rad2deg(ana), n_in, n_out)
        worst = max(worst, abs(float(got) - ref))
    assert worst < 1e-11


def test_conoscopic_render_matches_independent_maxwell_solve():
    """The conoscopic tracer's own kernel (the closed-form slab) through `render`, at
    pixel centres, against the 6 × 6 Maxwell solve: random crystals, media and polars."""
    rng = np.random.default_rng(5)
    h, w, na = 5, 7, 0.8
    i, j = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    u, v = (2 * j + 1 - w) / h, (h - 2 * i - 1) / h
    inside = u**2 + v**2 <= 1
    for _ in range(6):
        n_o = rng.uniform(1.45, 1.9)
        n_e = n_o + rng.uniform(-0.2, 0.2)
        tilt, azim = rng.uniform(0, 180), rng.uniform(-180, 180)
        d, lam = rng.uniform(0.5, 60), rng.uniform(400, 760)
        n_in, n_out = rng.uniform(1, 1.5), rng.uniform(1, 1.5)
        pol, ana = rng.uniform(-180, 180, 2)
        plate = tsjax.Plate(tsjax.UniaxialMaterial(n_o=n_o, n_e=n_e), d, tilt, azim)
        scope = tsjax.Microscope(plate, mode="conoscopic", na=na, n_in=n_in, n_out=n_out,
                                 polarizer_deg=pol, analyzer_deg=ana, mounting=None)
        img = tsjax.render(scope, shape=(h, w), sampler=tsjax.Quadrature(samples_per_bin=1),
                           wavelengths_nm=[lam], dtype=jnp.float64)
        for a, b in zip(*np.nonzero(inside), strict=True):
            ref = reference_transmittance(n_o, n_e, np.deg2rad(tilt), np.deg2rad(azim), d, lam,
                                          na * u[a, b], na * v[a, b], np.deg2rad(pol),
                                          np.deg2rad(ana), n_in, n_out)
            np.testing.assert_allclose(float(img.spectrum[a, b, 0]), ref, atol=1e-10)


def test_waves_near_the_optic_axis_in_float32():
    """Oblique waves within 1e-8…1e-2 of the optic axis: float32 stays within 1e-5 of
    float64 (the mode fields switch to the isotropic pair together near the axis)."""
    rng = np.random.default_rng(1)
    n = 4000
    tilt, azim = rng.uniform(5, 35, n), rng.uniform(-180, 180, n)
    dist, ang = 10 ** rng.uniform(-8, -2, n), rng.uniform(0, 2 * np.pi, n)
    k = 1.6 * np.sin(np.deg2rad(tilt))
    kx = k * np.cos(np.deg2rad(azim)) + dist * np.cos(ang)
    ky = k * np.sin(np.deg2rad(azim)) + dist * np.sin(ang)
    args = [np.asarray(v, np.float32) for v in (tilt, azim, kx, ky)]

    def run(dtype):
        tilt, azim, kx, ky = (jnp.asarray(v, dtype) for v in args)
        m = tsjax.UniaxialMaterial(n_o=jnp.asarray(1.6, dtype), n_e=jnp.asarray(1.61, dtype))
        plate = tsjax.Plate(m, jnp.asarray(30.0, dtype), tilt, azim)
        return np.asarray(tsjax.plane_wave_transmittance(plate, jnp.asarray(550.0, dtype), kx,
                                                         ky), np.float64)

    t32, t64 = run(jnp.float32), run(jnp.float64)
    assert np.all(np.isfinite(t32)) and t32.max() <= 1
    np.testing.assert_allclose(t32, t64, atol=1e-5)
    # exactly on the axis, in float64, against the independent solve
    ref = reference_transmittance(1.6, 1.61, np.deg2rad(20), np.deg2rad(37), 30.0, 550.0,
                                  1.6 * np.sin(np.deg2rad(20)) * np.cos(np.deg2rad(37)),
                                  1.6 * np.sin(np.deg2rad(20)) * np.sin(np.deg2rad(37)), 0.0,
                                  np.pi / 2, 1.0, 1.0)
    plate = tsjax.Plate(tsjax.UniaxialMaterial(n_o=1.6, n_e=1.61), 30.0, 20.0, 37.0)
    k = 1.6 * np.sin(np.deg2rad(20))
    got = tsjax.plane_wave_transmittance(plate, 550.0, k * np.cos(np.deg2rad(37)),
                                         k * np.sin(np.deg2rad(37)))
    np.testing.assert_allclose(got, ref, rtol=1e-6)


def test_gradient_at_vanishing_tilt_is_finite_and_small():
    def lab(tilt):
        scope = tsjax.Microscope(tsjax.Plate(tsjax.mineral("calcite"), 30.0, tilt, 30.0))
        return tsjax.render(scope, shape=(1, 1), sampler="quadrature",
                            dtype=jnp.float64).lab.sum()

    for tilt in (0.0, 1e-17, 1e-9, 1e-4):
        g = jax.grad(lab)(tilt)
        assert np.isfinite(g) and abs(g) < 1e-3, (tilt, g)


def test_na_above_the_crystal_index_is_refused():
    ice = tsjax.mineral("ice")
    with pytest.raises(ValueError, match="na must be below"):
        tsjax.Microscope(tsjax.Plate(ice, 30.0, 30.0), mode="conoscopic", na=1.4, n_in=1.52,
                         n_out=1.52)


def test_monte_carlo_conoscopy_matches_plane_waves_and_keeps_the_aperture():
    """Each pixel averages the directions inside it; pixels whose centre lies outside the
    aperture are black, whatever the sampler."""
    plate = tsjax.Plate(tsjax.mineral("calcite"), 10.0, 0.0)
    h = w = 8
    na = 0.5
    scope = tsjax.Microscope(plate, mode="conoscopic", na=na, mounting=None)
    img = tsjax.render(scope, shape=(h, w), n_rays=2_000_000, wavelength_bins=4)
    # reference: plane waves averaged over a fine grid of directions inside each pixel
    q = 16
    f = (np.arange(q) + 0.5) / q
    i, j = np.arange(h)[:, None, None, None], np.arange(w)[None, :, None, None]
    u = (2 * (j + f[None, None, None, :]) - w) / min(h, w)
    v = (h - 2 * (i + f[None, None, :, None])) / min(h, w)
    edges = tsjax.colour._cie.bin_edges(4)
    lam = 0.5 * (edges[1:] + edges[:-1])
    centre = ((2 * np.arange(w) + 1 - w) / w) ** 2 + ((h - 2 * np.arange(h)[:, None] - 1) / h) ** 2
    inside = centre <= 1
    # per-bin mean over wavelengths too
    lam_f = edges[:-1, None] + (edges[1:] - edges[:-1])[:, None] * f[None, :]
    t = tsjax.plane_wave_transmittance(plate, lam_f[None, None, None, None],
                                       (na * u)[..., None, None], (na * v)[..., None, None])
    ref = np.asarray(t).mean(axis=(2, 3, 5)) * inside[..., None]
    assert np.all(np.asarray(img.spectrum)[~inside] == 0)
    np.testing.assert_allclose(img.spectrum, ref, atol=1.5e-2)
    del lam


def test_stage_turns_the_wedge():
    wedge = tsjax.Wedge(tsjax.mineral("calcite"), 3.0, 0.0, 90.0, 45.0)
    out = []
    for stage in (0.0, 90.0):
        scope = tsjax.Microscope(wedge, field_of_view_um=100.0, stage_deg=stage)
        s = np.asarray(tsjax.render(scope, shape=(16, 16), sampler="quadrature",
                                    wavelengths_nm=[589.3]).spectrum[..., 0])
        out.append((s.std(axis=0).mean(), s.std(axis=1).mean()))
    (along_rows0, along_cols0), (along_rows90, along_cols90) = out
    assert along_cols0 > 0.1 and along_rows0 < 1e-3  # fringes across x at stage 0
    assert along_rows90 > 0.1 and along_cols90 < 1e-3  # across y after a quarter turn


def test_stratified_sampler_refuses_too_few_rays():
    scope = tsjax.Microscope(tsjax.Plate(tsjax.mineral("quartz"), 30.0, 90.0, 45.0))
    with pytest.raises(ValueError, match="n_rays"):
        tsjax.render(scope, shape=(4, 4), n_rays=200)
    img = tsjax.render(scope, shape=(4, 4), n_rays=200,
                       sampler=tsjax.MonteCarlo(stratified=False))
    assert np.all(np.isfinite(img.spectrum))


def test_ray_loop_memory_does_not_depend_on_the_ray_count():
    """The compiled batch's temporaries are the same for 4 and 64 chunks of rays."""
    scope = tsjax.Microscope(tsjax.Plate(tsjax.mineral("quartz"), 30.0, 90.0, 45.0))
    imap, sampler = tsjax.IntensityMap(), tsjax.MonteCarlo()
    n, chunk = 48 * 64 * 40, 2**14
    state = imap.init(n, chunk, True, jnp.float32)

    def temp_bytes(n_chunks):
        args = (state, tsjax.rendering._render._cast(scope, jnp.float32), None,
                jnp.zeros(4, jnp.uint32), jnp.uint32(0), jnp.int32(0), jnp.int32(0), sampler,
                imap, (48, 64), 40, 380.0, 10.0, chunk, n_chunks, jnp.float32)
        compiled = eqx.filter_jit(_trace_batch).lower(*args).compile()
        return compiled.compiled.memory_analysis().temp_size_in_bytes

    small, large = temp_bytes(4), temp_bytes(64)
    assert small == large
    assert small < 64 * chunk * 4  # a few dozen chunk-sized temporaries at most
