"""phi_M's safe set: the state invariants `always P` among the surrogate's specs, and how much of a
trace lies inside it.

Past a trace's first exit phi_M is already violated and the surrogate's behaviour no longer
decides anything (a car whose lane detector failed and that left the road is not a kinematic
bicycle on the road any more), so `cegis identify` measures the dynamics and the learner reads
perception errors only up to there.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from cegis.runtime.expr import Compare, evaluate, free_names
from cegis.runtime.mtl.formula import UNBOUNDED, Always, And, Const, Formula, Not, Or, Predicate
from cegis.runtime.scenario import Scenario
from cegis.runtime.trace import Trace


def safe_set(scenario: Scenario) -> tuple[Formula, ...]:
    """The state invariants of phi_M: `always P` (from time 0, unbounded) among the surrogate's
    specs, where P is a Boolean combination of predicates on the surrogate's states."""
    states = set(scenario.surrogate.state)
    found = []
    for spec in scenario.surrogate.specs:
        formula = spec.formula
        if (
            isinstance(formula, Always)
            and formula.interval.lo == 0
            and formula.interval.hi == UNBOUNDED.hi
            and _is_state_formula(formula.arg, states)
        ):
            found.append(formula.arg)
    return tuple(found)


def _is_state_formula(formula: Formula, states: set[str]) -> bool:
    if isinstance(formula, Const):
        return True
    if isinstance(formula, Predicate):
        return (free_names(formula.left) | free_names(formula.right)) <= states
    if isinstance(formula, Not):
        return _is_state_formula(formula.arg, states)
    if isinstance(formula, (And, Or)):
        return _is_state_formula(formula.left, states) and _is_state_formula(formula.right, states)
    return False


def _holds(formula: Formula, env: Mapping[str, np.ndarray]) -> np.ndarray:
    """Pointwise truth of a state formula over the samples in `env`."""
    if isinstance(formula, Const):
        return np.full(len(next(iter(env.values()))), formula.value)
    if isinstance(formula, Predicate):
        return np.asarray(evaluate(Compare(formula.op, formula.left, formula.right), env))
    if isinstance(formula, Not):
        return ~_holds(formula.arg, env)
    combine = np.logical_and if isinstance(formula, And) else np.logical_or
    return combine(_holds(formula.left, env), _holds(formula.right, env))


def counted(scenario: Scenario, trace: Trace, invariants: tuple[Formula, ...]) -> int:
    """How many of `trace`'s transitions lie before its first state outside `invariants`
    (x(i) and x(i+1) both inside)."""
    n = trace.length
    inside = np.ones(n, dtype=bool)
    if invariants:
        env = {s: trace.signals[s] for s in scenario.surrogate.state}
        with np.errstate(all="ignore"):
            for formula in invariants:
                inside &= _holds(formula, env)
    first_out = int(np.argmin(inside)) if not inside.all() else n
    return max(first_out - 1, 0)
