"""Statistical checks of the counter-based generator (`hash32`, `uniform01`,
`ray_uniforms`) over 2^20 consecutive ray counters.

Tolerances: with N = 2^20 samples the standard error of a mean is 0.289/1024 ≈ 2.8e-4, of
a variance ≈ 7.4e-5 / √(N/…) ≈ 8e-5 and of a correlation coefficient 1/1024 ≈ 1e-3; the
bounds below are 5–7 standard errors. A chi-square statistic with k bins has mean ≈ k and
standard deviation ≈ √(2k); the bound k + 6√(2k) is generous but catches a broken hash.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from tsjax.rendering import _random

# Compiled once per shape (eager JAX would compile each of the hash's ops on its own).
hash32 = jax.jit(_random.hash32)
uniform01 = jax.jit(_random.uniform01, static_argnums=1)
ray_uniforms = jax.jit(_random.ray_uniforms, static_argnums=(2, 3))

N = 2**20
SEEDS = (0x12345678, 0x9ABCDEF0, 0x00000007, 0xDEADBEEF)


def triple32_reference(x: int) -> int:
    """Wellons' triple32, in Python integers (independent of the JAX uint32 arithmetic)."""
    m = 0xFFFFFFFF
    x ^= x >> 17
    x = (x * 0xED5AD4BB) & m
    x ^= x >> 11
    x = (x * 0xAC4C1B51) & m
    x ^= x >> 15
    x = (x * 0x31848BAB) & m
    return x ^ (x >> 14)


@functools.lru_cache(maxsize=4)
def streams(seeds=SEEDS):
    counter = jnp.arange(N, dtype=jnp.uint32)
    out = ray_uniforms(counter, jnp.asarray(seeds, dtype=jnp.uint32), len(seeds), jnp.float64)
    return tuple(np.asarray(u) for u in out)


def chi2_uniform(u, bins):
    counts = np.bincount(np.floor(u * bins).astype(np.int64), minlength=bins)
    assert counts.size == bins
    expected = u.size / bins
    return float(((counts - expected) ** 2 / expected).sum())


def chi2_bound(bins):
    return bins + 6 * np.sqrt(2 * bins)


# ------------------------------------------------------------------------------------------
# The hash itself


def test_hash32_matches_python_reference():
    xs = [0, 1, 2, 3, 255, 256, 65535, 2**31 - 1, 2**31, 0xDEADBEEF, 0xFFFFFFFE, 0xFFFFFFFF]
    got = np.asarray(hash32(jnp.asarray(xs, dtype=jnp.uint32)))
    assert got.dtype == np.uint32
    assert [int(v) for v in got] == [triple32_reference(x) for x in xs]


def test_hash32_is_a_bijection_on_consecutive_counters():
    h = np.asarray(hash32(jnp.arange(N, dtype=jnp.uint32)))
    assert np.unique(h).size == N


def test_hash32_avalanche():
    """Flipping one input bit flips about half the output bits."""
    x = jnp.arange(4096, dtype=jnp.uint32) * jnp.uint32(2654435761)
    h0 = np.asarray(hash32(x))
    for bit in (0, 7, 16, 31):
        h1 = np.asarray(hash32(x ^ jnp.uint32(1 << bit)))
        flips = np.unpackbits((h0 ^ h1).view(np.uint8)).mean() * 32
        assert 15.0 < flips < 17.0, (bit, flips)


# ------------------------------------------------------------------------------------------
# uniform01


@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float64])
def test_uniform01_range_and_extremes(dtype):
    bits = jnp.asarray([0, 255, 256, 0x80000000, 0xFFFFFFFF], dtype=jnp.uint32)
    u = np.asarray(uniform01(bits, dtype))
    assert u.dtype == dtype
    np.testing.assert_array_equal(u, [0.0, 0.0, 2.0**-24, 0.5, 1.0 - 2.0**-24])
    assert u.max() < 1.0  # strictly below 1 even in float32


# ------------------------------------------------------------------------------------------
# ray_uniforms


def test_deterministic_and_in_range():
    a, b = streams(), streams()
    again = ray_uniforms(jnp.arange(N, dtype=jnp.uint32), jnp.asarray(SEEDS, jnp.uint32),
                         len(SEEDS), jnp.float64)
    for u, v, w in zip(a, b, again, strict=True):
        assert u.shape == (N,)
        np.testing.assert_array_equal(u, v)
        np.testing.assert_array_equal(u, np.asarray(w))
        assert u.min() >= 0.0 and u.max() < 1.0


def test_ray_uniforms_float32():
    u = ray_uniforms(jnp.arange(1024, dtype=jnp.uint32), jnp.asarray(SEEDS, jnp.uint32), 2,
                     jnp.float32)
    assert len(u) == 2 and all(x.dtype == jnp.float32 for x in u)
    f64 = streams()[:2]
    for a, b in zip(u, f64, strict=True):
        np.testing.assert_array_equal(np.asarray(a, np.float64), b[:1024])  # exact: 24 bits


def test_stream_is_hash_of_counter_xor_seed():
    c = jnp.arange(16, dtype=jnp.uint32)
    (u,) = ray_uniforms(c, jnp.asarray([0xABCDEF01], jnp.uint32), 1, jnp.float64)
    ref = [(triple32_reference(i ^ 0xABCDEF01) >> 8) * 2.0**-24 for i in range(16)]
    np.testing.assert_array_equal(np.asarray(u), ref)


@pytest.mark.parametrize("k", range(len(SEEDS)))
def test_moments(k):
    u = streams()[k]
    assert abs(u.mean() - 0.5) < 0.002
    assert abs(u.var() - 1 / 12) < 0.002
    # tighter, still > 5 standard errors
    assert abs(u.mean() - 0.5) < 5 * np.sqrt(1 / 12 / N)


@pytest.mark.parametrize("k", range(len(SEEDS)))
def test_chi_square_64_bins(k):
    assert chi2_uniform(streams()[k], 64) < chi2_bound(64)


@pytest.mark.parametrize("k", range(len(SEEDS)))
def test_lag1_autocorrelation(k):
    u = streams()[k]
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 0.005


def test_streams_uncorrelated():
    s = streams()
    for i in range(len(s)):
        for j in range(i + 1, len(s)):
            assert abs(np.corrcoef(s[i], s[j])[0, 1]) < 0.005, (i, j)


def test_pairs_fill_a_16_by_16_grid():
    u0, u1 = streams()[:2]
    cell = np.floor(u0 * 16).astype(np.int64) * 16 + np.floor(u1 * 16).astype(np.int64)
    counts = np.bincount(cell, minlength=256)
    expected = N / 256
    assert counts.min() > 0
    assert ((counts - expected) ** 2 / expected).sum() < chi2_bound(256)


def test_consecutive_pairs_of_one_stream_fill_the_grid():
    """Lag-1 pairs (u[i], u[i+1]) of one stream: the counter increment must not leave a
    lattice structure."""
    u = streams()[0]
    cell = np.floor(u[:-1:2] * 16).astype(np.int64) * 16 + np.floor(u[1::2] * 16).astype(np.int64)
    counts = np.bincount(cell, minlength=256)
    expected = cell.size / 256
    assert ((counts - expected) ** 2 / expected).sum() < chi2_bound(256)


def test_different_seeds_give_different_streams():
    a = streams()[0]
    b = streams(seeds=(SEEDS[0] ^ 1,))[0]
    assert not np.array_equal(a, b)
    assert np.mean(a == b) < 1e-3
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.005


def test_counter_offset_shifts_the_stream():
    """The stream depends on the global counter only: an offset batch continues it."""
    full = streams()[0]
    (tail,) = ray_uniforms(jnp.arange(N // 2, N, dtype=jnp.uint32),
                           jnp.asarray(SEEDS[:1], jnp.uint32), 1, jnp.float64)
    np.testing.assert_array_equal(np.asarray(tail), full[N // 2:])
