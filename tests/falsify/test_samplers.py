"""The sampler interface and registry: every entry builds, proposes in bounds, is seeded, and the
active ones learn from what they observe."""

import math

import numpy as np
import pytest

from cegis.diagnostics import CegisError
from cegis.runtime.cube import CubeEncoding
from cegis.runtime.falsify.samplers import SAMPLERS, Sampler, make_sampler, register_sampler
from cegis.runtime.falsify.search import PerSpecSearch
from cegis.runtime.scenario import Normal, Options, Param, ParamSpace, Range

SPACE = ParamSpace(
    (
        Param("d0", Range(-0.4, 0.4), "m"),
        Param("v0", Range(15 / 3.6, 25 / 3.6), "km/h", 1 / 3.6),
        Param("hue", Normal(0.5, 0.1, 0.2, 0.9)),
        Param("car", Options(("sedan", "truck", "van"))),
    )
)


def objective(a):
    target = {"sedan": 0.3, "truck": 0.0, "van": -0.3}[a["car"]]
    return abs(a["d0"] - target) + abs(a["hue"] - 0.6) - 0.05


@pytest.mark.parametrize("name", sorted(SAMPLERS))
def test_every_registered_sampler_builds_and_proposes_valid_assignments(name):
    sampler = make_sampler(name, SPACE, seed=3)
    assert isinstance(sampler, Sampler)
    for _ in range(4):
        batch = sampler.propose(6)
        assert len(batch) == 6
        for a in batch:
            assert SPACE.complete(a) == a  # every value lies in its parameter's support
        sampler.observe(batch, [objective(a) for a in batch])


@pytest.mark.parametrize("name", sorted(SAMPLERS))
def test_same_seed_same_proposals_and_other_seed_others(name):
    def run(seed):
        sampler = make_sampler(name, SPACE, seed=seed)
        out = []
        for _ in range(3):
            batch = sampler.propose(5)
            sampler.observe(batch, [objective(a) for a in batch])
            out += batch
        return out

    assert run(11) == run(11)
    assert run(11) != run(12)


@pytest.mark.parametrize("name", ["cross-entropy", "annealing", "bayesian"])
def test_active_samplers_minimise_better_than_random(name):
    def best(sampler_name, seed):
        sampler = make_sampler(sampler_name, SPACE, seed=seed)
        values = []
        for _ in range(12):
            batch = sampler.propose(5)
            rho = [objective(a) for a in batch]
            sampler.observe(batch, rho)
            values += rho
        return min(values)

    seeds = range(8)
    ours = np.median([best(name, s) for s in seeds])
    baseline = np.median([best("random", s) for s in seeds])
    assert ours < baseline


@pytest.mark.parametrize("name", sorted(SAMPLERS))
def test_failed_samples_nan_or_infinite_robustness_are_survived(name):
    sampler = make_sampler(name, SPACE, seed=0)
    for values in ([math.nan] * 4, [math.inf, -math.inf, math.nan, 1.0], [0.5, 0.2, math.nan, 3]):
        batch = sampler.propose(4)
        sampler.observe(batch, values)
    batch = sampler.propose(3)
    assert len(batch) == 3
    for a in batch:  # valid assignments, no NaN leaked into a proposal
        assert SPACE.complete(a) == a
        assert all(math.isfinite(v) for v in a.values() if not isinstance(v, str))


def _failing(a):
    """The objective, with every episode failing (NaN) where car is "van"."""
    return math.nan if a["car"] == "van" else objective(a)


@pytest.mark.parametrize("name", ["cross-entropy", "annealing", "bayesian"])
def test_active_samplers_are_not_drawn_to_where_episodes_fail(name):
    # A sampler that took a failure for a low robustness, or stayed most uncertain where
    # episodes fail, would spend its budget there (measured: 90-95% of the later proposals).
    def run(sampler_name, seed):
        sampler = make_sampler(sampler_name, SPACE, seed=seed)
        values, late = [], []
        for b in range(12):
            batch = sampler.propose(5)
            rho = [_failing(a) for a in batch]
            sampler.observe(batch, rho)
            values += [r for r in rho if not math.isnan(r)]
            late += [a["car"] == "van" for a in batch] if b >= 6 else []
        return min(values, default=math.inf), np.mean(late)

    ours = [run(name, s) for s in range(8)]
    baseline = [run("random", s) for s in range(8)]
    assert np.median([share for _, share in ours]) < 0.25  # random: 1/3
    assert np.median([best for best, _ in ours]) < np.median([best for best, _ in baseline])


def test_bayesian_explores_categorical_options_and_finds_the_best():
    sampler = make_sampler("bayesian", SPACE, seed=5)
    seen = []
    for _ in range(8):
        batch = sampler.propose(4)
        sampler.observe(batch, [objective(a) for a in batch])
        seen += batch
    assert {a["car"] for a in seen} == {"sedan", "truck", "van"}
    assert min(objective(a) for a in seen) < 0


def test_unknown_sampler_is_a_user_error_listing_the_choices():
    with pytest.raises(CegisError, match="unknown sampler 'bo'.*bayesian"):
        make_sampler("bo", SPACE)


def test_a_user_sampler_registers_without_touching_the_campaign():
    class Origin(Sampler):
        def _propose_points(self, n):
            return np.zeros((n, self.encoding_.dim))

    register_sampler("origin", Origin)
    try:
        search = PerSpecSearch("origin", SPACE, ["a"], seed=0)
        batch = search.propose(2)
        assert batch[0]["d0"] == -0.4 and batch[0]["car"] == "sedan"
    finally:
        del SAMPLERS["origin"]
    with pytest.raises(TypeError):
        register_sampler("bad", object)


def test_per_spec_search_takes_turns_and_shares_every_batch_by_spec():
    search = PerSpecSearch("annealing", SPACE, ["s1", "s2"], seed=0)
    assert len(search.samplers) == 2
    first, second = search.samplers
    for _ in range(4):
        batch = search.propose(3)
        search.observe(batch, [{"s1": 1.0, "s2": -1.0} for _ in batch])
    assert search.batches_ == 4
    assert first.seen_.tolist() == [1.0] * 12 and second.seen_.tolist() == [-1.0] * 12
    assert first.current_value_ == 1.0 and second.current_value_ == -1.0
    assert len(PerSpecSearch("halton", SPACE, ["s1", "s2"], seed=0).samplers) == 1


def test_encoding_round_trips_and_follows_the_declared_distribution():
    enc = CubeEncoding(SPACE)
    a = {"d0": 0.1, "v0": 20 / 3.6, "hue": 0.55, "car": "van"}
    back = enc.decode(enc.encode(a))
    assert back["car"] == "van"
    for k in ("d0", "v0", "hue"):
        assert back[k] == pytest.approx(a[k])
    symmetric = CubeEncoding(ParamSpace((Param("h", Normal(1.0, 0.5, 0.0, 2.0)),)))
    assert symmetric.decode([0.5])["h"] == pytest.approx(1.0)  # the median of a symmetric normal
    draws = [symmetric.decode([u])["h"] for u in np.random.default_rng(0).random(4000)]
    assert np.mean(np.abs(np.array(draws) - 1.0) < 0.5) == pytest.approx(0.68 / 0.954, abs=0.03)
    assert enc.features(np.array([[0.5, 0.5, 0.5, 0.9]])).tolist() == [[0.5, 0.5, 0.5, 0, 0, 1]]


def test_bayesian_warp_keeps_the_order_and_compresses_only_far_values():
    sampler = make_sampler("bayesian", SPACE, seed=0)
    batch = sampler.propose(6)
    sampler.observe(batch, [-1.0, 0.1, 0.2, 100.0, math.inf, math.nan])
    valid = ~np.isnan(sampler.values_)
    warped = sampler._targets(valid)
    assert np.all(np.diff(warped[[0, 1, 2, 3]]) > 0) and warped[4] >= warped[3]
    assert warped[1] == pytest.approx(0.1, rel=0.01)  # near the threshold: almost unchanged
    assert warped[3] < 5.0  # far from it: logarithmic


def test_cross_entropy_stays_uniform_until_a_population_is_observed():
    sampler = make_sampler("cross-entropy", SPACE, seed=0, population=10)
    batch = sampler.propose(9)
    uniform = [np.full(len(p), 1.0 / len(p)) for p in sampler.probabilities_]
    sampler.observe(batch, [objective(a) for a in batch])
    assert all(np.array_equal(p, q) for p, q in zip(sampler.probabilities_, uniform, strict=True))
    batch = sampler.propose(1)
    sampler.observe(batch, [objective(a) for a in batch])
    assert any(not np.allclose(p, q) for p, q in zip(sampler.probabilities_, uniform, strict=True))


@pytest.mark.parametrize("restart_from", ["best", "random"])
def test_annealing_restarts_with_the_temperature_reset_after_a_stall(restart_from):
    sampler = make_sampler("annealing", SPACE, seed=0, patience=8, restart_from=restart_from)
    batch = sampler.propose(4)
    sampler.observe(batch, [3.0, 1.0, 2.0, 4.0])  # the walk starts at the second point
    best = sampler.best_.copy()
    sampler.observe(sampler.propose(4), [5.0] * 4)
    assert sampler.restarts_ == 0 and sampler.temperature_ < sampler.temperature
    sampler.observe(sampler.propose(4), [5.0] * 4)  # 8 samples without a new best
    assert sampler.restarts_ == 1 and sampler.temperature_ == sampler.temperature
    if restart_from == "best":
        assert np.array_equal(sampler.current_, best) and sampler.current_value_ == 1.0
    else:  # a fresh uniform batch starts the next walk
        assert sampler.current_ is None
        batch = sampler.propose(4)
        sampler.observe(batch, [9.0, 8.0, 7.0, 9.5])
        assert sampler.current_value_ == 7.0


def test_annealing_without_patience_never_restarts():
    sampler = make_sampler("annealing", SPACE, seed=0, patience=None)
    for _ in range(30):
        sampler.observe(sampler.propose(4), [1.0] * 4)
    assert sampler.restarts_ == 0 and sampler.temperature_ < 0.1


def test_corners_come_first_and_distinct_then_sobol_points_carry_on():
    space = ParamSpace((Param("a", Range(0.0, 2.0)), Param("car", Options(("x", "y", "z")))))
    batch = make_sampler("corners", space, seed=0).propose(16)
    at_bound = [a["a"] in (0.0, 2.0) for a in batch]
    # 2 x 3 corners, every other proposal from the first, then Sobol points only
    assert at_bound == [True, False] * 6 + [False] * 4
    assert len({(a["a"], a["car"]) for a, c in zip(batch, at_bound, strict=True) if c}) == 6
    every = make_sampler("corners", space, seed=0, share=1.0).propose(6)
    assert all(a["a"] in (0.0, 2.0) for a in every)
