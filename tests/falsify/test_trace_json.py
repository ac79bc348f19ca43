"""A trace survives its JSON form (and the store) exactly: inf, -inf and NaN at any position of
any series come back as they were, and the JSON is strict (no bare Infinity or NaN)."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples

from cegis.runtime.falsify.store import Sample, Store
from cegis.runtime.trace import PerceptionTrace, Trace

SPECIAL = (math.inf, -math.inf, math.nan)


def _trace(n: int) -> Trace:
    ramp = np.linspace(-1.5, 2.5, n)
    return Trace(
        dt=0.1,
        signals={"d": ramp.copy(), "v": ramp + 1},
        observables={"ego.speed": ramp * 3},
        perception={"d_hat": PerceptionTrace("d", ramp - 0.25, ramp.copy())},
        controls={"brake": ramp / 7},
        params={"d0": 40.0, "car": "van"},
        controller={"p1": 25.0},
    )


def _series(trace: Trace) -> dict[str, np.ndarray]:
    table = {f"signals.{k}": v for k, v in trace.signals.items()}
    table |= {f"observables.{k}": v for k, v in trace.observables.items()}
    table |= {f"controls.{k}": v for k, v in trace.controls.items()}
    for k, p in trace.perception.items():
        table[f"perception.{k}.values"] = p.values
        table[f"perception.{k}.true_values"] = p.true_values
    return table


def _same(a: Trace, b: Trace) -> None:
    left, right = _series(a), _series(b)
    assert left.keys() == right.keys()
    for name in left:
        assert np.array_equal(left[name], right[name], equal_nan=True), name
        assert np.array_equal(np.signbit(left[name]), np.signbit(right[name])), name
    assert (a.dt, a.params, a.controller) == (b.dt, b.params, b.controller)


def _through_json(trace: Trace) -> Trace:
    text = json.dumps(trace.to_json(), allow_nan=False)  # strict JSON or this raises
    return Trace.from_json(json.loads(text))


N = 5
NAMES = tuple(_series(_trace(N)))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("position", range(N))
@pytest.mark.parametrize("value", SPECIAL, ids=("inf", "-inf", "nan"))
def test_non_finite_values_at_every_position_of_every_series_read_back(name, position, value):
    trace = _trace(N)
    _series(trace)[name][position] = value
    back = _through_json(trace)
    assert math.isnan(value) == math.isnan(_series(back)[name][position])
    _same(trace, back)


@settings(max_examples=examples(60))
@given(
    st.lists(
        st.tuples(
            st.sampled_from(NAMES),
            st.integers(0, N - 1),
            st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=False, allow_infinity=False)),
        ),
        max_size=12,
    )
)
def test_any_mixture_of_values_reads_back_exactly(edits):
    trace = _trace(N)
    for name, position, value in edits:
        _series(trace)[name][position] = value
    _same(trace, _through_json(trace))


def test_the_store_keeps_non_finite_samples_exactly(tmp_path):
    trace = _trace(N)
    for i, name in enumerate(NAMES):
        _series(trace)[name][i % N] = SPECIAL[i % 3]
    with Store(tmp_path / "store.sqlite") as store:
        store.record(Sample(0, {"d0": 40.0}, {"a": -1.0}), trace)
    with Store(tmp_path / "store.sqlite") as store:
        (back,) = store.counterexamples()
    _same(trace, back)


def test_a_trace_written_by_an_earlier_version_reads_as_before():
    old = {
        "dt": 0.1,
        "signals": {"d": [1.0, None]},
        "perception": {"d_hat": {"truth": "d", "values": [None, 2.0], "true_values": [1.0, None]}},
    }
    back = Trace.from_json(old)
    assert math.isnan(back.signals["d"][1])
    assert back.perception["d_hat"].values[0] == math.inf
    assert math.isnan(back.perception["d_hat"].true_values[1])
