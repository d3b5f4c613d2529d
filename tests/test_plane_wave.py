"""The plane-wave physics of a uniaxial plate against independent closed forms."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import ATOL, cast, e_index_normal, random_plates

import tsjax
from tsjax.optics._faces import ModeSet, reflection, transmission
from tsjax.optics._jones import coherent_intensity
from tsjax.optics._modes import (
    isotropic_kz,
    isotropic_modes,
    optic_axis,
    poynting_z,
    uniaxial_kz,
    uniaxial_modes,
)
from tsjax.optics._oblique import oblique_slab_vectors
from tsjax.optics._slab import (
    normal_incidence_vectors,
    paths_through,
    slab_amplitudes,
    slab_vectors,
)
from tsjax.scene._mounting import face_factors

LAMBDAS = np.array([400.0, 486.1, 550.0, 589.3, 656.3, 760.0])


def test_normal_incidence_crossed_closed_form():
    """Crossed polars, normal incidence: T = sin²2ψ · sin²(πΓ/λ)."""
    for plate, p in random_plates(20, seed=1):
        t = plate_t = tsjax.plane_wave_transmittance(plate, LAMBDAS, model="projection")
        n_et = e_index_normal(p["n_o"], p["n_e"], np.deg2rad(p["tilt_deg"]))
        gamma = (n_et - p["n_o"]) * p["thickness_um"] * 1e3
        psi = np.deg2rad(p["azimuth_deg"])
        expected = np.sin(2 * psi) ** 2 * np.sin(np.pi * gamma / LAMBDAS) ** 2
        np.testing.assert_allclose(plate_t, expected, atol=1e-12)
        del t


@pytest.mark.parametrize("pol,ana", [(0.0, 90.0), (0.0, 0.0), (20.0, 65.0), (-35.0, 110.0)])
def test_normal_incidence_general_polars(pol, ana):
    """Any polariser/analyser pair: T = cos²(A−P) − sin 2(ψ−P) sin 2(ψ−A) sin²(δ/2)."""
    for plate, p in random_plates(10, seed=2):
        t = tsjax.plane_wave_transmittance(plate, LAMBDAS, polarizer_deg=pol, analyzer_deg=ana,
                                           model="projection")
        n_et = e_index_normal(p["n_o"], p["n_e"], np.deg2rad(p["tilt_deg"]))
        delta = 2 * np.pi * (n_et - p["n_o"]) * p["thickness_um"] * 1e3 / LAMBDAS
        psi, P, A = np.deg2rad([p["azimuth_deg"], pol, ana])
        expected = np.cos(A - P) ** 2 - np.sin(2 * (psi - P)) * np.sin(2 * (psi - A)) * np.sin(
            delta / 2
        ) ** 2
        np.testing.assert_allclose(t, expected, atol=1e-12)


def test_normal_incidence_fresnel_closed_form():
    """Fresnel model at normal incidence: each mode crosses both faces with its own
    index (n_o, or n_e(θ) for the e wave), t = 2n₁/(n₁+n₂) at each face, and the two
    modes interfere after the analyser."""
    n_in, n_out = 1.0, 1.52
    for plate, p in random_plates(10, seed=3):
        t = tsjax.plane_wave_transmittance(plate, LAMBDAS, polarizer_deg=10.0, analyzer_deg=80.0,
                                           n_in=n_in, n_out=n_out)
        n_o = p["n_o"]
        n_et = e_index_normal(n_o, p["n_e"], np.deg2rad(p["tilt_deg"]))
        a = np.deg2rad(p["azimuth_deg"])
        ve, vo = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
        pol, ana = np.array([np.cos(0.1745329252), np.sin(0.1745329252)]), np.array(
            [np.cos(np.deg2rad(80.0)), np.sin(np.deg2rad(80.0))]
        )
        amp = 0
        for v, n in ((vo, n_o), (ve, n_et)):
            tt = 2 * n_in / (n_in + n) * 2 * n / (n + n_out)
            amp = amp + (ana @ v) * (v @ pol) * tt * np.exp(
                2j * np.pi * n * p["thickness_um"] * 1e3 / LAMBDAS
            )
        np.testing.assert_allclose(t, n_out / n_in * np.abs(amp) ** 2, atol=1e-12)


def test_isotropic_limit_is_textbook_fresnel():
    """n_o = n_e: an isotropic slab; s and p transmit with the textbook t_s, t_p."""
    n1, n2, n3 = 1.0, 1.6, 1.33
    plate = tsjax.Plate(tsjax.UniaxialMaterial(n_o=n2, n_e=n2), 12.0, 37.0, 12.0)
    for theta in np.deg2rad([0.0, 20.0, 45.0, 70.0]):
        for beta in np.deg2rad([0.0, 30.0, 135.0]):
            k = n1 * np.sin(theta)
            kx, ky = k * np.cos(beta), k * np.sin(beta)
            c1 = np.cos(theta)
            c2 = np.sqrt(1 - (k / n2) ** 2)
            c3 = np.sqrt(1 - (k / n3) ** 2)
            ts = (2 * n1 * c1 / (n1 * c1 + n2 * c2)) * (2 * n2 * c2 / (n2 * c2 + n3 * c3))
            tp = (2 * n1 * c1 / (n2 * c1 + n1 * c2)) * (2 * n2 * c2 / (n3 * c2 + n2 * c3))
            ratio = n3 * c3 / (n1 * c1)
            for pol, expected in ((np.rad2deg(beta) + 90, ratio * ts**2),
                                  (np.rad2deg(beta), ratio * tp**2)):
                t = tsjax.plane_wave_transmittance(plate, 550.0, kx, ky, pol, pol, n1, n3)
                np.testing.assert_allclose(t, expected, rtol=1e-12)
            # crossed polars leak: |t_p cos(P−β) cos(A−β) + t_s sin(P−β) sin(A−β)|²
            t = tsjax.plane_wave_transmittance(plate, 550.0, kx, ky, 0.0, 90.0, n1, n3)
            leak = ratio * (tp * np.cos(-beta) * np.cos(np.pi / 2 - beta)
                            + ts * np.sin(-beta) * np.sin(np.pi / 2 - beta)) ** 2
            np.testing.assert_allclose(t, leak, atol=1e-14)


def _random_waves(n, seed, k_max=0.9):
    rng = np.random.default_rng(seed)
    k = k_max * np.sqrt(rng.uniform(0, 1, n))
    b = rng.uniform(-np.pi, np.pi, n)
    return k * np.cos(b), k * np.sin(b)


def test_e_wave_satisfies_index_ellipsoid():
    """k_e = (kx, ky, kz_o + Δkz) satisfies k·ε·k = n_o² n_e² (float64)."""
    rng = np.random.default_rng(4)
    n = 500
    n_o, n_e = rng.uniform(1.4, 2.0, n), rng.uniform(1.4, 2.0, n)
    axis = optic_axis(rng.uniform(0, np.pi, n), rng.uniform(-np.pi, np.pi, n))
    kx, ky = _random_waves(n, 5, k_max=1.3)
    kz_o, dkz, kz_b = uniaxial_kz(n_o, n_e, axis, kx, ky)
    for kz in (kz_o + dkz, kz_b):
        k = np.stack([kx, ky, kz], -1)
        kc = np.sum(k * axis, -1)
        lhs = n_o**2 * np.sum(k * k, -1) + (n_e**2 - n_o**2) * kc**2
        np.testing.assert_allclose(lhs, n_o**2 * n_e**2, rtol=1e-12)
    np.testing.assert_allclose(kz_o, np.sqrt(n_o**2 - kx**2 - ky**2), rtol=1e-14)


def test_cancellation_free_kz_difference_in_float32():
    """On a 1 mm quartz-like plate, the float32 phase (kz_e − kz_o) k0 d is within 1e-4 rad
    of float64, while the naive root of the quadratic loses far more."""
    rng = np.random.default_rng(6)
    n = 2000
    n_o = np.full(n, 1.5442)
    n_e = np.full(n, 1.5533)
    axis = np.asarray(optic_axis(rng.uniform(0, np.pi, n), rng.uniform(-np.pi, np.pi, n)))
    kx, ky = _random_waves(n, 7)
    d_over_lambda = 2 * np.pi * 1e6 / 550.0
    f32 = [np.asarray(x, np.float32) for x in (n_o, n_e, axis, kx, ky)]
    _, dkz32, _ = uniaxial_kz(*[jnp.asarray(x) for x in f32])
    _, dkz64, _ = uniaxial_kz(*[jnp.asarray(x, jnp.float64) for x in f32])
    err = np.abs(np.asarray(dkz32, np.float64) - np.asarray(dkz64)) * d_over_lambda
    assert err.max() < 1e-4

    # The naive root: kz_e = (−B + sqrt(B² − AC)) / A, minus kz_o, in float32.
    o, e, c, x, y = f32
    delta = e * e - o * o
    kc = x * c[:, 0] + y * c[:, 1]
    a = o * o + delta * c[:, 2] ** 2
    b = delta * c[:, 2] * kc
    cc = o * o * (x * x + y * y) + delta * kc * kc - o * o * e * e
    naive = (-b + np.sqrt(b * b - a * cc)) / a - np.sqrt(o * o - x * x - y * y)
    err_naive = np.abs(naive.astype(np.float64) - np.asarray(dkz64)) * d_over_lambda
    assert err_naive.max() > 10 * err.max()


@pytest.mark.parametrize("model", ["fresnel", "projection"])
def test_float32_matches_float64(model):
    """plane_wave_transmittance in float32 is within 1e-4 of the float64 evaluation."""
    kx, ky = _random_waves(200, 8, k_max=0.85)
    lam = np.linspace(380.0, 780.0, 200)
    for plate, _ in random_plates(6, seed=9, max_thickness_um=100.0):
        args = (lam, kx, ky, 13.0, 97.0, 1.0, 1.0, model)
        t64 = tsjax.plane_wave_transmittance(plate, *args)
        p32 = cast(plate, jnp.float32)
        a32 = [jnp.asarray(v, jnp.float32) for v in (lam, kx, ky)]
        t32 = tsjax.plane_wave_transmittance(p32, *a32, 13.0, 97.0, 1.0, 1.0, model)
        assert t32.dtype == jnp.float32
        np.testing.assert_allclose(t32, t64, atol=ATOL[jnp.float32])


def _modeset_iso(n, kx, ky):
    kz = isotropic_kz(n, kx, ky)
    return ModeSet(*isotropic_modes(n, kx, ky, kz), *isotropic_modes(n, kx, ky, -kz)), kz


def test_energy_conservation_at_each_face():
    """R + T = 1 at the entrance and the exit face, for every input polarisation."""
    rng = np.random.default_rng(10)
    n = 300
    n_o, n_e = rng.uniform(1.4, 2.0, n), rng.uniform(1.4, 2.0, n)
    axis = optic_axis(rng.uniform(0, np.pi, n), rng.uniform(-np.pi, np.pi, n))
    kx, ky = _random_waves(n, 11)
    n_iso = rng.uniform(1.0, 1.6, n)
    kz_o, dkz, kz_b = uniaxial_kz(n_o, n_e, axis, kx, ky)
    e_f, h_f = uniaxial_modes(n_o, axis, kx, ky, kz_o, kz_o + dkz)
    e_b, h_b = uniaxial_modes(n_o, axis, kx, ky, -kz_o, kz_b)
    crystal = ModeSet(e_f, h_f, e_b, h_b)
    iso, _ = _modeset_iso(n_iso, kx, ky)
    s_crys_f = poynting_z(e_f, h_f)
    s_crys_b = poynting_z(e_b, h_b)
    s_iso_f = poynting_z(iso.e_fwd, iso.h_fwd)
    s_iso_b = poynting_z(iso.e_bwd, iso.h_bwd)
    u = rng.normal(size=(n, 2))
    for left, right, s_in, s_r, s_t in (
        (iso, crystal, s_iso_f, s_iso_b, s_crys_f),
        (crystal, iso, s_crys_f, s_crys_b, s_iso_f),
    ):
        t = transmission(left, right)
        r = reflection(left, right, t)
        tu = np.einsum("nij,nj->ni", t, u)
        ru = np.einsum("nij,nj->ni", r, u)
        p_in = np.sum(u**2 * s_in, -1)
        p_out = np.sum(tu**2 * s_t, -1) - np.sum(ru**2 * s_r, -1)
        np.testing.assert_allclose(p_out, p_in, rtol=1e-10)


def test_parallel_plus_crossed_is_open_projection():
    """Projection model: parallel + crossed analysers = the open transmittance = 1."""
    kx, ky = _random_waves(100, 12)
    for plate, _ in random_plates(8, seed=13):
        for pol in (0.0, 33.0, 121.0):
            t_par = tsjax.plane_wave_transmittance(plate, 500.0, kx, ky, pol, pol,
                                                   model="projection")
            t_cross = tsjax.plane_wave_transmittance(plate, 500.0, kx, ky, pol, pol + 90,
                                                     model="projection")
            np.testing.assert_allclose(t_par + t_cross, 1.0, atol=1e-12)


def test_parallel_plus_crossed_is_open_fresnel():
    """Fresnel model: parallel + crossed = |J e|², the light the plate lets through."""
    kx, ky = _random_waves(100, 14)
    for plate, _ in random_plates(5, seed=15):
        pol = 25.0
        j = tsjax.jones_matrix(plate, 500.0, kx, ky, 1.0, 1.3)
        b = np.arctan2(ky, kx)
        e = np.stack([np.cos(np.deg2rad(pol) - b), np.sin(np.deg2rad(pol) - b)], -1)
        t_open = np.sum(np.abs(np.einsum("nij,nj->ni", j, e)) ** 2, -1)
        t_par = tsjax.plane_wave_transmittance(plate, 500.0, kx, ky, pol, pol, 1.0, 1.3)
        t_cross = tsjax.plane_wave_transmittance(plate, 500.0, kx, ky, pol, pol + 90, 1.0, 1.3)
        np.testing.assert_allclose(t_par + t_cross, t_open, atol=1e-12)
        assert np.all(t_open < 1.0) and np.all(t_open > 0.5)  # interface losses


@pytest.mark.parametrize("model", ["fresnel", "projection"])
def test_rotation_covariance(model):
    """Turning the wave, the optic axis and both polars together changes nothing."""
    kx, ky = _random_waves(50, 16)
    rot = 37.0
    c, s = np.cos(np.deg2rad(rot)), np.sin(np.deg2rad(rot))
    for plate, p in random_plates(5, seed=17):
        t0 = tsjax.plane_wave_transmittance(plate, 520.0, kx, ky, 10.0, 95.0, model=model)
        turned = tsjax.Plate(plate.material, p["thickness_um"], p["tilt_deg"],
                             p["azimuth_deg"] + rot)
        t1 = tsjax.plane_wave_transmittance(turned, 520.0, c * kx - s * ky, s * kx + c * ky,
                                            10.0 + rot, 95.0 + rot, model=model)
        np.testing.assert_allclose(t1, t0, atol=1e-12)


@pytest.mark.parametrize("model", ["fresnel", "projection"])
def test_normal_incidence_fast_path_matches_general_solution(model):
    """The closed normal-incidence form used by orthoscopy equals the general 2 × 2 one."""
    rng = np.random.default_rng(18)
    n = 200
    n_o, n_e = rng.uniform(1.4, 2.0, n), rng.uniform(1.4, 2.0, n)
    tilt = rng.uniform(0, np.pi, n)
    tilt[:5] = 0.0  # the axis along the normal
    azimuth = rng.uniform(-np.pi, np.pi, n)
    axis = optic_axis(tilt, azimuth)
    pol, ana = rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n)
    n_in, n_out = rng.uniform(1.0, 1.6, n), rng.uniform(1.0, 1.6, n)
    d, lam = rng.uniform(0, 100, n), rng.uniform(380, 780, n)
    zero = np.zeros(n)
    general = slab_amplitudes(n_o, n_e, axis, zero, zero, pol, ana, n_in, n_out, model)
    # the orthoscopic tracer's closed form: pupil vectors, then the analyser
    w_o, w_e, kz_o, dkz = normal_incidence_vectors(n_o, n_e, axis, azimuth, pol, n_in, n_out,
                                                   model)
    project = lambda w: np.cos(ana) * w[0] + np.sin(ana) * w[1]
    closed = (np.stack([project(w_o), project(w_e)], -1), kz_o, dkz)
    np.testing.assert_allclose(closed[1], general[1], rtol=1e-14)
    np.testing.assert_allclose(closed[2], general[2], rtol=1e-12, atol=1e-15)
    # the mode amplitudes themselves (where the axis is not along the normal) ...
    np.testing.assert_allclose(closed[0][5:], general[0][5:], atol=1e-12)
    # ... and the transmittance everywhere
    t = [coherent_intensity(paths_through(*x, d, lam)) for x in (closed, general)]
    np.testing.assert_allclose(t[0], t[1], atol=1e-12)


@pytest.mark.parametrize("dtype", [jnp.float64, jnp.float32])
@pytest.mark.parametrize("mounted", [False, True])
def test_conoscopic_closed_form_matches_general_solution(dtype, mounted):
    """The conoscopic tracer's closed-form slab (`oblique_slab_vectors`) equals the general
    2 × 2 mode-matching solution for random oblique waves, including the axis along the
    normal or in the section, the wave along the axis, normal incidence and Δn = 0."""
    rng = np.random.default_rng(31)
    n = 4000
    tilt, azimuth = rng.uniform(0, np.pi, n), rng.uniform(-np.pi, np.pi, n)
    tilt[:100], tilt[100:200] = 0.0, np.pi / 2
    n_o = rng.uniform(1.4, 1.8, n)
    n_e = n_o + rng.uniform(-0.2, 0.2, n)
    n_e[200:300] = n_o[200:300]
    n_in, n_out = rng.uniform(1.0, 1.6, n), rng.uniform(1.0, 1.6, n)
    k_max = 0.95 * np.minimum.reduce([n_in, n_out, n_o, n_e])
    r, beta = k_max * np.sqrt(rng.uniform(0, 1, n)), rng.uniform(-np.pi, np.pi, n)
    kx, ky = r * np.cos(beta), r * np.sin(beta)
    kx[300:400] = ky[300:400] = 0.0  # normal incidence (with tilt 0 for 0:100 as well)
    # K = n_o sin t (cos a, sin a): the forward o wave along the axis for t < 90°, the
    # backward (reflected) one for t > 90°
    kx[400:450] = n_o[400:450] * np.sin(tilt[400:450]) * np.cos(azimuth[400:450])
    ky[400:450] = n_o[400:450] * np.sin(tilt[400:450]) * np.sin(azimuth[400:450])
    k_max[400:450] = np.inf
    keep = kx**2 + ky**2 < (0.95 * np.minimum.reduce([n_in, n_out, n_o, n_e])) ** 2
    pol = rng.uniform(-np.pi, np.pi, n)
    args = [jnp.asarray(v[keep], dtype) for v in (n_o, n_e, tilt, azimuth, kx, ky, pol,
                                                  n_in, n_out)]
    n_o, n_e, tilt, azimuth, kx, ky, pol, n_in, n_out = args
    axis = optic_axis(tilt, azimuth)
    if mounted:
        lam = jnp.full_like(kx, 550.0)
        n_in, pre, post, (num, den) = face_factors(
            tsjax.Mounting(*[tsjax.IsotropicMaterial(n=v) for v in (1.52, 1.54)]),
            lam, kx, ky, n_in, n_out)
        n_out, f = n_in, num / den
        general = slab_vectors(n_o, n_e, axis, kx, ky, pol, n_in, n_out, "fresnel",
                               (pre[0] * f, pre[1] * f), post)
        closed = oblique_slab_vectors(n_o, n_e, tuple(axis[:, i] for i in range(3)), kx, ky,
                                      pol, n_in, n_out, pre, post, (num, den))
    else:
        general = slab_vectors(n_o, n_e, axis, kx, ky, pol, n_in, n_out, "fresnel")
        closed = oblique_slab_vectors(n_o, n_e, tuple(axis[:, i] for i in range(3)), kx, ky,
                                      pol, n_in, n_out)
    tol = 1e-12 if dtype == jnp.float64 else 2e-5
    for i in range(2):
        for j in range(2):
            np.testing.assert_allclose(closed[i][j], general[i][j], atol=tol)
    np.testing.assert_array_equal(closed[2], general[2])
    np.testing.assert_allclose(closed[3], general[3], atol=tol * 1e-2)


def test_conoscopic_closed_form_gradients():
    """Gradients of the closed form equal those of the general solution for oblique waves,
    and at normal incidence the derivative along +x (the frozen plane of incidence)
    matches a central difference."""
    axis = (np.sin(0.7) * np.cos(0.4), np.sin(0.7) * np.sin(0.4), np.cos(0.7))

    def field(fn, kx, ky, n_e=1.65):
        out = fn(1.55, n_e, axis, kx, ky, 0.3, 1.5, 1.6)
        return out[0][0] + 2 * out[1][1] + 3 * out[3]

    closed = lambda kx, ky, n_e=1.65: field(oblique_slab_vectors, kx, ky, n_e)
    general = lambda kx, ky, n_e=1.65: field(
        lambda n_o, n_e, c, kx, ky, pol, n1, n2: slab_vectors(
            *(jnp.asarray(v) for v in (n_o, n_e, c, kx, ky, pol, n1, n2)), "fresnel"),
        kx, ky, n_e)
    grad_closed, grad_general = (jax.jit(jax.grad(f, (0, 1, 2))) for f in (closed, general))
    for k in [(0.31, -0.42), (0.0, 0.5), (-0.7, 0.1)]:
        np.testing.assert_allclose(grad_closed(*k, 1.65), grad_general(*k, 1.65), atol=1e-10)
    h = 1e-6
    fd = (closed(h, 0.0) - closed(-h, 0.0)) / (2 * h)
    np.testing.assert_allclose(jax.grad(closed)(0.0, 0.0), fd, rtol=1e-6)


def test_zero_retardation_is_black_between_crossed_polars():
    """Axis along the wave, or no birefringence: no light between crossed polars."""
    q = tsjax.mineral("quartz")
    for plate in (tsjax.Plate(q, 30.0, 0.0, 17.0),
                  tsjax.Plate(tsjax.UniaxialMaterial(n_o=1.6, n_e=1.6), 30.0, 50.0, 17.0)):
        for model in ("fresnel", "projection"):
            t = tsjax.plane_wave_transmittance(plate, LAMBDAS, model=model)
            np.testing.assert_allclose(t, 0.0, atol=1e-25)
    # A plate of zero thickness: black in the lossless model; with Fresnel faces the o and
    # e waves are transmitted unequally (diattenuation), a faint (t_o − t_e)²/4 leak.
    thin = tsjax.Plate(q, 0.0, 90.0, 45.0)
    np.testing.assert_allclose(tsjax.plane_wave_transmittance(thin, 589.3, model="projection"),
                               0.0, atol=1e-25)
    n_o, n_e = 1.5442, 1.5533
    f = [4 * n / (1 + n) ** 2 for n in (n_o, n_e)]
    np.testing.assert_allclose(tsjax.plane_wave_transmittance(thin, 589.3),
                               (f[0] - f[1]) ** 2 / 4, rtol=2e-3)


def test_half_wave_plate_turns_polarisation_by_two_theta():
    theta = 22.0
    lam = 550.0
    dn = 0.01
    plate = tsjax.Plate(tsjax.UniaxialMaterial(n_o=1.5, n_e=1.5 + dn), lam / (2 * dn) * 1e-3,
                        90.0, theta)
    j = tsjax.jones_matrix(plate, lam, model="projection")
    out = np.asarray(j) @ np.array([1.0, 0.0])
    out = out * np.exp(-1j * np.angle(out[np.argmax(np.abs(out))]))  # drop the common phase
    np.testing.assert_allclose(np.imag(out), 0.0, atol=1e-12)  # still linear
    angle = np.rad2deg(np.arctan2(np.real(out[1]), np.real(out[0])))
    np.testing.assert_allclose(np.linalg.norm(out), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.mod(angle, 180.0), 2 * theta, atol=1e-9)


def test_coherency_matrix_route_matches_amplitudes():
    """Formula 9: CM' = M CM M†, with the polariser's pure state CM = e eᵀ (formula 7)."""
    kx, ky = _random_waves(20, 19)
    for plate, _ in random_plates(4, seed=20):
        j = tsjax.jones_matrix(plate, 480.0, kx, ky)
        b = np.arctan2(ky, kx)
        pol, ana = np.deg2rad(15.0), np.deg2rad(100.0)
        e = np.stack([np.cos(pol - b), np.sin(pol - b)], -1)
        cm = tsjax.coherency_matrix(e)
        out = tsjax.apply_modifier(j, cm)
        out = tsjax.apply_modifier(tsjax.linear_polarizer(ana - b), out)
        t = np.real(np.trace(out, axis1=-2, axis2=-1))
        ref = tsjax.plane_wave_transmittance(plate, 480.0, kx, ky, 15.0, 100.0)
        np.testing.assert_allclose(t, ref, atol=1e-12)


def test_gradients_finite_and_match_finite_differences():
    q = tsjax.UniaxialMaterial(n_o=1.5443, n_e=1.5534)

    def t_of(params, kx=0.0, ky=0.0):
        d, tilt, azim, dn = params
        m = tsjax.UniaxialMaterial(n_o=1.5443, n_e=1.5443 + dn)
        return tsjax.plane_wave_transmittance(tsjax.Plate(m, d, tilt, azim), 550.0, kx, ky,
                                              0.0, 90.0)

    del q
    grad = jax.grad(t_of)
    for params, k in (
        (jnp.array([30.0, 50.0, 30.0, 0.009]), (0.3, -0.2)),
        (jnp.array([30.0, 0.0, 30.0, 0.009]), (0.0, 0.0)),  # axis along the ray
        (jnp.array([30.0, 50.0, 30.0, 0.0]), (0.3, -0.2)),  # no birefringence
        (jnp.array([1e-3, 50.0, 30.0, 0.009]), (0.0, 0.0)),  # nearly zero thickness
    ):
        g = grad(params, *k)
        assert np.all(np.isfinite(g)), (params, g)
        h = 1e-7
        fd = np.array([
            (t_of(params.at[i].add(h), *k) - t_of(params.at[i].add(-h), *k)) / (2 * h)
            for i in range(4)
        ])
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-7)


def test_bad_inputs_raise_clear_errors():
    q = tsjax.mineral("quartz")
    with pytest.raises(ValueError, match="thickness_um"):
        tsjax.Plate(q, -1.0)
    with pytest.raises(ValueError, match="tilt_deg"):
        tsjax.Plate(q, 10.0, float("nan"))
    with pytest.raises(ValueError, match="material"):
        tsjax.Plate("quartz", 10.0)
    plate = tsjax.Plate(q, 10.0, 45.0)
    with pytest.raises(ValueError, match="model"):
        tsjax.plane_wave_transmittance(plate, 500.0, model="jones")
    with pytest.raises(ValueError, match="wavelength_nm"):
        tsjax.plane_wave_transmittance(plate, float("nan"))
    with pytest.raises(ValueError, match="wavelength_nm"):
        tsjax.plane_wave_transmittance(plate, -5.0)
    with pytest.raises(ValueError, match="n_in"):
        tsjax.plane_wave_transmittance(plate, 500.0, n_in=0.5)
    with pytest.raises(ValueError, match="kx, ky"):
        tsjax.plane_wave_transmittance(plate, 500.0, 1.2, 0.0)
    # traced, the same wave gives NaN, through no host callback: the program stays fit for
    # the persistent compilation cache
    traced = jax.jit(lambda kx: tsjax.plane_wave_transmittance(plate, 500.0, kx, 0.0))
    assert np.isnan(traced(1.2)) and np.isfinite(traced(0.5))
    assert "callback" not in traced.lower(0.5).as_text()
