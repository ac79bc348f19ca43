"""The interval algebra of the MTL semantics: robustness over sets of traces, for `cegis prove`.

A signal is an `Interval` [..., n] (cegis.runtime.interval): at every sample, the values it may
take. The robustness of a formula is then an interval holding the robustness of every trace that
stays inside the signals' intervals: min, max and every window of them are non-decreasing in
each argument, so they act on the lower and the upper bounds apart (the exact numpy algebra on
each), and negation swaps the bounds (`Interval.__neg__`). Predicates are evaluated with the
interval backend of the expression language, rounding outward.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from cegis.runtime import interval as iv
from cegis.runtime.expr import INTERVAL
from cegis.runtime.interval import Interval
from cegis.runtime.mtl.formula import Formula, Predicate
from cegis.runtime.mtl.monitor import as_formula
from cegis.runtime.mtl.numpy_algebra import NumpyAlgebra
from cegis.runtime.mtl.samples import check_dt
from cegis.runtime.mtl.semantics import Algebra, robustness_signals

_EXACT = NumpyAlgebra()


class IntervalAlgebra(Algebra):
    """Lower and upper bounds of robustness, each by the exact numpy algebra."""

    backend = INTERVAL
    inf = np.inf

    def max2(self, a: Interval, b: Interval) -> Interval:
        return iv.maximum(a, b)

    def min2(self, a: Interval, b: Interval) -> Interval:
        return iv.minimum(a, b)

    def window_max(self, x: Interval, width: int) -> Interval:
        return Interval(_EXACT.window_max(x.lo, width), _EXACT.window_max(x.hi, width))

    def window_min(self, x: Interval, width: int) -> Interval:
        return Interval(_EXACT.window_min(x.lo, width), _EXACT.window_min(x.hi, width))

    def suffix_max(self, x: Interval) -> Interval:
        return Interval(_EXACT.suffix_max(x.lo), _EXACT.suffix_max(x.hi))

    def suffix_min(self, x: Interval) -> Interval:
        return Interval(_EXACT.suffix_min(x.lo), _EXACT.suffix_min(x.hi))

    def full(self, shape: tuple[int, ...], value: float) -> Interval:
        return Interval(np.full(shape, value, dtype=float))

    def cat(self, a: Interval, b: Interval) -> Interval:
        return iv.concatenate((a, b))

    def flip(self, x: Interval) -> Interval:
        return x[..., ::-1]

    def interleave(self, even: Interval, odd: Interval) -> Interval:
        return Interval(_EXACT.interleave(even.lo, odd.lo), _EXACT.interleave(even.hi, odd.hi))

    def predicate(self, value: Any, shape: tuple[int, ...], source: Predicate) -> Interval:
        """An undefined predicate value (NaN) is already the whole line in an interval."""
        return Interval.of(value).broadcast_to(shape)


def robustness(formula: str | Formula, signals: Mapping[str, Any], dt: float = 1.0) -> Interval:
    """An interval [..., n] holding the robustness at every sample of every trace inside the
    signals' intervals (`Interval`s, or plain arrays for exactly known ones, shaped [..., n])."""
    formula = as_formula(formula)
    dt = check_dt(dt)
    env = {name: Interval.of(values) for name, values in signals.items()}
    shape = np.broadcast_shapes(*(v.shape for v in env.values()))
    return robustness_signals(formula, env, dt, IntervalAlgebra(), tuple(shape))[formula]
