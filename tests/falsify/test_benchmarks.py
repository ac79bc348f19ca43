"""The pure-Python benchmark problems: dynamics, windowed robustness and known optima."""

import math

import numpy as np
import pytest

from cegis.runtime.falsify import chasing_cars, synthetic
from cegis.runtime.falsify.problems import ChasingCarsProblem, SyntheticProblem

N = 2 * chasing_cars.SEGMENTS


def test_windows_match_a_brute_force_definition_cut_at_the_trace_end():
    rng = np.random.default_rng(0)
    x = rng.normal(size=57)
    dt = chasing_cars.DT
    for a, b in [(0, 0), (0, 1.3), (0.5, 2.0), (1.0, 10.0)]:
        lo, hi = round(a / dt), round(b / dt)
        expected_min = [
            x[t + lo : t + hi + 1].min() if t + lo < len(x) else math.inf for t in range(len(x))
        ]
        expected_max = [
            x[t + lo : t + hi + 1].max() if t + lo < len(x) else -math.inf for t in range(len(x))
        ]
        assert chasing_cars.always(x, a, b).tolist() == expected_min
        assert chasing_cars.eventually(x, a, b).tolist() == expected_max


def test_cars_at_rest_keep_their_gaps_and_full_throttle_opens_the_last_gap():
    y = chasing_cars.simulate([0.0] * N)
    assert np.allclose(y, np.array(chasing_cars.START)[:, None])
    assert chasing_cars.robustness("CC1", [0.0] * N) == pytest.approx(30.0)  # 40 - gap of 10
    assert chasing_cars.robustness("CC2", [0.0] * N) == pytest.approx(-5.0)  # gap never >= 15
    y = chasing_cars.simulate([1.0] * chasing_cars.SEGMENTS + [0.0] * chasing_cars.SEGMENTS)
    assert y[0, -1] < -4000  # the leader drives toward -y, v' = -1 for 100 s
    assert np.all(np.diff(y[:, -1]) > 0)  # the cars keep their order


def test_problems_expose_their_space_and_evaluate_to_the_module_functions():
    problem = ChasingCarsProblem("CC4")
    assert len(problem.space) == N and problem.specs == ("CC4",)
    rng = np.random.default_rng(3)
    u = rng.random(N).tolist()
    rho, trace = problem.evaluate(dict(zip(problem.space.names, u, strict=True)))
    assert rho == {"CC4": chasing_cars.robustness("CC4", u)}
    assert trace.signals["y5"][0] == 40.0 and trace.dt == chasing_cars.DT
    with pytest.raises(ValueError):
        ChasingCarsProblem("CC9")


def test_synthetic_functions_reach_their_published_minima():
    assert synthetic.branin([(math.pi + 5) / 15, 2.275 / 15]) == pytest.approx(0.397887, abs=1e-6)
    optimum = [0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573]
    assert synthetic.hartmann6(optimum) == pytest.approx(-3.32237, abs=1e-5)
    problem = SyntheticProblem("hartmann6")
    rho, _ = problem.evaluate(dict(zip(problem.space.names, optimum, strict=True)))
    assert rho["hartmann6"] < 0
    rho, _ = problem.evaluate({n: 0.9 for n in problem.space.names})
    assert rho["hartmann6"] > 0
