"""The fitting engine on its own (`fitting.core._engine`, `_params`): toy problems from
perturbed starts, its uncertainties, basins, solvers and unconstrained coordinates."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import optimistix as optx
import pytest
from fit_helpers import angle_error

from fitting.core import _engine, _params
from fitting.core._params import Param

# --------------------------------------------------------------------------------------
# the engine on its own, from perturbed starts


def _toy_model(values, data):
    x = data["x"]
    rgb = jnp.stack([values["scale"] * jnp.exp(-values["decay"] * x),
                     0.5 + 0.4 * jnp.cos(6.0 * x + jnp.deg2rad(values["phase_deg"])),
                     values["offset"] + 0.1 * x], axis=-1)
    return _engine.Prediction(rgb)


def _toy_derive(values, data):
    return dict(values)


TOY_SPEC = {"decay": Param(2.0, True, "log"), "phase_deg": Param(40.0, True, "angle"),
            "offset": Param(0.3, True, "square"),
            "scale": Param(1.2, True, ("bounded", 0.0, 2.0))}
TOY_START = {"decay": 2.6, "phase_deg": 65.0, "offset": 0.6, "scale": 0.7}


def _toy_target(values, x):
    """The model's colours as the engine's camera sees them (clipped at 0, smoothly)."""
    camera = _engine.Camera("none", False)
    return _engine.camera_response(_toy_model(values, {"x": x}), values, None, None, camera)[0]


def _toy_solve(target, starts=TOY_START, solver=None, max_steps=80):
    x = jnp.linspace(0.0, 1.0, 200)
    return _engine.solve(_toy_model, _toy_derive, TOY_SPEC, {"x": x}, target,
                         jnp.ones(200), starts, camera=_engine.Camera("none", False),
                         solver=solver, max_steps=max_steps)


# the default for a few colours (optimistix's, compiled) and for images (the host's loop)
SOLVERS = [None, _engine.HostLevenbergMarquardt()]


@pytest.mark.parametrize("solver", SOLVERS, ids=["optimistix", "host"])
def test_engine_recovers_parameters_from_a_perturbed_start(solver):
    x = jnp.linspace(0.0, 1.0, 200)
    truth = {k: p.value for k, p in TOY_SPEC.items()}
    out = _toy_solve(_toy_target(truth, x), solver=solver)
    assert _engine.successful(out.results[0]), _engine.result_message(out.results[0])
    for k, v in truth.items():
        assert out.values[0][k] == pytest.approx(v, rel=1e-6, abs=1e-6), k
    assert out.costs[0] < 1e-12
    assert out.dof == 200 * 3 - len(TOY_SPEC)


def test_engine_uncertainties_match_the_scatter_of_noisy_fits():
    x = jnp.linspace(0.0, 1.0, 200)
    truth = {k: p.value for k, p in TOY_SPEC.items()}
    clean = np.asarray(_toy_target(truth, x))
    rng = np.random.default_rng(0)
    fits = [_toy_solve(clean + 0.01 * rng.standard_normal(clean.shape)) for _ in range(40)]
    for k in ("decay", "phase_deg", "scale"):
        estimates = np.array([f.derived[0][k] for f in fits])
        sigma = np.mean([f.sigma[0][k] for f in fits])
        assert 0.7 < np.std(estimates) / sigma < 1.4, (k, np.std(estimates), sigma)
        assert abs(np.mean(estimates) - truth[k]) < 4 * sigma / math.sqrt(len(fits))


def test_host_solver_agrees_with_optimistix_within_a_tenth_of_the_errors():
    """On noisy data the host's Levenberg–Marquardt stops once a full Gauss–Newton step
    is below 0.1 standard errors: it lands where optimistix's (run to its strict Cauchy
    test) does, well within the errors, and each stops on its own test."""
    x = jnp.linspace(0.0, 1.0, 200)
    truth = {k: p.value for k, p in TOY_SPEC.items()}
    rng = np.random.default_rng(3)
    target = np.asarray(_toy_target(truth, x)) + 0.01 * rng.standard_normal((200, 3))
    host = _toy_solve(target, solver=_engine.HostLevenbergMarquardt())
    ref = _toy_solve(target, solver=optx.LevenbergMarquardt(rtol=1e-8, atol=1e-10),
                     max_steps=500)
    assert _engine.successful(host.results[0]) and _engine.successful(ref.results[0])
    for k in ("decay", "phase_deg", "scale", "offset"):
        assert abs(host.derived[0][k] - ref.derived[0][k]) < 0.15 * ref.sigma[0][k], k
    assert host.costs[0] <= ref.costs[0] * (1 + 0.01 * 4 / host.dof) + 1e-12
    assert host.damping[0] is not None and ref.damping[0] is None
    # out of steps: said so, and the last accepted point (not a trial) comes back
    short = _toy_solve(target, solver=_engine.HostLevenbergMarquardt(sigma_tol=None),
                       max_steps=5)
    assert not _engine.successful(short.results[0]) and short.steps[0] == 5
    start = _toy_solve(target, solver=_engine.HostLevenbergMarquardt(), max_steps=1)
    assert short.costs[0] < start.costs[0]


def test_engine_keeps_the_best_start_of_each_basin():
    x = jnp.linspace(0.0, 1.0, 200)
    truth = {k: p.value for k, p in TOY_SPEC.items()}
    target = _toy_target(truth, x)
    # three starts: two in the right basin (phase near 40°), one half a turn away
    starts = {"decay": 2.0, "offset": 0.3, "scale": 1.2,
              "phase_deg": np.array([45.0, 50.0, 220.0])}
    out = _engine.solve(_toy_model, _toy_derive, TOY_SPEC, {"x": x}, target, jnp.ones(200),
                        starts, camera=_engine.Camera("none", False), n_refine=3,
                        basins=np.array([0, 0, 1]))
    assert len(out.costs) == 2 and out.costs[0] <= out.costs[1]
    assert angle_error(out.values[0]["phase_deg"], 40.0) < 1e-4
    assert out.start_costs.shape == (3,)


def test_engine_refuses_a_solver_that_is_not_optimistix():
    with pytest.raises(ValueError, match="solver must be an optimistix"):
        _engine.solve(_toy_model, _toy_derive, TOY_SPEC, {"x": jnp.zeros(3)}, jnp.zeros((3, 3)),
                      jnp.ones(3), TOY_START, solver="LM")


# --------------------------------------------------------------------------------------
# parameters in unconstrained coordinates

KINDS = [("real", [-3.5, 0.0, 12.0]), ("log", [1e-3, 1.0, 250.0]),
         ("square", [0.0, 0.04, 9.0]), ("angle", [-170.0, 0.0, 400.0]),
         (("bounded", 1.3, 2.6), [1.31, 1.6, 2.59])]


@pytest.mark.parametrize("kind, values", KINDS, ids=[str(k) for k, _ in KINDS])
def test_params_round_trip(kind, values):
    for v in values:
        spec = {"a": _params.free(v, kind), "b": _params.fixed(7.0, kind="real")}
        y = _params.to_unconstrained(spec)
        assert set(y) == {"a"}  # fixed values are not the solver's
        back = _params.from_unconstrained(spec, y, _params.fixed_values(spec))
        assert float(back["a"]) == pytest.approx(v, rel=1e-12, abs=1e-12)
        assert float(back["b"]) == 7.0
        # and from given values rather than the spec's
        y2 = _params.to_unconstrained(spec, {"a": v})
        assert float(y2["a"]) == float(y["a"])
    assert _params.structure({"a": _params.free(1.0, kind)}) == (("a", kind, True),)


def test_params_map_the_whole_real_line_into_the_domain():
    u = jnp.linspace(-30.0, 30.0, 61)
    assert jnp.all(_params._inverse("log", u) > 0)
    assert jnp.all(_params._inverse("square", u) >= 0)
    b = _params._inverse(("bounded", 1.3, 2.6), u)
    assert jnp.all((b >= 1.3) & (b <= 2.6))


def test_params_check_kind():
    for kind, v in [("real", -1e9), ("angle", 720.0), ("log", 1e-9), ("square", 0.0),
                    (("bounded", 0.0, 1.0), 0.5)]:
        _params.check_kind("x", kind, v)
    for kind, v, match in [("log", 0.0, "> 0"), ("log", -1.0, "> 0"),
                           ("square", -0.1, ">= 0"), (("bounded", 0.0, 1.0), 1.0, r"\(0.0"),
                           ("cubic", 1.0, "unknown parameter kind"),
                           (("bounded", 0.0), 0.5, "unknown parameter kind")]:
        with pytest.raises(ValueError, match=match):
            _params.check_kind("x", kind, v)


def test_params_refuse_non_finite_starts():
    with pytest.raises(ValueError, match="a: the start value must be finite"):
        _params.to_unconstrained({"a": _params.free(math.nan)})
    with pytest.raises(ValueError, match="b: the start value"):
        _params.to_unconstrained({"b": _params.free(1.0)}, {"b": math.inf})


@pytest.mark.parametrize("kind, value", [("log", -1.0), (("bounded", 0.0, 1.0), 2.0),
                                         ("cubic", 1.0)])
def test_params_refuse_starts_outside_their_domain(kind, value):
    with pytest.raises(ValueError, match=r"^x( must|:)"):
        _params.to_unconstrained({"x": _params.free(value, kind)})
    with pytest.raises(ValueError, match=r"^x( must|:)"):  # one of several starts
        _params.to_unconstrained({"x": _params.free(0.5, kind)}, {"x": np.array([0.5, value])})


def test_engine_refuses_starts_outside_their_domain():
    with pytest.raises(ValueError, match="decay must be > 0"):
        _toy_solve(jnp.zeros((200, 3)), {**TOY_START, "decay": np.array([1.0, -1.0])})
