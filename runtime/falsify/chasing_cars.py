"""The ARCH-COMP chasing-cars benchmark (CC1-CC5) as a pure-Python black box.

Dependency-light on purpose (numpy only, no cegis imports) so that a peer tool's environment can
load this file by path.

Source. The model is the Simulink/Stateflow model `cars.mdl` used in the ARCH-COMP falsification
category (the copy in FalStar's repository, ERATOMMSD/falstar, falstar/resource/simulink/cars.mdl,
from which the equations below are read off chart by chart). Five cars on a line, all at rest at
y = 0, 10, 20, 30, 40 m. Car 1 ("Run" chart) is driven by the inputs throttle and brake in [0, 1]:
    y_1' = v_1,   v_1' = -throttle - brake * v_1
so it drives toward -y. Cars 2-5 are the same three-state chart on their own (y_i, v_i) and the
position y_{i-1} of the car ahead (gap g_i = y_i - y_{i-1}), starting in Keeping:
    Keeping:  y_i' = v_i,  v_i' = 0      -> Chasing when g_i >= 15 (first), -> Braking when g_i <= 5
    Chasing:  y_i' = -v_i, v_i' = 1      -> Keeping when g_i <= 10
    Braking:  y_i' = -v_i, v_i' = -v_i   -> Chasing when g_i >= 20
Keeping's y' = +v (not -v) and its missing v_dot (Stateflow: derivative 0) are as in the model:
a follower in Keeping backs off at its speed, so followers chatter between Chasing and Keeping
with ever higher speeds. The specifications are the ARCH-COMP CC1-CC5 formulas as STGEM's
competition configuration states them (CC4 with the inner always over [0, 5], as in FalStar's;
FalStar's CC3 has y5 - y4 <= 40 in its second disjunct where STGEM has >= 40, kept here).

Instance. As the competition's "instance 2" (e.g. STGEM's setup: piecewise-constant inputs, a
control point every 5 s): throttle and brake are each constant over `SEGMENTS` = 20 pieces of
5 s, 40 inputs in [0, 1], horizon 100 s.

Numerics and deviations. Within a mode every car's motion has a closed form; a follower's guard
crossings are located exactly (the gap is a quadratic in time when no exponential mode is
involved, else a safeguarded Newton search after a sign check every `CHECK` s), which is what
Simulink's zero-crossing detection aims at, so results do not depend on a step size (the
previous version integrated with forward Euler at 0.1 s and had Keeping's y' = -v: random
inputs then violated CC3 and CC5 almost always and CC1, CC2, CC4 a third to a half of the time;
now 1-3% of them violate CC1, CC2, CC3 and CC5, none CC4). A cross-check: over 100 random inputs
car 1 spans y in [-266, 0] and car 5 [-217, 40], near the ranges STGEM's configuration records
from 1000 random runs of the Simulink model ([-250, 0] and [-210, 40]).
Deviations from the competition: the outputs are
sampled every `DT` = 0.1 s and the robustness is the discrete-time one over those samples
(RTAMT's semantics, a window cut at the trace's end), where Simulink tools use the solver's
output times; a crossing that enters and leaves a guard within `CHECK` s while an exponential
mode is active (a graze of a few millimetres) is not seen.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

HORIZON = 100.0  # s
DT = 0.1  # s, sampling period of the outputs
SEGMENTS = 20  # pieces of the piecewise-constant inputs
START = (0.0, 10.0, 20.0, 30.0, 40.0)  # initial positions, m; all cars start at rest
KEEPING, CHASING, BRAKING = 0, 1, 2
# mode -> ((sense, threshold, next mode), ...): sense +1 fires at gap >= threshold, -1 at <=;
# listed in the chart's execution order.
GUARDS = {
    KEEPING: ((1.0, 15.0, CHASING), (-1.0, 5.0, BRAKING)),
    CHASING: ((-1.0, 10.0, KEEPING),),
    BRAKING: ((1.0, 20.0, CHASING),),
}
CHECK = 0.1  # s, longest stretch of an exponential mode searched without a sign check
_EPS = 1e-10

# A piece of a car's trajectory is (t0, c0, c1, c2, a, rate): for 0 <= s until the next piece,
#     y(t0 + s) = c0 + c1 s + c2 s^2 + a (1 - exp(-rate s)).
Piece = tuple[float, float, float, float, float, float]


def input_names() -> list[str]:
    """The black box's inputs: throttle_1..throttle_S then brake_1..brake_S, each in [0, 1]."""
    return [f"throttle_{k + 1}" for k in range(SEGMENTS)] + [
        f"brake_{k + 1}" for k in range(SEGMENTS)
    ]


def _leader(throttle: Sequence[float], brake: Sequence[float]) -> list[Piece]:
    """Car 1, one closed-form piece per input segment (v' = -u - b v)."""
    length = HORIZON / len(throttle)
    pieces: list[Piece] = []
    y, v = START[0], 0.0
    for k, (u, b) in enumerate(zip(throttle, brake, strict=True)):
        t0 = k * length
        if b * length < 1e-9:  # no brake: constant deceleration
            pieces.append((t0, y, v, -0.5 * u, 0.0, 0.0))
            y, v = y + v * length - 0.5 * u * length**2, v - u * length
        else:
            limit = -u / b
            a = (v - limit) / b
            pieces.append((t0, y, limit, 0.0, a, b))
            e = -math.expm1(-b * length)
            y, v = y + limit * length + a * e, v + (limit - v) * e
    return pieces


def _own_piece(t: float, mode: int, y: float, v: float) -> Piece:
    if mode == KEEPING:
        return (t, y, v, 0.0, 0.0, 0.0)
    if mode == CHASING:
        return (t, y, -v, -0.5, 0.0, 0.0)
    return (t, y, 0.0, 0.0, -v, 1.0)  # braking: v = v0 e^-s, y' = -v


def _position(p: Piece, s: float) -> float:
    y = p[1] + s * (p[2] + p[3] * s)
    return y - p[4] * math.expm1(-p[5] * s) if p[4] else y


def _rate(p: Piece, s: float) -> float:
    r = p[2] + 2.0 * p[3] * s
    return r + p[4] * p[5] * math.exp(-p[5] * s) if p[4] else r


def _first_quadratic_crossing(a: float, b: float, c: float) -> float:
    """Smallest s > 0 with a s^2 + b s + c >= 0, given c < 0 (inf if none)."""
    if abs(a) < 1e-14:
        return -c / b if b > 0 else math.inf
    disc = b * b - 4.0 * a * c
    if disc < 0 or (a < 0 and b <= 0):
        return math.inf
    root = math.sqrt(disc)
    # The first crossing is (-b + root) / 2a in both cases; this form avoids cancellation.
    return 2.0 * c / (-b - root) if b > 0 else (-b + root) / (2.0 * a)


def _locate(
    mine: Piece,
    ahead: Piece,
    t: float,
    s0: float,
    s1: float,
    f0: float,
    f1: float,
    sense: float,
    threshold: float,
) -> float:
    """The crossing of sense * (gap - threshold) = 0 in (s0, s1] after t, given its values f0 < 0
    at s0 and f1 >= 0 at s1: Newton's method kept inside the bracket."""
    so, sa = t - mine[0], t - ahead[0]
    lo, hi = s0, s1
    s = lo + (hi - lo) * (-f0) / (f1 - f0)
    for _ in range(60):
        value = sense * (_position(mine, so + s) - _position(ahead, sa + s) - threshold)
        if abs(value) < _EPS:
            return s
        if value > 0:
            hi = s
        else:
            lo = s
        if hi - lo < _EPS:
            return hi
        slope = sense * (_rate(mine, so + s) - _rate(ahead, sa + s))
        step = s - value / slope if slope else lo - 1.0
        s = step if lo < step < hi else 0.5 * (lo + hi)
    return hi


def _follower(ahead: list[Piece], y0: float) -> list[Piece]:
    """The pieces of a following car, given the pieces of the car ahead (the coupling only goes
    backwards, so the cars are simulated one after the other)."""
    mode, y, v, t = KEEPING, y0, 0.0, 0.0
    mine = _own_piece(0.0, mode, y, v)
    pieces = [mine]
    j, count = 0, len(ahead)
    while j < count:
        piece = ahead[j]
        t_end = ahead[j + 1][0] if j + 1 < count else HORIZON
        span = t_end - t
        if span <= _EPS:
            j += 1
            continue
        guards = GUARDS[mode]
        first, target = math.inf, mode
        so, sa = t - mine[0], t - piece[0]
        if not mine[4] and not piece[4]:
            # Both polynomial: gap(s) = g0 + g1 s + g2 s^2 exactly on this stretch.
            g0 = _position(mine, so) - _position(piece, sa)
            g1 = _rate(mine, so) - _rate(piece, sa)
            g2 = mine[3] - piece[3]
            for sense, threshold, nxt in guards:
                c = sense * (g0 - threshold)
                s = 0.0 if c >= 0 else _first_quadratic_crossing(sense * g2, sense * g1, c)
                if s <= span and s < first:
                    first, target = s, nxt
        else:
            # An exponential piece: check the guards every CHECK s, then locate the crossing.
            s0, gap0 = 0.0, _position(mine, so) - _position(piece, sa)
            while s0 < span and first == math.inf:
                s1 = min(span, s0 + CHECK)
                gap1 = _position(mine, so + s1) - _position(piece, sa + s1)
                for sense, threshold, nxt in guards:
                    f1 = sense * (gap1 - threshold)
                    if f1 < 0:
                        continue
                    f0 = sense * (gap0 - threshold)
                    s = s0 if f0 >= 0 else _locate(mine, piece, t, s0, s1, f0, f1, sense, threshold)
                    if s < first:
                        first, target = s, nxt
                s0, gap0 = s1, gap1
        if first == math.inf:
            t = t_end
            j += 1
            continue
        t += first
        tau = t - mine[0]
        y = _position(mine, tau)
        if mode == CHASING:
            v += tau
        elif mode == BRAKING:
            v *= math.exp(-tau)
        mode = target
        mine = _own_piece(t, mode, y, v)
        pieces.append(mine)
    return pieces


def _sample(pieces: list[Piece], times: np.ndarray) -> np.ndarray:
    table = np.array(pieces)
    p = table[np.searchsorted(table[:, 0], times, side="right") - 1]
    s = times - p[:, 0]
    return p[:, 1] + s * (p[:, 2] + p[:, 3] * s) - p[:, 4] * np.expm1(-p[:, 5] * s)


def simulate(inputs: Sequence[float]) -> np.ndarray:
    """Positions y (5 x samples, every DT s from 0 to HORIZON) for the inputs of
    `input_names()`."""
    if len(inputs) != 2 * SEGMENTS:
        raise ValueError(f"expected {2 * SEGMENTS} inputs, got {len(inputs)}")
    values = [float(x) for x in inputs]
    times = np.arange(round(HORIZON / DT) + 1) * DT
    pieces = _leader(values[:SEGMENTS], values[SEGMENTS:])
    out = [_sample(pieces, times)]
    for y0 in START[1:]:
        pieces = _follower(pieces, y0)
        out.append(_sample(pieces, times))
    return np.array(out)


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
    """G[0,100] (y5 - y4 <= 40)"""
    return always(40.0 - (y[4] - y[3]), 0, 100)


def _cc2(y: np.ndarray) -> np.ndarray:
    """G[0,70] F[0,30] (y5 - y4 >= 15)"""
    return always(eventually((y[4] - y[3]) - 15.0, 0, 30), 0, 70)


def _cc3(y: np.ndarray) -> np.ndarray:
    """G[0,80] (G[0,20] (y2 - y1 <= 20) or F[0,20] (y5 - y4 >= 40))"""
    first = always(20.0 - (y[1] - y[0]), 0, 20)
    second = eventually((y[4] - y[3]) - 40.0, 0, 20)
    return always(np.maximum(first, second), 0, 80)


def _cc4(y: np.ndarray) -> np.ndarray:
    """G[0,65] F[0,30] G[0,5] (y5 - y4 >= 8)"""
    return always(eventually(always((y[4] - y[3]) - 8.0, 0, 5), 0, 30), 0, 65)


def _cc5(y: np.ndarray) -> np.ndarray:
    """G[0,72] F[0,8] (G[0,5] (y2 - y1 >= 9) -> G[5,20] (y5 - y4 >= 9))"""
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
