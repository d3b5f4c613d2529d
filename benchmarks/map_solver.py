"""The map's damped Gauss–Newton against the fitting engine, on one map's pixels: the
measurement behind `fitting.map._solve`'s choice of its own solver.

From the same perturbed starts, with the same residual and the same number of steps:

- (a) the map's `_gauss_newton`, vmapped over the pixels in one compiled program;
- (b) the engine's `solve`, called once a pixel, as every fit case calls it;
- (c) the engine's solver under vmap: optimistix's Levenberg–Marquardt on the engine's
  materialised forward-mode Jacobian, vmapped over the same pixels.

    python benchmarks/map_solver.py [--steps 10] [--pixels 256]

Prints the compile (with the first run) and the run time a pixel of each, and the median
cost each reaches.
"""

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

import fitting
import tsjax
from fitting.core import _engine
from fitting.core._params import Param
from fitting.map import _physics, _solve

SIZE = 24
POLARS = [0.0, 22.5, 45.0, 67.5, 22.5, 67.5, 22.5, 67.5]
BEAMS = [None] * 4 + [(0.15, 0.0), (0.0, 0.15), (-0.15, 0.0), (0.0, -0.15)]
ENGINE_PIXELS = 32  # (b) is timed on this many pixels and scaled


def _problem():
    """A quartz section's 8-image fabric-analyser stack, fitted once by the map."""
    sec = tsjax.voronoi_section(tsjax.mineral("quartz"), 6, 10.0 * SIZE, jax.random.key(4),
                                (SIZE, SIZE), 30.0)
    images = []
    for i, (p, k) in enumerate(zip(POLARS, BEAMS, strict=True)):
        kw = {} if k is None else {"illumination": k}
        scope = tsjax.Microscope(sec, field_of_view_um=10.0 * SIZE, polarizer_deg=p,
                                 analyzer_deg=p + 90.0, **kw)
        img = tsjax.render(scope, shape=(SIZE, SIZE), n_rays=SIZE * SIZE * 160,
                           key=jax.random.key(i))
        images.append(fitting.degrade(np.asarray(img.linear_rgb), seed=i, noise=0.01))
    return fitting.fit_orthoscopic_map(np.stack(images), polarizer_deg=POLARS,
                                       illumination=BEAMS, material="quartz",
                                       thickness_um=30.0)


def _timed(f, *args):
    t0 = time.perf_counter()
    jax.block_until_ready(f(*args))
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    out = jax.block_until_ready(f(*args))
    return out, first, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--pixels", type=int, default=256)
    args = ap.parse_args()
    steps, n = args.steps, args.pixels

    omap = _problem()
    prob = omap._problem
    setup, data, gains = prob["setup"], prob["data"], prob["gains"]
    target, weight = jnp.asarray(prob["target"][:n]), jnp.asarray(prob["valid"][:n])
    tilt = np.deg2rad(omap.tilt_deg.reshape(-1)[:n])
    az = np.deg2rad(omap.azimuth_deg.reshape(-1)[:n])
    u0 = np.tan(tilt / 2)[:, None] * np.stack([np.cos(az), np.sin(az)], -1)
    u0 = jnp.asarray(u0 + np.random.default_rng(0).normal(0, 0.05, u0.shape), target.dtype)

    # (a) the map's own
    fa = jax.jit(jax.vmap(lambda u, t, w: _solve._gauss_newton(u, t, w, gains, data, setup,
                                                               steps)))
    (_, cost_a, _), first_a, run_a = _timed(fa, u0, target, weight)

    # (c) the engine's solver, vmapped
    def residual(u, args):
        return _physics._residual(u, args[0], args[1], gains, data, setup)

    solver = optx.LevenbergMarquardt(rtol=1e-4, atol=1e-6)
    flat = _engine._with_materialised_jacobian(residual, lambda z: z)

    def one(u, t, w):
        sol = optx.least_squares(flat, solver, u, args=(t, w), max_steps=steps, throw=False)
        r = residual(sol.value, (t, w))
        return jnp.sum(r * r)

    cost_c, first_c, run_c = _timed(jax.jit(jax.vmap(one)), u0, target, weight)

    # (b) the engine's solve, a call a pixel
    def model(values, d):
        u = jnp.stack([values["u0"], values["u1"]])
        return _engine.Prediction(_physics._model(u, d, setup) * gains[None, :])

    spec = {"u0": Param(0.0, True, "real"), "u1": Param(0.0, True, "real")}
    camera = _engine.Camera("none", background=False)

    def solve(i):
        return _engine.solve(model, lambda values, d: dict(values), spec, data, target[i],
                             weight[i], {"u0": float(u0[i, 0]), "u1": float(u0[i, 1])},
                             camera=camera, max_steps=steps, n_refine=1)

    t0 = time.perf_counter()
    solve(0)
    first_b = time.perf_counter() - t0
    m = min(ENGINE_PIXELS, n)
    t0 = time.perf_counter()
    cost_b = [float(solve(i).costs[0]) for i in range(m)]
    run_b = (time.perf_counter() - t0) / m * n

    print(f"{n} pixels, {steps} steps, {jax.devices()[0].platform}, "
          f"{jnp.result_type(float)}")
    rows = [("(a) the map's Gauss–Newton, vmapped", first_a, run_a, np.median(cost_a)),
            ("(b) the engine's solve, a call a pixel", first_b, run_b, np.median(cost_b)),
            ("(c) the engine's solver, vmapped", first_c, run_c, np.median(cost_c))]
    for name, first, run, cost in rows:
        print(f"{name:40s} compile and first run {first:6.1f} s, "
              f"{1e3 * run / n:7.3f} ms a pixel, median cost {cost:.4g}")
    print(f"(b) on the first {m} pixels; (a) there: median cost "
          f"{np.median(np.asarray(cost_a)[:m]):.4g}")


if __name__ == "__main__":
    main()
