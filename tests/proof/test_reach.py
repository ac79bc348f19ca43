"""Soundness of the proof: sampled rollouts never go below a box's proved lower bound; a linear
system's reachable set is matched (closed form); a controller with a violating rollout is never
proved."""

from pathlib import Path

import numpy as np
import pytest
from synth_helpers import PI_FILTER, band, toy, with_settings

from cegis.lang import load
from cegis.runtime.expr import NUMPY
from cegis.runtime.proof.search import Box, _bound, _scenarios, dimensions, prove
from cegis.runtime.surrogate.error_model import load as load_model
from cegis.runtime.synthesis.closed_loop import arrays, closed_loop, exact
from cegis.runtime.synthesis.problem import compile_problem

HERE = Path(__file__).parent
ROOT = HERE.parents[1]
SAMPLES = 10_000


def _boxes(d: int) -> list[Box]:
    """The whole cube, a corner, a thin slab and a small box off the centre."""
    cuts = [
        (np.zeros(d), np.ones(d)),
        (np.zeros(d), np.full(d, 0.25)),
        (np.r_[0.7, np.zeros(d - 1)], np.r_[0.72, np.ones(d - 1)]),
        (np.full(d, 0.55), np.full(d, 0.6)),
    ]
    return [Box(lo, hi, (), 1.0, np.zeros(0)) for lo, hi in cuts]


def _check_sound(problem, controller):
    """Every box's lower bound (per spec) is at most the robustness of SAMPLES rollouts drawn
    inside it; returns the bounds and the sampled minima."""
    dims = dimensions(problem)
    boxes = _boxes(len(dims))
    _, bounds = _bound(problem, controller, dims, boxes)
    p = np.array([[controller[c.name] for c in problem.controller]])
    rng = np.random.default_rng(5)
    lowest = []
    for j, box in enumerate(boxes):
        scenarios = _scenarios(problem, dims, [box] * SAMPLES, rng, centre=False)
        rho = exact(problem, np.broadcast_to(p, (SAMPLES, p.shape[1])), scenarios)
        assert np.all(rho >= bounds[j]), (j, bounds[j], rho.min(0))
        lowest.append(rho.min(0))
    return bounds, np.array(lowest)


def test_lane_bounds_hold_every_sampled_rollout():
    scenario = load(ROOT / "scenarios" / "lane.scn")
    problem = compile_problem(scenario, None, scenario.synthesize)
    bounds, lowest = _check_sound(problem, {"p1": -3.23, "p2": -0.229})
    assert np.all(np.isfinite(bounds))
    # Tight on the small boxes: within 0.02 (m, rad) of the sampled minimum.
    assert np.all(lowest[3] - bounds[3] < 0.02)


@pytest.mark.slow
@pytest.mark.parametrize("perception", ["step", "episode"])
def test_lane_bounds_hold_with_a_five_cluster_model(perception):
    scenario = load(ROOT / "scenarios" / "lane.scn")
    model = load_model(ROOT / "bench" / "models" / "lane_5.json")
    settings = with_settings(scenario, perception=perception).synthesize
    problem = compile_problem(scenario, model, settings)
    _check_sound(problem, {"p1": -3.23, "p2": -0.229})


@pytest.mark.parametrize("perception", ["step", "episode"])
def test_toy_bounds_hold_with_a_band_and_the_worst_disturbance(perception):
    scenario = with_settings(toy(), perception=perception, disturbance="worst")
    problem = compile_problem(scenario, band("x_hat", -0.05, 0.05), scenario.synthesize)
    bounds, _ = _check_sound(problem, {"p1": -3.0, "p2": 0.0})
    assert np.all(np.isfinite(bounds))


@pytest.mark.parametrize("perception", ["step", "episode"])
def test_bounds_hold_with_a_controller_state(tmp_path, perception):
    """An integral and a low-pass filter in the law: every sampled rollout stays above the
    bound, and the filter's box does not blow up (the bounds stay finite over the horizon)."""
    scenario = with_settings(toy(tmp_path, PI_FILTER), perception=perception, disturbance="worst")
    problem = compile_problem(scenario, band("x_hat", -0.05, 0.05), scenario.synthesize)
    controller = {"p1": -2.0, "p2": 0.0, "p3": -0.5, "p4": 0.6}
    bounds, _ = _check_sound(problem, controller)
    assert np.all(np.isfinite(bounds))


def test_the_state_of_the_interval_loop_holds_the_sampled_states(tmp_path):
    """The interval signals of the controller's state hold the exact rollouts' values."""
    scenario = with_settings(toy(tmp_path, PI_FILTER), disturbance="worst")
    problem = compile_problem(scenario, band("x_hat", -0.05, 0.05), scenario.synthesize)
    controller = {"p1": -2.0, "p2": 0.0, "p3": -0.5, "p4": 0.6}
    dims = dimensions(problem)
    (box,) = _boxes(len(dims))[:1]
    traces, _ = _bound(problem, controller, dims, [box])
    scenarios = _scenarios(problem, dims, [box] * 2000, np.random.default_rng(1), centre=False)
    p = np.array([[controller[c.name] for c in problem.controller]])
    signals, _ = closed_loop(problem, np.broadcast_to(p, (2000, 4)), arrays(scenarios), NUMPY)
    for name in ("integral", "x_filt", "x"):
        enclosure = traces.signals[name]
        assert np.all(enclosure.lo[0] <= signals[name]) and np.all(signals[name] <= enclosure.hi[0])


@pytest.mark.slow
def test_braking_bounds_hold_every_sampled_rollout():
    scenario = load(ROOT / "scenarios" / "braking.scn")
    problem = compile_problem(scenario, None, scenario.synthesize)
    _check_sound(problem, {"p1": 25.0, "p2": 7.49, "p3": 1.06})


def test_a_linear_system_matches_its_closed_form_reachable_set():
    """x' = v, v' = -p1 x - p2 v held over each step: RK4 integrates the quadratic exactly, so
    x(i+1) = A x(i) with A = [[1 - p1 h^2/2, h - p2 h^2/2], [-p1 h, 1 - p2 h]], and the box
    X0 = [0.2, 0.6] x [-0.3, 0.1] reaches A^i X0, whose hull is A^i c +- |A^i| r. The proof's
    intervals hold it and are at most 1e-6 wider (relative) at every sample, for a damped and
    an oscillating loop (the mean-value form on boxes alone ends 16 to 270 times wider)."""
    scenario = load(HERE / "linear.scn")
    problem = compile_problem(scenario, None, scenario.synthesize)
    dims = dimensions(problem)
    h = scenario.step
    for p1, p2 in [(2.0, 3.0), (5.0, 1.0)]:
        traces, _ = _bound(problem, {"p1": p1, "p2": p2}, dims, _boxes(2)[:1])
        a = np.array([[1 - p1 * h * h / 2, h - p2 * h * h / 2], [-p1 * h, 1 - p2 * h]])
        centre, radius = np.array([0.4, -0.1]), np.array([0.2, 0.2])
        power = np.eye(2)
        for i in range(scenario.steps):
            low, high = (
                power @ centre - np.abs(power) @ radius,
                power @ centre + np.abs(power) @ radius,
            )
            lo = np.array([traces.signals[s].lo[0, i] for s in ("x", "v")])
            hi = np.array([traces.signals[s].hi[0, i] for s in ("x", "v")])
            assert np.all(lo <= low + 1e-12) and np.all(hi >= high - 1e-12)
            assert np.all((hi - lo) <= (high - low) * (1 + 1e-6))
            power = a @ power


def test_a_controller_with_a_violating_rollout_is_never_proved():
    """p1 = +1 pushes the toy away from 0: its corners leave |x| <= 1. The proof says `not
    proved` whatever the budget, with a counterexample whose robustness is below 0."""
    scenario = toy()
    problem = compile_problem(scenario, None, scenario.synthesize)
    proof = prove(problem, {"p1": 1.0, "p2": 0.0}, budget=5.0, seed=0)
    assert not proof.proved and proof.unproved_share > 0
    assert proof.lower_bound < 0
    example = proof.counterexample
    assert example is not None and min(float(v) for v in example["robustness"].values()) < 0


def test_a_good_toy_controller_is_proved_with_a_band_model():
    scenario = with_settings(toy(), disturbance="worst")
    problem = compile_problem(scenario, band("x_hat", -0.05, 0.05), scenario.synthesize)
    proof = prove(problem, {"p1": -3.0, "p2": 0.0}, budget=30.0, seed=0)
    assert proof.proved and proof.unproved_share == 0 and proof.lower_bound > 0
    assert proof.counterexample is None


@pytest.mark.slow
def test_the_documented_lane_controller_is_proved_on_exact_perception():
    scenario = load(ROOT / "scenarios" / "lane.scn")
    problem = compile_problem(scenario, None, scenario.synthesize)
    proof = prove(problem, {"p1": -3.23, "p2": -0.229}, budget=300.0, seed=0)
    assert proof.proved and proof.lower_bound > 0
