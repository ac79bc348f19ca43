"""`learn calibrate conformal`: bands widened by the conformal quantile of the held-out
distances, so that a model of a few traces holds a fresh campaign while one of many is the
fitted model."""

import dataclasses

import numpy as np
from learning_helpers import LANE, point_traces

from cegis.runtime.learning.coverage import coverage, held_out_widening
from cegis.runtime.learning.describe import describe
from cegis.runtime.learning.learn import ErrorLearner

SETTINGS = {"region": "all", "max_clusters": 8, "bound": 0.1}


def _moving_step(traces: int, rng: np.random.Generator, per_trace: int = 12):
    """A lane detector's staircase whose edge moves from trace to trace: exact below a
    look-ahead offset drawn per trace, 1.7 m off above it (so a held-out miss is by 1.7 m)."""
    X = np.column_stack(
        [rng.uniform(-1, 1, traces * per_trace), rng.uniform(-0.2, 0.2, traces * per_trace)]
    )
    edge = np.repeat(rng.uniform(-1.0, 1.0, traces), per_trace)
    e = np.where(X[:, 0] + 6 * np.sin(X[:, 1]) > edge, -1.7, 0.0)
    return point_traces(X, e, per_trace)


def _fits(traces):
    calibrated = ErrorLearner(**SETTINGS).fit(LANE, traces)
    fitted = ErrorLearner(**SETTINGS, calibrate="none").fit(LANE, traces)
    return calibrated, fitted


def test_a_few_traces_widen_every_band_by_the_held_out_quantile():
    traces = _moving_step(12, np.random.default_rng(0))
    calibrated, fitted = _fits(traces)
    held = calibrated.provenance["held_out"]["d_hat"]
    fold = ErrorLearner(**SETTINGS, calibrate="none", folds=0)
    again = held_out_widening(lambda part: fold.fit(LANE, part), LANE, traces, 0.9, 5, "all")
    assert (held["inside"], held["total"], held["widening"]) == again["d_hat"]
    assert held["coverage"] == 0.9 and held["widening"] > 0.1
    q = held["widening"]
    for wide, tight in zip(
        calibrated.outputs["d_hat"].clusters, fitted.outputs["d_hat"].clusters, strict=True
    ):
        assert wide.domain == tight.domain
        assert wide.low.bias == tight.low.bias - q and wide.up.bias == tight.up.bias + q
    assert "bands widened by" in describe(calibrated) and "on both sides" in describe(calibrated)


def test_the_widened_model_holds_a_fresh_campaign_the_fitted_one_misses():
    traces = _moving_step(12, np.random.default_rng(0))
    fresh = _moving_step(100, np.random.default_rng(10))
    calibrated, fitted = _fits(traces)
    inside, total = coverage(calibrated, LANE, fresh, region="all")["d_hat"]
    tight, _ = coverage(fitted, LANE, fresh, region="all")["d_hat"]
    assert inside / total >= 0.95
    assert 4 * (total - inside) <= total - tight


def test_a_model_whose_held_out_errors_lie_inside_is_not_widened():
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(-1, 1, 600), rng.uniform(-0.2, 0.2, 600)])
    e = np.where(X[:, 0] + 6 * np.sin(X[:, 1]) > 0.8, -1.7, 0.0)
    traces = point_traces(X, e, per_trace=10)
    calibrated, fitted = _fits(traces)
    assert calibrated.provenance["held_out"]["d_hat"]["widening"] == 0.0
    assert calibrated.outputs == fitted.outputs
    assert "bands not widened: at least 90% of the held-out errors lie inside" in describe(
        calibrated
    )


def test_too_few_traces_for_the_level_leave_the_model_as_fitted():
    traces = _moving_step(8, np.random.default_rng(4))
    calibrated, fitted = _fits(traces)
    assert calibrated.provenance["held_out"]["d_hat"]["widening"] is None
    assert calibrated.outputs == fitted.outputs
    assert "too few traces for a 90% conformal quantile" in describe(calibrated)
    nine = dataclasses.replace(ErrorLearner(**SETTINGS).settings, coverage=0.8)
    lower = ErrorLearner(**dataclasses.asdict(nine)).fit(LANE, traces)
    assert lower.provenance["held_out"]["d_hat"]["widening"] is not None


def test_choose_score_widens_by_the_folds_of_the_number_it_chose():
    traces = _moving_step(12, np.random.default_rng(0))
    params = {**SETTINGS, "choose": "score", "max_clusters": 4}
    learner = ErrorLearner(**params)
    model = learner.fit(LANE, traces)
    chosen = learner.fits_["d_hat"].clusters
    fold = ErrorLearner(**{**SETTINGS, "clusters": chosen, "calibrate": "none", "folds": 0})
    again = held_out_widening(lambda part: fold.fit(LANE, part), LANE, traces, 0.9, 5, "all")
    assert model.provenance["held_out"]["d_hat"]["widening"] == again["d_hat"][2]
