"""Dynamics disturbances: `worst` pushes inside the declared boxes at every step (and phi_M
unsatisfiable under it is reported as such), `random` draws them uniformly."""

import numpy as np
import pytest
from synth_helpers import ROOT, toy, with_settings

from cegis.lang import load
from cegis.runtime.synthesis.problem import compile_problem
from cegis.runtime.synthesis.scenarios import random, structured
from cegis.runtime.synthesis.search import synthesize

WIDE = {"x' = 2 m/s * steer + [-0.5, 0.5]": "x' = 2 m/s * steer + [-3, 3]"}


def test_a_disturbance_beyond_the_control_authority_is_reported_unsatisfiable(tmp_path):
    scenario = with_settings(toy(tmp_path, WIDE), disturbance="worst")
    result = synthesize(scenario, None, {})
    assert result.status == "failure"
    assert "unsatisfiable under `disturbance worst`" in result.reason
    assert "x' [-3, 3]" in result.reason
    # The worst case pushes with the whole box, the same way at every step.
    (push,) = result.worst_case.disturbance.values()
    assert push["min"] == push["max"] == push["mean"] and abs(push["min"]) == 3.0


def test_a_small_worst_case_disturbance_is_survivable():
    scenario = with_settings(toy(), disturbance="worst")
    result = synthesize(scenario, None, {})
    assert result.status == "success", result.reason
    assert nominal_robustness(result) > result.robustness  # the pushes cost robustness


def nominal_robustness(result):
    return synthesize(toy(), None, result.controller).robustness


@pytest.mark.parametrize("kind", ["worst", "random"])
def test_pushes_lie_in_the_declared_box_and_change_every_step(kind):
    scenario = with_settings(toy(), disturbance=kind)
    problem = compile_problem(scenario, None, scenario.synthesize)
    assert problem.disturbance == {"x": (-0.5, 0.5)}
    drawn = random(problem, 50, np.random.default_rng(0)).push
    assert drawn.shape == (50, problem.samples - 1, 1)
    assert ((drawn >= 0) & (drawn <= 1)).all() and drawn.std(axis=1).min() > 0.05
    if kind == "worst":
        ends = structured(problem, np.random.default_rng(0)).push
        assert set(np.unique(ends)) == {0.0, 1.0}


def test_nominal_has_no_disturbance():
    problem = compile_problem(toy(), None, toy().synthesize)
    assert problem.disturbance == {} and random(problem, 3, np.random.default_rng(0)).push is None


@pytest.mark.slow
def test_lane_under_its_declared_worst_case_disturbance_is_unsatisfiable():
    lane = with_settings(load(ROOT / "scenarios" / "lane.scn"), disturbance="worst")
    result = synthesize(lane, None, {})
    assert result.status == "failure" and "unsatisfiable" in result.reason
