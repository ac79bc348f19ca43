"""Explanations: the predicate and sample that set the robustness, the first violation."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples
from mtl_strategies import SETTINGS, formulas, traces

from cegis.runtime.expr import Call, Name, Num
from cegis.runtime.mtl.explain import explain
from cegis.runtime.mtl.formula import (
    Always,
    And,
    Eventually,
    Interval,
    Next,
    Predicate,
    to_text,
)
from cegis.runtime.mtl.monitor import robustness

D = Predicate(Call("abs", (Name("d"),)), "<=", Num(1.0))


def test_always_reports_its_worst_sample_and_first_violation():
    d = np.array([0.0, 0.5, 1.2, 0.9, 1.5, 0.2])
    why = explain(Always(D), {"d": d}, dt=0.1)
    assert why.robustness == -0.5 and not why.holds
    assert why.cause.predicate == D and why.cause.index == 4
    assert why.first_violation == 2


def test_conjunction_of_invariants_reports_the_earliest_failure():
    theta = Predicate(Name("theta"), "<=", Num(0.1))
    f = And(Always(D), Always(theta))
    signals = {"d": np.array([0.0, 0.0, 0.0, 3.0]), "theta": np.array([0.0, 0.2, 0.0, 0.0])}
    why = explain(f, signals)
    assert why.first_violation == 1
    assert (why.cause.predicate, why.cause.index) == (D, 3)


def test_satisfied_formula_has_no_violation():
    why = explain(Eventually(D, Interval(0, 2)), {"d": np.array([3.0, 0.5, 2.0])})
    assert why.holds and why.first_violation is None
    assert why.cause.index == 1


def test_value_from_the_end_of_the_trace_says_so():
    why = explain(Next(D), {"d": np.array([0.0])})
    assert why.robustness == math.inf and why.cause.predicate is None
    assert "last sample" in why.cause.note


@settings(max_examples=examples(100), **SETTINGS)
@given(st.data())
def test_cause_is_a_predicate_sample_with_exactly_that_value(data):
    formula = data.draw(formulas(4, 1.0))
    signals = data.draw(traces(1, 16))
    at = data.draw(st.integers(0, len(signals["x"]) - 1))
    why = explain(formula, signals, 1.0, at)
    assert why.robustness == robustness(formula, signals)[at]
    if why.cause.predicate is not None:
        value = robustness(why.cause.predicate, signals)[why.cause.index]
        assert abs(value) == abs(why.robustness), to_text(formula)
    else:
        assert math.isinf(why.robustness), to_text(formula)
    assert (why.first_violation is None) == (why.robustness >= 0)


def test_missed_eventually_is_seen_at_its_deadline():
    d = np.array([2.0, 3.0, 2.5, 4.0, 0.0, 0.0])
    why = explain(Eventually(D, Interval(0, 0.3)), {"d": d}, dt=0.1)
    assert not why.holds and why.first_violation == 3
    assert (why.cause.predicate, why.cause.index) == (D, 0)
