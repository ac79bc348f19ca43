"""The one surrogate rollout: RK4 with the controls held, numpy and torch alike, and `replay` of
a simulator trace's own perception errors on the surrogate."""

import dataclasses
import math

import numpy as np
import pytest
import torch
from scipy.integrate import solve_ivp
from synth_helpers import ROOT, surrogate_trace, toy

from cegis.diagnostics import CegisError
from cegis.lang import load
from cegis.runtime.expr import Binary, Name, torch_backend
from cegis.runtime.mtl.monitor import evaluate_specs
from cegis.runtime.sim.episode import EpisodeOptions, run_episode
from cegis.runtime.surrogate.rollout import integrate, replay, rollout
from cegis.runtime.trace import PerceptionTrace, Trace, perception_error

LANE = load(ROOT / "scenarios" / "lane.scn")


def test_one_step_is_rk4_with_the_controls_held():
    dynamics = LANE.surrogate.dynamics
    state = {"d": np.array([0.3]), "theta": np.array([0.2]), "v": np.array([6.0])}
    env = {"steer": np.array([-0.4])}
    after = integrate(dynamics, state, env, 0.05)

    def f(_, y):
        d, theta, v = y
        return [v * math.sin(theta), v / 2.5 * math.tan(-0.4), 0.0]

    exact = solve_ivp(f, (0, 0.05), [0.3, 0.2, 6.0], rtol=1e-12, atol=1e-12).y[:, -1]
    got = [after[s][0] for s in ("d", "theta", "v")]
    assert got == pytest.approx(exact, abs=1e-9)


def test_numpy_and_torch_rollouts_agree():
    scenario = toy()
    x0 = np.linspace(-0.6, 0.6, 7)

    def run(backend, array):
        env = {"p1": array(np.full(7, -1.5)), "p2": array(np.full(7, 0.1))}
        errors = array(np.sin(np.arange(11))[:, None] * 0.1 + np.zeros((11, 7)))
        out = rollout(
            scenario,
            env,
            {"x": array(x0)},
            lambda i, x: {"x_hat": x["x"] + errors[i]},
            backend=backend,
        )
        return {k: np.asarray(v) for k, v in out.signals.items()}

    from cegis.runtime.expr import NUMPY

    a = run(NUMPY, np.asarray)
    b = run(torch_backend(), lambda v: torch.as_tensor(v, dtype=torch.float64))
    for name in a:
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-12)
    assert a["x"].shape == (7, 11)


def test_replaying_a_surrogate_trace_reproduces_it():
    scenario = toy()
    errors = np.array([0.1, math.inf, -0.2, 0.0, 0.05, math.inf, 0.3, -0.1, 0.0, 0.2, 0.1])
    controller = {"p1": -1.2, "p2": 0.1}
    trace = surrogate_trace(scenario, errors, controller)
    again = replay(scenario, trace, controller)
    np.testing.assert_array_equal(again.signals["x"], trace.signals["x"])
    np.testing.assert_array_equal(
        again.perception["x_hat"].values, trace.perception["x_hat"].values
    )
    np.testing.assert_array_equal(again.controls["steer"], trace.controls["steer"])
    replayed = evaluate_specs(scenario.surrogate.specs, again)
    assert replayed == evaluate_specs(scenario.surrogate.specs, trace)
    assert replayed == pytest.approx({"stays": 0.5, "settles": 0.1697}, abs=1e-4)


def test_replay_adds_the_recorded_errors_to_the_surrogates_own_state():
    scenario = toy()
    x_sim = np.array([0.5, 0.45, 0.42, 0.3, 0.2, 0.15, 0.1, 0.05, 0.0, -0.02, -0.03])
    recorded = x_sim + np.array([0.1, 0.1, 0.1, 0, 0, 0, 0, 0, 0, 0, 0])
    recorded[4] = math.inf
    trace = Trace(
        dt=scenario.step,
        signals={"x": x_sim},
        perception={"x_hat": PerceptionTrace("x", recorded, x_sim)},
        params={"x0": 0.5},
    )
    out = replay(scenario, trace, {"p1": -2.0, "p2": 0.0})
    x_m, y_m = out.signals["x"], out.perception["x_hat"].values
    assert x_m[0] == 0.5 and len(x_m) == len(x_sim)
    errors = perception_error(recorded, x_sim)
    np.testing.assert_allclose(
        np.where(np.isinf(errors), 0, y_m - x_m), np.where(np.isinf(errors), 0, errors)
    )
    assert y_m[4] == math.inf and out.controls["steer"][4] == -1.0  # clip(-2 * inf) = -1 rad
    assert not np.array_equal(x_m, x_sim)  # the surrogate's own dynamics, not the recording


def test_replay_refuses_a_non_finite_control():
    scenario = toy()
    law = (("steer", Binary("/", Name("p2"), Binary("-", Name("x_hat"), Name("x_hat")))),)
    broken = dataclasses.replace(
        scenario, controller=dataclasses.replace(scenario.controller, law=law)
    )
    trace = surrogate_trace(scenario, np.zeros(11), {"p1": -1.0, "p2": 0.0})
    with pytest.raises(CegisError, match=r"^control steer is nan at t = 0 s"):
        replay(broken, trace, {"p1": -1.0, "p2": 0.0})


def test_replay_of_a_simulator_episode_keeps_its_perception_errors():
    params = LANE.params.complete({"d0": 0.2, "theta0": 0.1})
    options = EpisodeOptions(camera_size=(64, 48), horizon=1.0)
    trace = run_episode(LANE, params, {}, options)
    out = replay(LANE, trace, {"p1": -0.5, "p2": -0.8})
    recorded = trace.perception["d_hat"].values - trace.signals["d"]
    np.testing.assert_allclose(
        out.perception["d_hat"].values - out.signals["d"], recorded, atol=1e-12
    )
    np.testing.assert_array_equal(out.perception["theta_hat"].values, out.signals["theta"])
    assert out.signals["d"][0] == trace.signals["d"][0] and out.length == trace.length
    # phi_M on the replay: close to the simulator's own robustness (0.718, 0.015) but its own.
    replayed = evaluate_specs(LANE.surrogate.specs, out)
    assert replayed == pytest.approx({"bounded": 0.7399, "settles": 0.0343}, abs=1e-3)
