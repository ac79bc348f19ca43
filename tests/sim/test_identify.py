"""`identify`: the surrogate's one-step mismatch against the simulator, and declared bounds."""

import dataclasses

import pytest
from sim_scenarios import braking_scenario

from cegis.runtime.sim.episode import EpisodeOptions
from cegis.runtime.sim.identify import identify, sample_traces, summarize

SHORT = EpisodeOptions(camera_size=(64, 48), horizon=3.0)


@pytest.fixture(scope="module")
def traces():
    return sample_traces(braking_scenario(), episodes=2, seed=11, options=SHORT)


def _with_bounds(scenario, bounds):
    dynamics = tuple(
        dataclasses.replace(d, disturbance=bounds.get(d.state)) for d in scenario.surrogate.dynamics
    )
    surrogate = dataclasses.replace(scenario.surrogate, dynamics=dynamics)
    return dataclasses.replace(scenario, surrogate=surrogate)


def test_braking_dynamics_match_the_simulator_closely(traces):
    result = summarize(braking_scenario(), traces, seed=11)
    assert result.transitions == 2 * 30
    d, v = result.states
    assert d.state == "d" and v.state == "v"
    # d' = -v holds to centimetres per 0.1 s step: the distance is the physics car's own.
    assert d.p99_error < 0.05
    low, high = d.needed
    assert low <= 0 <= high and max(-low, high) < 0.6
    assert v.max_error < 0.25  # m/s in one step: the brakes realise the command at once


def test_declared_bounds_are_checked_against_fresh_samples(traces):
    generous = _with_bounds(braking_scenario(), {"d": (-5.0, 5.0), "v": (-20.0, 20.0)})
    assert all(s.holds for s in summarize(generous, traces, seed=11).states)
    tight = _with_bounds(braking_scenario(), {"d": (-1e-6, 1e-6), "v": (-1e-6, 1e-6)})
    assert all(not s.holds and s.outside > 0 for s in summarize(tight, traces, seed=11).states)


def test_identify_is_reproducible():
    first = identify(braking_scenario(), episodes=1, seed=4, options=SHORT)
    again = identify(braking_scenario(), episodes=1, seed=4, options=SHORT)
    assert first == again
