"""Transmission of plane-wave modes across a planar interface (one pass, no multiple
reflections), from the continuity of the tangential E and H fields.

A medium is described, for one transverse wave vector, by the tangential fields of its
two forward modes and of its two backward modes, each as 2 × 2 matrices whose rows are
the x and y components and whose columns are the modes. With the backward admittance
``W = B_H B_E⁻¹`` of the left medium the reflected waves drop out and

    t = (F_H^R − W F_E^R)⁻¹ (F_H^L − W F_E^L) u,      r = B_E⁻¹ (F_E^R t − F_E^L u),

for forward amplitudes ``u`` incident from the left. All matrices are real for
propagating waves in lossless media, so this is real 2 × 2 algebra.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

__all__ = ["ModeSet", "transmission", "reflection", "inv2", "matmul2"]


class ModeSet(NamedTuple):
    """Fields of a medium's modes for one transverse wave vector.

    ``e_fwd, h_fwd, e_bwd, h_bwd``: (..., 3, 2) unit-amplitude E and H of the forward
    and backward modes (columns).
    """

    e_fwd: jnp.ndarray
    h_fwd: jnp.ndarray
    e_bwd: jnp.ndarray
    h_bwd: jnp.ndarray


def matmul2(a, b):
    """Batched 2 × 2 matrix product, written out elementwise (XLA fuses it; a batched
    dot of 2 × 2 matrices would not be)."""
    rows = [
        jnp.stack([a[..., i, 0] * b[..., 0, k] + a[..., i, 1] * b[..., 1, k] for k in range(2)],
                  axis=-1)
        for i in range(2)
    ]
    return jnp.stack(rows, axis=-2)


def inv2(m):
    """Inverse of batched 2 × 2 matrices by the adjugate."""
    a, b = m[..., 0, 0], m[..., 0, 1]
    c, d = m[..., 1, 0], m[..., 1, 1]
    det = a * d - b * c
    adj = jnp.stack([jnp.stack([d, -b], -1), jnp.stack([-c, a], -1)], -2)
    return adj / det[..., None, None]


def _tangential(f):
    return f[..., :2, :]


def transmission(left: ModeSet, right: ModeSet):
    """2 × 2 matrix from forward mode amplitudes on the left to those on the right."""
    w = matmul2(_tangential(left.h_bwd), inv2(_tangential(left.e_bwd)))
    lhs = _tangential(right.h_fwd) - matmul2(w, _tangential(right.e_fwd))
    rhs = _tangential(left.h_fwd) - matmul2(w, _tangential(left.e_fwd))
    return matmul2(inv2(lhs), rhs)


def reflection(left: ModeSet, right: ModeSet, t):
    """2 × 2 matrix from forward amplitudes on the left to the reflected (backward)
    amplitudes on the left, given the transmission matrix ``t``."""
    return matmul2(
        inv2(_tangential(left.e_bwd)),
        matmul2(_tangential(right.e_fwd), t) - _tangential(left.e_fwd),
    )
