"""One closed-loop episode: the trace's contents, determinism, reuse of the client, errors."""

import math

import numpy as np
import pytest
from cegis.runtime.sim import client
from cegis.runtime.sim.episode import EpisodeOptions, run_episode

from cegis.diagnostics import CegisError
from sim_scenarios import braking_scenario, lane_scenario

SMALL = EpisodeOptions(camera_size=(64, 48), horizon=1.0)


def _lane(params=None, controller=None, options=SMALL):
    scenario = lane_scenario()
    return run_episode(scenario, scenario.params.complete(params or {}), controller or {}, options)


def test_lane_trace_holds_states_observables_perception_and_controls():
    trace = _lane({"d0": 0.2, "theta0": -0.05})
    assert trace.dt == 0.05 and trace.length == 21
    assert set(trace.signals) == {"d", "theta", "v"}
    assert trace.signals["d"][0] == pytest.approx(0.2, abs=1e-3)
    assert trace.signals["theta"][0] == pytest.approx(-0.05, abs=1e-3)
    assert {"ego.lane_offset", "ego.heading", "ego.speed", "road.heading"} <= set(trace.observables)
    d_hat = trace.perception["d_hat"]
    assert d_hat.truth == "d"
    np.testing.assert_array_equal(d_hat.true_values, trace.signals["d"])
    theta_hat = trace.perception["theta_hat"]
    np.testing.assert_allclose(theta_hat.values, trace.signals["theta"], atol=1e-9)
    assert set(trace.controls) == {"steer"}
    assert trace.controller == {"p1": -0.5, "p2": -0.8}
    # The controller steers back towards the centre: d shrinks.
    assert abs(trace.signals["d"][-1]) < 0.2


def test_episodes_are_bit_for_bit_reproducible_in_one_process():
    first = _lane({"d0": 0.3, "theta0": 0.1}, {"p1": -1.0})
    _lane({"d0": -0.3})  # something else in between
    again = _lane({"d0": 0.3, "theta0": 0.1}, {"p1": -1.0})
    for name in first.signals:
        np.testing.assert_array_equal(first.signals[name], again.signals[name])
    np.testing.assert_array_equal(
        first.perception["d_hat"].values, again.perception["d_hat"].values
    )


def test_many_episodes_reuse_one_client_and_rebuild_the_world():
    p = client.pybullet()
    _lane(options=EpisodeOptions(camera_size=(32, 24), horizon=0.1))
    bodies = p.getNumBodies(physicsClientId=client.client())
    for _ in range(3):
        _lane(options=EpisodeOptions(camera_size=(32, 24), horizon=0.1))
    assert p.getNumBodies(physicsClientId=client.client()) == bodies


def test_controller_parameters_are_checked():
    with pytest.raises(CegisError, match="no parameter 'p3'"):
        _lane(controller={"p3": 1.0})


def test_braking_trace_has_the_follower_gap_and_cone_estimates():
    scenario = braking_scenario()
    params = scenario.params.complete({"d0": 20.0, "v0": 10.0, "car_hue": 0.6})
    trace = run_episode(scenario, params, {}, EpisodeOptions(horizon=1.0))
    assert set(trace.signals) == {"d", "v", "d_car"}
    assert trace.signals["d"][0] == pytest.approx(20.0, abs=1e-6)
    assert trace.signals["d_car"][0] == pytest.approx(params["gap0"], abs=1e-6)
    d_hat = trace.perception["d_hat"]
    assert d_hat.truth == "d"
    seen = d_hat.values[np.isfinite(d_hat.values)]
    assert seen.size > 0 and np.all(np.abs(seen - d_hat.true_values[np.isfinite(d_hat.values)]) < 8)
    # Cones within p1 = 25 m: the ego brakes and slows down.
    assert trace.controls["brake"].max() > 0
    assert trace.signals["v"][-1] < 10.0 - 1.0
    assert not math.isnan(trace.signals["d_car"][-1])
