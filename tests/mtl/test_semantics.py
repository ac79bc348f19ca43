"""Conventions of the exact monitor a user relies on: end of trace, bounds in seconds, errors."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples
from mtl_strategies import SETTINGS, formulas, reference_robustness, traces

import cegis
from cegis.diagnostics import CegisError
from cegis.runtime.expr import Name, Num
from cegis.runtime.mtl.formula import (
    Always,
    Const,
    Eventually,
    Historically,
    Interval,
    Next,
    Once,
    Predicate,
    Previous,
    Spec,
    Until,
    to_text,
)
from cegis.runtime.mtl.monitor import evaluate_specs, robustness
from cegis.runtime.mtl.samples import interval_samples
from cegis.runtime.trace import PerceptionTrace, Trace

X = {"x": np.array([1.0, -2.0, 3.0, 0.0, 5.0])}
P = Predicate(Name("x"), ">=", Num(0))


def test_predicate_robustness_follows_rtamt():
    x = X["x"]
    assert robustness(Predicate(Name("x"), ">=", Num(1)), X).tolist() == (x - 1).tolist()
    assert robustness(Predicate(Name("x"), "<", Num(1)), X).tolist() == (1 - x).tolist()
    assert robustness(Predicate(Name("x"), "==", Num(1)), X).tolist() == (-abs(x - 1)).tolist()
    assert robustness(Predicate(Name("x"), "!=", Num(1)), X).tolist() == abs(x - 1).tolist()


def test_end_of_trace_conventions():
    inf = math.inf
    assert robustness(Always(P, Interval(1, 2)), X).tolist() == [-2, 0, 0, 5, inf]
    assert robustness(Eventually(P, Interval(4, 9)), X).tolist() == [5, -inf, -inf, -inf, -inf]
    assert robustness(Next(P), X).tolist() == [-2, 3, 0, 5, inf]
    assert robustness(Previous(P), X).tolist() == [inf, 1, -2, 3, 0]
    assert robustness(Historically(P, Interval(1, 2)), X).tolist() == [inf, 1, -2, -2, 0]
    assert robustness(Once(P, Interval(3, 3)), X).tolist() == [-inf, -inf, -inf, 1, -2]


def test_constants_are_infinite():
    assert robustness(Const(True), X).tolist() == [math.inf] * 5
    assert robustness(Const(False), X).tolist() == [-math.inf] * 5


def test_bounds_in_seconds_become_samples_without_rounding_error():
    assert interval_samples(Interval(0.3, 0.7), 0.1) == (3, 7)
    assert interval_samples(Interval(0.25, 0.75), 0.1) == (3, 7)  # ceil(2.5), floor(7.5)
    assert interval_samples(Interval(0.0, math.inf), 0.1) == (0, None)
    x = np.arange(10.0)
    at_dt = robustness(Always(P, Interval(0.3, 0.6)), {"x": x}, dt=0.1)
    in_samples = robustness(Always(P, Interval(3, 6)), {"x": x}, dt=1.0)
    assert at_dt.tolist() == in_samples.tolist()


def test_interval_without_a_sample_is_an_error():
    with pytest.raises(CegisError, match="holds no sample"):
        robustness(Always(P, Interval(0.01, 0.02)), X, dt=0.1)


def test_nan_in_a_signal_names_it_and_the_first_index():
    with pytest.raises(CegisError, match=r"signal 'x' is NaN at index 2"):
        robustness(P, {"x": np.array([0.0, 1.0, np.nan, np.nan])})


def test_missing_signal_and_ragged_lengths_are_errors():
    with pytest.raises(CegisError, match="signal 'y' is missing"):
        robustness(Predicate(Name("x"), ">=", Name("y")), X)
    with pytest.raises(CegisError, match="samples"):
        robustness(Predicate(Name("x"), ">=", Name("y")), {"x": np.zeros(3), "y": np.zeros(4)})


def test_undefined_predicate_value_is_an_error():
    both = {"x": np.array([0.0, math.inf]), "y": np.array([0.0, math.inf])}
    with pytest.raises(CegisError, match="NaN.*sample 1"):
        robustness(Predicate(Name("x"), ">=", Name("y")), both)


def test_one_sample_trace():
    # RTAMT 0.4.10 raises on a 1-sample trace; ours is the same definition cut at the end.
    one = {"x": np.array([2.0])}
    assert robustness(Always(P, Interval(0, 3)), one).tolist() == [2.0]
    assert robustness(Next(P), one).tolist() == [math.inf]


def test_unbounded_window_with_a_start_offset():
    # always[2, inf) at t: the minimum from sample t+2 to the end (+inf when none is left).
    f = Always(P, Interval(2, math.inf))
    assert robustness(f, X).tolist() == [0, 0, 5, math.inf, math.inf]
    g = Until(P, Predicate(Name("x"), "<=", Num(0)), Interval(2, math.inf))
    assert robustness(g, X).tolist() == reference_robustness(g, X, 1.0).tolist()


@settings(max_examples=examples(80), **SETTINGS)
@given(st.data())
def test_matches_the_definitions_on_any_bounds(data):
    dt = data.draw(st.sampled_from((1.0, 0.1)))
    formula = data.draw(formulas(3, dt))
    signals = data.draw(traces(1, 16))
    np.testing.assert_allclose(
        robustness(formula, signals, dt),
        reference_robustness(formula, signals, dt),
        rtol=0,
        atol=1e-9,
        err_msg=to_text(formula),
    )


def test_long_windows_are_linear_time():
    import time

    x = np.sin(np.arange(200_000) * 0.001)
    f = Until(P, Predicate(Name("x"), "<=", Num(0)), Interval(0, 5000))
    start = time.process_time()
    rho = robustness(Always(Eventually(f, Interval(0, 20000)), Interval(0, 50000)), {"x": x})
    assert time.process_time() - start < 5.0  # quadratic would be ~10^10 operations
    assert rho.shape == x.shape


def test_evaluate_specs_reads_every_trace_table():
    trace = Trace(
        dt=0.5,
        signals={"d": np.array([0.2, 0.4, 0.9])},
        perception={"d_hat": PerceptionTrace("d", np.array([0.1, math.inf, 1.0]), np.zeros(3))},
        controls={"steer": np.array([0.0, 0.1, -0.1])},
    )
    specs = [
        Spec("bounded", Always(Predicate(Name("d"), "<=", Num(1.0)))),
        Spec("seen", Eventually(Predicate(Name("d_hat"), ">=", Num(2.0)), Interval(0, 0.5))),
        Spec("steer", Always(Predicate(Name("steer"), ">=", Num(-0.05)))),
    ]
    result = evaluate_specs(specs, trace)
    assert result == pytest.approx({"bounded": 0.1, "seen": math.inf, "steer": -0.05})


def test_formula_text_is_parsed_in_the_mtl_syntax():
    x = {"x": np.array([1.0, 2.0, -1.0, 3.0])}
    text = cegis.robustness("always[0, 0.2 s] (x >= 0)", x, dt=0.1)
    assert text.tolist() == robustness(Always(P, Interval(0, 0.2)), x, dt=0.1).tolist()
    with pytest.raises(CegisError, match="never closed"):
        cegis.robustness("always[0, 2](x >= ", x)


@pytest.mark.parametrize(
    ("formula", "dt", "expected"),
    [
        ("always[0, 1e308 s] (d <= 1)", 0.05, [-0.2, -0.2, -0.2]),  # the rest of the trace
        ("eventually[0, 1e308 s] (d <= 0.5)", 1e-300, [0.4, 0.0, -0.7]),
        ("always[1e300 s, 1e308 s] (d <= 1)", 0.05, [math.inf] * 3),  # beyond any trace
        ("once[0, 1e308 s] (d >= 1)", 0.05, [-0.9, -0.5, 0.2]),
        ("(d <= 1) until[0, 1e308 s] (d > 1)", 0.05, [0.2, 0.2, 0.2]),
    ],
)
def test_bounds_far_beyond_any_trace_mean_its_end_and_never_overflow(formula, dt, expected):
    from cegis.lang import parse_formula
    from cegis.runtime.mtl import torch_monitor

    d = np.array([0.1, 0.5, 1.2])
    parsed = parse_formula(formula)
    np.testing.assert_allclose(robustness(parsed, {"d": d}, dt), expected)
    import torch

    smooth = torch_monitor.robustness(parsed, {"d": torch.tensor(d[None])}, dt)
    np.testing.assert_allclose(smooth.numpy()[0], expected)
