"""Biaxial crystals: the material, the plate's orientation, and the exact plane-wave
physics against the independent 6 × 6 solver in `berreman` and against closed forms."""

import berreman
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import cast

import tsjax
from tsjax.optics._biaxial import biaxial_kz, euler_rotation
from tsjax.rendering._sampler import Rays

LAMBDAS = np.array([400.0, 486.1, 550.0, 589.3, 656.3, 760.0])
_T = eqx.filter_jit(tsjax.plane_wave_transmittance)
_J = eqx.filter_jit(tsjax.jones_matrix)
# float32 against the float64 reference: the transmittance of 30-60 µm plates at up to
# 0.95 n_min (measured worst ~1e-5 over these cases; documented in the README)
F32_ATOL = 1e-4


def _random_biaxial(rng, big=False):
    n = np.sort(rng.uniform(1.45, 1.9, 3))
    spread = rng.uniform(0.002, 0.25 if big else 0.08)
    n = n[0] + (n - n[0]) * spread / max(n[2] - n[0], 1e-9)
    return n


def _random_case(rng):
    n = _random_biaxial(rng)
    angles = rng.uniform(-np.pi, np.pi, 3)
    r = np.asarray(euler_rotation(*angles))
    n_in, n_out = rng.uniform(1.0, 1.6, 2)
    k = rng.uniform(0, 0.95) * min(n_in, n_out, n[0])
    phi = rng.uniform(0, 2 * np.pi)
    return dict(n=n, r=r, d=rng.uniform(1, 60), lam=rng.uniform(400, 700), kx=k * np.cos(phi),
                ky=k * np.sin(phi), pol=rng.uniform(-np.pi, np.pi),
                ana=rng.uniform(-np.pi, np.pi), n_in=n_in, n_out=n_out)


def _plate(c, dtype=None):
    plate = tsjax.Plate(tsjax.BiaxialMaterial(*c["n"]), c["d"], orientation=c["r"])
    return plate if dtype is None else cast(plate, dtype)


@jax.jit
@jax.vmap
def _batched(n, r, d, lam, kx, ky, pol, ana, n_in, n_out):
    plate = tsjax.Plate(tsjax.BiaxialMaterial(n[0], n[1], n[2]), d, orientation=r)
    return tsjax.plane_wave_transmittance(plate, lam, kx, ky, jnp.rad2deg(pol),
                                          jnp.rad2deg(ana), n_in, n_out)


_FIELDS = ("n", "r", "d", "lam", "kx", "ky", "pol", "ana", "n_in", "n_out")


def _tsjax_t(cases, dtype=jnp.float64):
    """tsjax's transmittances of a list of cases, in one compiled call."""
    return np.asarray(_batched(*(jnp.asarray(np.stack([c[f] for c in cases]), dtype)
                                 for f in _FIELDS)))


def _reference_t(cases):
    out = []
    for c in cases:
        eps = c["r"] @ np.diag(c["n"] ** 2) @ c["r"].T
        out.append(berreman.transmittance_eps(eps, c["d"], c["lam"], c["kx"], c["ky"], c["pol"],
                                              c["ana"], c["n_in"], c["n_out"]))
    return np.array(out)


# ------------------------------------------------------------------------------------------
# the material


def test_two_v_against_the_tangent_formula_and_limits():
    rng = np.random.default_rng(0)
    for _ in range(50):
        a, b, g = _random_biaxial(rng, big=True)
        m = tsjax.BiaxialMaterial(a, b, g)
        tan2 = (1 / a**2 - 1 / b**2) / (1 / b**2 - 1 / g**2)
        expected = 2 * np.rad2deg(np.arctan(np.sqrt(tan2)))
        np.testing.assert_allclose(float(m.two_v_deg(589.3)), expected, rtol=1e-12)
        assert m.optic_sign == ("+" if expected < 90 else "-")
        np.testing.assert_allclose(float(m.acute_two_v_deg()), min(expected, 180 - expected),
                                   rtol=1e-12)
    assert float(tsjax.BiaxialMaterial(1.5, 1.5, 1.6).two_v_deg()) == 0.0
    assert float(tsjax.BiaxialMaterial(1.5, 1.6, 1.6).two_v_deg()) == 180.0
    assert tsjax.BiaxialMaterial(1.5, 1.5, 1.6).optic_sign == "+"
    assert tsjax.BiaxialMaterial(1.5, 1.6, 1.6).optic_sign == "-"


def test_two_v_keeps_its_digits_for_tiny_birefringence():
    """A 2V of 1e-4° from indices that differ by 1e-12: the factored form does not lose
    it (cos² V_z written naively would be 1 − 1e-13 and lose 3 digits)."""
    b = 1.6
    a = b - 1e-12
    g = b + 1e-3
    m = tsjax.BiaxialMaterial(a, b, g)
    tan_v = (g / a) * np.sqrt((b - a) * (b + a) / ((g - b) * (g + b)))
    np.testing.assert_allclose(float(m.two_v_deg()), 2 * np.rad2deg(np.arctan(tan_v)),
                               rtol=1e-9)


def test_dispersion_laws_and_the_two_v_dispersion():
    m = tsjax.BiaxialMaterial(n_alpha=tsjax.Cauchy((1.55, 0.004)),
                              n_beta=tsjax.Cauchy((1.58, 0.005)),
                              n_gamma=lambda lam: 1.63 + 0 * lam, name="x", source="test",
                              valid_range_nm=(400.0, 700.0))
    v = m.two_v_deg(np.array([450.0, 650.0]))
    assert v.shape == (2,) and np.all(np.isfinite(v)) and v[0] != v[1]
    assert m.name == "x" and m.source == "test" and m.valid_range_nm == (400.0, 700.0)


def test_unordered_indices_raise_naming_the_argument():
    with pytest.raises(ValueError, match="n_beta must be >= n_alpha"):
        tsjax.BiaxialMaterial(1.6, 1.5, 1.7)
    with pytest.raises(ValueError, match="n_gamma must be >= n_beta"):
        tsjax.BiaxialMaterial(1.5, 1.7, 1.6)
    with pytest.raises(ValueError, match="n_gamma"):
        tsjax.BiaxialMaterial(1.5, 1.5, 0.5)
    with pytest.raises(ValueError, match="n_alpha must be finite"):
        tsjax.BiaxialMaterial(float("nan"), 1.5, 1.6)


# ------------------------------------------------------------------------------------------
# the plate's orientation


def test_orientation_validation():
    m = tsjax.BiaxialMaterial(1.5, 1.55, 1.6)
    tsjax.Plate(m, 30.0)  # the identity
    tsjax.Plate(m, 30.0, orientation=np.asarray(euler_rotation(0.1, 0.2, 0.3)))
    with pytest.raises(ValueError, match="orientation must be a 3 × 3"):
        tsjax.Plate(m, 30.0, orientation=np.eye(2))
    with pytest.raises(ValueError, match="orientation must be orthonormal"):
        tsjax.Plate(m, 30.0, orientation=np.diag([1.0, 1.0, 1.1]))
    with pytest.raises(ValueError, match="orientation must be a proper rotation"):
        tsjax.Plate(m, 30.0, orientation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="orientation must be finite"):
        tsjax.Plate(m, 30.0, orientation=np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match="tilt_deg: a biaxial plate is oriented"):
        tsjax.Plate(m, 30.0, tilt_deg=10.0)
    with pytest.raises(ValueError, match="orientation is for a BiaxialMaterial"):
        tsjax.Plate(tsjax.mineral("quartz"), 30.0, orientation=np.eye(3))
    with pytest.raises(ValueError, match="rotation: a uniaxial plate"):
        tsjax.Plate(tsjax.mineral("quartz"), 30.0).rotation()
    with pytest.raises(ValueError, match="axis: a biaxial plate"):
        tsjax.Plate(m, 30.0).axis()


def test_stage_turns_the_indicatrix_about_z():
    r = np.asarray(euler_rotation(0.4, 0.9, -0.3))
    plate = tsjax.Plate(tsjax.BiaxialMaterial(1.5, 1.55, 1.6), 30.0, orientation=r)
    t = np.deg2rad(30.0)
    rz = np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])
    np.testing.assert_allclose(plate.rotation(30.0), rz @ r, atol=1e-15)


# ------------------------------------------------------------------------------------------
# plane waves against the independent solver


def test_matches_the_6x6_reference_in_float64():
    rng = np.random.default_rng(1)
    cases = [_random_case(rng) for _ in range(200)]
    worst = np.max(np.abs(_tsjax_t(cases) - _reference_t(cases)))
    assert worst < 1e-10, worst


def test_matches_the_6x6_reference_for_strong_birefringence():
    rng = np.random.default_rng(2)
    cases = []
    for _ in range(100):
        c = _random_case(rng)
        c["n"] = _random_biaxial(rng, big=True)
        k = np.hypot(c["kx"], c["ky"])
        scale = min(1.0, 0.97 * min(c["n_in"], c["n_out"], c["n"][0]) / max(k, 1e-300))
        c["kx"], c["ky"] = c["kx"] * scale, c["ky"] * scale
        cases.append(c)
    assert np.max(np.abs(_tsjax_t(cases) - _reference_t(cases))) < 1e-10


def test_float32_matches_the_reference():
    rng = np.random.default_rng(3)
    cases = [_random_case(rng) for _ in range(200)]
    t32 = _tsjax_t(cases, jnp.float32)
    assert t32.dtype == np.float32
    err = np.max(np.abs(t32 - _reference_t(cases)))
    assert err < F32_ATOL, err


def test_float32_is_float32():
    c = _random_case(np.random.default_rng(4))
    f = lambda v: jnp.asarray(v, jnp.float32)
    t = tsjax.plane_wave_transmittance(_plate(c, jnp.float32), f(550.0), f(0.1), f(0.2))
    assert t.dtype == jnp.float32
    # the default orientation adapts to float32 inputs
    plate = cast(tsjax.Plate(tsjax.BiaxialMaterial(1.5, 1.55, 1.6), 30.0), jnp.float32)
    assert tsjax.plane_wave_transmittance(plate, f(550.0), f(0.1)).dtype == jnp.float32


def test_phase_difference_keeps_float32_accuracy_for_thick_plates():
    """kz_slow − kz_fast in float32 against float64: its error is ~ε·(n_γ² − n_α²), not
    ~ε·n (the difference of the two computed roots): a 1 mm plate's retardation phase
    stays within ~5e-4 rad at 550 nm."""
    rng = np.random.default_rng(5)
    cases = [_random_case(rng) for _ in range(100)]
    args = [np.array([c["n"][i] for c in cases]) for i in range(3)] + [
        np.stack([c[f] for c in cases]) for f in ("r", "kx", "ky")]
    f = jax.jit(biaxial_kz)
    args = [np.asarray(a, np.float32) for a in args]  # the reference sees the same inputs
    _, d64, _ = f(*(jnp.asarray(a, jnp.float64) for a in args))
    _, d32, _ = f(*(jnp.asarray(a) for a in args))
    err = np.abs(np.asarray(d32, np.float64) - np.asarray(d64))
    spread = np.asarray(args[2], np.float64) ** 2 - np.asarray(args[0], np.float64) ** 2
    assert np.all(err <= 4 * np.finfo(np.float32).eps * spread), np.max(err / spread)
    assert np.max(2 * np.pi * 1000e3 / 550.0 * err) < 5e-4


# ------------------------------------------------------------------------------------------
# the uniaxial limit


def _uniaxial_as_biaxial(n_o, n_e, tilt_deg, azimuth_deg):
    """The same crystal as a BiaxialMaterial: positive with Z along the optic axis,
    negative with X along it."""
    t, a = np.deg2rad(tilt_deg), np.deg2rad(azimuth_deg)
    c = np.array([np.sin(t) * np.cos(a), np.sin(t) * np.sin(a), np.cos(t)])
    u = np.cross(c, [0.3, -0.5, 0.8])
    u /= np.linalg.norm(u)
    w = np.cross(c, u)
    if n_e >= n_o:
        return tsjax.BiaxialMaterial(n_o, n_o, n_e), np.stack([u, w, c], axis=1)
    return tsjax.BiaxialMaterial(n_e, n_o, n_o), np.stack([c, u, w], axis=1)


@pytest.mark.parametrize("model", ["fresnel", "projection"])
def test_uniaxial_limit_is_todays_result(model):
    """n_α = n_β (positive, axis Z) and n_β = n_γ (negative, axis X) give today's uniaxial
    transmittances and Jones matrices to 1e-12. The lossless projection model projects on
    the fast wave's vibration direction, which is the o wave's only for a positive
    crystal: for a negative one it agrees along the normal only (and differs by
    O(Δn K²) off it)."""
    rng = np.random.default_rng(6)
    a = lambda v: jnp.asarray(v, jnp.float64)
    for sign in (1, -1):
        for _ in range(15):
            n_o = rng.uniform(1.45, 1.8)
            n_e = n_o + sign * rng.uniform(0.001, 0.2)
            tilt, az = rng.uniform(0, 180), rng.uniform(-180, 180)
            d = rng.uniform(1, 60)
            m, r = _uniaxial_as_biaxial(n_o, n_e, tilt, az)
            assert np.linalg.det(r) > 0
            uni = tsjax.Plate(tsjax.UniaxialMaterial(a(n_o), a(n_e)), a(d), a(tilt), a(az))
            bi = tsjax.Plate(m, a(d), orientation=r)
            oblique = model == "fresnel" or sign > 0
            k = rng.uniform(0, 0.9) * min(n_o, n_e, 1.3) if oblique else 0.0
            phi = rng.uniform(0, 2 * np.pi)
            kw = dict(kx=a(k * np.cos(phi)), ky=a(k * np.sin(phi)), n_in=a(1.3),
                      n_out=a(1.5), model=model)
            pa = dict(polarizer_deg=a(rng.uniform(0, 180)), analyzer_deg=a(rng.uniform(0, 180)))
            np.testing.assert_allclose(_T(bi, a(LAMBDAS), **kw, **pa),
                                       _T(uni, a(LAMBDAS), **kw, **pa), atol=1e-12)
            # the Jones matrices agree as power transmittances of every input
            jb, ju = (_J(p, a(550.0), **kw) for p in (bi, uni))
            np.testing.assert_allclose(np.abs(jb) ** 2, np.abs(ju) ** 2, atol=1e-12)


# ------------------------------------------------------------------------------------------
# the optic axes


def _optic_axes(n, r):
    """The two optic axes in the specimen frame: ±V_z from Z in the X–Z plane."""
    v = np.deg2rad(float(tsjax.BiaxialMaterial(*n).two_v_deg())) / 2
    return [r @ np.array([s * np.sin(v), 0.0, np.cos(v)]) for s in (1, -1)]


def test_the_two_kz_meet_along_the_optic_axes():
    """Along an optic axis the wave normal's index is n_β for both waves: the wave vector
    n_β ô has K = n_β (ô_x, ô_y), and there the two forward kz are equal (= n_β ô_z);
    a little away they part linearly (a conical point), as the reference's do."""
    rng = np.random.default_rng(7)
    found = 0
    while found < 20:
        n = _random_biaxial(rng)
        r = np.asarray(euler_rotation(*rng.uniform(-np.pi, np.pi, 3)))
        for o in _optic_axes(n, r):
            o = o if o[2] > 0 else -o
            kx, ky = n[1] * o[0], n[1] * o[1]
            if np.hypot(kx, ky) > 0.95 * n[0]:
                continue
            found += 1
            kz0, dkz, _ = biaxial_kz(*map(jnp.asarray, (*n, r, kx, ky)))
            assert abs(float(dkz)) < 1e-12
            np.testing.assert_allclose(float(kz0), n[1] * o[2], atol=1e-12)
            ref = berreman.crystal_kz(r @ np.diag(n**2) @ r.T, kx, ky)
            assert ref[1] - ref[0] < 1e-6  # the eigensolver's own limit at a double root
            for h in (1e-6, 1e-4):
                _, d_off, _ = biaxial_kz(*map(jnp.asarray, (*n, r, kx + h, ky)))
                ref = berreman.crystal_kz(r @ np.diag(n**2) @ r.T, kx + h, ky)
                np.testing.assert_allclose(float(d_off), ref[1] - ref[0], rtol=1e-4,
                                           atol=1e-12)
                assert float(d_off) > 0


def test_gradients_are_finite_along_an_optic_axis():
    """Exactly on the axis, and next to it, the gradients with respect to the indices,
    the orientation's Euler angles and kx are finite, in float64 and float32; off the
    axis they match central differences."""
    n = np.array([1.56, 1.59, 1.60])
    angles = np.array([0.3, 0.5, -0.2])
    r = np.asarray(euler_rotation(*angles))
    o = _optic_axes(n, r)[1]
    o = o if o[2] > 0 else -o
    k_axis = n[1] * o[:2]

    def t(params, kx, ky):
        a, b, g, p1, th, p2 = params
        plate = tsjax.Plate(tsjax.BiaxialMaterial(a, b, g), 30.0,
                            orientation=euler_rotation(p1, th, p2))
        return tsjax.plane_wave_transmittance(plate, 550.0, kx, ky, 10.0, 80.0, 1.52, 1.54)

    value_and_grad = jax.jit(jax.value_and_grad(t, argnums=(0, 1)))
    for dtype in (jnp.float64, jnp.float32):
        params = jnp.asarray(np.concatenate([n, angles]), dtype)
        for offset in (0.0, 1e-9, 1e-5):
            kx, ky = (jnp.asarray(v, dtype) for v in (k_axis[0] + offset, k_axis[1]))
            value, (g_p, g_k) = value_and_grad(params, kx, ky)
            assert np.isfinite(value) and np.all(np.isfinite(g_p)) and np.isfinite(g_k), (
                dtype, offset)
    # off the axis: central differences (float64)
    params = np.concatenate([n, angles])
    kx, ky = k_axis[0] + 0.02, k_axis[1] - 0.01
    _, (g_p, g_k) = value_and_grad(jnp.asarray(params), jnp.asarray(kx), jnp.asarray(ky))
    h = 1e-6
    steps = np.concatenate([np.eye(7), -np.eye(7)]) * h
    # the values from the same compiled program (a second program of this graph would
    # cost ~10 s of compilation)
    vals = np.array([value_and_grad(jnp.asarray(params + s[:6]), jnp.asarray(kx + s[6]),
                                    jnp.asarray(ky))[0] for s in steps])
    fd = (vals[:7] - vals[7:]) / (2 * h)
    np.testing.assert_allclose(np.append(g_p, g_k), fd, rtol=1e-5, atol=1e-7)


def test_along_the_optic_axis_the_plate_is_isotropic():
    """Looking along an optic axis (K on it), crossed polars are dark at every
    polariser angle (up to the Fresnel faces' small p/s difference: zero with the
    lossless projection)."""
    n = np.array([1.55, 1.58, 1.60])
    r = np.asarray(euler_rotation(0.2, 0.6, 0.9))
    o = _optic_axes(n, r)[0]
    o = o if o[2] > 0 else -o
    kx, ky = n[1] * o[0], n[1] * o[1]
    plate = tsjax.Plate(tsjax.BiaxialMaterial(*n), 200.0, orientation=r)
    pol = np.linspace(0, 180, 7)
    t = tsjax.plane_wave_transmittance(plate, 550.0, kx, ky, pol, pol + 90, model="projection")
    assert np.max(np.abs(t)) < 1e-15


# ------------------------------------------------------------------------------------------
# closed forms


@pytest.mark.parametrize("normal", ["X", "Y", "Z"])
def test_normal_incidence_closed_form(normal):
    """Crossed polars along the normal: T = sin²2ψ sin²(πΓ/λ), Γ = d (n₂ − n₁) from the
    indicatrix section normal to the plate: Z normal (n_α, n_β), Y (n_α, n_γ), X (n_β,
    n_γ); ψ the azimuth of a vibration direction."""
    rng = np.random.default_rng(8)
    for _ in range(10):
        a, b, g = _random_biaxial(rng, big=True)
        psi = rng.uniform(-np.pi, np.pi)
        d = rng.uniform(1, 60)
        cp, sp = np.cos(psi), np.sin(psi)
        u, w = np.array([cp, sp, 0.0]), np.array([-sp, cp, 0.0])
        zn = np.array([0.0, 0.0, 1.0])
        r, pair = {"Z": (np.stack([u, w, zn], 1), (a, b)),
                   "Y": (np.stack([u, -zn, w], 1), (a, g)),
                   "X": (np.stack([zn, u, w], 1), (b, g))}[normal]
        plate = tsjax.Plate(tsjax.BiaxialMaterial(a, b, g), d, orientation=r)
        t = tsjax.plane_wave_transmittance(plate, LAMBDAS, model="projection")
        gamma = d * 1e3 * (pair[1] - pair[0])
        np.testing.assert_allclose(t, np.sin(2 * psi) ** 2 * np.sin(np.pi * gamma / LAMBDAS) ** 2,
                                   atol=1e-12)


@pytest.mark.parametrize("model", ["fresnel", "projection"])
def test_parallel_plus_crossed_is_the_total_transmitted(model):
    """No absorption: with the analyser at θ and at θ + 90° the two transmittances add to
    the power the plate transmits (1 for the lossless projection; the Jones matrix's
    |J e|² with the Fresnel faces), whatever θ."""
    rng = np.random.default_rng(9)
    a = lambda v: jnp.asarray(v, jnp.float64)
    for _ in range(20):
        c = _random_case(rng)
        plate = _plate(c)
        kw = dict(kx=a(c["kx"]), ky=a(c["ky"]), n_in=a(c["n_in"]), n_out=a(c["n_out"]),
                  model=model)
        pol = a(np.rad2deg(c["pol"]))
        theta = np.array([0.0, 17.0, 45.0, 101.0])
        total = (_T(plate, a(c["lam"]), polarizer_deg=pol, analyzer_deg=a(theta), **kw)
                 + _T(plate, a(c["lam"]), polarizer_deg=pol, analyzer_deg=a(theta + 90), **kw))
        j = _J(plate, a(c["lam"]), **kw)
        beta = np.arctan2(c["ky"], c["kx"]) if np.hypot(c["kx"], c["ky"]) > 0 else 0.0
        e = np.array([np.cos(c["pol"] - beta), np.sin(c["pol"] - beta)])
        expected = np.sum(np.abs(np.asarray(j) @ e) ** 2)
        np.testing.assert_allclose(total, expected, atol=1e-12)
        if model == "projection":
            np.testing.assert_allclose(total, 1.0, atol=1e-12)
        else:
            assert np.all(total <= 1 + 1e-12)


# ------------------------------------------------------------------------------------------
# the microscope


def _acute_bisectrix_negative():
    """A muscovite-like crystal with X normal to the section, Z along x (the optic axes in
    the x–z plane)."""
    mica = tsjax.BiaxialMaterial(1.560, 1.594, 1.599)
    return mica, np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


@pytest.mark.parametrize("mode", ["orthoscopic", "conoscopic"])
def test_microscope_uniaxial_limit_with_mounting_stage_and_accessory(mode):
    """The whole microscope — mounted section, stage turned, gypsum plate — gives today's
    uniaxial result for a uniaxial crystal written as biaxial (both signs), to 1e-12."""
    rng = np.random.default_rng(10)
    lam = jnp.asarray(rng.uniform(400, 700, 16))
    k = rng.uniform(0, 0.8, 16)
    phi = rng.uniform(0, 2 * np.pi, 16)
    kx, ky = jnp.asarray(k * np.cos(phi)), jnp.asarray(k * np.sin(phi))
    f = eqx.filter_jit(tsjax.wave_transmittance)
    for n_o, n_e in ((1.544, 1.553), (1.658, 1.486)):
        tilt, az = rng.uniform(0, 180), rng.uniform(-180, 180)
        m, r = _uniaxial_as_biaxial(n_o, n_e, tilt, az)
        scopes = [tsjax.Microscope(p, mode=mode, stage_deg=33.0, polarizer_deg=5.0,
                                   analyzer_deg=97.0, accessory="gypsum", na=0.85)
                  for p in (tsjax.Plate(tsjax.UniaxialMaterial(n_o, n_e), 30.0, tilt, az),
                            tsjax.Plate(m, 30.0, orientation=r))]
        t_uni, t_bi = (f(s, lam, kx, ky) for s in scopes)
        np.testing.assert_allclose(t_bi, t_uni, atol=1e-12)


def test_microscope_bare_plate_is_the_plane_wave_transmittance_with_the_stage_turned():
    r = np.asarray(euler_rotation(0.4, 0.7, 0.3))
    plate = tsjax.Plate(tsjax.BiaxialMaterial(1.55, 1.58, 1.60), 30.0, orientation=r)
    turned = tsjax.Plate(plate.material, 30.0, orientation=np.asarray(plate.rotation(20.0)))
    lam = jnp.asarray([450.0, 550.0, 650.0])
    kx, ky = jnp.asarray([0.1, 0.0, -0.3]), jnp.asarray([0.2, 0.0, 0.05])
    for mode in ("orthoscopic", "conoscopic"):
        scope = tsjax.Microscope(plate, mode=mode, mounting=None, stage_deg=20.0, n_in=1.3,
                                 n_out=1.4)
        k = (kx, ky) if mode == "conoscopic" else (0.0, 0.0)
        np.testing.assert_allclose(
            tsjax.wave_transmittance(scope, lam, kx, ky),
            tsjax.plane_wave_transmittance(turned, lam, *k, 0.0, 90.0, 1.3, 1.4), atol=1e-13)


def test_orthoscopic_render_is_the_normal_incidence_closed_form():
    """A Z-normal section between crossed polars, rendered (float32): T = sin²2ψ
    sin²(π d (n_β − n_α)/λ) at every pixel, the stage adding to ψ."""
    a, b, g, d, psi = 1.55, 1.57, 1.60, 20.0, 10.0
    t = np.deg2rad(psi)
    r = np.array([[np.cos(t), -np.sin(t), 0.0], [np.sin(t), np.cos(t), 0.0], [0.0, 0.0, 1.0]])
    plate = tsjax.Plate(tsjax.BiaxialMaterial(a, b, g), d, orientation=r)
    lines = [450.0, 550.0, 650.0]
    img = tsjax.render(tsjax.Microscope(plate, stage_deg=15.0, model="projection",
                                        mounting=None), shape=(2, 3), sampler="quadrature",
                       wavelengths_nm=lines)
    expected = np.sin(2 * np.deg2rad(psi + 15.0)) ** 2 * np.sin(
        np.pi * d * 1e3 * (b - a) / np.array(lines)) ** 2
    np.testing.assert_allclose(img.spectrum, np.broadcast_to(expected, (2, 3, 3)), atol=2e-5)


def test_melatopes_sit_at_mallards_sin_e():
    """The acute-bisectrix figure at stage 45°: along the axial plane's trace (the image's
    u = v diagonal) the white-light intensity vanishes at the melatopes, at
    sin E = n_β sin V (E in air; K = sin E, u = K / NA); and there the two waves' phase
    difference through the tracer is zero."""
    mica, r = _acute_bisectrix_negative()
    v = np.deg2rad(180.0 - float(mica.two_v_deg(589.3))) / 2
    plate = tsjax.Plate(mica, 30.0, orientation=r)
    na, n = 0.85, 101
    scope = tsjax.Microscope(plate, mode="conoscopic", na=na, stage_deg=45.0, mounting=None)
    img = tsjax.render(scope, shape=(n, n), sampler="quadrature", wavelength_bins=10)
    white = np.asarray(img.spectrum).sum(-1)
    rows = np.arange(n)
    diagonal = white[rows, n - 1 - rows]  # pixel centres with u = v
    u = (2 * (n - 1 - rows) + 1 - n) / n
    rho = np.sqrt(2) * u * na  # |K| along the diagonal, signed
    for side in (1, -1):
        i = np.argmin(np.where((side * rho > 0.2) & (np.abs(rho) < 0.95 * na), diagonal, np.inf))
        y0, y1, y2 = diagonal[i - 1:i + 2]
        step = rho[i + 1] - rho[i]
        found = rho[i] + step * 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
        expected = side * float(mica.n_beta(589.3)) * np.sin(v)
        assert abs(found - expected) < 0.25 * abs(step), (found, expected, step)
    # the tracer's two waves are degenerate exactly there (float64)
    k = float(mica.n_beta(550.0)) * np.sin(v) / np.sqrt(2)
    lam = jnp.asarray([550.0, 550.0])
    kx = ky = jnp.asarray([k, k + 0.01])
    paths = scope.tracer().paths(jnp.zeros(2), jnp.zeros(2), kx, ky,
                                 Rays(*(jnp.zeros(2),) * 6, lam),
                                 jnp.ones(2, bool))
    assert abs(float(paths.phase[0, 1])) < 1e-12 < abs(float(paths.phase[1, 1]))


def test_conoscopic_kernel_matches_the_general_solution():
    """The closed-form ray kernel against the general 2 × 2 mode matching, with and
    without a mounting's faces, float64 and float32."""
    from tsjax.optics._biaxial_oblique import biaxial_oblique_vectors
    from tsjax.optics._biaxial_slab import biaxial_slab_vectors as general
    from tsjax.scene._mounting import face_factors, standard_mounting

    rng = np.random.default_rng(11)
    n_rays = 300
    n = np.sort(rng.uniform(1.45, 1.9, (n_rays, 3)), axis=1)
    r = euler_rotation(*(jnp.asarray(rng.uniform(-np.pi, np.pi, n_rays)) for _ in range(3)))
    k = rng.uniform(0, 0.95, n_rays) * np.minimum(n[:, 0], 1.45)
    phi = rng.uniform(0, 2 * np.pi, n_rays)
    kx, ky = jnp.asarray(k * np.cos(phi)), jnp.asarray(k * np.sin(phi))
    pol = jnp.asarray(rng.uniform(0, 3, n_rays))
    idx = [jnp.asarray(n[:, i]) for i in range(3)]
    lam = jnp.asarray(rng.uniform(400, 700, n_rays))
    n_in, n_out = jnp.full(n_rays, 1.5), jnp.full(n_rays, 1.52)
    fast = jax.jit(biaxial_oblique_vectors)
    # the reference jitted too: run eagerly, its ~250 operations compiled one by one (20 s)
    biaxial_slab_vectors = jax.jit(general, static_argnums=9)
    for dtype, tol in ((jnp.float64, 1e-12), (jnp.float32, 2e-5)):
        c = lambda v, dtype=dtype: jnp.asarray(v, dtype)
        args = [c(v) for v in idx] + [c(r), c(kx), c(ky), c(pol)]
        ref = biaxial_slab_vectors(*args, c(n_in), c(n_out), "fresnel")
        got = fast(*args, c(n_in), c(n_out))
        if dtype == jnp.float64:  # the reference's own float64 solution serves float32
            ref64 = ref
        for i in range(2):
            for j in range(2):
                np.testing.assert_allclose(got[i][j], ref64[i][j], atol=tol)
        np.testing.assert_allclose(got[3], ref64[3], atol=tol * 1e-1 + 1e-12)
    # a mounting's faces: the same factors as the general path applies
    mounting = standard_mounting()
    n_side, pre, post, factor = face_factors(mounting, lam, kx, ky, jnp.asarray(1.0),
                                             jnp.asarray(1.0))
    args = idx + [r, kx, ky, pol]
    ref = biaxial_slab_vectors(*args, n_side, n_side, "fresnel", pre, post, factor)
    got = fast(*args, n_side, n_side, pre, post, factor)
    for i in range(2):
        for j in range(2):
            np.testing.assert_allclose(got[i][j], ref[i][j], atol=1e-12)


# ------------------------------------------------------------------------------------------
# the data


def test_biaxial_data_entries():
    """Each entry has a source and range, ordered indices, the handbook's sign, and a 2V
    from its indices within 10° of the handbook's."""
    from tsjax.data import BIAXIAL_MINERALS

    assert {"muscovite", "gypsum", "olivine_fo90"} <= set(BIAXIAL_MINERALS)
    for name, e in BIAXIAL_MINERALS.items():
        m = tsjax.biaxial_mineral(name.upper())
        assert m.source == e.source and e.source.strip() and m.valid_range_nm == e.valid_range_nm
        assert e.n_alpha <= e.n_beta <= e.n_gamma
        assert m.optic_sign == e.sign, name
        lo, hi = e.two_v_handbook_deg
        acute = float(m.acute_two_v_deg())
        assert lo - 10 <= acute <= hi + 10, (name, acute)
    with pytest.raises(ValueError, match="unknown biaxial mineral"):
        tsjax.biaxial_mineral("unobtainium")
