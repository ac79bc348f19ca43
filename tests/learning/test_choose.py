"""`learn choose score`: the number of clusters with the least cross-validated interval score
(whole traces held out), recorded per number in the model file and shown by `model show`."""

import numpy as np
import pytest
from learning_helpers import BRAKING, LANE, point_traces

from cegis.diagnostics import CegisError
from cegis.runtime.learning.coverage import held_out_score, interval_score
from cegis.runtime.learning.describe import describe
from cegis.runtime.learning.learn import ErrorLearner
from cegis.runtime.surrogate.error_model import Box, Cluster, Linear, OutputModel


def _staircase(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A lane detector's error: exact, or 1.7 m off once the look-ahead offset passes 1 m."""
    X = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-0.4, 0.4, n)])
    e = np.where(X[:, 0] + 6 * np.sin(X[:, 1]) > 1.0, -1.7, 0.0) + rng.uniform(-0.02, 0.02, n)
    return X, e


def _constant(low: float, high: float, box: tuple[float, float]) -> Cluster:
    return Cluster(Box((box[0],), (box[1],)), Linear((0.0,), low), Linear((0.0,), high))


def test_the_interval_score_is_the_union_length_plus_the_penalised_miss():
    output = OutputModel(
        "d_hat", ("d",), (_constant(0.0, 1.0, (0, 10)), _constant(0.5, 2.0, (5, 10)))
    )
    X = np.array([[2.0], [7.0], [7.0], [20.0], [20.0]])
    e = np.array([0.3, 1.5, 3.0, 0.0, -0.25])
    # [0, 1]; [0, 1] u [0.5, 2] = [0, 2]; 1 m above it; E = {0} outside every domain.
    assert interval_score(output, X, e, penalty=20.0).tolist() == [1.0, 2.0, 22.0, 0.0, 5.0]


def test_choose_score_keeps_the_number_with_the_least_held_out_score():
    X, e = _staircase(240, np.random.default_rng(0))
    traces = point_traces(X, e, per_trace=20)
    params = {"max_clusters": 4, "folds": 3, "region": "all", "domain": "box", "calibrate": "none"}
    learner = ErrorLearner(choose="score", **params)
    model = learner.fit(LANE, traces)
    fit = learner.fits_["d_hat"]
    assert set(fit.scores) == {1, 2, 3, 4}
    best = min(fit.scores, key=lambda k: fit.scores[k][0])
    assert fit.clusters == best
    # Each number's row is the cross-validation of the learner with that many clusters.
    for k, row in fit.scores.items():
        fixed = {**params, "clusters": k, "folds": 0}
        again = held_out_score(
            lambda part, fixed=fixed: ErrorLearner(**fixed).fit(LANE, part),
            LANE,
            traces,
            0.9,
            3,
            "all",
        )
        assert again["d_hat"] == row
    # The model is the one fitted with that many clusters on every trace.
    same = ErrorLearner(**{**params, "clusters": best, "folds": 0}).fit(LANE, traces)
    assert model.outputs == same.outputs
    held = model.provenance["held_out"]["d_hat"]
    assert (held["inside"], held["total"]) == fit.scores[best][1:]
    recorded = model.provenance["fit"]["d_hat"]["scores"]
    assert recorded[str(best)]["score"] == fit.scores[best][0]
    text = describe(model)
    assert f"{best} clusters by the least held-out interval score" in text
    assert "interval score [m] at coverage 0.9, 3-fold over traces" in text


def test_a_higher_coverage_weighs_misses_more_and_keeps_fewer_clusters():
    X, e = _staircase(240, np.random.default_rng(1))
    traces = point_traces(X, e, per_trace=20)
    params = {"choose": "score", "max_clusters": 6, "folds": 3, "region": "all", "domain": "box"}
    params["calibrate"] = "none"
    loose, strict = ErrorLearner(coverage=0.5, **params), ErrorLearner(coverage=0.999, **params)
    loose.fit(LANE, traces)
    strict.fit(LANE, traces)
    assert strict.fits_["d_hat"].clusters < loose.fits_["d_hat"].clusters


@pytest.mark.parametrize(
    "params",
    [
        {"choose": "score", "folds": 0, "calibrate": "none"},
        {"choose": "score", "folds": 5, "clusters": 3},
    ],
)
def test_choose_score_needs_folds_and_a_free_number_of_clusters(params):
    with pytest.raises(CegisError, match="needs clusters 0 and folds 2-20"):
        ErrorLearner(**params).fit(BRAKING, [])
