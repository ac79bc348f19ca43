"""The perception adversary plays inside h_M: every value it picks lies in the learned set,
`episode` keeps one position per cluster for the whole trace, `step` may change it every step."""

import math

import numpy as np
import pytest
from synth_helpers import toy, with_settings

from cegis.runtime.expr import NUMPY
from cegis.runtime.surrogate.error_model import (
    Box,
    Cluster,
    ErrorModel,
    Linear,
    MissRegion,
    OutputModel,
)
from cegis.runtime.synthesis import closed_loop
from cegis.runtime.synthesis.attack import pairs
from cegis.runtime.synthesis.problem import compile_problem
from cegis.runtime.synthesis.scenarios import Scenarios, random, structured
from cegis.runtime.trace import perception_error

# Overlapping clusters (one with a state-dependent band), a miss region overlapping the second
# cluster and reaching past it, exact perception beyond |x| = 1.
OUTPUT = OutputModel(
    "x_hat",
    ("x",),
    (
        Cluster(Box((-1.0,), (0.0,)), Linear((0.1,), -0.1), Linear((0.2,), 0.15)),
        Cluster(Box((-0.5,), (0.5,)), Linear((0.0,), 0.0), Linear((0.0,), 0.2)),
    ),
    (MissRegion(Box((0.3,), (1.0,))),),
)
MODEL = ErrorModel({"x_hat": OUTPUT})


def _traces(perception, n=400, seed=3, controller=(-1.0, 0.0)):
    scenario = with_settings(toy(), perception=perception)
    problem = compile_problem(scenario, MODEL, scenario.synthesize)
    rng = np.random.default_rng(seed)
    scenarios = Scenarios.concat([structured(problem, rng), random(problem, n, rng)])
    rows = np.tile(controller, (len(scenarios), 1))
    with np.errstate(all="ignore"):
        signals, invalid = closed_loop.closed_loop(
            problem, rows, closed_loop.arrays(scenarios), NUMPY
        )
    return problem, scenarios, signals


@pytest.mark.parametrize("perception", ["episode", "step"])
def test_every_perceived_value_lies_in_h_M(perception):
    _, _, signals = _traces(perception)
    x, x_hat = signals["x"], signals["x_hat"]
    error = perception_error(x_hat, x)
    assert OUTPUT.contains(x[..., None], error).all()
    # Each kind of value occurs: exact (0), inside a band, and a miss.
    assert (error == math.inf).any() and (error == 0).any() and (np.abs(error) > 0.01).any()


@pytest.mark.parametrize("perception", ["episode", "step"])
def test_where_only_a_miss_region_holds_x_nothing_is_detected(perception):
    _, _, signals = _traces(perception)
    x, x_hat = signals["x"], signals["x_hat"]
    only_miss = (x > 0.5) & (x <= 1.0)
    assert only_miss.any()
    assert (x_hat[only_miss] == math.inf).all()
    outside = np.abs(x) > 1.0
    np.testing.assert_array_equal(x_hat[outside], x[outside])


def test_episode_keeps_one_band_position_for_the_whole_trace_and_step_does_not():
    def positions(perception):
        _, scenarios, signals = _traces(perception)
        x, e = signals["x"], signals["x_hat"] - signals["x"]
        # In the second cluster alone (0 < x < 0.3: no miss, no overlap) the band is [0, 0.2].
        inside = (x > 0.0) & (x < 0.3)
        spread = [np.ptp(e[b][inside[b]] / 0.2) for b in range(len(x)) if inside[b].sum() > 1]
        return np.array(spread)

    assert positions("episode").max() < 1e-9
    assert positions("step").max() > 0.5


def test_an_episode_scenario_is_a_step_scenario_held_constant():
    """The step adversary can do all the episode one can: same scenario, same robustness."""
    scenario = toy()
    episode = compile_problem(scenario, MODEL, with_settings(scenario).synthesize)
    step = compile_problem(scenario, MODEL, with_settings(scenario, perception="step").synthesize)
    scenarios = random(episode, 64, np.random.default_rng(0))
    held = Scenarios(
        scenarios.start,
        scenarios.options,
        {k: np.repeat(v, step.samples, 1) for k, v in scenarios.position.items()},
        {k: np.repeat(v, step.samples, 1) for k, v in scenarios.priority.items()},
        {k: np.repeat(v, step.samples, 1) for k, v in scenarios.miss.items()},
        None,
        scenarios.origin,
    )
    p = np.array([[-1.5, 0.1]])
    np.testing.assert_array_equal(pairs(episode, p, scenarios), pairs(step, p, held))


def test_without_a_model_perception_is_exact():
    scenario = toy()
    problem = compile_problem(scenario, None, scenario.synthesize)
    scenarios = random(problem, 16, np.random.default_rng(0))
    signals, _ = closed_loop.closed_loop(
        problem, np.tile([-1.0, 0.2], (16, 1)), closed_loop.arrays(scenarios), NUMPY
    )
    np.testing.assert_array_equal(signals["x_hat"], signals["x"])


@pytest.mark.parametrize("perception", ["episode", "step"])
def test_a_model_over_features_is_played_at_the_features(tmp_path, perception):
    # E(2 * x): the one cluster holds where the feature 2x lies in [0.4, 2], i.e. x >= 0.2;
    # below it perception is exact. The same check in numpy and in torch.
    import torch

    scenario = with_settings(toy(tmp_path, {"x + E(x)": "x + E(2 * x)"}), perception=perception)
    cluster = Cluster(Box((0.4,), (2.0,)), Linear((0.0,), 0.1), Linear((0.0,), 0.3))
    model = ErrorModel({"x_hat": OutputModel("x_hat", ("2 * x",), (cluster,))})
    problem = compile_problem(scenario, model, scenario.synthesize)
    rng = np.random.default_rng(5)
    scenarios = random(problem, 200, rng)
    rows = np.tile((-1.0, 0.0), (len(scenarios), 1))
    arrays = closed_loop.arrays(scenarios)
    with np.errstate(all="ignore"):
        signals, _ = closed_loop.closed_loop(problem, rows, arrays, NUMPY)
    x, error = signals["x"], signals["x_hat"] - signals["x"]
    inside = 2 * x >= 0.4
    assert inside.any() and (~inside).any()
    assert (error[~inside] == 0).all()
    assert ((error[inside] >= 0.1 - 1e-12) & (error[inside] <= 0.3 + 1e-12)).all()
    tensors = closed_loop.tensors(scenarios)
    from cegis.runtime.expr import torch_backend

    torch_signals, _ = closed_loop.closed_loop(
        problem, torch.from_numpy(rows), tensors, torch_backend()
    )
    assert torch_signals["x_hat"].numpy() == pytest.approx(signals["x_hat"])
