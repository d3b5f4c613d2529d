"""One target's fit (vectorised over targets by `fitting.map._tiles`): the extinction
direction in closed form, the order from the colour curve, the slow/fast and dip choices
by the whole stack's residual, then damped Gauss–Newton steps.

Why the map has its own damped Gauss–Newton, not the fitting engine's
(`fitting.core._engine.solve`, optimistix's Levenberg–Marquardt):

- The engine fits one target a call: it ranks the starts, runs one compiled refinement
  per kept start from the host, and computes the covariances (delta method, HAC sandwich)
  in NumPy. A map has 10⁵–10⁶ targets, which must go through one compiled program,
  vmapped over the pixels and sharded over the devices. Called once a pixel, the engine
  took 18 ms a pixel against this solver's 0.32 ms (56 times slower), after a 62 s
  compile against 13 s.
- Vmapped, the engine's solver (optimistix on the engine's materialised forward-mode
  Jacobian) reached the same costs but took 0.55 ms a pixel (1.7 times) after a 41 s
  compile: its while loop runs every pixel of a batch until the last one stops (and,
  as the engine's own docstring says, its branches all run under vmap), and jacfwd
  through the oblique Fresnel solution costs more evaluations of the model than the
  central differences of `_linearised`. Here a fixed number of steps runs in a scan.
- The engine solves the camera per target in closed form; a map's gains are common to
  the whole stack (`fitting.map._gains`), since a pixel's own gains would trade a
  first-order grey's brightness against its retardation.

Measured with ``benchmarks/map_solver.py`` (256 pixels of a 24 × 24 quartz section, 8
images, 10 steps from the same perturbed starts; float32 on 2 CPU cores shared with other
work, so the times are rough, the ratios less so). With the map's default of one step a
pixel (``--steps 1``): 0.009 ms a pixel here, 4.6 ms for the engine a call a pixel, 0.029
ms for its solver vmapped, whose one step left the median cost 30 times higher (0.13
against 0.004).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from ._physics import _CLIP, _images, _residual, _Setup

_FD_STEP = 1e-3  # in the parameters: tan(t/2) (0.1° of tilt) or ln Γ and radians


def _bound_residual(target, weight, gains, data, setup):
    """The residual of one target as a function of its parameters u (2,) alone."""
    return functools.partial(_residual, target=target, weight=weight, gains=gains, data=data,
                             setup=setup)


def _linearised(res, u):
    """``(J (M, 2), r (M,))``: the Jacobian of ``res`` at ``u`` by central differences, and
    the residual there. Through the oblique Fresnel solution jacfwd costs 11 evaluations
    of the model, central differences 4 (O(h²) ≈ 1e-6 relative; the residual is exact, so
    the optimum is not moved, only the path to it)."""
    return _differences(_at_steps(res, u))


def _at_steps(fn, u):
    """``fn`` (vmapped) at u + h e₁, u + h e₂, u − h e₁, u − h e₂ and u (h = `_FD_STEP`)."""
    e = _FD_STEP * jnp.eye(2, dtype=u.dtype)
    return jax.vmap(fn)(jnp.concatenate([u[None] + e, u[None] - e, u[None]]))


def _differences(rs):
    """``(J (M, 2), r (M,))`` from the residuals (5, M) of `_at_steps`."""
    return ((rs[:2] - rs[2:4]) / (2 * _FD_STEP)).T, rs[4]


def _gauss_newton(u, target, weight, gains, data, setup, steps):
    """``steps`` damped Gauss–Newton (Levenberg) steps, each kept only if it lowers the
    cost: ``(u, cost, JᵀJ)``, the normal matrix from the last linearisation (at the result
    when the last step was refused; else one step before it, which is what the standard
    errors need to first order). The map's own solver, not the engine's: see the module's
    docstring."""
    res = _bound_residual(target, weight, gains, data, setup)
    lin = functools.partial(_linearised, res)

    def step(carry, _):
        u, lam, cost, _ = carry
        jac, r = lin(u)
        a = jac.T @ jac
        g = jac.T @ r
        damp = a + lam * (jnp.diag(jnp.diag(a)) + 1e-9 * jnp.eye(2))
        du = -jnp.linalg.solve(damp, g)
        r_new = res(u + du)
        c_new = jnp.sum(r_new * r_new)
        better = c_new < jnp.sum(r * r)
        return (jnp.where(better, u + du, u), jnp.where(better, lam * 0.3, lam * 10.0),
                jnp.where(better, c_new, jnp.sum(r * r)), a), None

    if steps == 0:
        jac, r = lin(u)
        return u, jnp.sum(r * r), jac.T @ jac
    # the carry's scalars derived from u: under the map's vmap they are batched from the
    # start, so vmap's rule for the scan batches its body once, not twice (to find them)
    zero = 0.0 * u[0]
    init = (u, zero + 1e-3, zero, jnp.zeros((2, 2), u.dtype) + zero)
    (u, _, cost, ata), _ = jax.lax.scan(step, init, None, length=steps)
    return u, cost, ata


def _mirror(u, setup):
    """The same extinction, retardation and tilt with the c-axis dipping the other way."""
    return -u if setup.mode == "axis" else u


def _harmonic(target, weight, data, setup):
    """The extinction direction mod 90° (radians, in the stage-0 frame) and the colour at
    45° (3,) from the crossed normal-incidence images: I_c = K_c sin² 2(φ + θ − P)."""
    sel = np.asarray(setup.crossed)
    alpha = jnp.deg2rad(data["stage_deg"][sel] - data["polarizer_deg"][sel])
    t, w = target[sel], weight[sel]
    lum = t.sum(-1)
    a = jnp.stack([jnp.ones_like(alpha), jnp.cos(4 * alpha), jnp.sin(4 * alpha)], -1)
    aw = a * w[:, None]
    coef = jnp.linalg.solve(aw.T @ a + 1e-12 * jnp.eye(3), aw.T @ lum)
    phi = jnp.arctan2(coef[2], -coef[1]) / 4  # sin²2x = (1 − cos 4x)/2, x = φ + α
    s = jnp.sin(2 * (phi + alpha)) ** 2
    k = (s * w) @ t / jnp.maximum((s * s * w).sum(), 1e-12)
    return jnp.mod(phi, jnp.pi / 2), k


def _best_two(cost, gap):
    """Indices of the best minimum of ``cost`` (G,) and of the best one at least ``gap``
    grid steps away from it."""
    i1 = jnp.argmin(cost)
    far = jnp.abs(jnp.arange(cost.shape[0]) - i1) >= gap
    i2 = jnp.argmin(jnp.where(far, cost, jnp.inf))
    return jnp.stack([i1, i2])


def _params_of(grid_value, phi, dip, setup):
    """Parameters u from a curve value (tilt rad or ln Γ), an azimuth (rad) and a dip."""
    if setup.mode == "axis":
        r = jnp.tan(grid_value / 2)
        a = phi + jnp.where(dip > 0, 0.0, jnp.pi)
        return jnp.stack([r * jnp.cos(a), r * jnp.sin(a)])
    return jnp.stack([grid_value, phi])


def _fit_one(target, weight, extra, gains, data, setup: _Setup, refine_alternative):
    """The whole per-target pipeline: ``(u, cost, JᵀJ, alternative cost ratio)``.

    The order from the colour curve (two candidates, scored on the normal-incidence
    images), then the slow/fast and dip choices scored on the whole stack, with the
    ``extra`` starts (E, 2) (a grain's pixels' consensus), then Gauss–Newton. The
    alternative is the fit's dip mirror refined alike (``refine_alternative``; else with
    half the steps): their cost ratio is the dip's evidence."""
    phi0, k = _harmonic(target, weight, data, setup)
    curve, values = data["curve"], data["curve_values"]  # (G, 3) at 45°, (G,)
    cost = jnp.sum((curve * gains[None, :] - k[None, :]) ** 2, axis=-1)
    orders = _best_two(cost, data["curve_gap"])[: setup.n_orders]
    res = _bound_residual(target, weight, gains, data, setup)
    score = lambda u: jnp.sum(res(u) ** 2)
    if setup.n_orders > 1:  # the order by the normal-incidence images (cheap physics)
        sel = np.asarray(setup.normal)

        def normal_cost(u):
            x = _images(u, data, setup, "normal")
            x = 0.5 * (x + jnp.sqrt(x * x + _CLIP**2))
            return jnp.sum(weight[sel][:, None] * (x * gains[None, :] - target[sel]) ** 2)

        # one vmapped copy of the physics for every (order, azimuth) pair, not one each:
        # the batch's program compiles and traces in less time
        pairs = jnp.stack([
            _params_of(values[o], phi0 + j * jnp.pi / 2, jnp.asarray(1.0), setup)
            for o in orders for j in range(setup.n_az)])
        order_costs = jax.vmap(normal_cost)(pairs).reshape(setup.n_orders, setup.n_az)
        best_order = orders[jnp.argmin(jnp.min(order_costs, axis=1))]
    else:
        best_order = orders[0]
    # the c-axis (or slow direction) lies along the extinction direction φ0 or φ0 + 90°
    cands = jnp.stack([_params_of(values[best_order], phi0 + j * jnp.pi / 2,
                                  jnp.asarray(dip), setup)
                       for j in range(setup.n_az) for dip in (1.0, -1.0)[: setup.n_dip]])
    cands = jnp.concatenate([cands, extra.astype(cands.dtype)])
    costs = jax.vmap(score)(cands) if cands.shape[0] > 1 else jnp.zeros(1)
    u, c, ata = _gauss_newton(cands[jnp.argmin(costs)], target, weight, gains, data, setup,
                              setup.steps)
    if setup.n_dip > 1:  # the same fit dipping the other way, refined: the dip's evidence
        alt_steps = setup.steps if refine_alternative else max(1, setup.steps // 2)
        u_alt, c_alt, ata_alt = _gauss_newton(_mirror(u, setup), target, weight, gains,
                                              data, setup, alt_steps)
        swap = c_alt < c
        u, c, c_alt, ata = (jnp.where(swap, u_alt, u), jnp.where(swap, c_alt, c),
                            jnp.where(swap, c, c_alt), jnp.where(swap, ata_alt, ata))
    else:
        c_alt = jnp.asarray(jnp.inf, c.dtype)
    return u, c, ata, c_alt / jnp.maximum(c, 1e-30)
