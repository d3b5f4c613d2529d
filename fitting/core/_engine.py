"""The fitting engine shared by every case: residual, closed-form colour, global stage,
Levenberg–Marquardt refinement, uncertainties.

A case (conoscopic, orthoscopic, …) supplies

- a parameter spec (`fitting.core._params`), free and fixed values in fit units;
- ``model(values, data) -> Prediction``: the rendered target in linear RGB, (M, 3) for
  M target samples (pixels, or one mean colour per image), from the deterministic
  quadrature physics of tsjax — plus optional multiplicative modulators (vignetting)
  and prior residuals;
- ``derive(values, data) -> dict``: the reported quantities in API units (degrees, nm, µm),
  whose standard errors follow from the Jacobian by the delta method;
- starts for the global stage.

The camera's response is solved in closed form inside the residual (variable
projection), after the model's colours are clipped at 0 as a sensor clips them:
per-channel gains (white balance and exposure) or a full 3 × 3 colour matrix, each
optionally with a background (stray light) level and with modulators. The camera's
non-linear look comes before those gains, each piece a free parameter when the case adds
it: gains before the tone curve (exposure and white balance, as log factors
``"log_gain_r"``, ``"log_gain_g"``, ``"log_gain_b"``), a power ``q = pred^γ``
(``"gamma"``), an S-shaped curve on the sRGB-encoded values, ``e − τ sin(2πe)/2π``
(``"tone"``), and a saturation boost about the Rec. 709 luma, ``l + s (e − l)``
(``"saturation"``). The residual
is ``sqrt(weight) · (camera(q) − target)`` in linear RGB, optionally through a robust
loss.

The compiled programs are per (case, parameter structure, options, target shape): the
cost of every global start (vmapped); then, from each of the best few starts, the
Jacobian with the residual (for Marquardt's scaling, every Levenberg–Marquardt step of
`HostLevenbergMarquardt`, the default for images, and the covariance at the optimum),
the solver's compiled loop where it is an optimistix solver (the default for small
targets, or ``solver=``), and the reported values with their gradients. Targets of the
same shape reuse the compiled programs.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from tsjax import srgb_decode, srgb_encode
from tsjax.internal import kernel_options

from . import _quality
from ._params import Param, fixed_values, from_unconstrained, structure, to_unconstrained

__all__ = ["Prediction", "Camera", "HostLevenbergMarquardt", "solve", "Solved"]

COLOUR_MODELS = ("gains", "matrix", "none")
ROBUST = (None, "huber", "cauchy")


class Prediction(NamedTuple):
    """What a case's model returns.

    Attributes:
        rgb: (M, 3) linear RGB of the model at the M target samples (before the camera).
        modulators: None or (M, K): extra columns multiplying the channels (e.g. ρ² for
            vignetting), each with its own closed-form coefficient.
        prior: None or (P,) extra residuals (weak priors on badly determined values).
    """

    rgb: jax.Array
    modulators: jax.Array | None = None
    prior: jax.Array | None = None


class Camera(NamedTuple):
    """How the camera's linear response is fitted (all in closed form).

    Attributes:
        colour: ``"gains"`` (one gain per channel), ``"matrix"`` (a 3 × 3 colour matrix)
            or ``"none"`` (the model's colours as they are).
        background: fit a per-channel background (stray light, black level).
        robust: None (least squares), ``"huber"`` or ``"cauchy"``.
        robust_scale: the residual scale of the robust loss, linear RGB units.
    """

    colour: str = "gains"
    background: bool = True
    robust: str | None = None
    robust_scale: float = 0.05


def _design(q, modulators, background):
    """Columns (M, 3, P) of the per-channel linear camera model."""
    cols = [q]
    if modulators is not None:
        cols += [q * modulators[:, k:k + 1] for k in range(modulators.shape[1])]
    if background:
        cols.append(jnp.ones_like(q))
    return jnp.stack(cols, axis=-1)


def _linear_fit(design, target, weight):
    """Weighted least squares per channel: coefficients (3, P) and the fitted (M, 3)."""
    w = weight[:, None, None]
    a = jnp.einsum("mcp,mcq->cpq", design * w, design)
    b = jnp.einsum("mcp,mc->cp", design * w, target)
    p = a.shape[-1]
    ridge = 1e-9 * (jnp.trace(a, axis1=-2, axis2=-1)[:, None, None] + 1e-12) * jnp.eye(p)[None]
    coef = jnp.linalg.solve(a + ridge, b[..., None])[..., 0]
    return coef, jnp.einsum("mcp,cp->mc", design, coef)


def _matrix_fit(q, modulators, background, target, weight):
    """A full 3 × 3 colour matrix (plus modulators and background) in closed form."""
    cols = [q]
    if modulators is not None:
        cols += [q * modulators[:, k:k + 1] for k in range(modulators.shape[1])]
    if background:
        cols.append(jnp.ones_like(q[:, :1]))
    x = jnp.concatenate(cols, axis=-1)  # (M, P)
    a = (x * weight[:, None]).T @ x
    ridge = 1e-9 * (jnp.trace(a) + 1e-12) * jnp.eye(a.shape[0])
    coef = jnp.linalg.solve(a + ridge, (x * weight[:, None]).T @ target)
    return coef, x @ coef


_CLIP_SOFTNESS = 1e-3
_LUMA = (0.2126, 0.7152, 0.0722)
PRE_GAINS = ("log_gain_r", "log_gain_g", "log_gain_b")


def camera_response(pred: Prediction, values, target, weight, camera: Camera):
    """The camera's view of the model, its linear coefficients fitted in closed form.

    Saturated interference colours lie outside the sRGB gamut: their linear sRGB has
    negative components, which a camera (whose sensor counts photons) clips. The model's
    colours are clipped at 0 the same way, smoothly (``(x + sqrt(x² + ε²))/2``, ε = 1e-3)
    so the gradient stays finite; gains are non-negative, so clipping before them is
    clipping after them.
    """
    x = pred.rgb
    q = 0.5 * (x + jnp.sqrt(x * x + _CLIP_SOFTNESS**2))
    if PRE_GAINS[0] in values:  # exposure and white balance, before the tone curve
        q = q * jnp.exp(jnp.stack([values[k] for k in PRE_GAINS]))[None, :]
    if "gamma" in values:
        q = jnp.exp(values["gamma"] * jnp.log(jnp.maximum(q, 1e-6)))
    if "tone" in values or "saturation" in values:  # a camera's "look", on encoded values
        e = srgb_encode(jnp.clip(q, 0.0, 1.0))
        if "tone" in values:  # an S-shaped curve
            e = e - values["tone"] * jnp.sin(2 * jnp.pi * e) / (2 * jnp.pi)
        if "saturation" in values:  # a boost about the Rec. 709 luma
            luma = (e @ jnp.asarray(_LUMA, e.dtype))[:, None]
            e = jnp.clip(luma + values["saturation"] * (e - luma), 0.0, 1.0)
        q = srgb_decode(e)
    if camera.colour == "none":
        return q, None
    if camera.colour == "matrix":
        coef, fitted = _matrix_fit(q, pred.modulators, camera.background, target, weight)
    else:
        coef, fitted = _linear_fit(_design(q, pred.modulators, camera.background), target,
                                   weight)
    return fitted, coef


def _robust(r, camera: Camera):
    if camera.robust is None:
        return r
    x = (r / camera.robust_scale) ** 2
    small = x < 1e-8
    xs = jnp.where(small, 1.0, x)
    if camera.robust == "cauchy":
        factor = jnp.where(small, 1.0, jnp.log1p(xs) / xs)
    else:  # huber: quadratic inside the scale, linear outside
        factor = jnp.where(x <= 1.0, 1.0, (2 * jnp.sqrt(xs) - 1) / xs)
    return r * jnp.sqrt(factor)


class Problem(NamedTuple):
    """The static description of a fit (hashable: it keys the compiled program)."""

    model: Callable
    derive: Callable
    spec: tuple  # _params.structure(spec)
    camera: Camera


def _spec_from(structure_):
    return {n: Param(0.0, f, k) for n, k, f in structure_}


def _residual_and_view(problem: Problem):
    """``f(values, args) -> (r, fitted)``: the flat residual and the camera's view of the
    model (M, 3), which the residual cannot give back where a weight is 0."""
    spec = _spec_from(problem.spec)

    def residual(y, args):
        data, target, weight, fixed = args
        values = from_unconstrained(spec, y, fixed)
        pred = problem.model(values, data)
        fitted, _ = camera_response(pred, values, target, weight, problem.camera)
        r = _robust(jnp.sqrt(weight)[:, None] * (fitted - target), problem.camera).reshape(-1)
        if pred.prior is not None:
            r = jnp.concatenate([r, pred.prior])
        return r, fitted

    return residual


def _residual_fn(problem: Problem):
    residual = _residual_and_view(problem)
    return lambda y, args: residual(y, args)[0]


def _jacobian(residual, unravel, x, args):
    """The forward-mode Jacobian (M, p) of the flat residual and its value (M,); with
    ``residual`` returning ``(r, aux)``, also ``aux``."""
    def both(z):
        out = residual(unravel(z), args)
        return (out[0], out) if isinstance(out, tuple) else (out, out)

    return jax.jacfwd(both, has_aux=True)(x)


def _with_materialised_jacobian(residual, unravel):
    """``residual`` of a flat vector, whose derivative is its forward-mode Jacobian,
    computed once per linearisation. A Gauss–Newton-type solver linearises the residual
    and then applies the linear map once per parameter (to materialise it) and again for
    each damped solve; through the whole render that costs several Jacobians a step, while
    a stored (M, p) matrix costs a product. Only the derivative in ``x`` is defined:
    ``args`` are data, never differentiated."""

    @jax.custom_jvp
    def flat(x, args):
        return residual(unravel(x), args)

    @flat.defjvp
    def _jvp(primals, tangents):
        x, args = primals
        dx = tangents[0]
        jac, r = _jacobian(residual, unravel, x, args)
        return r, jac @ dx

    return flat


class HostLevenbergMarquardt(NamedTuple):
    """The engine's default solver for images: Levenberg–Marquardt driven from Python on
    the compiled Jacobian program, in the Marquardt-scaled coordinates (the Jacobian's
    columns of unit norm at the start). A step solves ``(JᵀJ + μI) δ = −Jᵀr``; it is
    taken where the cost falls by at least 1 % of the fall predicted, and the damping
    follows Nielsen's rule (K. Madsen, H. B. Nielsen, O. Tingleff, *Methods for
    non-linear least squares problems*, 2nd ed., DTU 2004, §3.2): from ``μ = damping ·
    max diag(JᵀJ)``, ×max(1/3, 1 − (2ρ − 1)³) after a step whose gain ratio is ρ, ×2,
    4, 8, … after failures. (Optimistix's trust region, from μ = 1 and shrinking it only
    after near-perfect predictions, crawled along the valleys of a figure's correlated
    parameters: twelve steps on 128² cells for what a less damped solver does in five.)
    Converged, at an accepted point, on any of three tests: optimistix's Cauchy test
    (every coordinate's step and every residual's change below ``atol + rtol·|value|``);
    a statistical one (``sigma_tol``, None to leave it out): the full Gauss–Newton step
    from the point would lower the cost by less than ``sigma_tol²`` times the cost per
    degree of freedom, ``gᵀ(JᵀJ)⁺g ≤ sigma_tol² |r|²/dof`` — a step of less than
    ``sigma_tol`` standard errors (delta method, Mahalanobis norm), far below what the
    data can tell, where the Cauchy test, on every residual, can go on for steps that move
    nothing one can measure; or that full step's predicted fall below the cost's own
    rounding (10 ε of the dtype, relative). A solver whose damped steps keep failing
    (μ grown by 1/ε²) or that runs out of steps is not converged.

    Why from the host: every step evaluates the model's Jacobian anyway (a Gauss–Newton
    solver linearises at each trial point), and a compiled loop around it would hold, and
    compile, a second copy of that Jacobian, which for an image target costs as much
    compilation as the Jacobian's own program (7–8 s on 2 cores for a conoscopic figure).
    A step's host work (a p × p solve) is microseconds against the Jacobian's
    milliseconds to seconds. It is the default for image targets (``solve(...,
    image_shape=...)``: conoscopic figures); where a step is cheap (a stack's few mean
    colours, ~0.1 ms) the host's dispatch would dominate — 2.6 × slower, measured on
    orthoscopic stacks — and the default is optimistix's `LevenbergMarquardt` with the
    same tolerances, compiled. Any optimistix solver passed as ``solver=`` runs compiled."""

    rtol: float = 1e-4
    atol: float = 1e-6
    sigma_tol: float | None = 0.1
    damping: float = 1e-3


def _host_levenberg_marquardt(jac_fn, x0, scale, args, solver: HostLevenbergMarquardt,
                              max_steps: int, at_x0):
    """Minimise ½|r|² from ``x0``; ``jac_fn(x, *args) -> (J, r, fitted)`` is the compiled
    Jacobian, and ``at_x0`` its value at ``x0``. Returns the last accepted point with its
    Jacobian, residual and view (so the caller needs no second evaluation there), the
    optimistix result and the step count."""
    dtype = np.asarray(x0).dtype
    scale = np.asarray(scale, float)

    def evaluate(z):
        jac, r, fitted = jac_fn(jnp.asarray(z * scale, dtype), *args)
        return np.asarray(jac, float) * scale, np.asarray(r, float), fitted

    def within(diff, value):  # optimistix's Cauchy test, in the max norm
        return np.max(np.abs(diff) / (solver.atol + solver.rtol * np.abs(value))) < 1

    rounding = 10 * float(np.finfo(dtype).eps)  # of |r|², relative, summed in the dtype

    def newton_small(w, v, grad, r):  # the statistical test, and the rounding floor
        keep = w > 1e-12 * max(float(np.max(w)), 1e-300)
        decrement = float(np.sum((v.T @ grad)[keep] ** 2 / w[keep]))  # 2 × the full fall
        if decrement <= rounding * float(r @ r):
            return True
        if solver.sigma_tol is None:
            return False
        dof = max(int(np.count_nonzero(r)) - len(w), 1)
        return decrement <= solver.sigma_tol**2 * float(r @ r) / dof

    z = np.asarray(x0, float) / scale
    jac, r, fitted = np.asarray(at_x0[0], float) * scale, np.asarray(at_x0[1], float), at_x0[2]
    steps = 1
    result = optx.RESULTS.nonlinear_max_steps_reached
    hess = jac.T @ jac
    w, v = np.linalg.eigh(hess)
    grad = jac.T @ r
    if newton_small(w, v, grad, r):
        return (z * scale, jac / scale, r, fitted, optx.RESULTS.successful, steps,
                solver.damping)
    mu, nu = solver.damping * max(float(np.max(np.diag(hess))), 1e-300), 2.0
    mu_max = mu / np.finfo(dtype).eps ** 2
    while steps < max_steps and mu < mu_max:
        # the damped Gauss–Newton step: (JᵀJ + μI) δ = −Jᵀr
        delta = -(v @ ((v.T @ grad) / (np.maximum(w, 0.0) + mu)))
        predicted = float(grad @ delta + 0.5 * np.sum((jac @ delta) ** 2))
        jac_t, r_t, fitted_t = evaluate(z + delta)
        steps += 1
        change = 0.5 * float(r_t @ r_t - r @ r)
        accept = bool(np.isfinite(change)) and predicted < 0 and change <= 0.01 * predicted
        if accept:  # Nielsen's update: less damping the better the model predicted
            rho = change / predicted
            mu, nu = mu * max(1 / 3, 1 - (2 * rho - 1) ** 3), 2.0
        else:
            mu, nu = mu * nu, nu * 2
        if accept:
            done = within(delta, z + delta) and within(r_t - r, r_t)
            z, jac, r, fitted = z + delta, jac_t, r_t, fitted_t
            if done:
                result = optx.RESULTS.successful
                break
            w, v = np.linalg.eigh(jac.T @ jac)
            grad = jac.T @ r
            if newton_small(w, v, grad, r):
                result = optx.RESULTS.successful
                break
    damping = mu / max(float(np.max(np.diag(jac.T @ jac))), 1e-300)
    return z * scale, jac / scale, r, fitted, result, steps, damping


@functools.cache
def _compiled(problem: Problem, names: tuple):
    """The cost of every global start (one vmapped program), and the refinement of one
    start (run once per kept start: under vmap, the solver's branches would all run),
    which drives the Jacobian's program (with the residual and the camera's view) —
    through the host's Levenberg–Marquardt, or around an optimistix solver's compiled
    loop — and the reported values' program with their gradients."""
    residual = _residual_fn(problem)
    with_view = _residual_and_view(problem)
    spec = _spec_from(problem.spec)
    unravel = lambda x: {n: x[i] for i, n in enumerate(names)}

    def start_costs(starts, data, target, weight, fixed):
        args = (data, target, weight, fixed)
        return jax.vmap(lambda x: jnp.sum(residual(unravel(x), args) ** 2))(starts)

    def jacobian(x, data, target, weight, fixed):
        jac, (r, fitted) = _jacobian(with_view, unravel, x, (data, target, weight, fixed))
        return jac, r, fitted

    def levenberg_marquardt(x0, scale, data, target, weight, fixed, solver, max_steps):
        args = (data, target, weight, fixed)
        scaled = _with_materialised_jacobian(residual, lambda z: unravel(z * scale))
        sol = optx.least_squares(scaled, solver, x0 / scale, args=args,
                                 max_steps=max_steps, throw=False)
        return sol.value * scale, sol.result, sol.stats["num_steps"]

    def derived(x, data, fixed):
        derive = lambda z: problem.derive(from_unconstrained(spec, unravel(z), fixed), data)
        return derive(x), jax.jacfwd(derive)(x)

    # Hot kernels (`tsjax.internal.kernel_options`: full optimisation, and on CPU 512-bit
    # vectors, as tsjax.render's trace; 1.4–1.6 × where the CPU has AVX-512). Not the wide
    # vectors for the vmapped start costs: with them, XLA's CPU backend (jax 0.10)
    # returned wrong costs once the batch of starts reached ~64 (every start scored
    # alike); tests/test_fit_conoscopic.py checks that batched and single costs agree.
    options = kernel_options()
    jac_fn = jax.jit(jacobian, compiler_options=options)
    lm_fn = jax.jit(levenberg_marquardt, static_argnames=("solver", "max_steps"),
                    compiler_options=options)
    derived_fn = jax.jit(derived)
    def refine(x0, data, target, weight, fixed, solver, max_steps):
        # The Jacobian's program serves the scaling at the start, every step of the host's
        # solver and the covariance at the end. The scaling: the Jacobian's columns start
        # with equal norms, since the solver's damping is isotropic, and a pixel, a degree
        # and a log-thickness differ in leverage by orders of magnitude (Marquardt's
        # scaling, fixed at the start).
        args = (data, target, weight, fixed)
        at_x0 = jax.device_get(jac_fn(x0, *args))
        jac0 = np.asarray(at_x0[0], float)
        # A column far weaker than the others (a blur near 0, whose u² barely moves
        # anything) is scaled as if 10³ × weaker than the median, not 10⁸: the linear
        # model that the scaling trusts holds only near the start.
        norms = np.sqrt(np.sum(jac0 * jac0, axis=0))
        floor = 1e-3 * np.median(norms)
        scale = 1.0 / np.where(norms > floor, norms, floor if floor > 0 else 1.0)
        if isinstance(solver, HostLevenbergMarquardt):
            x, jac, r, fitted, result, steps, damping = _host_levenberg_marquardt(
                jac_fn, x0, scale, args, solver, max_steps, at_x0)
        else:
            x, result, steps = lm_fn(x0, jnp.asarray(scale, jnp.asarray(x0).dtype), *args,
                                     solver=solver, max_steps=max_steps)
            jac, r, fitted = jac_fn(x, *args)
            damping = None
        values, djac = derived_fn(jnp.asarray(x, jnp.asarray(x0).dtype), data, fixed)
        return dict(x=x, result=result, steps=steps, cost=float(np.sum(np.square(r))),
                    jac=jac, r=r, derived=values, djac=djac, fitted=fitted,
                    damping=damping)

    return jax.jit(start_costs, compiler_options=kernel_options(wide_vectors=False)), refine


class Solved(NamedTuple):
    """The refined solutions, best first (numpy)."""

    values: list[dict]        # every parameter in fit units
    derived: list[dict]       # reported quantities
    sigma: list[dict]         # their standard errors
    costs: np.ndarray
    results: list             # optx RESULTS
    steps: np.ndarray
    dof: int
    start_costs: np.ndarray
    fitted: list[np.ndarray]  # the camera's view of each solution, (M, 3)
    damping: list             # the host solver's last relative damping (None otherwise):
    #                           a continuation from the solution may start from it


def solve(model, derive, spec: dict[str, Param], data, target, weight, starts: dict,
          camera: Camera | None = None, solver=None, max_steps: int = 80,
          n_refine: int = 3, basins=None, rank_target=None, rank_starts=None,
          image_shape=None, prior_variance: float = 0.0, rank=None, prerank=None) -> Solved:
    """Fit ``model`` to ``target`` (M, 3) with per-sample ``weight`` (M,).

    ``starts`` holds, for every free parameter, an array (S,) of global-stage start values
    in fit units (a scalar is broadcast). ``basins`` (S,) optionally labels each start
    with the basin it stands for (an interference order, a twin): the best start of each
    basin competes. The ``n_refine`` best are refined.

    ``rank_target`` and ``rank_starts`` (a dict of fit-unit values) optionally replace the
    target and some start values while the starts are ranked, not while they are refined
    — e.g. a blurred target and a matching blur, which tolerate a start's misplaced fine
    detail that the sharp target would punish. ``rank = (model, data, weight)``
    optionally ranks with another model and data (a coarser grid, fewer wavelengths:
    ``rank_target`` is then that model's target). ``prerank = (model, data, weight,
    target, keep, expand)`` optionally scores every start first with a cheaper model (a
    coarser grid, fewer wavelengths, a cost blind to some parameters) and passes on to the
    ranking only the starts of its ``keep`` best basins (``basins`` required), each
    repeated with the offsets ``expand[name]`` (fit units) added to the free ``name``
    (a parameter that the pre-ranking's cost does not see), as basins of their own. Its
    ``data`` may be an iterable of ``(data, indices)``: the starts at ``indices`` are
    scored with their own group's data (what the model precomputes once for them all).

    ``solver``: None for the default — `HostLevenbergMarquardt` where the target is an
    image (``image_shape`` given), optimistix's `LevenbergMarquardt` (rtol 1e-4, atol
    1e-6), compiled, otherwise —, a `HostLevenbergMarquardt`, or any optimistix
    least-squares solver or minimiser (compiled). ``max_steps``: its step budget.

    Standard errors: the delta method ``s² (JᵀJ)⁻¹`` (``s² = cost / dof``); where the
    target is an image (``image_shape`` = (H, W), its samples row-major), the larger of
    that and the spatial HAC sandwich (`fitting.core._quality.sandwich_covariance`, a Bartlett
    kernel 4 × the residual's correlation length wide), which allows for residuals that
    neighbouring pixels share (blur, resampling, JPEG, model error). ``prior_variance``:
    the variance of a prior row's pseudo-observation.
    """
    camera = Camera() if camera is None else camera
    if solver is None:  # the host's loop where a step is dear (an image), else compiled
        solver = (HostLevenbergMarquardt() if image_shape is not None
                  else optx.LevenbergMarquardt(rtol=1e-4, atol=1e-6))
    if not isinstance(solver, (optx.AbstractLeastSquaresSolver, optx.AbstractMinimiser,
                               HostLevenbergMarquardt)):
        raise ValueError(
            "solver must be an optimistix least-squares solver or minimiser, got "
            f"{type(solver).__name__}"
        )
    free_names = [n for n, p in spec.items() if p.free]
    n_starts = max([np.size(v) for v in starts.values()] + [1])
    start_values = {
        n: jnp.broadcast_to(jnp.asarray(starts.get(n, spec[n].value), float), (n_starts,))
        for n in free_names
    }
    ys0 = to_unconstrained(spec, start_values)
    problem = Problem(model, derive, structure(spec), camera)
    target = jnp.asarray(target, float)
    weight = jnp.asarray(weight, float)
    names = tuple(free_names)
    costs_fn, refine_fn = _compiled(problem, names)
    fixed = fixed_values(spec)
    x0 = jnp.stack([ys0[n] for n in names], axis=-1)  # (S, p)
    x_rank = x0
    if rank_starts:
        ranked = to_unconstrained(spec, {**start_values, **{
            n: jnp.broadcast_to(jnp.asarray(v, float), (n_starts,))
            for n, v in rank_starts.items()}})
        x_rank = jnp.stack([ranked[n] for n in names], axis=-1)
    t_rank = target if rank_target is None else jnp.asarray(rank_target, float)
    kept = np.arange(n_starts)
    if prerank is not None and basins is not None and n_starts > 1:
        p_model, p_data, p_weight, p_target, keep, expand = prerank
        p_fn = _compiled(problem._replace(model=p_model), names)[0]
        p_costs = np.empty(n_starts)
        for d, idx in ([(p_data, slice(None))] if isinstance(p_data, dict) else p_data):
            p_costs[idx] = _in_chunks(p_fn, x_rank[idx], d, jnp.asarray(p_target, float),
                                      jnp.asarray(p_weight, float), fixed)
        labels = np.asarray(basins)
        best = {}
        for lab, c in zip(labels, np.where(np.isfinite(p_costs), p_costs, np.inf), strict=True):
            best[lab] = min(best.get(lab, np.inf), c)
        top = sorted(best, key=best.get)[:int(keep)]
        kept = np.flatnonzero(np.isin(labels, top))
        x0, x_rank, labels = x0[kept], x_rank[kept], labels[kept]
        for name, offsets in (expand or {}).items():
            if name not in names:
                continue
            j, k = names.index(name), len(offsets)
            step = jnp.zeros(len(names)).at[j].set(1.0)
            shift = jnp.asarray(offsets, float)[:, None, None] * step[None, None, :]
            x0 = (x0[None] + shift).reshape(-1, len(names))
            x_rank = (x_rank[None] + shift).reshape(-1, len(names))
            labels = (labels[None] * k + np.arange(k)[:, None]).reshape(-1)
        basins, n_starts = labels, x0.shape[0]
        kept = np.arange(n_starts)
    if n_starts == 1 or (n_refine >= n_starts and basins is None):
        # nothing to rank: a refinement from a solution, or every start refined anyway
        start_costs = np.zeros(n_starts)
    elif rank is not None:
        r_model, r_data, r_weight = rank
        r_costs = _compiled(problem._replace(model=r_model), names)[0]
        start_costs = _in_chunks(r_costs, x_rank, r_data, t_rank, jnp.asarray(r_weight, float),
                                 fixed)
    else:
        start_costs = _in_chunks(costs_fn, x_rank, data, t_rank, weight, fixed)
    if kept.size < n_starts:  # the starts the pre-ranking dropped rank last
        full = np.full(n_starts, np.inf)
        full[kept] = start_costs
        start_costs = full
    order = np.argsort(np.where(np.isfinite(start_costs), start_costs, np.inf), kind="stable")
    if basins is not None:
        labels = np.asarray(basins)[order]
        _, first = np.unique(labels, return_index=True)
        order = order[np.sort(first)]  # the best start of each basin, best basin first
    runs = [jax.device_get(refine_fn(x0[i], data, target, weight, fixed, solver,
                                     int(max_steps)))
            for i in order[:max(1, int(n_refine))]]
    m = int(np.count_nonzero(np.asarray(weight) > 0)) * 3
    dof = max(m - len(names), 1)
    runs.sort(key=lambda o: float(o["cost"]))
    values, derived, sigma = [], [], []
    for run in runs:
        y = {n: run["x"][i] for i, n in enumerate(names)}
        values.append({n: float(v) for n, v in jax.device_get(from_unconstrained(
            spec, {n: jnp.asarray(v) for n, v in y.items()}, fixed)).items()})
        jac = np.asarray(run["jac"], float)
        covs = [float(run["cost"]) / dof * np.linalg.pinv(jac.T @ jac)]
        if image_shape is not None:
            h, w = image_shape
            r = np.asarray(run["r"], float)
            corr = _quality.correlation_length(r[:3 * h * w].reshape(h, w, 3),
                                               np.asarray(weight).reshape(h, w))
            bandwidth = min(max(2.0, 4.0 * corr), min(h, w) / 3)
            covs.append(_quality.sandwich_covariance(jac, r, (h, w), bandwidth,
                                                     prior_variance))
        derived.append({k: float(v) for k, v in run["derived"].items()})
        sigma.append({k: float(np.sqrt(max([max(np.asarray(g) @ c @ np.asarray(g), 0.0)
                                            for c in covs])))
                      for k, g in run["djac"].items()})
    return Solved(values, derived, sigma, np.array([float(o["cost"]) for o in runs]),
                  [o["result"] for o in runs],
                  np.array([int(o["steps"]) for o in runs]), dof, start_costs,
                  [np.asarray(o["fitted"]) for o in runs], [o["damping"] for o in runs])


_START_CHUNK = 256  # starts scored at once: memory bounded, one compiled batch shape


def _in_chunks(costs_fn, x, *args):
    """``costs_fn(x, *args)`` over the starts ``x`` (S, p) in batches of `_START_CHUNK`
    (the last padded with its own last row), so that memory stays bounded whatever the
    number of starts and every batch runs the same program."""
    n = x.shape[0]
    chunk = min(n, _START_CHUNK)
    pad = -n % chunk
    xs = jnp.concatenate([x, jnp.repeat(x[-1:], pad, axis=0)]) if pad else x
    out = [np.asarray(costs_fn(xs[i:i + chunk], *args)) for i in range(0, n + pad, chunk)]
    return np.concatenate(out)[:n]


def result_message(result) -> str:
    """The solver's words for its result (``optx.RESULTS[result]``)."""
    if successful(result):
        return "converged"
    return optx.RESULTS[result] or "not converged"


def successful(result) -> bool:
    return bool(result == optx.RESULTS.successful)

