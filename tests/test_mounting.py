"""Mounted thin sections: glass slide, Canada balsam, crystal, balsam, cover glass."""

import jax.numpy as jnp
import numpy as np
import pytest

import tsjax
from tsjax.data.glasses import GLASSES

QUARTZ = tsjax.mineral("quartz")


def _bk7(lam):
    return np.asarray(GLASSES["N-BK7"].n(lam))


def test_mounted_plate_at_normal_incidence_closed_form():
    """T = |Σ_m P_m τ t_m e^{iφ_m}|² with τ the four isotropic faces (2n₁/(n₁+n₂) each)
    and t_m the balsam–crystal–balsam faces of each mode."""
    d = 30.0
    scope = tsjax.Microscope(tsjax.Plate(QUARTZ, d, 90.0, 30.0), mounting="standard")
    img = tsjax.render(scope, shape=(1, 1), sampler=tsjax.Quadrature(samples_per_bin=1),
                       dtype=jnp.float64)
    lam = np.asarray(img.wavelengths_nm, dtype=float)
    n_g, n_b = _bk7(lam), 1.54
    t = lambda n1, n2: 2 * n1 / (n1 + n2)
    tau = t(1.0, n_g) * t(n_g, n_b) * t(n_b, n_g) * t(n_g, 1.0)
    n_o, n_e = np.asarray(QUARTZ.n_o(lam)), np.asarray(QUARTZ.n_e(lam))
    a = np.deg2rad(30.0)
    p_e = np.sin(a) * np.cos(a)  # (analyser · v_e)(v_e · polariser), crossed polars
    amp = 0
    for n, p in ((n_o, -p_e), (n_e, p_e)):
        amp = amp + p * tau * t(n_b, n) * 2 * n / (n + n_b) * np.exp(2j * np.pi * n * d * 1e3
                                                                   / lam)
    np.testing.assert_allclose(img.spectrum[0, 0], np.abs(amp) ** 2, atol=1e-10)


def test_isotropic_mounted_stack_leaks_at_high_na():
    """No birefringence at all: between crossed polars the mounted stack leaks where s and
    p are transmitted unequally, |(τ_p − τ_s) cos β sin β|², black along the polars."""
    glass = tsjax.Plate(tsjax.UniaxialMaterial(n_o=1.54, n_e=1.54), 30.0)
    h = w = 8
    na = 0.9
    scope = tsjax.Microscope(glass, mode="conoscopic", na=na, mounting="standard")
    img = tsjax.render(scope, shape=(h, w), sampler=tsjax.Quadrature(samples_per_bin=1),
                       wavelengths_nm=[550.0])
    t = np.asarray(img.spectrum[..., 0], dtype=float)
    i, j = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    u, v = (2 * j + 1 - w) / w, (h - 2 * i - 1) / h
    inside = u**2 + v**2 <= 1
    k = np.where(inside, na * np.hypot(u, v), 0.0)
    beta = np.arctan2(v, u)
    n = [1.0, float(_bk7(550.0)), 1.54, 1.54, 1.54, float(_bk7(550.0)), 1.0]
    kz = [np.sqrt(x * x - k * k) for x in n]
    tp = ts = 1.0
    for a in range(len(n) - 1):
        ts = ts * 2 * kz[a] / (kz[a] + kz[a + 1])
        tp = tp * 2 * n[a] * n[a + 1] * kz[a] / (n[a + 1] ** 2 * kz[a] + n[a] ** 2 * kz[a + 1])
    ref = ((tp - ts) * np.cos(beta) * np.sin(beta)) ** 2
    np.testing.assert_allclose(t[inside], ref[inside], atol=1e-6)
    assert t[inside].max() > 1e-3


def test_conoscope_centre_matches_orthoscopy_when_mounted():
    plate = tsjax.Plate(QUARTZ, 30.0, 60.0, 20.0)
    q = tsjax.Quadrature(samples_per_bin=1)
    ortho = tsjax.render(tsjax.Microscope(plate, mounting="standard"), shape=(1, 1), sampler=q)
    cono = tsjax.render(tsjax.Microscope(plate, mode="conoscopic", mounting="standard"),
                        shape=(1, 1), sampler=q)
    np.testing.assert_allclose(cono.spectrum, ortho.spectrum, atol=1e-6)


def test_bad_mounting():
    with pytest.raises(ValueError, match="mounting"):
        tsjax.Microscope(tsjax.Plate(QUARTZ, 30.0), mounting="epoxy")
    with pytest.raises(ValueError, match="slide"):
        tsjax.Mounting("glass", None, None)


def test_standard_mounting_is_the_default_and_lossless_model_ignores_it():
    plate = tsjax.Plate(QUARTZ, 30.0, 90.0, 45.0)
    assert isinstance(tsjax.Microscope(plate).mounting, tsjax.Mounting)
    q = tsjax.Quadrature(samples_per_bin=1)
    mounted = tsjax.render(tsjax.Microscope(plate), shape=(1, 1), sampler=q).spectrum
    bare = tsjax.render(tsjax.Microscope(plate, mounting=None), shape=(1, 1), sampler=q).spectrum
    assert 0 < float(np.max(np.abs(mounted - bare))) < 0.05  # index matching by the balsam
    lossless = [tsjax.render(tsjax.Microscope(plate, mounting=m, model="projection"),
                             shape=(1, 1), sampler=q).spectrum for m in ("standard", None)]
    np.testing.assert_array_equal(lossless[0], lossless[1])
