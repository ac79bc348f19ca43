"""The ARCH-COMP chasing-cars benchmark (CC1-CC5) as a pure-numpy black box.

Dependency-light on purpose (numpy only, no cegis imports) so that a peer tool's environment can
load this file by path. Five cars drive toward -y; car 1 is driven by the falsifier's inputs
(throttle and brake in [0, 1], piecewise constant over `SEGMENTS` pieces of 5 s, the
competition's input parametrisation), cars 2-5 chase the car ahead with a three-mode gap
controller (the follower logic is reconstructed from a summary of the published model, so
robustness values are not comparable with competition figures):
    v_i' = -throttle_i - brake_i * v_i,  y_i' = v_i
    gap_i = y_i - y_{i-1}: > 15 m chase (throttle 1), 10-15 m keep (coast), < 10 m brake (brake 1).
The specifications are the published CC1-CC5 formulas over the gaps, evaluated with discrete-time
robustness (RTAMT's semantics: a window is cut at the end of the trace).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

HORIZON = 100.0  # s
DT = 0.1  # s, Euler step and sampling period
SEGMENTS = 20  # pieces of the piecewise-constant inputs
START = (0.0, 10.0, 20.0, 30.0, 40.0)  # initial positions, m; all cars start at rest
CHASE_ABOVE = 15.0  # m
BRAKE_BELOW = 10.0  # m


def input_names() -> list[str]:
    """The black box's inputs: throttle_1..throttle_S then brake_1..brake_S, each in [0, 1]."""
    return [f"throttle_{k + 1}" for k in range(SEGMENTS)] + [
        f"brake_{k + 1}" for k in range(SEGMENTS)
    ]


def simulate(inputs: Sequence[float]) -> np.ndarray:
    """Positions y (5 x samples) of the five cars for the inputs of `input_names()`."""
    if len(inputs) != 2 * SEGMENTS:
        raise ValueError(f"expected {2 * SEGMENTS} inputs, got {len(inputs)}")
    throttle, brake = list(inputs[:SEGMENTS]), list(inputs[SEGMENTS:])
    steps = int(round(HORIZON / DT))
    y = list(START)
    v = [0.0] * 5
    out = np.empty((5, steps + 1))
    out[:, 0] = y
    for k in range(steps):
        segment = min(int(k * SEGMENTS / steps), SEGMENTS - 1)
        accel = [-throttle[segment] - brake[segment] * v[0]]
        for i in range(1, 5):
            gap = y[i] - y[i - 1]
            if gap > CHASE_ABOVE:
                accel.append(-1.0)
            elif gap < BRAKE_BELOW:
                accel.append(-v[i])
            else:
                accel.append(0.0)
        for i in range(5):
            y[i] += DT * v[i]
            v[i] += DT * accel[i]
        out[:, k + 1] = y
    return out


def _steps(seconds: float) -> int:
    return int(round(seconds / DT))


def _window(x: np.ndarray, a: float, b: float, reduce: Callable, empty: float) -> np.ndarray:
    """reduce(x[t+a .. t+b]) at every t, the window cut at the trace's end, `empty` past it."""
    lo, hi = _steps(a), _steps(b)
    padded = np.concatenate([x, np.full(hi + 1, empty)])
    windows = np.lib.stride_tricks.sliding_window_view(padded, hi - lo + 1)
    return reduce(windows[lo : lo + len(x)], axis=1)


def always(x: np.ndarray, a: float, b: float) -> np.ndarray:
    return _window(x, a, b, np.min, math.inf)


def eventually(x: np.ndarray, a: float, b: float) -> np.ndarray:
    return _window(x, a, b, np.max, -math.inf)


def _cc1(y: np.ndarray) -> np.ndarray:
    return always(40.0 - (y[4] - y[3]), 0, 100)


def _cc2(y: np.ndarray) -> np.ndarray:
    return always(eventually((y[4] - y[3]) - 15.0, 0, 30), 0, 70)


def _cc3(y: np.ndarray) -> np.ndarray:
    first = always(20.0 - (y[1] - y[0]), 0, 20)
    second = eventually((y[4] - y[3]) - 40.0, 0, 20)
    return always(np.maximum(first, second), 0, 80)


def _cc4(y: np.ndarray) -> np.ndarray:
    return always(eventually(always((y[4] - y[3]) - 8.0, 0, 5), 0, 30), 0, 65)


def _cc5(y: np.ndarray) -> np.ndarray:
    premise = always((y[1] - y[0]) - 9.0, 0, 5)
    conclusion = always((y[4] - y[3]) - 9.0, 5, 20)
    return always(eventually(np.maximum(-premise, conclusion), 0, 8), 0, 72)


SPECS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "CC1": _cc1,
    "CC2": _cc2,
    "CC3": _cc3,
    "CC4": _cc4,
    "CC5": _cc5,
}


def robustness(spec: str, inputs: Sequence[float]) -> float:
    """Robustness at t = 0 of CC1..CC5 for one input vector (negative: falsified)."""
    return float(SPECS[spec](simulate(inputs))[0])
