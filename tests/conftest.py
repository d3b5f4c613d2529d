"""Strict numerics for the whole suite: x64 available, strict dtype promotion, and rank
promotion raises (so a wavelength axis cannot broadcast silently against a pixel axis)."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")
# Every program goes into the persistent compilation cache, however quickly it compiled:
# the suite's processes (two workers, the notebooks' kernels, the command line's
# subprocesses, which inherit the variable) then compile each small eager operation once
# between them, and a warm run compiles none. Measured on 2 cores: the whole suite warm
# 561 → 418 s, cold 1024 → 1001 s (tests/test_cli.py alone, cold: 160 → 136 s).
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")
# The suite compiles thousands of programs and runs most of them a few times: XLA's
# optimisation passes cost more than they save (JAX's own switch for that case, inherited by
# the same subprocesses). The hot kernels (the render's trace, the fits' Jacobians, starts
# and solvers, the map's batches) compile fully optimised regardless
# (`tsjax.internal.kernel_options`), so a fit runs as fast as users' do. The programs
# compute the same values up to rounding; tolerances are the dtype's. Measured on 2 cores,
# cold, on test_render, test_biaxial, test_plane_wave, test_absorption,
# test_optical_activity and test_fit_orthoscopic: 267 and 266 s → 227 s (every program
# unoptimised: 191 s, but the fit tests then run up to twice as long: 15 → 31 s).
os.environ.setdefault("JAX_DISABLE_MOST_OPTIMIZATIONS", "1")
# XLA's classic fusion emitters for every program that does not choose (the render's trace
# asks for the new ones: `tsjax.internal.kernel_options`). The new MLIR emitters cost
# compilation time that the suite's few runs of each program never earn back. Measured on 2
# cores, cold, on the six modules above: 227 → 161 s (every program classic, the trace too:
# 149 s); the whole suite 860–962 s → 730 s.
if "xla_cpu_use_fusion_emitters" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "")
                               + " --xla_cpu_use_fusion_emitters=false").strip()

import jax  # noqa: E402
import pytest  # noqa: E402

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")
jax.config.update("jax_numpy_rank_promotion", "raise")
jax.config.update("jax_persistent_cache_min_compile_time_secs",  # were JAX imported before
                  float(os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"]))


# The scopes that take longest, longest first (seconds with a cold compilation cache on a
# 2-core machine: 250, 235, 190, 160, 130, 130, 95, 80, 55). pyproject runs pytest-xdist
# with `--dist loadscope --no-loadscope-reorder`: scopes are handed out in collection
# order, so the long ones start first and the many short ones fill in at the end
# (longest-processing-time-first). xdist's own reordering, by the number of tests in a
# scope, started the notebooks (6 tests, 280 s) last, and one worker ran them alone.
_LONGEST_FIRST = (
    "tests/test_fit_conoscopic.py", "tests/test_cli.py", "tests/test_map.py",
    "tests/test_fit_biaxial.py", "tests/test_biaxial.py", "tests/test_photographs.py",
    "tests/test_fit_orthoscopic.py",
    "tests/test_notebooks.py::Test_05", "tests/test_notebooks.py::Test_03",
    "tests/test_notebooks.py::Test_04",
)


def _rank(item):
    for i, prefix in enumerate(_LONGEST_FIRST):
        if item.nodeid.startswith(prefix):
            return i
    return len(_LONGEST_FIRST)


def pytest_collection_modifyitems(config, items):
    items.sort(key=_rank)  # stable: the rest keep their order


@pytest.fixture
def float32():
    """One test in JAX's default precision (x64 off), as users run it: a float32 fit at
    its documented tolerances and at float32's speed (the biaxial fit test: 58 → 42 s)."""
    with jax.enable_x64(False):
        yield
