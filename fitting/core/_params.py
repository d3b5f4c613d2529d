"""Named fit parameters, free or fixed, in unconstrained coordinates.

A fit's parameters are a dict ``name → Param``. Each has a value in the unit the fit
works in, whether it is free, and a *kind* that says how it is mapped to an unconstrained
real number for the solver — bounds come from the map, never from clipping:

- ``"real"``: the value itself (pixel coordinates, unit-vector components);
- ``"log"``: a positive value as its logarithm (thickness, retardation, blur, gamma);
- ``"square"``: a non-negative value as ``u²`` (stray light, blur: quantities whose
  best value may be exactly 0, which ``"log"`` would chase to −∞ without converging);
- ``"angle"``: degrees, handled in radians (periodic: the solver may wander past 360°,
  the value is wrapped when it is reported);
- ``("bounded", lo, hi)``: ``lo + (hi − lo) · sigmoid(u)`` (a mean index, a plate's
  retardation within its makers' range).

New specimen kinds add names to the dict; nothing else changes.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["Param", "free", "fixed", "to_unconstrained", "from_unconstrained"]


class Param(NamedTuple):
    """One parameter: ``value`` (fit units), ``free`` (fitted or held), ``kind``."""

    value: float
    free: bool = True
    kind: object = "real"


def free(value, kind="real") -> Param:
    return Param(float(value), True, kind)


def fixed(value, kind="real") -> Param:
    return Param(float(value), False, kind)


def _forward(kind, value):
    """Fit units → unconstrained."""
    if kind == "real":
        return value
    if kind == "log":
        return jnp.log(value)
    if kind == "square":
        return jnp.sqrt(value)
    if kind == "angle":
        return jnp.deg2rad(value)
    _, lo, hi = kind
    p = (value - lo) / (hi - lo)
    return jnp.log(p) - jnp.log1p(-p)


def _inverse(kind, u):
    """Unconstrained → fit units."""
    if kind == "real":
        return u
    if kind == "log":
        return jnp.exp(u)
    if kind == "square":
        return u * u
    if kind == "angle":
        return jnp.rad2deg(u)
    _, lo, hi = kind
    return lo + (hi - lo) * jax.nn.sigmoid(u)


def check_kind(name, kind, value):
    """Raise ValueError naming ``name`` if ``kind`` is unknown or ``value`` outside its
    domain (a log needs > 0, a square ≥ 0, a bounded value its open interval)."""
    if kind in ("real", "angle"):
        return
    if kind == "square":
        if not value >= 0:
            raise ValueError(f"{name} must be >= 0, got {value}")
        return
    if kind == "log":
        if not value > 0:
            raise ValueError(f"{name} must be > 0, got {value}")
        return
    if not (isinstance(kind, tuple) and len(kind) == 3 and kind[0] == "bounded"):
        raise ValueError(f"{name}: unknown parameter kind {kind!r}")
    if not kind[1] < value < kind[2]:
        raise ValueError(f"{name} must lie in ({kind[1]}, {kind[2]}), got {value}")


def to_unconstrained(spec: dict[str, Param], values=None) -> dict:
    """The free parameters of ``spec`` (or ``values``, a dict of fit-unit values for
    them) in unconstrained coordinates: a dict ``name → scalar array``."""
    out = {}
    for name, p in spec.items():
        if not p.free:
            continue
        v = p.value if values is None else values[name]
        if not isinstance(v, jax.core.Tracer):
            arr = np.asarray(v, float)
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}: the start value must be finite, got {v}")
            for x in np.unique(arr):
                check_kind(name, p.kind, float(x))
        out[name] = _forward(p.kind, jnp.asarray(v, dtype=float))
    return out


def from_unconstrained(spec: dict[str, Param], y: dict, fixed_values: dict) -> dict:
    """Every parameter in fit units: the free ones from ``y``, the fixed ones from
    ``fixed_values`` (arrays, so that the same compiled fit serves other values)."""
    return {
        name: _inverse(p.kind, y[name]) if p.free else fixed_values[name]
        for name, p in spec.items()
    }


def fixed_values(spec: dict[str, Param], dtype=float) -> dict:
    return {n: jnp.asarray(p.value, dtype) for n, p in spec.items() if not p.free}


def structure(spec: dict[str, Param]) -> tuple:
    """The hashable part of a spec (names, kinds, free flags): what a compiled fit
    depends on. Values are not part of it."""
    return tuple((n, p.kind, p.free) for n, p in spec.items())
