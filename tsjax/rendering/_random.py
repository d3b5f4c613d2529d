"""Counter-based random numbers for the ray loop.

`jax.random` on CPU spends about half of a simple ray kernel in its rolled threefry loop.
The tracer instead hashes a ray's global index with a per-render seed, using the
"triple32" integer hash (C. Wellons' hash-prospector, bias ≈ 0.021), which avalanches
well enough that consecutive counters give independent-looking uniforms. The seeds come
from the user's JAX key through `jax.random`, so the same key gives the same image.
"""

from __future__ import annotations

import jax.numpy as jnp

__all__ = ["hash32", "uniform01", "ray_uniforms"]


def hash32(x):
    """The triple32 avalanche hash of uint32 values."""
    x = x ^ (x >> 17)
    x = x * jnp.uint32(0xED5AD4BB)
    x = x ^ (x >> 11)
    x = x * jnp.uint32(0xAC4C1B51)
    x = x ^ (x >> 15)
    x = x * jnp.uint32(0x31848BAB)
    return x ^ (x >> 14)


def uniform01(bits, dtype):
    """Uniform floats in [0, 1) from the top 24 bits of uint32 ``bits``."""
    return (bits >> 8).astype(dtype) * jnp.asarray(2.0**-24, dtype)


def ray_uniforms(counter, seeds, n: int, dtype):
    """``n`` uniforms in [0, 1) per uint32 ray counter: a tuple of arrays.

    Stream k is ``hash(counter ^ s_k)``: one hash per stream, and a stream that the
    physics does not use costs nothing (XLA drops it).
    """
    return tuple(uniform01(hash32(counter ^ seeds[k]), dtype) for k in range(n))
