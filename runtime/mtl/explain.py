"""Why a formula has its robustness: the predicate and sample that set the value, and when the
violation is first seen (an `always` failing, an `eventually` missing its deadline).

The exact semantics only ever selects values (min, max, negation), so the robustness at t equals
the value of one predicate at one sample (or an infinity from an empty window at an end of the
trace); following the selecting child down the formula finds it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.mtl.formula import (
    Always,
    And,
    Const,
    Eventually,
    Formula,
    Historically,
    Implies,
    Next,
    Not,
    Once,
    Or,
    Predicate,
    Previous,
    Since,
    Until,
)
from cegis.runtime.mtl.monitor import robustness_table
from cegis.runtime.mtl.samples import check_dt, interval_samples


@dataclass(frozen=True)
class Cause:
    """What set a robustness value: `predicate` at sample `index`, or, when predicate is None,
    the reason given in `note` (a constant, or an empty window at an end of the trace)."""

    predicate: Predicate | None
    index: int
    note: str = ""


@dataclass(frozen=True)
class Explanation:
    """The robustness at sample `at`, whether it holds (>= 0), the sample at which the
    violation is first seen (None if it holds; see `_Walker.first_violation`), and the cause."""

    robustness: float
    holds: bool
    first_violation: int | None
    cause: Cause


def explain(
    formula: Formula, signals: Mapping[str, np.ndarray], dt: float = 1.0, at: int = 0
) -> Explanation:
    """Explain the robustness of `formula` at sample `at` (default t = 0)."""
    dt = check_dt(dt)
    table = robustness_table(formula, signals, dt)
    n = len(table[formula])
    if not 0 <= at < n:
        raise CegisError(f"sample {at} is outside the trace (0 .. {n - 1})")
    walker = _Walker(table, dt, n)
    value = float(table[formula][at])
    holds = value >= 0
    first = None if holds else walker.first_violation(formula, at)
    return Explanation(value, holds, first, walker.cause(formula, at))


class _Walker:
    def __init__(self, table: dict[Formula, np.ndarray], dt: float, n: int) -> None:
        self.table = table
        self.dt = dt
        self.n = n

    def window(self, f: Always | Eventually | Until, t: int) -> range:
        lo, hi = interval_samples(f.interval, self.dt)
        last = self.n - 1 if hi is None else min(t + hi, self.n - 1)
        return range(t + lo, last + 1)

    def past_window(self, f: Historically | Once | Since, t: int) -> range:
        lo, hi = interval_samples(f.interval, self.dt)
        first = 0 if hi is None else max(t - hi, 0)
        return range(first, t - lo + 1)

    def first_equal(self, f: Formula, samples: range, value: float) -> int | None:
        """The first of `samples` (in their order) at which f has `value`."""
        index = np.asarray(samples, dtype=int)
        hits = np.flatnonzero(self.table[f][index] == value)
        return int(index[hits[0]]) if len(hits) else None

    def cause(self, f: Formula, t: int) -> Cause:
        v = self.table[f][t]
        match f:
            case Predicate():
                return Cause(f, t)
            case Const(value):
                return Cause(None, t, f"the constant {'true' if value else 'false'}")
            case Not(arg):
                return self.cause(arg, t)
            case And(left, right) | Or(left, right):
                return self.cause(left if self.table[left][t] == v else right, t)
            case Implies(left, right):
                return self.cause(right if self.table[right][t] == v else left, t)
            case Next(arg):
                if t + 1 < self.n:
                    return self.cause(arg, t + 1)
                return Cause(None, t, "next at the last sample of the trace")
            case Previous(arg):
                if t > 0:
                    return self.cause(arg, t - 1)
                return Cause(None, t, "prev at the first sample of the trace")
            case Always(arg) | Eventually(arg):
                s = self.first_equal(arg, self.window(f, t), v)
                if s is None:
                    return Cause(None, t, "an empty window past the end of the trace")
                return self.cause(arg, s)
            case Historically(arg) | Once(arg):
                s = self.first_equal(arg, self.past_window(f, t)[::-1], v)
                if s is None:
                    return Cause(None, t, "an empty window before the start of the trace")
                return self.cause(arg, s)
            case Until(left, right):
                return self.until_cause(left, right, t, self.window(f, t), v)
            case Since(left, right):
                return self.until_cause(left, right, t, self.past_window(f, t)[::-1], v)
        raise TypeError(f"not a formula: {f!r}")

    def until_cause(self, left: Formula, right: Formula, t: int, samples: range, v: float) -> Cause:
        """The sample s where right, or left at a sample strictly between t and s, sets v.

        `samples` runs away from t (forward for until, backward for since).
        """
        if len(samples) == 0:
            return Cause(None, t, "an empty window at an end of the trace")
        step = 1 if samples[-1] >= t else -1
        index = np.asarray(samples, dtype=int)
        # lowest[k]: min of left over the k + 1 samples from t towards the window's far end.
        lowest = np.minimum.accumulate(self.table[left][np.arange(t, samples[-1] + step, step)])
        offsets = np.abs(index - t)
        before = np.where(offsets > 0, lowest[np.maximum(offsets - 1, 0)], math.inf)
        s = int(index[np.flatnonzero(np.minimum(self.table[right][index], before) == v)[0]])
        if self.table[right][s] == v:
            return self.cause(right, s)
        return self.cause(left, self.first_equal(left, range(t, s, step), v))

    def first_violation(self, f: Formula, t: int) -> int | None:
        """When the obligation of f at t is first seen to fail (None if it holds at t).

        `always`: the first sample of its window where its argument fails (recursively);
        `and`: the earlier of its failing sides; `eventually`: the end of its window (its
        deadline, cut at the end of the trace); any other formula: t itself.
        """
        if self.table[f][t] >= 0:
            return None
        match f:
            case Always(arg):
                window = self.window(f, t)
                first = np.flatnonzero(self.table[arg][window.start : window.stop] < 0)[0]
                return self.first_violation(arg, window.start + int(first))
            case And(left, right):
                found = [self.first_violation(c, t) for c in (left, right)]
                return min(s for s in found if s is not None)
            case Eventually():
                window = self.window(f, t)
                return window.stop - 1 if len(window) else t
        return t
