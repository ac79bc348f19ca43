"""One closed-loop episode: the trace's contents, determinism, reuse of the client, errors."""

import math
import multiprocessing
import sys

import numpy as np
import pytest
from sim_scenarios import braking_scenario, lane_scenario, short_lane_trace

from cegis.diagnostics import CegisError
from cegis.runtime.cube import CubeEncoding
from cegis.runtime.sim import client
from cegis.runtime.sim.episode import EpisodeOptions, run_episode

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


def test_an_episode_in_a_spawned_worker_matches_this_process():
    params = {"d0": -0.25, "theta0": 0.08}
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        remote = pool.apply(short_lane_trace, (params,))
    local = short_lane_trace(params)
    for name in local.signals:
        np.testing.assert_array_equal(local.signals[name], remote.signals[name])
    np.testing.assert_array_equal(local.controls["steer"], remote.controls["steer"])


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
    params = scenario.params.complete({"d0": 40.0, "v0": 10.0, "car_hue": 0.6})
    trace = run_episode(scenario, params, {}, EpisodeOptions(horizon=3.5))
    assert set(trace.signals) == {"d", "v", "d_car"}
    assert trace.signals["d"][0] == pytest.approx(40.0, abs=1e-3)
    assert trace.signals["d_car"][0] == pytest.approx(params["gap0"], abs=1e-3)
    d_hat = trace.perception["d_hat"]
    assert d_hat.truth == "d"
    near = d_hat.true_values < 25.0
    assert near.any()
    errors = np.abs(d_hat.values[near] - d_hat.true_values[near])
    assert np.all(errors < 0.5 * d_hat.true_values[near] + 1.0)  # boxes a few rows tall
    # The estimate is coarse far out (a few pixels of box) and close to the truth near by.
    assert errors[-5:].mean() < np.abs(d_hat.values[:5] - d_hat.true_values[:5]).mean()
    assert trace.controls["brake"].max() > 0
    assert trace.signals["v"][-1] < 10.0 - 1.0
    assert not math.isnan(trace.signals["d_car"][-1])


def _rss_mb() -> float:
    with open("/proc/self/status") as status:
        return int(status.read().split("VmRSS:")[1].split()[0]) / 1024


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_many_episodes_in_one_process_keep_memory_flat():
    scenario = braking_scenario()
    options = EpisodeOptions(camera_size=(64, 48), horizon=0.3)
    rng = np.random.default_rng(0)
    encoding = CubeEncoding(scenario.params)

    def episode():
        params = scenario.params.complete(encoding.decode(rng.random(encoding.dim)))
        run_episode(scenario, params, {}, options)

    for _ in range(5):
        episode()
    before = _rss_mb()
    for _ in range(40):
        episode()
    # A world rebuilt per episode used to keep 0.15 MB of PyBullet meshes each time.
    assert _rss_mb() - before < 2.0


def test_a_car_held_by_its_brakes_sleeps_and_stays_put():
    from cegis.runtime.sim.world import AgentSetup
    from cegis.runtime.sim.worlds import StraightRoad

    cid = client.reset(StraightRoad.physics_dt)
    world = StraightRoad(cid, {"lanes": 3}, [AgentSetup("ego", "Car", {"lane": 1, "speed": 5.0})])
    assert world.observables()["ego.speed"] == pytest.approx(5.0, abs=0.05)  # launched, t = 0
    world.apply({"brake": 5.0})
    world.advance(0.8)
    assert not world.ego.asleep  # stopping
    world.advance(1.0)
    assert world.ego.asleep and abs(world.ego.speed()) < 0.01
    stopped = world.ego.pose()
    world.apply({"brake": 0.0})
    world.advance(1.0)
    assert world.ego.pose() == stopped
