"""Ground truth on a small problem: a 21 x 21 grid of p, each judged by the same attack as the
search, finds the feasible set; the synthesized p lies in it, reaches the grid's robustness
under the `robust` rule, and synthesis fails exactly when the grid finds no safe p."""

import numpy as np
import pytest
from synth_helpers import band, soundness, toy, with_settings

from cegis.runtime.synthesis.attack import Attack
from cegis.runtime.synthesis.grid import grid
from cegis.runtime.synthesis.problem import compile_problem
from cegis.runtime.synthesis.search import synthesize

# x_hat = x + e: exact; a consistent offset the law can compensate; a spread wider than the
# 0.4 m the settling set allows (no p can settle inside it for both ends).
MODELS = {
    "exact": None,
    "offset": band("x_hat", 0.1, 0.2),
    "spread": band("x_hat", -0.25, 0.25),
}


def _ground_truth(scenario, model):
    problem = compile_problem(scenario, model, scenario.synthesize)
    attack = Attack(problem, np.random.default_rng(1))
    return problem, attack, grid(problem, attack, seed=5, n=21)


def _in_grid_region(problem, table, p):
    """Some corner of the grid cell holding p is feasible."""
    n = 21
    unit = problem.to_unit(p) * (n - 1)
    corners = [
        np.clip(np.floor(unit) + np.array(c), 0, n - 1) for c in ((0, 0), (0, 1), (1, 0), (1, 1))
    ]
    feasible = table.feasible.reshape(n, n)
    return any(feasible[int(i), int(j)] for i, j in corners)


@pytest.mark.parametrize("select", ["nearest", "robust"])
@pytest.mark.parametrize("perception", ["episode", "step"])
@pytest.mark.parametrize("case", ["exact", "offset"])
def test_the_synthesized_p_is_in_the_grids_feasible_set(case, perception, select):
    scenario = with_settings(toy(), perception=perception, select=select)
    model = MODELS[case]
    problem, attack, table = _ground_truth(scenario, model)
    assert table.feasible.any()
    result = synthesize(scenario, model, {})
    assert result.status == "success", result.reason
    p = np.array([result.controller["p1"], result.controller["p2"]])
    judged = attack(p[None], np.random.default_rng(5)).overall[0]
    assert judged >= problem.settings.margin
    assert _in_grid_region(problem, table, p)
    if select == "robust":
        assert judged >= table.worst[table.best] - 1e-6
    # The soundness attack: 10,000 fresh scenarios from a seed the search never used.
    assert soundness(scenario, model, result.controller, seed=20_251) >= problem.settings.margin


def test_nearest_moves_the_current_controller_only_as_far_as_needed():
    scenario = toy()
    current = {"p1": -1.0, "p2": 0.0}  # feasible with exact perception
    assert synthesize(scenario, None, current).controller == pytest.approx(current)
    moved = synthesize(scenario, MODELS["offset"], current)
    assert moved.status == "success"
    assert moved.controller != pytest.approx(current)
    robust = synthesize(with_settings(scenario, select="robust"), MODELS["offset"], current)
    distance = lambda c: abs(c["p1"] - current["p1"]) / 4 + abs(c["p2"] - current["p2"]) / 2  # noqa: E731
    assert distance(moved.controller) < distance(robust.controller)


@pytest.mark.parametrize("perception", ["episode", "step"])
def test_failure_exactly_when_the_grid_finds_no_safe_p(perception):
    scenario = with_settings(toy(), perception=perception)
    problem, attack, table = _ground_truth(scenario, MODELS["spread"])
    assert not table.feasible.any()
    result = synthesize(scenario, MODELS["spread"], {})
    assert result.status == "failure"
    assert "no controller the search found reaches the margin" in result.reason
    # The best p found and its worst case are reported, exactly: as good as the grid's best.
    assert result.robustness < problem.settings.margin
    assert set(result.worst_case.initial_state) == {"x"}
    p = np.array([[result.controller["p1"], result.controller["p2"]]])
    judged = attack(p, np.random.default_rng(5)).overall[0]
    assert table.worst[table.best] - 1e-3 <= judged < problem.settings.margin
