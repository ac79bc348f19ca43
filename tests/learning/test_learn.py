"""The learner: every training point lies in the learned h_M (the paper's Eq. 3), a model
survives its JSON file, and on synthetic data with known bands it finds them."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples
from learning_helpers import BRAKING, LANE, point_traces

from cegis.diagnostics import CegisError
from cegis.runtime.learning.learn import ErrorLearner, fit_model
from cegis.runtime.scenario import LearnSettings
from cegis.runtime.surrogate.error_model import ErrorModel, load


@st.composite
def data_sets(draw):
    """Small point sets with repeated points, constant coordinates and no-detection points."""
    k = draw(st.sampled_from([1, 2]))
    n = draw(st.integers(1, 40))
    grid = st.sampled_from([-2.0, -0.5, 0.0, 0.25, 1.0, 3.0])
    value = st.one_of(grid, st.floats(-50, 50, allow_nan=False, width=32))
    X = np.array(draw(st.lists(st.lists(value, min_size=k, max_size=k), min_size=n, max_size=n)))
    if draw(st.booleans()):
        X[:, 0] = X[0, 0]  # all equal in a coordinate
    e = np.array(draw(st.lists(st.one_of(value, st.just(math.inf)), min_size=n, max_size=n)))
    return X, e


learners = st.builds(
    ErrorLearner,
    method=st.sampled_from(["kmeans", "gmm"]),
    clusters=st.integers(0, 4),
    max_clusters=st.integers(1, 5),
    bound=st.sampled_from([0.0, 0.5, 100.0]),
    margin=st.sampled_from([0.0, 2.0]),
    domain=st.just("box"),
    region=st.just("all"),
    seed=st.integers(0, 3),
)


@settings(max_examples=examples(40))
@given(data_sets(), learners, st.integers(1, 7))
def test_every_training_point_lies_in_the_learned_relation(data, learner, per_trace):
    X, e = data
    model = learner.fit(LANE if X.shape[1] == 2 else BRAKING, point_traces(X, e, per_trace))
    points = learner.points_["d_hat"]
    assert len(points) == len(e)
    assert model.outputs["d_hat"].contains(points.X, points.e).all()
    boxes = [c.domain for c in model.outputs["d_hat"].clusters]
    for box in boxes:  # a band never crosses inside its box
        cluster = model.outputs["d_hat"].clusters[boxes.index(box)]
        corners = box.vertices()
        assert (cluster.low(corners) <= cluster.up(corners)).all()


@settings(max_examples=examples(15))
@given(data_sets(), learners)
def test_a_saved_model_answers_exactly_as_the_fitted_one(tmp_path_factory, data, learner):
    X, e = data
    model = learner.fit(LANE if X.shape[1] == 2 else BRAKING, point_traces(X, e))
    path = tmp_path_factory.mktemp("model") / "model.json"
    model.save(path)
    again = load(path)
    assert again == model
    probes = np.concatenate([X, X + 0.3, np.random.default_rng(0).uniform(-60, 60, X.shape)])
    errors = np.concatenate([e, e - 0.1, np.zeros(len(e))])
    for name, output in model.outputs.items():
        a, b = output.intervals(probes), again.outputs[name].intervals(probes)
        for field in ("low", "up", "active", "may_miss"):
            assert np.array_equal(getattr(a, field), getattr(b, field))
        assert np.array_equal(
            output.contains(probes, errors), again.outputs[name].contains(probes, errors)
        )


def _two_regions(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Region A over d in [0, 20] m, theta in [0, 2]: e in 0.05 d +- 0.3 (width 0.6). Region B
    over d in [10, 40], theta in [1, 3]: e in -0.4 d + 0.5 theta +- 0.5 (width 1), and from
    d = 30 m on no detection (inf) half of the time. They overlap in [10, 20] x [1, 2].
    Returns the states, the errors and each point's true band width."""
    region = rng.integers(0, 2, n)
    d = np.where(region == 0, rng.uniform(0, 20, n), rng.uniform(10, 40, n))
    theta = np.where(region == 0, rng.uniform(0, 2, n), rng.uniform(1, 3, n))
    u = rng.uniform(-1, 1, n)
    e = np.where(region == 0, 0.05 * d + 0.3 * u, -0.4 * d + 0.5 * theta + 0.5 * u)
    missed = (region == 1) & (d >= 30) & (rng.uniform(size=n) < 0.5)
    width = np.where(region == 0, 0.6, 1.0)
    return np.column_stack([d, theta]), np.where(missed, math.inf, e), width


def test_two_regions_with_known_bands_are_learned():
    X, e, width = _two_regions(500, np.random.default_rng(0))
    learner = ErrorLearner(method="gmm", bound=1.2, region="all", seed=0, domain="box", margin=2.0)
    model = learner.fit(LANE, point_traces(X, e))
    output = model.outputs["d_hat"]
    assert learner.fits_["d_hat"].clusters == 2 and learner.fits_["d_hat"].bound_met
    fresh_X, fresh_e, _ = _two_regions(10_000, np.random.default_rng(1))
    assert output.contains(fresh_X, fresh_e).mean() >= 0.98
    finite = np.isfinite(e)
    bands = output.bands(X[finite])
    own = learner.fits_["d_hat"].labels[finite]  # each point's cluster
    learned = (bands.up - bands.low)[np.arange(finite.sum()), own]
    assert learned.mean() <= 1.5 * width[finite].mean()
    between = output.intervals(np.array([[5.0, 2.8]]))
    assert between.active[0].tolist() == [False] * len(output.clusters) + [True]  # E = {0}
    overlap = output.bands(np.array([[15.0, 1.5]]))
    assert overlap.active[0].sum() == 2  # a union of two bands
    threshold = min(m.domain.low[0] for m in output.miss_regions)
    assert abs(threshold - 30.0) <= 1.0
    assert not output.bands(np.array([[25.0, 2.0]])).may_miss[0]


def test_fit_model_reads_the_scenarios_learn_settings_and_records_provenance():
    X, e, _ = _two_regions(200, np.random.default_rng(3))
    model = fit_model(LANE, point_traces(X, e), LearnSettings(region="all", seed=4), ["runs/a"])
    p = model.provenance
    assert p["scenario"]["name"] == "lane_keeping" and len(p["scenario"]["sha256"]) == 64
    assert p["runs"] == ["runs/a"] and p["seed"] == 4 and p["learner"]["method"] == "tree"
    assert p["units"]["d"] == "m" and p["data"]["points"] == {"d_hat": 200}
    assert ErrorModel.from_json(model.to_json()) == model  # the JSON keeps every value
    same = fit_model(LANE, point_traces(X, e), LearnSettings(region="all", seed=4), ["runs/a"])
    assert same == model  # deterministic from the seed


def test_a_fixed_number_of_clusters_is_kept_and_an_unmet_bound_is_reported():
    X, e, _ = _two_regions(300, np.random.default_rng(5))
    learner = ErrorLearner(clusters=3, region="all")
    model = learner.fit(LANE, point_traces(X, e))
    assert len(model.outputs["d_hat"].clusters) == 3 and learner.fits_["d_hat"].bound_met
    strict = ErrorLearner(bound=0.0, max_clusters=3, region="all")
    strict.fit(LANE, point_traces(X, e))
    fit = strict.fits_["d_hat"]
    assert not fit.bound_met and set(fit.tried) == {1, 2, 3}
    assert fit.worst_mean_width == min(fit.tried.values())


def test_no_traces_give_the_exact_model():
    model = ErrorLearner().fit(BRAKING, [])
    output = model.outputs["d_hat"]
    assert output.clusters == () and output.miss_regions == ()
    assert output.contains(np.array([[3.0]]), np.array([0.0])).all()


@pytest.mark.parametrize(
    "params, words",
    [
        ({"method": "dbscan"}, "method must be one of"),
        ({"clusters": -1}, "clusters must be"),
        ({"max_clusters": 0}, "max_clusters must be"),
        ({"bound": math.nan}, "bound must be"),
        ({"margin": -1.0}, "margin must be"),
        ({"region": "near"}, "region must be one of"),
        ({"domain": "ball"}, "domain must be one of"),
        ({"margin": 2.0, "domain": "hull"}, "widens box domains only"),
    ],
)
def test_bad_learner_parameters_are_one_line_errors(params, words):
    with pytest.raises(CegisError, match=words):
        ErrorLearner(**params).fit(BRAKING, [])


@pytest.mark.parametrize("domain", ["box", "oblique", "hull"])
def test_clusters_that_miss_the_bound_are_split_until_they_meet_it(domain):
    # Errors in three steps of theta (a detector locked onto one line or the other): one
    # cluster of it all has bands 1.8 m wide; split where needed, every band is narrow.
    rng = np.random.default_rng(0)
    d, theta = rng.uniform(-1, 1, 600), rng.uniform(-0.6, 0.6, 600)
    e = np.where(theta < -0.2, 1.8, np.where(theta > 0.2, -1.7, 0.0)) + rng.uniform(
        -0.02, 0.02, 600
    )
    traces = point_traces(np.column_stack([d, theta]), e, per_trace=20)
    one = ErrorLearner(method="gmm", clusters=1, region="all", margin=0, domain=domain)
    one.fit(LANE, traces)
    assert one.fits_["d_hat"].worst_mean_width > 1.7
    learner = ErrorLearner(
        method="gmm", bound=0.1, max_clusters=12, region="all", margin=0, domain=domain
    )
    model = learner.fit(LANE, traces)
    fit = learner.fits_["d_hat"]
    assert fit.bound_met and fit.clusters <= 12 and fit.worst_mean_width <= 0.1
    X = np.column_stack([d, theta])
    assert model.outputs["d_hat"].contains(X, e).all()
