"""The physics model against its closed forms: the measured agreement, float64 and float32.

    python examples/validation.py [--only NAME ...] [--markdown]

Each row evaluates one closed form, limit or independent reference that a test in
``tests/`` asserts, with the same kind of scene, and prints the worst disagreement it
measures — in float64 (x64 on) and in float32 (every input cast, the default user path).
The numbers quoted in ``docs/physics.md`` come from this script. It takes about three
minutes on 2 cores (2.5 here; compiling ~40 small programs dominates).

Errors are absolute transmittances (power out / power in) unless a row says otherwise.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

import colour  # noqa: E402
import equinox as eqx  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import tsjax  # noqa: E402
from tsjax.colour._cie import bin_edges  # noqa: E402
from tsjax.optics._faces import ModeSet, reflection, transmission  # noqa: E402
from tsjax.optics._modes import (  # noqa: E402
    isotropic_kz,
    isotropic_modes,
    optic_axis,
    poynting_z,
    uniaxial_kz,
    uniaxial_modes,
)
from tsjax.optics._oblique import oblique_slab_vectors  # noqa: E402
from tsjax.optics._slab import slab_vectors  # noqa: E402
from tsjax.scene._mounting import face_factors  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from berreman import transmittance as maxwell_6x6  # noqa: E402  (shares no code with tsjax)

warnings.filterwarnings("ignore", category=tsjax.ValidRangeWarning)

F32, F64 = jnp.float32, jnp.float64
LAMBDAS = np.array([400.0, 486.1, 550.0, 589.3, 656.3, 760.0])
QUARTZ, CALCITE = tsjax.mineral("quartz"), tsjax.mineral("calcite")
CHECKS = []


def check(name, test, unit="|ΔT|", asserted=""):
    """Register ``fn(dtype) -> float`` (None where a dtype does not apply)."""

    def register(fn):
        CHECKS.append(dict(name=name, test=test, unit=unit, asserted=asserted, fn=fn,
                           key=fn.__name__))
        return fn

    return register


def cast(tree, dtype):
    return jax.tree.map(lambda x: x.astype(dtype) if eqx.is_inexact_array(x) else x, tree)


def arr(x, dtype):
    return jnp.asarray(np.asarray(x, float), dtype)


def worst(a, b):
    return float(np.max(np.abs(np.asarray(a, float) - np.asarray(b, float))))


def expect_dtype(x, dtype):
    assert jnp.asarray(x).dtype == dtype, (jnp.asarray(x).dtype, dtype)
    return x


def random_plates(n, seed, max_thickness_um=60.0):
    """As tests/helpers.py: constant indices n_o ∈ [1.45, 1.9], |Δn| ≤ 0.2, any axis."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        n_o = rng.uniform(1.45, 1.9)
        p = dict(n_o=n_o, n_e=n_o + rng.uniform(-0.2, 0.2),
                 d=rng.uniform(0.5, max_thickness_um), tilt=rng.uniform(0, 180),
                 azim=rng.uniform(-180, 180))
        out.append(p)
    return out


def plate_of(p, dtype):
    m = tsjax.UniaxialMaterial(n_o=arr(p["n_o"], dtype), n_e=arr(p["n_e"], dtype))
    return tsjax.Plate(m, arr(p["d"], dtype), arr(p["tilt"], dtype), arr(p["azim"], dtype))


def e_index(n_o, n_e, tilt_rad):
    """n_e(t): the e index of the wave along the normal, axis tilted by t."""
    return n_o * n_e / np.sqrt((n_o * np.sin(tilt_rad)) ** 2 + (n_e * np.cos(tilt_rad)) ** 2)


def random_waves(n, seed, k_max=0.9):
    rng = np.random.default_rng(seed)
    k, b = k_max * np.sqrt(rng.uniform(0, 1, n)), rng.uniform(-np.pi, np.pi, n)
    return k * np.cos(b), k * np.sin(b)


# ------------------------------------------------------------------------------------------
# Normal incidence


@check("crossed polars, normal incidence: T = sin²2ψ · sin²(πΓ/λ), Γ = d(n_e(t) − n_o)",
       "test_plane_wave.py::test_normal_incidence_crossed_closed_form", asserted="1e-12")
def normal_incidence(dtype):
    err = 0.0
    for p in random_plates(20, seed=1):
        t = plate_t = tsjax.plane_wave_transmittance(plate_of(p, dtype), arr(LAMBDAS, dtype),
                                                     model="projection")
        expect_dtype(t, dtype)
        gamma = (e_index(p["n_o"], p["n_e"], np.deg2rad(p["tilt"])) - p["n_o"]) * p["d"] * 1e3
        ref = np.sin(2 * np.deg2rad(p["azim"])) ** 2 * np.sin(np.pi * gamma / LAMBDAS) ** 2
        err = max(err, worst(plate_t, ref))
    return err


@check("any polars: T = cos²(A−P) − sin2(ψ−P) sin2(ψ−A) sin²(δ/2)",
       "test_plane_wave.py::test_normal_incidence_general_polars", asserted="1e-12")
def general_polars(dtype):
    err = 0.0
    for pol, ana in ((0.0, 90.0), (0.0, 0.0), (20.0, 65.0), (-35.0, 110.0)):
        for p in random_plates(10, seed=2):
            t = tsjax.plane_wave_transmittance(plate_of(p, dtype), arr(LAMBDAS, dtype),
                                               polarizer_deg=arr(pol, dtype),
                                               analyzer_deg=arr(ana, dtype),
                                               model="projection")
            delta = 2 * np.pi * (e_index(p["n_o"], p["n_e"], np.deg2rad(p["tilt"]))
                                 - p["n_o"]) * p["d"] * 1e3 / LAMBDAS
            psi, pp, aa = np.deg2rad([p["azim"], pol, ana])
            ref = np.cos(aa - pp) ** 2 - np.sin(2 * (psi - pp)) * np.sin(2 * (psi - aa)) * \
                np.sin(delta / 2) ** 2
            err = max(err, worst(expect_dtype(t, dtype), ref))
    return err


@check("Fresnel faces at normal incidence: each mode t = 2n₁/(n₁+Y)·2Y/(Y+n₂), Y = n_o, n_e(t)",
       "test_plane_wave.py::test_normal_incidence_fresnel_closed_form", asserted="1e-12")
def normal_fresnel(dtype):
    n_in, n_out, err = 1.0, 1.52, 0.0
    for p in random_plates(10, seed=3):
        t = tsjax.plane_wave_transmittance(plate_of(p, dtype), arr(LAMBDAS, dtype),
                                           polarizer_deg=arr(10.0, dtype),
                                           analyzer_deg=arr(80.0, dtype),
                                           n_in=arr(n_in, dtype), n_out=arr(n_out, dtype))
        n_et = e_index(p["n_o"], p["n_e"], np.deg2rad(p["tilt"]))
        a = np.deg2rad(p["azim"])
        ve, vo = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
        pol = np.array([np.cos(np.deg2rad(10.0)), np.sin(np.deg2rad(10.0))])
        ana = np.array([np.cos(np.deg2rad(80.0)), np.sin(np.deg2rad(80.0))])
        amp = 0
        for v, n in ((vo, p["n_o"]), (ve, n_et)):
            tt = 2 * n_in / (n_in + n) * 2 * n / (n + n_out)
            amp = amp + (ana @ v) * (v @ pol) * tt * np.exp(2j * np.pi * n * p["d"] * 1e3
                                                            / LAMBDAS)
        err = max(err, worst(expect_dtype(t, dtype), n_out / n_in * np.abs(amp) ** 2))
    return err


@check("n_o = n_e: the textbook Fresnel t_s, t_p of a slab, and the crossed-polar leak",
       "test_plane_wave.py::test_isotropic_limit_is_textbook_fresnel", unit="rel.",
       asserted="1e-12 rel.")
def isotropic_limit(dtype):
    n1, n2, n3 = 1.0, 1.6, 1.33
    plate = tsjax.Plate(tsjax.UniaxialMaterial(n_o=arr(n2, dtype), n_e=arr(n2, dtype)),
                        arr(12.0, dtype), arr(37.0, dtype), arr(12.0, dtype))
    err = 0.0
    for theta in np.deg2rad([0.0, 20.0, 45.0, 70.0]):
        for beta in np.deg2rad([0.0, 30.0, 135.0]):
            k = n1 * np.sin(theta)
            c1, c2, c3 = np.cos(theta), np.sqrt(1 - (k / n2) ** 2), np.sqrt(1 - (k / n3) ** 2)
            ts = (2 * n1 * c1 / (n1 * c1 + n2 * c2)) * (2 * n2 * c2 / (n2 * c2 + n3 * c3))
            tp = (2 * n1 * c1 / (n2 * c1 + n1 * c2)) * (2 * n2 * c2 / (n3 * c2 + n2 * c3))
            ratio = n3 * c3 / (n1 * c1)
            for pol, ref in ((np.rad2deg(beta) + 90, ratio * ts**2),
                             (np.rad2deg(beta), ratio * tp**2)):
                t = tsjax.plane_wave_transmittance(
                    plate, arr(550.0, dtype), arr(k * np.cos(beta), dtype),
                    arr(k * np.sin(beta), dtype), arr(pol, dtype), arr(pol, dtype),
                    arr(n1, dtype), arr(n3, dtype))
                err = max(err, abs(float(expect_dtype(t, dtype)) / ref - 1))
    return err


# ------------------------------------------------------------------------------------------
# The modes and the exact k_z


@check("e wave on the index ellipsoid: k·ε·k = n_o² n_e² (any K up to 1.3, any axis)",
       "test_plane_wave.py::test_e_wave_satisfies_index_ellipsoid", unit="rel.",
       asserted="1e-12 rel.")
def index_ellipsoid(dtype):
    rng = np.random.default_rng(4)
    n = 500
    n_o, n_e = rng.uniform(1.4, 2.0, n), rng.uniform(1.4, 2.0, n)
    axis = np.asarray(optic_axis(rng.uniform(0, np.pi, n), rng.uniform(-np.pi, np.pi, n)))
    kx, ky = random_waves(n, 5, k_max=1.3)
    kz_o, dkz, kz_b = uniaxial_kz(*(arr(v, dtype) for v in (n_o, n_e, axis, kx, ky)))
    expect_dtype(dkz, dtype)
    err = 0.0
    for kz in (np.asarray(kz_o, float) + np.asarray(dkz, float), np.asarray(kz_b, float)):
        k = np.stack([kx, ky, kz], -1)
        kc = np.sum(k * axis, -1)
        lhs = n_o**2 * np.sum(k * k, -1) + (n_e**2 - n_o**2) * kc**2
        err = max(err, float(np.max(np.abs(lhs / (n_o**2 * n_e**2) - 1))))
    return err


@check("k_ze − k_zo without cancellation: phase k0·Δk_z·d of a 1 mm quartz-like plate, "
       "against float64 (float64 column: the naive root of the quadratic, in float32)",
       "test_plane_wave.py::test_cancellation_free_kz_difference_in_float32", unit="rad",
       asserted="1e-4 rad; naive > 10 ×")
def kz_difference(dtype):
    rng = np.random.default_rng(6)
    n = 2000
    n_o, n_e = np.full(n, 1.5442), np.full(n, 1.5533)
    axis = np.asarray(optic_axis(rng.uniform(0, np.pi, n), rng.uniform(-np.pi, np.pi, n)))
    kx, ky = random_waves(n, 7)
    k0d = 2 * np.pi * 1e6 / 550.0
    f32 = [np.asarray(x, np.float32) for x in (n_o, n_e, axis, kx, ky)]
    _, ref, _ = uniaxial_kz(*(jnp.asarray(x, F64) for x in f32))
    if dtype == F32:
        _, dkz, _ = uniaxial_kz(*(jnp.asarray(x) for x in f32))
        return float(np.max(np.abs(np.asarray(dkz, float) - np.asarray(ref)))) * k0d
    o, e, c, x, y = f32  # the naive root (−B + sqrt(B² − AC))/A − kz_o, in float32
    delta = e * e - o * o
    kc = x * c[:, 0] + y * c[:, 1]
    a = o * o + delta * c[:, 2] ** 2
    b = delta * c[:, 2] * kc
    cc = o * o * (x * x + y * y) + delta * kc * kc - o * o * e * e
    naive = (-b + np.sqrt(b * b - a * cc)) / a - np.sqrt(o * o - x * x - y * y)
    return float(np.max(np.abs(naive.astype(float) - np.asarray(ref)))) * k0d


@check("quartz's Δn from the Ghosh (1999) formulas, float32 against float64, as phase "
       "over 30 µm (float64 column: over 1 mm, float32)",
       "test_materials.py::test_formulas_in_float32_after_cast (indices; not the phase)",
       unit="rad", asserted="— (README: ~3e-3 rad over 1 mm)")
def dispersion_float32(dtype):
    lam = np.linspace(380.0, 780.0, 401)
    dn64 = np.asarray(QUARTZ.birefringence(jnp.asarray(lam, F64)), float)
    q32 = cast(QUARTZ, F32)
    dn32 = np.asarray(expect_dtype(q32.birefringence(jnp.asarray(lam, F32)), F32), float)
    d_um = 30.0 if dtype == F32 else 1000.0
    return float(np.max(np.abs(dn32 - dn64) * 2 * np.pi * d_um * 1e3 / lam))


@check("centred figure: dark isochromes where (k_ze − k_zo)·d = mλ, exact k_z (calcite 60 µm, "
       "NA 0.85, 589 nm, 256²); error in pixels (paraxial radii: off by 7–8 px)",
       "test_conoscopy.py::test_isochromes_sit_on_the_exact_plane_wave_condition", unit="px",
       asserted="0.1 px")
def isochromes(dtype):
    n, na, d, lam = 256, 0.85, 60.0, 589.0
    scope = tsjax.Microscope(tsjax.Plate(CALCITE, d, 0.0), mode="conoscopic", na=na,
                             mounting=None)
    img = tsjax.render(scope, shape=(n, n), sampler=tsjax.Quadrature(samples_per_bin=1),
                       wavelengths_nm=[lam], dtype=dtype)
    t = np.asarray(expect_dtype(img.spectrum, dtype)[..., 0], float)
    rows = np.arange(n // 2)
    k_diag = na * np.sqrt(2) * (n - 2 * rows - 1) / n
    inside = k_diag <= na
    k, tk = k_diag[inside][::-1], t[rows, n - 1 - rows][inside][::-1]
    found = []
    for i in range(1, len(tk) - 1):
        if tk[i] < tk[i - 1] and tk[i] <= tk[i + 1]:
            a, b, c = tk[i - 1], tk[i], tk[i + 1]
            found.append(k[i] + 0.5 * (a - c) / (a - 2 * b + c) * (k[i + 1] - k[i]))
    n_o, n_e = float(CALCITE.n_o(lam)), float(CALCITE.n_e(lam))
    grid = np.linspace(0, na, 200001)
    cycles = np.abs((n_o / n_e) * np.sqrt(n_e**2 - grid**2) - np.sqrt(n_o**2 - grid**2)) \
        * d * 1e3 / lam
    exact = np.interp(np.arange(1, int(cycles[-1]) + 1), cycles, grid)
    assert len(found) == len(exact)
    pixel = na * 2 / n * np.sqrt(2)
    return float(np.max(np.abs(np.array(found) - exact))) / pixel


@check("melatope (no retardation) at K = n_o sin t along the axis' azimuth (calcite, tilt "
       "20°/25°, 96²: the darkest pixel of two crossed pairs); error in pixels",
       "test_conoscopy.py::test_melatope_of_a_tilted_axis", unit="px",
       asserted="the nearest pixel centre")
def melatope(dtype):
    n, na, lam = 96, 0.85, 589.0
    err = 0.0
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    u, v = (2 * j + 1 - n) / n, (n - 2 * i - 1) / n
    for tilt, azimuth in ((20.0, 30.0), (25.0, -120.0)):
        plate = tsjax.Plate(CALCITE, 5.0, tilt, azimuth)
        s = sum(np.asarray(tsjax.render(
            tsjax.Microscope(plate, mode="conoscopic", na=na, mounting=None, model="projection",
                             polarizer_deg=p, analyzer_deg=p + 90.0), shape=(n, n),
            sampler=tsjax.Quadrature(samples_per_bin=1), wavelengths_nm=[lam], dtype=dtype
        ).spectrum[..., 0], float) for p in (0.0, 45.0))
        s = np.where(u**2 + v**2 <= 1, s, np.inf)
        a, b = np.unravel_index(np.argmin(s), s.shape)
        k = float(CALCITE.n_o(lam)) * np.sin(np.deg2rad(tilt))
        want = k * np.array([np.cos(np.deg2rad(azimuth)), np.sin(np.deg2rad(azimuth))])
        err = max(err, float(np.hypot(*(na * np.array([u[a, b], v[a, b]]) - want))) / (2 * na / n))
    return err


# ------------------------------------------------------------------------------------------
# Faces, energy, the independent Maxwell solve


def _modeset_iso(n, kx, ky):
    kz = isotropic_kz(n, kx, ky)
    return ModeSet(*isotropic_modes(n, kx, ky, kz), *isotropic_modes(n, kx, ky, -kz))


@check("energy at each anisotropic face: S_z(in) = S_z(transmitted) + S_z(reflected), any "
       "polarisation",
       "test_plane_wave.py::test_energy_conservation_at_each_face", unit="rel.",
       asserted="1e-10 rel.")
def face_energy(dtype):
    rng = np.random.default_rng(10)
    n = 300
    n_o, n_e = rng.uniform(1.4, 2.0, n), rng.uniform(1.4, 2.0, n)
    tilt, azim = rng.uniform(0, np.pi, n), rng.uniform(-np.pi, np.pi, n)
    kx, ky = random_waves(n, 11)
    n_iso = rng.uniform(1.0, 1.6, n)
    n_o, n_e, tilt, azim, kx, ky, n_iso = (arr(v, dtype) for v in
                                           (n_o, n_e, tilt, azim, kx, ky, n_iso))
    axis = optic_axis(tilt, azim)
    kz_o, dkz, kz_b = uniaxial_kz(n_o, n_e, axis, kx, ky)
    e_f, h_f = uniaxial_modes(n_o, axis, kx, ky, kz_o, kz_o + dkz)
    e_b, h_b = uniaxial_modes(n_o, axis, kx, ky, -kz_o, kz_b)
    crystal, iso = ModeSet(e_f, h_f, e_b, h_b), _modeset_iso(n_iso, kx, ky)
    s = [np.asarray(poynting_z(e, h), float) for e, h in
         ((e_f, h_f), (e_b, h_b), (iso.e_fwd, iso.h_fwd), (iso.e_bwd, iso.h_bwd))]
    u = rng.normal(size=(n, 2))
    err = 0.0
    for left, right, s_in, s_r, s_t in ((iso, crystal, s[2], s[3], s[0]),
                                        (crystal, iso, s[0], s[1], s[2])):
        t = transmission(left, right)
        r = reflection(left, right, t)
        expect_dtype(t, dtype)
        tu = np.einsum("nij,nj->ni", np.asarray(t, float), u)
        ru = np.einsum("nij,nj->ni", np.asarray(r, float), u)
        p_in = np.sum(u**2 * s_in, -1)
        p_out = np.sum(tu**2 * s_t, -1) - np.sum(ru**2 * s_r, -1)
        err = max(err, float(np.max(np.abs(p_out / p_in - 1))))
    return err


@check("parallel + crossed analysers = the open transmittance: 1 (lossless model), |J e|² "
       "(Fresnel faces, n_out = 1.3); random oblique waves",
       "test_plane_wave.py::test_parallel_plus_crossed_is_open_projection, …_fresnel",
       asserted="1e-12")
def parallel_plus_crossed(dtype):
    kx, ky = random_waves(100, 12)
    kx_, ky_ = arr(kx, dtype), arr(ky, dtype)
    err = 0.0
    for p in random_plates(8, seed=13):
        plate = plate_of(p, dtype)
        for pol in (0.0, 33.0, 121.0):
            par, cro = (tsjax.plane_wave_transmittance(plate, arr(500.0, dtype), kx_, ky_,
                                                       arr(pol, dtype), arr(a, dtype),
                                                       model="projection")
                        for a in (pol, pol + 90))
            err = max(err, worst(expect_dtype(par, dtype) + cro, 1.0))
    for p in random_plates(5, seed=15):
        plate, pol = plate_of(p, dtype), 25.0
        j = np.asarray(tsjax.jones_matrix(plate, arr(500.0, dtype), kx_, ky_, arr(1.0, dtype),
                                          arr(1.3, dtype)))
        b = np.arctan2(ky, kx)
        e = np.stack([np.cos(np.deg2rad(pol) - b), np.sin(np.deg2rad(pol) - b)], -1)
        t_open = np.sum(np.abs(np.einsum("nij,nj->ni", j, e)) ** 2, -1)
        par, cro = (tsjax.plane_wave_transmittance(plate, arr(500.0, dtype), kx_, ky_,
                                                   arr(pol, dtype), arr(a, dtype),
                                                   arr(1.0, dtype), arr(1.3, dtype))
                    for a in (pol, pol + 90))
        err = max(err, worst(np.asarray(par, float) + np.asarray(cro, float), t_open))
    return err


@check("independent 6 × 6 Maxwell solve (tests/berreman.py: scipy eigenmodes, full boundary "
       "systems; 120 random crystals, media, waves up to 0.95 n_min, polars)",
       "test_reference.py::test_fresnel_model_matches_independent_maxwell_solve",
       asserted="1e-11 (float64)")
def maxwell(dtype):
    rng = np.random.default_rng(0)
    err = 0.0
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
        ref = maxwell_6x6(n_o, n_e, tilt, azim, d, lam, kx, ky, pol, ana, n_in, n_out)
        plate = plate_of(dict(n_o=n_o, n_e=n_e, d=d, tilt=np.rad2deg(tilt),
                              azim=np.rad2deg(azim)), dtype)
        got = tsjax.plane_wave_transmittance(plate, *(arr(v, dtype) for v in (
            lam, kx, ky, np.rad2deg(pol), np.rad2deg(ana), n_in, n_out)))
        err = max(err, abs(float(expect_dtype(got, dtype)) - ref))
    return err


@check("render's conoscopic kernel at pixel centres against the 6 × 6 Maxwell solve (6 random "
       "scenes, 5 × 7 px, NA 0.8, bare crystal)",
       "test_reference.py::test_conoscopic_render_matches_independent_maxwell_solve",
       asserted="1e-10 (float64)")
def maxwell_render(dtype):
    rng = np.random.default_rng(5)
    h, w, na = 5, 7, 0.8
    i, j = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    u, v = (2 * j + 1 - w) / h, (h - 2 * i - 1) / h
    inside = u**2 + v**2 <= 1
    err = 0.0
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
                           wavelengths_nm=[lam], dtype=dtype)
        spec = np.asarray(expect_dtype(img.spectrum, dtype), float)
        for a, b in zip(*np.nonzero(inside), strict=True):
            ref = maxwell_6x6(n_o, n_e, np.deg2rad(tilt), np.deg2rad(azim), d, lam,
                              na * u[a, b], na * v[a, b], np.deg2rad(pol), np.deg2rad(ana),
                              n_in, n_out)
            err = max(err, abs(spec[a, b, 0] - ref))
    return err


@check("the conoscopic closed-form slab (_oblique.py) against the general 2 × 2 mode matching "
       "(4000 waves, incl. axis normal / in the section / along the wave, K = 0, Δn = 0; "
       "mounted); pupil fields",
       "test_plane_wave.py::test_conoscopic_closed_form_matches_general_solution",
       unit="|ΔE|", asserted="1e-12 / 2e-5")
def oblique_closed_form(dtype):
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
    kx[300:400] = ky[300:400] = 0.0
    kx[400:450] = n_o[400:450] * np.sin(tilt[400:450]) * np.cos(azimuth[400:450])
    ky[400:450] = n_o[400:450] * np.sin(tilt[400:450]) * np.sin(azimuth[400:450])
    keep = kx**2 + ky**2 < (0.95 * np.minimum.reduce([n_in, n_out, n_o, n_e])) ** 2
    pol = rng.uniform(-np.pi, np.pi, n)
    n_o, n_e, tilt, azimuth, kx, ky, pol, n_in, n_out = (
        jnp.asarray(v[keep], dtype) for v in (n_o, n_e, tilt, azimuth, kx, ky, pol, n_in,
                                              n_out))
    axis = optic_axis(tilt, azimuth)
    err = 0.0
    for mounted in (False, True):
        if mounted:
            m = tsjax.Mounting(*[tsjax.IsotropicMaterial(n=v) for v in (1.52, 1.54)])
            n1, pre, post, (num, den) = face_factors(m, jnp.full_like(kx, 550.0), kx, ky,
                                                     n_in, n_out)
            f = num / den
            general = slab_vectors(n_o, n_e, axis, kx, ky, pol, n1, n1, "fresnel",
                                   (pre[0] * f, pre[1] * f), post)
            closed = oblique_slab_vectors(n_o, n_e, tuple(axis[:, i] for i in range(3)), kx,
                                          ky, pol, n1, n1, pre, post, (num, den))
        else:
            general = slab_vectors(n_o, n_e, axis, kx, ky, pol, n_in, n_out, "fresnel")
            closed = oblique_slab_vectors(n_o, n_e, tuple(axis[:, i] for i in range(3)), kx,
                                          ky, pol, n_in, n_out)
        expect_dtype(closed[0][0], dtype)
        for i in range(2):
            for j in range(2):
                err = max(err, worst(closed[i][j], general[i][j]))
    return err


@check("plane_wave_transmittance in float32 against float64 (6 plates ≤ 100 µm, |Δn| ≤ 0.2, "
       "200 waves × 200 wavelengths)",
       "test_plane_wave.py::test_float32_matches_float64", asserted="1e-4")
def float32_vs_float64(dtype):
    if dtype == F64:
        return None
    kx, ky = random_waves(200, 8, k_max=0.85)
    lam = np.linspace(380.0, 780.0, 200)
    err = 0.0
    for p in random_plates(6, seed=9, max_thickness_um=100.0):
        for model in ("fresnel", "projection"):
            t64 = tsjax.plane_wave_transmittance(plate_of(p, F64), arr(lam, F64), arr(kx, F64),
                                                 arr(ky, F64), 13.0, 97.0, model=model)
            t32 = tsjax.plane_wave_transmittance(plate_of(p, F32), arr(lam, F32), arr(kx, F32),
                                                 arr(ky, F32), arr(13.0, F32), arr(97.0, F32),
                                                 arr(1.0, F32), arr(1.0, F32), model=model)
            err = max(err, worst(expect_dtype(t32, F32), t64))
    return err


@check("formula 9: CM' = M CM M† from the polariser's pure state (formula 7), through plate "
       "and analyser, against the signed-amplitude route",
       "test_plane_wave.py::test_coherency_matrix_route_matches_amplitudes", asserted="1e-12")
def coherency_route(dtype):
    kx, ky = random_waves(20, 19)
    b = np.arctan2(ky, kx)
    err = 0.0
    for p in random_plates(4, seed=20):
        plate = plate_of(p, dtype)
        lam, kx_, ky_ = arr(480.0, dtype), arr(kx, dtype), arr(ky, dtype)
        j = tsjax.jones_matrix(plate, lam, kx_, ky_)
        pol, ana = np.deg2rad(15.0), np.deg2rad(100.0)
        e = jnp.asarray(np.stack([np.cos(pol - b), np.sin(pol - b)], -1), dtype)
        out = tsjax.apply_modifier(j, tsjax.coherency_matrix(e))
        out = tsjax.apply_modifier(tsjax.linear_polarizer(arr(ana - b, dtype)), out)
        t = np.real(np.trace(np.asarray(out), axis1=-2, axis2=-1))
        ref = tsjax.plane_wave_transmittance(plate, lam, kx_, ky_, arr(15.0, dtype),
                                             arr(100.0, dtype))
        err = max(err, worst(t, expect_dtype(ref, dtype)))
    return err


# ------------------------------------------------------------------------------------------
# Limits


@check("zero retardation (axis along the wave, or Δn = 0) is black between crossed polars",
       "test_plane_wave.py::test_zero_retardation_is_black_between_crossed_polars",
       unit="T", asserted="1e-25")
def zero_retardation(dtype):
    lam = arr(LAMBDAS, dtype)
    out = 0.0
    for m, tilt in ((cast(QUARTZ, dtype), 0.0),
                    (tsjax.UniaxialMaterial(n_o=arr(1.6, dtype), n_e=arr(1.6, dtype)), 50.0)):
        plate = tsjax.Plate(m, arr(30.0, dtype), arr(tilt, dtype), arr(17.0, dtype))
        for model in ("fresnel", "projection"):
            t = tsjax.plane_wave_transmittance(plate, lam, model=model)
            out = max(out, float(np.max(np.abs(np.asarray(expect_dtype(t, dtype), float)))))
    return out


@check("a half-wave plate at θ turns linear polarisation by 2θ (θ = 22°)",
       "test_plane_wave.py::test_half_wave_plate_turns_polarisation_by_two_theta",
       unit="deg", asserted="1e-9 deg")
def half_wave(dtype):
    lam, dn, theta = 550.0, 0.01, 22.0
    plate = tsjax.Plate(tsjax.UniaxialMaterial(n_o=arr(1.5, dtype), n_e=arr(1.5 + dn, dtype)),
                        arr(lam / (2 * dn) * 1e-3, dtype), arr(90.0, dtype), arr(theta, dtype))
    j = np.asarray(tsjax.jones_matrix(plate, arr(lam, dtype), model="projection"))
    out = j @ np.array([1.0, 0.0])
    out = out * np.exp(-1j * np.angle(out[np.argmax(np.abs(out))]))
    angle = np.rad2deg(np.arctan2(np.real(out[1]), np.real(out[0])))
    return abs(float(np.mod(angle, 180.0)) - 2 * theta)


# ------------------------------------------------------------------------------------------
# Specimens, mounting, accessories, conoscopes


@check("3° calcite wedge (monochromatic, 800 px over 400 µm): T(x) = sin²(π Δn x tan α / λ), "
       "and the dark fringes' spacing λ/(Δn tan α) (relative, from parabola-refined minima)",
       "test_specimens.py::test_wedge_fringe_spacing", unit="|ΔT|; rel.",
       asserted="1e-4; one pixel")
def wedge(dtype):
    alpha, width, w = 3.0, 400.0, 800
    err_t, err_s = 0.0, 0.0
    for lam in (486.1, 589.3, 656.3):
        wedge = tsjax.Wedge(CALCITE, alpha, thickness_um=0.0, tilt_deg=90.0, azimuth_deg=45.0)
        scope = tsjax.Microscope(wedge, field_of_view_um=width, model="projection")
        img = tsjax.render(scope, shape=(1, w), sampler=tsjax.Quadrature(samples_per_bin=1),
                           wavelengths_nm=[lam], dtype=dtype)
        t = np.asarray(expect_dtype(img.spectrum, dtype)[0, :, 0], float)
        x = (np.arange(w) + 0.5) * width / w
        dn = abs(float(CALCITE.birefringence(lam)))
        tan = np.tan(np.deg2rad(alpha))
        err_t = max(err_t, worst(t, np.sin(np.pi * dn * x * tan * 1e3 / lam) ** 2))
        mins = []
        for i in range(1, w - 1):
            if t[i] < t[i - 1] and t[i] <= t[i + 1] and t[i] < 0.05:
                a, b, c = t[i - 1], t[i], t[i + 1]
                mins.append(x[i] + 0.5 * (a - c) / (a - 2 * b + c) * (x[1] - x[0]))
        spacing = lam * 1e-3 / (dn * tan)
        err_s = max(err_s, float(np.max(np.abs(np.diff(mins) / spacing - 1))))
    return f"{err_t:.1e}; {err_s:.1e}"


@check("mounted section at normal incidence (N-BK7, balsam): T = |Σ_m P_m τ t_m e^{iφ_m}|², τ "
       "the four isotropic faces 2n₁/(n₁+n₂)",
       "test_mounting.py::test_mounted_plate_at_normal_incidence_closed_form",
       asserted="1e-10 (float64)")
def mounted_normal(dtype):
    d = 30.0
    scope = tsjax.Microscope(tsjax.Plate(QUARTZ, d, 90.0, 30.0), mounting="standard")
    img = tsjax.render(scope, shape=(1, 1), sampler=tsjax.Quadrature(samples_per_bin=1),
                       dtype=dtype)
    lam = np.asarray(img.wavelengths_nm, float)
    from tsjax.data.glasses import GLASSES

    n_g, n_b = np.asarray(GLASSES["N-BK7"].n(lam)), 1.54
    t = lambda n1, n2: 2 * n1 / (n1 + n2)
    tau = t(1.0, n_g) * t(n_g, n_b) * t(n_b, n_g) * t(n_g, 1.0)
    n_o, n_e = np.asarray(QUARTZ.n_o(lam)), np.asarray(QUARTZ.n_e(lam))
    a = np.deg2rad(30.0)
    p_e = np.sin(a) * np.cos(a)
    amp = 0
    for n, p in ((n_o, -p_e), (n_e, p_e)):
        amp = amp + p * tau * t(n_b, n) * 2 * n / (n + n_b) * np.exp(2j * np.pi * n * d * 1e3
                                                                   / lam)
    return worst(expect_dtype(img.spectrum, dtype)[0, 0], np.abs(amp) ** 2)


@check("isotropic mounted stack at NA 0.9, crossed polars: leak |(τ_p − τ_s) cos β sin β|² "
       "(peak leak 2.6e-3)",
       "test_mounting.py::test_isotropic_mounted_stack_leaks_at_high_na", asserted="1e-6")
def mounted_leak(dtype):
    glass = tsjax.Plate(tsjax.UniaxialMaterial(n_o=1.54, n_e=1.54), 30.0)
    h = w = 8
    na = 0.9
    scope = tsjax.Microscope(glass, mode="conoscopic", na=na, mounting="standard")
    img = tsjax.render(scope, shape=(h, w), sampler=tsjax.Quadrature(samples_per_bin=1),
                       wavelengths_nm=[550.0], dtype=dtype)
    t = np.asarray(expect_dtype(img.spectrum, dtype)[..., 0], float)
    from tsjax.data.glasses import GLASSES

    i, j = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    u, v = (2 * j + 1 - w) / w, (h - 2 * i - 1) / h
    inside = u**2 + v**2 <= 1
    k = np.where(inside, na * np.hypot(u, v), 0.0)
    beta = np.arctan2(v, u)
    n_g = float(GLASSES["N-BK7"].n(550.0))
    n = [1.0, n_g, 1.54, 1.54, 1.54, n_g, 1.0]
    kz = [np.sqrt(x * x - k * k) for x in n]
    tp = ts = 1.0
    for a in range(len(n) - 1):
        ts = ts * 2 * kz[a] / (kz[a] + kz[a + 1])
        tp = tp * 2 * n[a] * n[a + 1] * kz[a] / (n[a + 1] ** 2 * kz[a] + n[a] ** 2 * kz[a + 1])
    ref = ((tp - ts) * np.cos(beta) * np.sin(beta)) ** 2
    return worst(t[inside], ref[inside])


@check("gypsum plate (550 nm at 550, quartz's dispersion): T = sin²(π(Γ(λ) ± Γ_plate(λ))/λ), "
       "slow along / across the plate's",
       "test_accessory.py::test_gypsum_adds_or_subtracts_550_nm", asserted="2e-5")
def gypsum(dtype):
    d, err = 20.0, 0.0
    for azimuth, sign in ((45.0, +1), (-45.0, -1), (135.0, -1)):
        scope = tsjax.Microscope(tsjax.Plate(QUARTZ, d, 90.0, azimuth), accessory="gypsum",
                                 model="projection")
        img = tsjax.render(scope, shape=(1, 1), sampler=tsjax.Quadrature(samples_per_bin=1),
                           dtype=dtype)
        lam = np.asarray(img.wavelengths_nm, float)
        dn = np.asarray(QUARTZ.birefringence(jnp.asarray(lam, F64)))
        gamma = dn * d * 1e3
        plate = 550.0 * dn / float(QUARTZ.birefringence(550.0))
        err = max(err, worst(expect_dtype(img.spectrum, dtype)[0, 0],
                             np.sin(np.pi * (gamma + sign * plate) / lam) ** 2))
    return err


@check("quartz wedge over a quartz plate of its thickness: black at every λ in subtraction, "
       "sin²(2π dΔn/λ) in addition",
       "test_accessory.py::test_quartz_wedge_compensates_a_quartz_plate",
       asserted="1e-10 (float64)")
def quartz_wedge(dtype):
    err = 0.0
    lam = np.linspace(400.0, 760.0, 10)
    for insertion in (0.1, 0.37):
        wedge = tsjax.QuartzWedge(insertion=insertion)
        d = float(wedge.thickness_um())
        for azimuth, factor in ((-45.0, 0.0), (45.0, 2.0)):
            scope = tsjax.Microscope(tsjax.Plate(QUARTZ, d, 90.0, azimuth), accessory=wedge,
                                     model="projection")
            img = tsjax.render(scope, shape=(1, 1), sampler="quadrature", wavelengths_nm=lam,
                               dtype=dtype)
            gamma = factor * d * 1e3 * np.asarray(QUARTZ.birefringence(lam))
            err = max(err, worst(expect_dtype(img.spectrum, dtype)[0, 0],
                                 np.sin(np.pi * gamma / lam) ** 2))
    return err


@check("with the gypsum plate, conoscopic (calcite 20 µm, tilt 25°): parallel + crossed = 1 in "
       "every direction (lossless model)",
       "test_accessory.py::test_energy_with_an_accessory", asserted="1e-5")
def accessory_energy(dtype):
    plate = tsjax.Plate(CALCITE, 20.0, 25.0, 10.0)
    kw = dict(shape=(8, 8), sampler=tsjax.Quadrature(samples_per_bin=1), wavelength_bins=8,
              dtype=dtype)
    spectra = [np.asarray(expect_dtype(tsjax.render(tsjax.Microscope(
        plate, mode="conoscopic", accessory="gypsum", model="projection", analyzer_deg=a),
        **kw).spectrum, dtype), float) for a in (0.0, 90.0)]
    total = spectra[0] + spectra[1]
    inside = total.max(axis=-1) > 0
    return worst(total[inside], 1.0)


@check("aplanatic conoscope: pixel (i, j) is the plane wave K = NA·(u, v) "
       "(calcite 30 µm, 6 × 8, NA 0.7, 8 bins)",
       "test_render.py::test_conoscopic_pixel_centres_match_plane_waves", asserted="1e-4")
def aplanatic_pixels(dtype):
    return _pixel_centres(dtype, "aplanatic")


@check("two-lens conoscope (the paper's): pixel (i, j) is the wave tan θ = ρ tan θ_max",
       "test_render.py::test_two_lens_conoscope_pixel_centres_match_plane_waves",
       asserted="1e-4")
def two_lens_pixels(dtype):
    return _pixel_centres(dtype, "two_lens")


def _pixel_centres(dtype, conoscope):
    plate = tsjax.Plate(CALCITE, 30.0, 15.0, 30.0)
    h, w, na = 6, 8, 0.7
    scope = tsjax.Microscope(plate, mode="conoscopic", na=na, mounting=None, conoscope=conoscope)
    img = tsjax.render(scope, shape=(h, w), sampler=tsjax.Quadrature(samples_per_bin=1),
                       wavelength_bins=8, dtype=dtype)
    i, j = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    u, v = (2 * j + 1 - w) / min(h, w), (h - 2 * i - 1) / min(h, w)
    rho = np.hypot(u, v)
    inside = rho <= 1
    if conoscope == "aplanatic":
        kx, ky = na * u, na * v
    else:
        theta = np.arctan(rho * np.tan(np.arcsin(na)))
        beta = np.arctan2(v, u)
        kx, ky = np.sin(theta) * np.cos(beta), np.sin(theta) * np.sin(beta)
    lam = np.asarray(img.wavelengths_nm, float)
    ref = tsjax.plane_wave_transmittance(plate, lam, np.where(inside, kx, 0)[..., None],
                                         np.where(inside, ky, 0)[..., None])
    ref = np.where(inside[..., None], np.asarray(ref), 0.0)
    return worst(expect_dtype(img.spectrum, dtype), ref)


@check("two-lens against aplanatic figure (calcite basal, 589 nm, 16²): max |ΔT| at NA 0.05 "
       "(d = 3 mm); float32 column: at NA 0.85 (d = 30 µm), where they must part",
       "test_render.py::test_two_lens_and_aplanatic_conoscopes_agree_at_low_na",
       asserted="< 0.005; > 0.2")
def two_lens_vs_aplanatic(dtype):
    na, d = (0.05, 3000.0) if dtype == F64 else (0.85, 30.0)
    plate = tsjax.Plate(CALCITE, d, 0.0)
    kw = dict(shape=(16, 16), sampler=tsjax.Quadrature(samples_per_bin=1),
              wavelengths_nm=[589.0], dtype=F64)
    a, b = (tsjax.render(tsjax.Microscope(plate, mode="conoscopic", na=na, mounting=None,
                                          conoscope=c), **kw).spectrum
            for c in ("aplanatic", "two_lens"))
    return worst(a, b)


# ------------------------------------------------------------------------------------------
# Samplers and maps


def bin_average(plate, n_bins=40, per_bin=64, **kw):
    edges = bin_edges(n_bins)
    frac = (np.arange(per_bin) + 0.5) / per_bin
    lam = edges[:-1, None] + (edges[1:] - edges[:-1])[:, None] * frac
    return np.asarray(tsjax.plane_wave_transmittance(plate, lam, **kw)).mean(axis=1)


@check("Monte Carlo (stratified, 3·10⁵ rays on 3 × 4 px) against bin-averaged plane waves "
       "(quartz 40 µm, tilt 70°, polars 5°/100°, bare)",
       "test_render.py::test_samplers_agree_with_plane_wave_reference", asserted="1e-2")
def mc_vs_plane_waves(dtype):
    plate = tsjax.Plate(QUARTZ, 40.0, 70.0, 30.0)
    scope = tsjax.Microscope(plate, polarizer_deg=5.0, analyzer_deg=100.0, mounting=None)
    img = tsjax.render(scope, shape=(3, 4), n_rays=300_000, dtype=dtype)
    ref = bin_average(plate, polarizer_deg=5.0, analyzer_deg=100.0)
    return worst(expect_dtype(img.spectrum, dtype), np.broadcast_to(ref, (3, 4, 40)))


@check("Monte Carlo convergence order: RMS error ∝ N^p over N = 4·10³…2.6·10⁵ (calcite 12 µm, "
       "2 × 2 px, 8 bins), and the RMS error at 2.6·10⁵; float64 column: the paper's i.i.d. "
       "loop, float32 column: the stratified (jittered) default",
       "test_render.py::test_monte_carlo_error_falls_as_inverse_square_root (i.i.d.)",
       unit="slope p (RMS)", asserted="−0.7 < p < −0.3 (i.i.d.)")
def mc_order(dtype):
    stratified = dtype == F32
    plate = tsjax.Plate(CALCITE, 12.0, 90.0, 30.0)
    scope = tsjax.Microscope(plate)
    ref = np.asarray(tsjax.render(scope, shape=(2, 2), sampler=tsjax.Quadrature(
        samples_per_bin=32), wavelength_bins=8, dtype=F64).spectrum)
    ns = np.array([4_096, 16_384, 65_536, 262_144])
    errs = []
    for n in ns:
        e = [np.sqrt(np.mean((np.asarray(tsjax.render(
            scope, shape=(2, 2), n_rays=int(n), key=jax.random.key(k), wavelength_bins=8,
            sampler=tsjax.MonteCarlo(stratified=stratified)).spectrum, float) - ref) ** 2))
            for k in range(4)]
        errs.append(np.mean(e))
    return f"{np.polyfit(np.log(ns), np.log(errs), 1)[0]:.2f} ({errs[-1]:.1e})"


@check("Quadrature convergence order in samples per wavelength bin (midpoint rule; calcite "
       "30 µm at 45°, 8 bins), error ∝ m^p against m = 256",
       "— (no test asserts this order; test_render.py checks Quadrature(8) to 2e-3)",
       unit="slope p", asserted="—")
def quadrature_order(dtype):
    plate = tsjax.Plate(CALCITE, 30.0, 90.0, 45.0)
    scope = tsjax.Microscope(plate, mounting=None)
    run = lambda m: np.asarray(tsjax.render(scope, shape=(1, 1), wavelength_bins=8,
                                            sampler=tsjax.Quadrature(samples_per_bin=m),
                                            dtype=dtype).spectrum, float)
    ref = run(256)
    ms = np.array([8, 16, 32, 64])
    errs = [np.max(np.abs(run(int(m)) - ref)) for m in ms]
    return f"{np.polyfit(np.log(ms), np.log(errs), 1)[0]:.2f}"


@check("the paper's map (phase bins of 0.01 rad, formula 5) equals the intensity map when "
       "every ray of a cell carries the same phases (bin-centre wavelengths, uniform plate)",
       "test_render.py::test_paper_map_agrees_for_uniform_plate_and_discrete_wavelengths",
       asserted="5e-3")
def paper_map_agrees(dtype):
    scope = tsjax.Microscope(tsjax.Plate(CALCITE, 30.0, 80.0, 30.0))
    sampler = tsjax.MonteCarlo(stratified=False, continuous_wavelength=False)
    kw = dict(shape=(2, 3), n_rays=60_000, sampler=sampler, wavelength_bins=16, dtype=dtype)
    a = tsjax.render(scope, **kw)
    b = tsjax.render(scope, interference_map="paper", **kw)
    return worst(expect_dtype(b.spectrum, dtype), a.spectrum)


@check("phases spread inside a bin (calcite 30 µm at 45°, Γ ≈ 5 µm, continuous λ): error of "
       "the intensity map (float64 column) and of the paper's map (float32 column) against "
       "bin-averaged plane waves, per bin",
       "test_render.py::test_paper_map_differs_when_phases_spread_inside_a_bin",
       asserted="ours < 1.5e-2; paper's > 0.1")
def paper_map_spread(dtype):
    plate = tsjax.Plate(CALCITE, 30.0, 90.0, 45.0)
    kw = dict(shape=(2, 2), n_rays=80_000, wavelength_bins=16)
    which = "intensity" if dtype == F64 else "paper"
    img = tsjax.render(tsjax.Microscope(plate), interference_map=which, **kw)
    return worst(np.asarray(img.spectrum).mean(axis=(0, 1)), bin_average(plate, n_bins=16))


# ------------------------------------------------------------------------------------------
# Colour


def _reference_xyz(g, polars="crossed"):
    shape = colour.SpectralShape(380, 780, 0.125)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape)
    d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(shape)
    lam = shape.wavelengths
    out = []
    for x in g:
        t = np.sin(np.pi * x / lam) ** 2
        t = 1.0 - t if polars == "parallel" else t
        out.append(colour.sd_to_XYZ(colour.SpectralDistribution(t, lam), cmfs, d65,
                                    method="Integration") / 100.0)
    return np.asarray(out)


@check("Michel-Lévy colours (1 nm bins) against an independent 0.125 nm colour-science "
       "integration, Γ = 0…4000 nm (81 values), crossed polars",
       "test_michel_levy.py::test_accuracy_against_colour_science", unit="ΔE2000",
       asserted="0.05")
def michel_levy_de(dtype):
    g = np.linspace(0.0, 4000.0, 81)
    ours = np.asarray(expect_dtype(tsjax.michel_levy_xyz(jnp.asarray(g, dtype)), dtype), float)
    white = np.asarray(tsjax.white_xyz())
    lab = colour.XYZ_to_Lab(ours, colour.XYZ_to_xy(white))
    ref = colour.XYZ_to_Lab(_reference_xyz(g), colour.XYZ_to_xy(white))
    return float(np.max(colour.delta_E(lab, ref, method="CIE 2000")))


@check("a rendered plate at 45° (quartz 30 µm, 400 bins, lossless, quadrature) against the "
       "Michel-Lévy colour of its retardation with dispersion",
       "test_accessory.py::test_quartz_wedge_sweeps_the_orders (wedge; ΔE76 < 1)",
       unit="ΔE2000", asserted="ΔE76 < 1 (wedge)")
def render_vs_michel_levy(dtype):
    d = 30.0
    scope = tsjax.Microscope(tsjax.Plate(QUARTZ, d, 90.0, 45.0), model="projection")
    xyz = np.asarray(tsjax.render(scope, shape=(1, 1), sampler="quadrature", dtype=dtype,
                                  wavelength_bins=400).xyz, float)[0, 0]
    gamma = float(QUARTZ.birefringence(589.3)) * d * 1e3
    ref = np.asarray(tsjax.michel_levy_xyz(jnp.asarray(gamma, F64), dispersion=QUARTZ))[0]
    white = np.asarray(tsjax.white_xyz())
    lab = colour.XYZ_to_Lab(np.stack([xyz, ref]), colour.XYZ_to_xy(white))
    return float(colour.delta_E(lab[0], lab[1], method="CIE 2000"))


@check("render's default 40 wavelength bins (10 nm; quadrature, 16 λ per bin) against the 1 nm "
       "Michel-Lévy integration, Γ = 0…4000 nm (41 plates at 45°, Δn = 0.01, no dispersion): "
       "the cost of bin-mean T × bin-integrated weights",
       "— (test_michel_levy.py notes ≈ 0.39 for 10 nm bins; test_accessory.py uses 200 bins)",
       unit="ΔE2000", asserted="—")
def colour_binning(dtype):
    white = np.asarray(tsjax.white_xyz())
    m = tsjax.UniaxialMaterial(n_o=1.55, n_e=1.56)
    g = np.linspace(0.0, 4000.0, 41)
    xyz = []
    for gamma in g:
        scope = tsjax.Microscope(tsjax.Plate(m, gamma / 10.0, 90.0, 45.0), model="projection")
        img = tsjax.render(scope, shape=(1, 1), sampler=tsjax.Quadrature(samples_per_bin=16),
                           dtype=dtype)
        xyz.append(np.asarray(expect_dtype(img.xyz, dtype), float)[0, 0])
    ref = np.asarray(tsjax.michel_levy_xyz(jnp.asarray(g, F64)), float)
    lab, lab_ref = (colour.XYZ_to_Lab(x, colour.XYZ_to_xy(white)) for x in (np.array(xyz), ref))
    de = colour.delta_E(lab, lab_ref, method="CIE 2000")
    return f"{np.max(de):.2f} (Γ = {g[np.argmax(de)]:.0f} nm)"


@check("the open microscope (parallel polars, empty, lossless) is D65 with Y = 1: XYZ against "
       "colour-science's D65 × CIE 1931 over 380–780 nm",
       "test_render.py::test_open_microscope_is_white_and_crossed_is_black; "
       "test_michel_levy.py::test_reference_white_matches", unit="|ΔXYZ|", asserted="1e-5")
def open_white(dtype):
    empty = tsjax.Plate(tsjax.UniaxialMaterial(n_o=1.5, n_e=1.5), 0.0)
    par = tsjax.render(tsjax.Microscope(empty, analyzer_deg=0.0, model="projection"),
                       shape=(2, 2), sampler="quadrature", dtype=dtype)
    ref = _reference_xyz([0.0], polars="parallel")[0]
    return worst(expect_dtype(par.xyz, dtype), np.broadcast_to(ref, (2, 2, 3)))


@check("sRGB encoding and CIELAB against colour-science (cctf_encoding, XYZ_to_Lab)",
       "test_colour.py::test_srgb_encode_matches_colour, …_xyz_to_lab_matches_colour_nd",
       unit="abs.", asserted="1e-6; 1e-9")
def srgb_lab(dtype):
    x = np.linspace(0.0, 1.0, 1001)
    e1 = worst(expect_dtype(tsjax.srgb_encode(jnp.asarray(x, dtype)), dtype),
               colour.cctf_encoding(x, function="sRGB"))
    xyz = np.random.default_rng(1).uniform(0.0, 1.1, (500, 3))
    white = np.asarray(tsjax.white_xyz())
    lab = tsjax.xyz_to_lab(jnp.asarray(xyz, dtype), white=jnp.asarray(white, dtype))
    e2 = worst(lab, colour.XYZ_to_Lab(xyz, illuminant=colour.XYZ_to_xy(white)))
    return f"{e1:.1e}; {e2:.1e} (L*a*b*)"


# ------------------------------------------------------------------------------------------


def machine():
    """The CPU's model name and core count, as this machine reports them."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
        name = next(x.split(":", 1)[1].strip() for x in lines if x.startswith("model name"))
    except (OSError, StopIteration):
        name = platform.processor() or platform.machine()
    return f"{name}, {os.cpu_count()} cores"


def fmt(v):
    if v is None:
        return "—"
    if isinstance(v, str):
        return v
    return "0" if v == 0 else f"{v:.1e}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", help="function names of the checks to run")
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = parser.parse_args()
    rows = [c for c in CHECKS if not args.only or c["key"] in args.only]
    start = time.perf_counter()
    print(f"# tsjax validation, {time.strftime('%Y-%m-%d')}, {machine()}, JAX {jax.__version__}"
          f" ({jax.devices()[0].platform}), colour-science {colour.__version__}", flush=True)
    results = []
    for c in rows:
        t0 = time.perf_counter()
        values = [c["fn"](d) for d in (F64, F32)]
        results.append((c, values))
        if not args.markdown:
            print(f"{c['key']:<24} float64 {fmt(values[0]):>22}   float32 {fmt(values[1]):>22}"
                  f"   [{c['unit']}]  ({time.perf_counter() - t0:.1f} s)", flush=True)
    if args.markdown:
        print("\n| closed form / reference | test | unit | float64 | float32 | the test asserts "
              "(float64 unless stated) |")
        print("|---|---|---|---|---|---|")
        cell = lambda x: str(x).replace("|", "\\|")  # a Markdown table's cell
        for c, (a, b) in results:
            print(f"| {cell(c['name'])} | `{c['test']}` | {cell(c['unit'])} | {cell(fmt(a))} | "
                  f"{cell(fmt(b))} | {cell(c['asserted'])} |")
    print(f"\n{len(results)} checks in {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
