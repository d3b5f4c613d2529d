"""Argument conversion and validation shared by the scene objects.

Wrong shapes or settings raise `ValueError` naming the argument. Values are checked
when they are concrete; inside `jit` or `grad` they are tracers and cannot be inspected
here: a wave that cannot propagate, or an index a dispersion formula makes unphysical,
then gives NaN (a host-callback error would keep the program out of JAX's persistent
compilation cache).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["as_float_array", "check_finite", "common_float_dtype", "host_array"]


def host_array(x, dtype=None) -> jax.Array:
    """A concrete value (a number, a list, a NumPy or a concrete JAX array) as a JAX array
    of ``dtype``, converted on the host (a copy) and put on the device: no XLA program is
    compiled or looked up for it. ``jnp.asarray`` runs one per dtype and shape (a staging
    copy, a conversion), which in a fresh process costs a lowering and a cache lookup
    each: a command-line render made ~40 of them before the tracer ran."""
    return jax.device_put(np.array(x, dtype=dtype))


def as_float_array(x) -> jax.Array:
    """``x`` as a JAX array, keeping the dtype of a floating array (so float32 inputs stay
    float32 when x64 is on) and using the default float dtype otherwise."""
    if isinstance(x, (jax.Array, np.ndarray)) and jnp.issubdtype(x.dtype, jnp.floating):
        return jnp.asarray(x)
    if isinstance(x, float):
        return jnp.asarray(x)  # weakly typed: it adopts the dtype of what it meets
    if isinstance(x, jax.Array):  # an integer array, or traced
        return jnp.asarray(x, dtype=jnp.result_type(float))
    return host_array(x, jnp.result_type(float))  # numbers, lists, integer NumPy arrays


def check_finite(name: str, value, minimum: float | None = None) -> None:
    """Raise ValueError naming ``name`` if a concrete value is NaN/inf or below minimum."""
    if isinstance(value, jax.core.Tracer):
        return
    v = np.asarray(value)
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {v}")
    if minimum is not None and np.any(v < minimum):
        raise ValueError(f"{name} must be >= {minimum}, got {v}")


def common_float_dtype(*arrays):
    """The widest floating dtype among the strongly typed ``arrays`` (weakly typed Python
    scalars adapt), chosen explicitly so that strict dtype promotion never has to."""
    strong = [a.dtype for a in arrays if not getattr(a, "weak_type", False)]
    if not strong:
        return jnp.result_type(float)
    return max(strong, key=lambda d: jnp.finfo(d).bits)
