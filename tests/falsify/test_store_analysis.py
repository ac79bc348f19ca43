"""The store keeps every sample and counterexample trace exactly; the analysis reads it."""

import csv
import math
import re
import sqlite3

import numpy as np
import pytest

from cegis.diagnostics import CegisError
from cegis.runtime.falsify.analysis import clopper_pearson, explain, violation_rate, write_csv
from cegis.runtime.falsify.store import Sample, Store
from cegis.runtime.scenario import Options, Param, ParamSpace, Range
from cegis.runtime.trace import Trace


def test_samples_traces_and_config_read_back_exactly(tmp_path):
    path = tmp_path / "run" / "store.sqlite"
    trace = Trace(dt=0.05, signals={"d": np.array([0.1, math.inf, -2.0])}, params={"d0": 0.1})
    with Store(path) as store:
        store.set_config({"sampler": "random", "seed": 3})
        store.record(Sample(0, {"d0": 0.1, "car": "van"}, {"a": -0.5, "b": math.inf}), trace)
        store.record(Sample(1, {"d0": 0.2, "car": "van"}, {"a": 1 / 3, "b": -math.inf}))
        store.record(Sample(2, {"d0": 0.3, "car": "van"}, {}, "timeout", "too slow", 2, 9.5))
    with Store(path) as store:
        assert store.config() == {"sampler": "random", "seed": 3}
        samples = store.samples()
        assert [s.index for s in samples] == [0, 1, 2]
        assert samples[0].robustness == {"a": -0.5, "b": math.inf}
        assert samples[1].robustness["a"] == 1 / 3 and samples[1].violated
        assert samples[2].status == "timeout" and samples[2].attempts == 2
        assert not samples[2].violated and samples[2].error == "too slow"
        (back,) = store.counterexamples()
        assert back.params == {"d0": 0.1} and back.signals["d"][0] == 0.1
        assert store.trace(1) is None
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_a_file_that_is_not_a_store_is_a_user_error(tmp_path):
    path = tmp_path / "store.sqlite"
    path.write_text("not a database, just text that is long enough to have a header" * 10)
    with pytest.raises(CegisError, match="not a campaign store"):
        Store(path)


def test_clopper_pearson_matches_the_exact_closed_forms():
    low, high = clopper_pearson(0, 10)
    assert low == 0 and high == pytest.approx(1 - 0.025 ** (1 / 10))
    low, high = clopper_pearson(10, 10)
    assert high == 1 and low == pytest.approx(0.025 ** (1 / 10))
    low, high = clopper_pearson(5, 20)
    assert low < 0.25 < high and (low, high) == pytest.approx((0.0866, 0.4910), abs=1e-4)


SPACE = ParamSpace(
    (
        Param("d0", Range(0.0, 100.0), "m"),
        Param("hue", Range(0.0, 1.0)),
        Param("car", Options(("sedan", "van"))),
    )
)


def _table(n=300):
    rng = np.random.default_rng(1)
    samples = []
    for i in range(n):
        p = {"d0": float(rng.uniform(0, 100)), "hue": float(rng.random()), "car": "sedan"}
        bad = p["d0"] > 30 and 0.2 <= p["hue"] <= 0.4
        samples.append(Sample(i, p, {"spec": -1.0 if bad else 1.0}))
    samples.append(Sample(n, {"d0": 1.0, "hue": 0.3, "car": "van"}, {}, "error", "boom", 2))
    return samples


def test_rate_excludes_errors_and_rules_recover_the_violating_region():
    samples = _table()
    rate = violation_rate(samples)
    truth = sum(s.violated for s in samples)
    assert rate.trials == 300 and rate.violations == truth
    assert rate.low < truth / 300 < rate.high
    rules = explain(samples, SPACE)
    assert rules, "a clean region must give a rule"
    match = re.fullmatch(
        r"d0 > ([\d.]+) m and hue in \[([\d.]+), ([\d.]+)\]  \((\d+) of \4 violate\)", rules[0]
    )
    assert match, rules[0]
    d0, low, high = (float(g) for g in match.groups()[:3])
    assert d0 == pytest.approx(30, abs=2) and low == pytest.approx(0.2, abs=0.03)
    assert high == pytest.approx(0.4, abs=0.03)


def test_rules_take_every_seed_a_campaign_takes():
    # A certificate's campaign seed lies above 2^32, where scikit-learn refuses a random_state.
    assert explain(_table(), SPACE, seed=2**62) == explain(_table(), SPACE, seed=2**62 % 2**32)
    assert explain(_table(), SPACE, seed=2**62)


def test_csv_has_one_row_per_sample_in_declared_units(tmp_path):
    space = ParamSpace((Param("v0", Range(10 / 3.6, 20 / 3.6), "km/h", 1 / 3.6),))
    samples = [Sample(0, {"v0": 5.0}, {"spec": -0.25}), Sample(1, {"v0": 4.0}, {}, "error", "x")]
    write_csv(samples, space, ["spec"], tmp_path / "t.csv")
    rows = list(csv.DictReader((tmp_path / "t.csv").read_text().splitlines()))
    assert float(rows[0]["v0 [km/h]"]) == pytest.approx(18.0)
    assert rows[0]["violated"] == "1" and rows[0]["rho_spec"] == "-0.25"
    assert rows[1]["status"] == "error" and rows[1]["rho_spec"] == ""


def test_numeric_options_are_shown_and_read_back_in_their_declared_unit(tmp_path):
    # param v0 = Options([10, 20, 30]) km/h: stored in SI, every value a user reads in km/h
    v0 = Param("v0", Options(tuple(v / 3.6 for v in (10, 20, 30))), "km/h", 1 / 3.6)
    gap = Param("gap", Options((5.0, 10.0)), "m")
    space = ParamSpace((v0, gap))
    samples = [
        Sample(i, {"v0": v / 3.6, "gap": g}, {"spec": -1.0 if v == 30 else 1.0})
        for i, (v, g) in enumerate([(v, g) for v in (10, 20, 30) for g in (5.0, 10.0)] * 5)
    ]
    write_csv(samples, space, ["spec"], tmp_path / "t.csv")
    rows = list(csv.DictReader((tmp_path / "t.csv").read_text().splitlines()))
    assert [r["v0 [km/h]"] for r in rows[:3]] == ["10.0", "10.0", "20.0"]
    assert explain(samples, space) == ["v0 in {30} km/h  (10 of 10 violate)"]
    assert [v0.in_unit(v) for v in v0.distribution.values] == [10, 20, 30]
    assert v0.show(30 / 3.6) == "30 km/h"
    # what a user reads is what --param takes back
    from types import SimpleNamespace

    from cegis.commands.values import parse_params

    scenario = SimpleNamespace(params=space)
    replay = space.complete(parse_params(scenario, [f"v0={rows[2]['v0 [km/h]']},gap=10"]))
    assert replay == {"v0": 20 / 3.6, "gap": 10.0}
    with pytest.raises(CegisError, match=r"v0: 2.78 km/h is not one of 10 km/h, 20 km/h"):
        space.complete(parse_params(scenario, ["v0=2.78"]))


def test_the_verdict_of_a_campaign_is_no_verdict_when_every_simulation_failed():
    from cegis.runtime.falsify.campaign import CampaignResult

    failed = [Sample(i, {"x": 0.1}, {}, "error", "boom", 2) for i in range(2)]
    ok = Sample(2, {"x": 0.5}, {"spec": 0.5})
    bad = Sample(3, {"x": 0.9}, {"spec": -0.5})
    assert CampaignResult(failed, 1.0).verdict == "no verdict"
    assert CampaignResult([*failed, ok], 1.0).verdict == "not falsified"
    assert CampaignResult([*failed, ok, bad], 1.0).verdict == "falsified"
    assert CampaignResult([], 0.0).verdict == "no verdict"
