"""`learn method tree`: leaves grown by the cut that narrows the bands most, and `domain cell`,
each leaf's whole cell within the box of the data, with a constant band. A user relies on the
cells tiling that box (Eq. 3's union never widens E) and on exact states staying exact."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples
from learning_helpers import BRAKING, LANE, point_traces

from cegis.runtime.learning.learn import ErrorLearner, _flat_cut


def _staircase(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """States (d, theta) and a lane detector's errors: exact (+-1 cm) while the look-ahead
    offset s = d + 6 sin(theta) is within 1.2 m, half a lane off beyond it, a lane beyond 2.4 m."""
    X = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-0.6, 0.6, n)])
    s = X[:, 0] + 6 * np.sin(X[:, 1])
    e = -np.sign(s) * np.select([np.abs(s) < 1.2, np.abs(s) < 2.4], [0.0, 1.75], 3.5)
    return X, e + rng.uniform(-0.01, 0.01, n)


def test_cells_tile_the_box_of_the_data_and_hold_every_point():
    X, e = _staircase(400, np.random.default_rng(0))
    learner = ErrorLearner(method="tree", domain="cell", region="all", max_clusters=12)
    output = learner.fit(LANE, point_traces(X, e, 20)).outputs["d_hat"]
    points = learner.points_["d_hat"]
    assert output.contains(points.X, points.e).all()
    low, high = X.min(axis=0), X.max(axis=0)
    fresh = np.random.default_rng(1).uniform(low, high, (2000, 2))
    active = output.bands(fresh).active
    assert (active.sum(-1) == 1).all()  # one cell each: cells share only faces
    assert output.bands(np.array([[1.5, 0.0], [0.0, 0.7]])).exact.all()  # E = {0} outside


def test_a_state_where_the_detector_is_exact_keeps_a_narrow_band():
    X, e = _staircase(600, np.random.default_rng(2))
    learner = ErrorLearner(method="tree", domain="cell", region="all", max_clusters=20)
    output = learner.fit(LANE, point_traces(X, e, 20)).outputs["d_hat"]
    centre = np.array([[0.0, 0.0], [0.3, -0.05], [-0.4, 0.1]])
    bands = output.bands(centre)
    assert (bands.active.sum(-1) == 1).all()
    assert (np.abs(np.where(bands.active, bands.low, 0)) <= 0.02).all()
    assert (np.abs(np.where(bands.active, bands.up, 0)) <= 0.02).all()


def test_a_fixed_number_of_leaves_is_kept_and_the_bound_stops_growth():
    X, e = _staircase(300, np.random.default_rng(3))
    fixed = ErrorLearner(method="tree", clusters=3, region="all")
    assert len(fixed.fit(LANE, point_traces(X, e, 10)).outputs["d_hat"].clusters) == 3
    loose = ErrorLearner(method="tree", bound=10.0, region="all")
    assert len(loose.fit(LANE, point_traces(X, e, 10)).outputs["d_hat"].clusters) == 1
    strict = ErrorLearner(method="tree", bound=0.05, max_clusters=20, region="all")
    strict.fit(LANE, point_traces(X, e, 10))
    fit = strict.fits_["d_hat"]
    assert list(fit.tried) == list(range(1, fit.clusters + 1))  # grown one leaf at a time
    assert list(fit.tried.values()) == sorted(fit.tried.values(), reverse=True)
    assert fit.bound_met == (fit.worst_mean_width <= 0.05)


def test_a_one_input_model_with_no_detections_keeps_its_miss_regions():
    X = np.array([[5.0], [6.0], [7.0], [30.0], [31.0], [45.0]])
    e = np.array([0.0, 0.01, -0.01, 2.0, 2.5, np.inf])
    learner = ErrorLearner(method="tree", region="all", bound=0.1)
    output = learner.fit(BRAKING, point_traces(X, e)).outputs["d_hat"]
    points = learner.points_["d_hat"]
    assert output.contains(points.X, points.e).all()
    assert len(output.miss_regions) == 1 and len(output.clusters) == 3  # 30 and 31 differ by 0.5


@settings(max_examples=examples(60))
@given(st.lists(st.tuples(st.sampled_from([0.0, 1.0, 2.0, 3.0]), st.floats(-5, 5)), min_size=2))
def test_the_flat_cut_is_the_best_of_every_cut(rows):
    values, e = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
    found = _flat_cut(values, e)
    cuts = [(a + b) / 2 for a, b in zip(np.unique(values)[:-1], np.unique(values)[1:], strict=True)]
    if not cuts:
        assert found is None
        return

    def total(cut):
        below, above = e[values <= cut], e[values > cut]
        return len(below) * np.ptp(below) + len(above) * np.ptp(above)

    assert found is not None and np.isclose(found[0], min(total(c) for c in cuts))
    assert np.isclose(total(found[1]), found[0])
