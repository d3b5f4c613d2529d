"""The render as a pure function: under jit, vmap, grad and jacfwd; memory under reverse
mode; ray counts sharing compiled programs; warnings for materials outside their data's
range; the persistent compilation cache's switches."""

import functools
import os
import subprocess
import sys
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tsjax
from tsjax import _cache
from tsjax.rendering import _render

SAMPLER = tsjax.Quadrature(1, 2)


def scope_of(p, mode="conoscopic"):
    d, dn, tilt = p[0], p[1], p[2]
    m = tsjax.UniaxialMaterial(n_o=1.658, n_e=1.658 + dn)
    return tsjax.Microscope(tsjax.Plate(m, d, tilt, 30.0), mode=mode, na=0.6, mounting=None)


def image(p, illuminant="A", dtype=jnp.float64):
    img = tsjax.render(scope_of(p), (6, 6), sampler=SAMPLER, wavelength_bins=6,
                       illuminant=illuminant, dtype=dtype)
    return img.linear_rgb


P = jnp.array([20.0, -0.02, 20.0])


def test_jit_vmap_equals_top_level_render():
    ps = jnp.stack([P, P.at[0].set(25.0), P.at[2].set(35.0)])
    batched = jax.jit(jax.vmap(image))(ps)
    for k in range(3):
        np.testing.assert_allclose(batched[k], image(ps[k]), rtol=1e-12, atol=1e-14)


def test_the_core_jitted_whole_equals_render():
    scope = scope_of(P)
    plan, _, _ = _render._make_plan(scope, (6, 6), None, SAMPLER, "intensity", 6, None,
                                    jnp.float64, 2**16, 2**24)
    core = jax.jit(functools.partial(_render._render_spectrum, plan))
    got = core(scope, jax.random.key(0))
    ref = tsjax.render(scope, (6, 6), sampler=SAMPLER, wavelength_bins=6, dtype=jnp.float64)
    np.testing.assert_allclose(got, ref.spectrum, rtol=1e-12, atol=1e-15)


def test_jacfwd_matches_finite_differences():
    """The Jacobian of the linear-RGB image (what Levenberg–Marquardt's jacfwd takes)
    against float64 central differences; test_render.py checks jacfwd against jax.grad."""
    jac = jax.jit(jax.jacfwd(image))(P)  # (6, 6, 3, 3)
    f = jax.jit(image)
    h = np.array([1e-5, 1e-8, 1e-5])
    for i in range(3):
        fd = (f(P.at[i].add(h[i])) - f(P.at[i].add(-h[i]))) / (2 * h[i])
        scale = float(jnp.max(jnp.abs(fd)))
        assert scale > 0
        np.testing.assert_allclose(jac[..., i], fd, rtol=1e-5, atol=1e-6 * scale)


def test_reverse_mode_memory_does_not_grow_with_the_ray_count():
    """The chunk body is checkpointed: the gradient's temporaries for 4 and 32 chunks of
    rays differ by far less than one chunk's worth of per-ray values."""
    chunk = 1024

    def temp_bytes(samples):
        def loss(p):
            img = tsjax.render(scope_of(p, "orthoscopic"), (4, 4), wavelength_bins=64,
                               sampler=tsjax.Quadrature(1, samples), chunk_size=chunk)
            return img.lab.sum()

        compiled = jax.jit(jax.grad(loss)).lower(P).compile()
        return compiled.memory_analysis().temp_size_in_bytes

    small, large = temp_bytes(4), temp_bytes(32)  # 4 and 32 chunks
    assert large - small < chunk * 8, (small, large)


def test_ray_counts_share_compiled_programs():
    scope = tsjax.Microscope(tsjax.Plate(tsjax.mineral("calcite"), 30.0, 60.0, 20.0))
    trace = _render._compiled_trace(jax.default_backend(), False)
    kw = dict(shape=(4, 5), key=jax.random.key(3))
    a = tsjax.render(scope, n_rays=300_000, **kw)  # 5 chunks of 2^16, padded to 8
    before = trace._cache_size(), _render._collect._cache_size()
    b = tsjax.render(scope, n_rays=450_001, **kw)  # 7 chunks, padded to 8
    assert (trace._cache_size(), _render._collect._cache_size()) == before
    assert a.n_rays == 300_000 and b.n_rays == 450_001
    # the padding changes nothing: another batching of the same rays gives the same image
    c = tsjax.render(scope, n_rays=300_000, chunk_size=2**15, batch_size=2**17, **kw)
    np.testing.assert_allclose(c.spectrum, a.spectrum, rtol=1e-6)


# ------------------------------------------------------------------------------------------
# Valid ranges


@pytest.fixture
def fresh_warnings(monkeypatch):
    monkeypatch.setattr(_render, "_WARNED", set())


def _render_with(material, **kw):
    scope = tsjax.Microscope(tsjax.Plate(material, 30.0, 90.0, 45.0))
    return tsjax.render(scope, shape=(1, 1), sampler=tsjax.Quadrature(1, 1),
                        wavelength_bins=4, **kw)


def test_extrapolated_formula_warns_once(fresh_warnings):
    rutile = tsjax.mineral("rutile")  # DeVore (1951): 430–1530 nm
    with pytest.warns(tsjax.ValidRangeWarning, match="rutile.*430.*extrapolated"):
        _render_with(rutile)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _render_with(rutile)  # once per material per process
        _render_with(rutile, wavelengths_nm=[500.0, 600.0])
        _render_with(tsjax.mineral("quartz"))  # Ghosh (1999) covers 198–2050 nm


def test_constant_entry_warns_about_dispersion_except_at_its_line(fresh_warnings):
    beryl = tsjax.mineral("beryl")  # (589.3, 589.3): sodium-D indices, no dispersion
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _render_with(beryl, wavelengths_nm=[589.3])
        _render_with(beryl, wavelengths_nm=[589.0])
    with pytest.warns(tsjax.ValidRangeWarning, match="beryl.*589.3 nm values with no dis"):
        _render_with(beryl)


def test_accessory_material_and_silencing(fresh_warnings):
    narrow = tsjax.UniaxialMaterial(1.55, 1.56, name="narrow-test", valid_range_nm=(500, 600))
    plate = tsjax.RetarderPlate(550.0, dispersion=narrow)
    scope = tsjax.Microscope(tsjax.Plate(tsjax.mineral("quartz"), 30.0, 90.0, 45.0),
                             accessory=plate)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", category=tsjax.ValidRangeWarning)
        tsjax.render(scope, shape=(1, 1), sampler="quadrature", wavelength_bins=4)


# ------------------------------------------------------------------------------------------
# The persistent compilation cache


@pytest.fixture
def jax_cache_config():
    keys = ("jax_compilation_cache_dir", "jax_enable_compilation_cache",
            "jax_persistent_cache_min_compile_time_secs")
    saved = {k: getattr(jax.config, k) for k in keys}
    yield
    for k, v in saved.items():
        jax.config.update(k, v)
    from jax.experimental.compilation_cache import compilation_cache

    compilation_cache.reset_cache()


def test_enable_compilation_cache(tmp_path, monkeypatch, jax_cache_config):
    for name in ("TSJAX_NO_CACHE", "TSJAX_CACHE_DIR", "JAX_COMPILATION_CACHE_DIR"):
        monkeypatch.delenv(name, raising=False)
    path = tsjax.enable_compilation_cache(tmp_path / "c", min_compile_time_secs=0.25)
    assert path == str(tmp_path / "c") and os.path.isdir(path)
    assert jax.config.jax_compilation_cache_dir == path
    assert jax.config.jax_persistent_cache_min_compile_time_secs == 0.25
    # on import: the user's own directory is kept, and the off switches are respected
    jax.config.update("jax_compilation_cache_dir", "/somewhere/of/theirs")
    assert _cache._enable_compilation_cache_on_import() is None
    assert jax.config.jax_compilation_cache_dir == "/somewhere/of/theirs"
    jax.config.update("jax_compilation_cache_dir", None)
    for name, value in (("TSJAX_NO_CACHE", "1"), ("TSJAX_CACHE_DIR", "")):
        with monkeypatch.context() as m:
            m.setenv(name, value)
            assert _cache._enable_compilation_cache_on_import() is None
            assert not jax.config.jax_compilation_cache_dir
    monkeypatch.setenv("TSJAX_CACHE_DIR", str(tmp_path / "d"))
    assert _cache._enable_compilation_cache_on_import() == str(tmp_path / "d")
    monkeypatch.delenv("TSJAX_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _cache._default_cache_dir().startswith(str(tmp_path / "xdg" / "tsjax" / "jax"))


def test_cache_enabled_on_import_in_a_fresh_process(tmp_path):
    code = "import jax, tsjax; print(jax.config.jax_compilation_cache_dir)"
    env = dict(os.environ, TSJAX_CACHE_DIR=str(tmp_path))
    for name in ("TSJAX_NO_CACHE", "JAX_COMPILATION_CACHE_DIR"):
        env.pop(name, None)
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == str(tmp_path)


def test_hot_kernels_ask_for_full_optimisation(monkeypatch):
    """The suite runs with `jax_disable_most_optimizations` (conftest); the hot kernels ask
    for XLA's full optimisation whatever it says, and on CPU for 512-bit vectors unless
    ``TSJAX_NO_WIDE_VECTORS`` is set or the kernel declines them; XLA's classic fusion
    emitters unless the kernel asks for the new ones (the render's trace does)."""
    from tsjax.internal import kernel_options

    monkeypatch.delenv("TSJAX_NO_WIDE_VECTORS", raising=False)
    full = kernel_options()
    assert full["xla_backend_optimization_level"] == 3
    assert full["xla_llvm_disable_expensive_passes"] is False
    assert full["xla_cpu_prefer_vector_width"] == 512
    assert full["xla_cpu_use_fusion_emitters"] is False
    assert kernel_options(fusion_emitters=True)["xla_cpu_use_fusion_emitters"] is True
    assert "xla_cpu_prefer_vector_width" not in kernel_options(wide_vectors=False)
    # the render's trace is compiled with the full options and the new emitters, and XLA
    # takes them
    asked = []
    monkeypatch.setattr(_render, "kernel_options",
                        lambda **kw: asked.append(kw) or kernel_options(**kw))
    trace = _render._compiled_trace.__wrapped__(jax.default_backend(), False)
    assert asked == [dict(fusion_emitters=True)]
    monkeypatch.setenv("TSJAX_NO_WIDE_VECTORS", "1")
    assert "xla_cpu_prefer_vector_width" not in kernel_options()
    scope = tsjax.Microscope(tsjax.Plate(tsjax.mineral("quartz"), 30.0, 45.0, 10.0))
    monkeypatch.setattr(_render, "_compiled_trace", lambda backend, nested: trace)
    img = tsjax.render(scope, (2, 2), sampler="quadrature")
    assert np.isfinite(np.asarray(img.spectrum)).all()
