"""Smooth relaxations on the torch backend give every controller parameter a gradient (the
braking threshold p1 included), never a NaN, and leave exact evaluation unchanged."""

import math

import numpy as np
import pytest
import torch

from cegis.lang import load
from cegis.runtime.expr import NUMPY, evaluate, torch_backend
from cegis.runtime.scenario import SynthesizeSettings
from cegis.runtime.surrogate.error_model import Box, ErrorModel, MissRegion, OutputModel
from cegis.runtime.synthesis import closed_loop
from cegis.runtime.synthesis.problem import compile_problem
from cegis.runtime.synthesis.scenarios import random, structured

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]
BRAKING = load(ROOT / "scenarios" / "braking.scn")
LANE = load(ROOT / "scenarios" / "lane.scn")


def _law(scenario):
    return dict(scenario.controller.law)


def _gradient(scenario, model, temperature, controller, n=24):
    """d(robustness of phi_M, summed over n scenarios)/d(p) through a surrogate rollout."""
    problem = compile_problem(scenario, model, SynthesizeSettings())
    scenarios = random(problem, n, np.random.default_rng(0))
    p = torch.tensor(controller, dtype=torch.float64, requires_grad=True)
    law = torch_backend(temperature) if temperature else torch_backend()
    signals, invalid = closed_loop.closed_loop(
        problem, p.expand(n, -1), closed_loop.tensors(scenarios), torch_backend(), law
    )
    rho = closed_loop.monitor(problem, signals, invalid, None)
    rho.sum().backward()
    return p.grad


def test_braking_threshold_gets_a_gradient_only_with_the_smooth_law():
    exact = _gradient(BRAKING, None, None, [25.0, 7.02, 1.5])
    assert exact[0] == 0  # torch.where: no gradient for p1 at all
    smooth = _gradient(BRAKING, None, 0.05, [25.0, 7.02, 1.5])
    assert torch.isfinite(smooth).all() and smooth[0] != 0 and smooth[1] != 0


def test_no_nan_gradient_where_nothing_is_detected():
    # A miss region over every distance: d_hat is +inf at random steps of every trace.
    blind = ErrorModel(
        {"d_hat": OutputModel("d_hat", ("d",), (), (MissRegion(Box((0.0,), (80.0,))),))}
    )
    grad = _gradient(BRAKING, blind, 0.05, [25.0, 7.02, 1.5])
    assert torch.isfinite(grad).all()


def test_saturated_clip_passes_a_gradient_when_smooth():
    law = _law(LANE)["steer"]
    env = {"theta_hat": torch.tensor([0.2]), "d_hat": torch.tensor([1.5])}
    for temperature, nonzero in ((None, False), (0.05, True)):
        p = torch.tensor([-3.0, -2.0], dtype=torch.float64, requires_grad=True)
        backend = torch_backend(temperature) if temperature else torch_backend()
        steer = evaluate(law, {**env, "p1": p[0], "p2": p[1]}, backend)
        steer.sum().backward()
        assert bool((p.grad != 0).all()) is nonzero


@pytest.mark.parametrize("scenario", [BRAKING, LANE], ids=["braking", "lane"])
def test_exact_torch_equals_numpy_and_smooth_tends_to_exact(scenario):
    rng = np.random.default_rng(1)
    n = 200
    env = {
        "d_hat": np.where(rng.uniform(size=n) < 0.1, math.inf, rng.uniform(-1, 60, n)),
        "v_hat": rng.uniform(0, 15, n),
        "theta_hat": rng.uniform(-0.3, 0.3, n),
        "p1": rng.uniform(-6, 40, n),
        "p2": rng.uniform(-6, 15, n),
        "p3": rng.uniform(0.5, 4, n),
    }
    tensors = {k: torch.as_tensor(v) for k, v in env.items()}
    for name, expr in scenario.controller.law:
        expected = evaluate(expr, env, NUMPY)
        np.testing.assert_array_equal(evaluate(expr, tensors, torch_backend()).numpy(), expected)
        errors = [
            np.abs(evaluate(expr, tensors, torch_backend(t)).numpy() - expected).mean()
            for t in (0.1, 0.01, 0.0001)
        ]
        assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-2, name


def test_structured_scenarios_cover_interval_ends_and_inf():
    blind = ErrorModel(
        {"d_hat": OutputModel("d_hat", ("d",), (), (MissRegion(Box((30.0,), (80.0,))),))}
    )
    problem = compile_problem(BRAKING, blind, SynthesizeSettings(perception="step"))
    origins = set(structured(problem, np.random.default_rng(0)).origin)
    assert {"structured: low", "structured: high", "structured: alternating"} <= origins
    assert any("inf" in o for o in origins)
