"""Many targets: `fitting.map._solve._fit_one` vmapped and compiled once per stack setup,
run over host tiles, each tile sharded over the JAX devices (memory bounded by the
tile)."""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from tsjax.internal import kernel_options

from ._physics import _Setup
from ._solve import _fit_one


@functools.cache
def _compiled(setup: _Setup, refine_alternative: bool):
    def batch(target, weight, extra, gains, data):
        return jax.vmap(_fit_one, in_axes=(0, 0, 0, None, None, None, None))(
            target, weight, extra, gains, data, setup, refine_alternative)
    return jax.jit(batch, compiler_options=kernel_options(wide_vectors=False))


def _run_tiled(setup, target, weight, gains, data, tile, devices, progress=False,
               refine_alternative=False, extra=None):
    """`_fit_one` over (P, N, 3) targets, in host tiles of ``tile`` pixels per device,
    each tile sharded over ``devices``: memory is bounded by the tile, whatever P."""
    n_dev = len(devices)
    fn = _compiled(setup, refine_alternative)
    mesh = Mesh(np.asarray(devices), ("p",))
    shard = NamedSharding(mesh, PartitionSpec("p"))
    repl = NamedSharding(mesh, PartitionSpec())
    data_r = jax.device_put(data, repl)
    gains_r = jax.device_put(gains, repl)
    p = target.shape[0]
    if extra is None:
        extra = np.zeros((p, 0, 2))
    # batches of a power of two of pixels (at least 256 a device, at most the tile): a
    # few compiled programs serve every map size
    block = n_dev * min(tile, max(256, 1 << (max(math.ceil(p / n_dev), 1) - 1).bit_length()))
    outs = []
    dtype = jnp.result_type(float)
    starts = range(0, p, block)
    if progress:
        from tqdm import tqdm
        starts = tqdm(starts, desc="fit_orthoscopic_map", unit="tile")
    for s in starts:
        t, w, e = target[s:s + block], weight[s:s + block], extra[s:s + block]
        pad = block - t.shape[0]
        if pad:
            t, w, e = (np.concatenate([a, np.zeros((pad,) + a.shape[1:])]) for a in (t, w, e))
        out = fn(*(jax.device_put(jnp.asarray(a, dtype), shard) for a in (t, w, e)),
                 gains_r, data_r)
        outs.append([np.asarray(o)[: len(t) - pad] for o in out])
    return [np.concatenate([o[k] for o in outs]) for k in range(4)]
