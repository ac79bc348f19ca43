"""The ARCH-COMP chasing-cars benchmark (CC1-CC5) as a pure-numpy black box.

Dependency-light on purpose (numpy only, no cegis imports) so that a peer tool's environment can
load this file by path. The model is the published hybrid automaton: five cars on a line; car 1
is driven by the falsifier's inputs (throttle and brake in [0, 1], piecewise constant over
`SEGMENTS` pieces of 5 s):
    y_1' = v_1,  v_1' = -throttle - brake * v_1
and each of cars 2-5 follows the car ahead with a three-mode controller with hysteresis on its
gap g_i = y_i - y_{i-1} (all start at rest in `keeping`):
    keeping:  y_i' = -v_i, v_i' = 0       -> chasing when g_i >= 15, -> braking when g_i <= 5
    chasing:  y_i' = -v_i, v_i' = 1       -> keeping when g_i <= 10
    braking:  y_i' = -v_i, v_i' = -v_i    -> chasing when g_i >= 20
The specifications are the published CC1-CC5 formulas over the gaps, evaluated with discrete-time
robustness (RTAMT's semantics: a window is cut at the end of the trace). Integration is forward
Euler at `DT`, so values differ slightly from the competition's Simulink runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

HORIZON = 100.0  # s
DT = 0.1  # s, Euler step and sampling period
SEGMENTS = 20  # pieces of the piecewise-constant inputs
START = (0.0, 10.0, 20.0, 30.0, 40.0)  # initial positions, m; all cars start at rest
KEEPING, CHASING, BRAKING = 0, 1, 2
# mode -> ((gap test, threshold, next mode), ...), checked in order before each step
SWITCHES = {
    KEEPING: ((">=", 15.0, CHASING), ("<=", 5.0, BRAKING)),
    CHASING: (("<=", 10.0, KEEPING),),
    BRAKING: ((">=", 20.0, CHASING),),
}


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
    mode = [KEEPING] * 5
    for k in range(steps):
        segment = min(int(k * SEGMENTS / steps), SEGMENTS - 1)
        dv = [-throttle[segment] - brake[segment] * v[0]]
        dy = [v[0]]
        for i in range(1, 5):
            gap = y[i] - y[i - 1]
            for test, threshold, target in SWITCHES[mode[i]]:
                if (gap >= threshold) if test == ">=" else (gap <= threshold):
                    mode[i] = target
                    break
            dv.append({KEEPING: 0.0, CHASING: 1.0, BRAKING: -v[i]}[mode[i]])
            dy.append(-v[i])
        for i in range(5):
            y[i] += DT * dy[i]
            v[i] += DT * dv[i]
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
