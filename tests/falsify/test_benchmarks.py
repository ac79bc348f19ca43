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
    assert y[0, -1] == pytest.approx(-5000.0)  # the leader drives toward -y, v' = -1 for 100 s
    assert np.all(np.diff(y[:, -1]) > 0)  # the cars keep their order
    # Car 2 waits in Keeping until the gap 10 + t^2/2 reaches 15 at t = sqrt(10), then chases.
    t = np.arange(y.shape[1]) * chasing_cars.DT
    assert np.all(y[1][t <= 3.1] == 10.0) and np.all(np.diff(y[1][t >= 3.2]) < 0)


def test_a_follower_in_keeping_backs_off_at_its_speed_as_in_the_published_chart():
    # Full throttle for 5 s, then full brake: car 2 chases, closes the gap to 10, and Keeping
    # (y' = +v, v' = 0) then moves it toward +y at the speed it had reached.
    u = [1.0] + [0.0] * 19 + [0.0] + [1.0] * 19
    y = chasing_cars.simulate(u)
    step = np.diff(y[1])
    k = 50 + int(np.argmax(step[50:] > 0))  # the first move toward +y: back in Keeping
    assert 10.0 < y[1][k] - y[0][k] < 11.0  # just before the gap reached Chasing's 10 m guard
    rate = step[k + 1 : k + 4] / chasing_cars.DT
    assert np.all(rate > 1.0) and np.allclose(rate, rate[0], rtol=1e-9)


def _euler_reference(inputs, seconds, h=1e-4):
    """An independent, naive integration of the same hybrid automaton (forward Euler, guards
    checked every h); positions at every DT up to `seconds`."""
    s = chasing_cars.SEGMENTS
    y, v, mode = list(chasing_cars.START), [0.0] * 5, [0] * 5
    every = round(chasing_cars.DT / h)
    out = [list(y)]
    for k in range(round(seconds / h)):
        segment = int(k * h // (chasing_cars.HORIZON / s))
        u, b = inputs[segment], inputs[s + segment]
        for i in range(1, 5):
            gap = y[i] - y[i - 1]
            if mode[i] == 0:
                mode[i] = 1 if gap >= 15 else 2 if gap <= 5 else 0
            elif mode[i] == 1 and gap <= 10:
                mode[i] = 0
            elif mode[i] == 2 and gap >= 20:
                mode[i] = 1
        dy = [v[0]] + [v[i] if mode[i] == 0 else -v[i] for i in range(1, 5)]
        dv = [-u - b * v[0]] + [(0.0, 1.0, -v[i])[mode[i]] for i in range(1, 5)]
        y = [y[i] + h * dy[i] for i in range(5)]
        v = [v[i] + h * dv[i] for i in range(5)]
        if (k + 1) % every == 0:
            out.append(list(y))
    return np.array(out).T


def test_exact_event_location_agrees_with_a_fine_step_integration():
    u = np.random.default_rng(2).random(N).tolist()
    seconds = 12.0
    reference = _euler_reference(u, seconds)
    y = chasing_cars.simulate(u)[:, : reference.shape[1]]
    assert np.abs(y - reference).max() < 0.02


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
