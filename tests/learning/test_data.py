"""The learner's data: (x, e) from traces, cut at the first exit from phi_M's safe set."""

import math

import numpy as np
import pytest
from learning_helpers import BRAKING, LANE

from cegis.diagnostics import CegisError
from cegis.runtime.learning.data import kept_samples, point_sets, points
from cegis.runtime.trace import PerceptionTrace, Trace


def _lane_trace(d, theta, d_hat) -> Trace:
    d, theta, d_hat = (np.asarray(v, dtype=float) for v in (d, theta, d_hat))
    return Trace(
        dt=0.05,
        signals={"d": d, "theta": theta, "v": np.full(len(d), 5.0)},
        perception={"d_hat": PerceptionTrace("d", d_hat, d.copy())},
    )


def test_errors_are_output_minus_nominal_over_the_e_inputs():
    trace = _lane_trace([0.1, 0.2], [0.0, 0.3], [0.15, -1.5])
    ((name, (X, e)),) = points(LANE, [trace]).items()
    assert name == "d_hat"
    assert X.tolist() == [[0.1, 0.0], [0.2, 0.3]]
    assert e == pytest.approx([0.05, -1.7])


def test_a_trace_counts_up_to_its_first_exit_from_the_safe_set_unless_all_is_asked():
    # lane's phi_M holds `always abs(d) <= 1 m`: the car leaves at sample 2 and comes back
    trace = _lane_trace([0.5, 0.9, 1.4, 0.2], [0, 0, 0, 0], [0.5, 0.9, 1.4, 0.2])
    assert kept_samples(LANE, trace) == 2
    assert kept_samples(LANE, trace, "all") == 4
    assert len(point_sets(LANE, [trace])["d_hat"]) == 2
    assert len(point_sets(LANE, [trace, trace], "all")["d_hat"]) == 8
    sources = point_sets(LANE, [trace, trace])["d_hat"]
    assert sources.trace.tolist() == [0, 0, 1, 1] and sources.step.tolist() == [0, 1, 0, 1]


def test_no_detection_is_an_infinite_error():
    trace = Trace(
        dt=0.1,
        signals={
            "d": np.array([50.0, 40.0]),
            "v": np.array([10.0, 10.0]),
            "d_car": np.array([12.0, 12.0]),
            "w": np.array([10.0, 10.0]),
        },
        perception={"d_hat": PerceptionTrace("d", np.array([math.inf, 38.0]), np.zeros(2))},
    )
    X, e = points(BRAKING, [trace])["d_hat"]
    assert X[:, 0].tolist() == [50.0, 40.0] and e.tolist() == [math.inf, -2.0]


@pytest.mark.parametrize(
    "d_hat, words",
    [
        ([0.1, math.nan], "step 1 \\(t = 0.05 s\\): d_hat = nan"),
        ([-math.inf, 0.1], "step 0 \\(t = 0 s\\): d_hat = -inf"),
    ],
)
def test_values_that_cannot_be_learned_are_one_line_errors_with_their_place(d_hat, words):
    trace = _lane_trace([0.1, 0.2], [0.0, 0.0], d_hat)
    with pytest.raises(CegisError, match=words) as info:
        points(LANE, [trace], labels=["runs/x sample 7"])
    assert str(info.value).startswith("runs/x sample 7, ") and "\n" not in str(info.value)


def test_a_non_finite_state_and_a_missing_series_are_errors():
    with pytest.raises(CegisError, match="trace 0, step 1 \\(t = 0.05 s\\): an E input of d_hat"):
        points(LANE, [_lane_trace([0.1, math.inf], [0, 0], [0.1, 0.1])], "all")
    foreign = Trace(dt=0.1, signals={"x": np.zeros(2)}, perception={})
    with pytest.raises(CegisError, match="no perception output 'd_hat'"):
        points(LANE, [foreign])
    with pytest.raises(CegisError, match="region must be one of"):
        points(LANE, [], "near")
