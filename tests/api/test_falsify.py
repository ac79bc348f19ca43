"""cegis.falsify and ask/tell over a plain Python function: every sampler, the same samples on
any number of workers, errors recorded per sample, specs judged on signals, units, the store."""

import math
import pickle
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from api_models import NAMES, mean_input, moody

import cegis
from cegis.runtime.falsify.samplers import SAMPLERS

SPACE = {n: cegis.Range(0, 1) for n in NAMES}


@pytest.mark.parametrize("name", sorted(SAMPLERS))
def test_every_sampler_falsifies_through_the_api_and_ask_tell_alike(name):
    result = cegis.falsify(mean_input, SPACE, sampler=name, budget=24, seed=5, batch=8)
    assert len(result.samples) == 24 and [s.index for s in result.samples] == list(range(24))
    for s in result.samples:
        assert set(s.params) == set(NAMES) and all(0 <= v <= 1 for v in s.params.values())
        assert s.robustness == s.values["objective"] == pytest.approx(mean_input(s.params))
    assert result.best.robustness == min(s.robustness for s in result.samples)

    search = cegis.sampler(name, SPACE, seed=5)
    for start in range(0, 24, 8):
        X = search.ask(8)
        assert X.shape == (8, 14)
        expected = result.samples[start : start + 8]
        assert X.tolist() == [[s.params[n] for n in NAMES] for s in expected]
        search.tell(X, [mean_input(dict(zip(NAMES, row, strict=True))) for row in X])
    assert search.points_.shape == (24, 14)
    assert search.best_value_ == result.best.robustness
    assert search.best_ == result.best.params


def test_the_bayesian_sampler_finds_the_corner_random_sampling_misses():
    found = cegis.falsify(mean_input, SPACE, sampler="bayesian", budget=48, seed=0)
    assert found.verdict == "falsified" and found.best.robustness < 0
    assert all(mean_input(s.params) < 0 for s in found.counterexamples)
    missed = cegis.falsify(mean_input, SPACE, sampler="random", budget=48, seed=0)
    assert missed.verdict == "not falsified" and missed.counterexamples == []
    assert missed.violation_rate.violations == 0 and missed.violation_rate.high < 0.1


def test_two_workers_give_the_samples_of_one():
    one = cegis.falsify(mean_input, SPACE, sampler="bayesian", budget=16, seed=2)
    two = cegis.falsify(mean_input, SPACE, sampler="bayesian", budget=16, seed=2, workers=2)
    assert [(s.params, s.values) for s in two.samples] == [
        (s.params, s.values) for s in one.samples
    ]


def test_an_unpicklable_objective_runs_in_process_with_a_warning():
    with pytest.raises(Exception):  # noqa: B017 - the premise: a lambda does not pickle
        pickle.dumps(lambda p: 0.0)
    with pytest.warns(RuntimeWarning, match="cannot go to worker processes.*in this process"):
        result = cegis.falsify(
            lambda p: mean_input(p), SPACE, sampler="halton", budget=8, workers=2
        )
    plain = cegis.falsify(mean_input, SPACE, sampler="halton", budget=8)
    assert [s.values for s in result.samples] == [s.values for s in plain.samples]


def test_raising_nan_inf_and_hanging_objectives_are_sample_errors():
    space = {"x": cegis.Range(0, 1)}
    result = cegis.falsify(moody, space, sampler="halton", budget=16, timeout=0.3)
    assert len(result.samples) == 16
    by_kind = {}
    for s in result.samples:
        x = s.params["x"]
        kind = 0 if x < 0.2 else 1 if x < 0.4 else 2 if x < 0.6 else 3 if x < 0.8 else 4
        by_kind.setdefault(kind, []).append(s)
    assert set(by_kind) == {0, 1, 2, 3, 4}
    assert all(s.status == "error" and "x is too small" in s.error for s in by_kind[0])
    assert all(s.status == "error" and "robustness of nan" in s.error for s in by_kind[1])
    assert all(s.status == "error" and "robustness of inf" in s.error for s in by_kind[2])
    assert all(s.status == "timeout" and "0.3 s" in s.error for s in by_kind[3])
    assert all(
        s.status == "ok" and s.robustness == pytest.approx(s.params["x"] - 0.9) for s in by_kind[4]
    )
    assert all(math.isnan(s.robustness) for s in result.errors)
    assert result.best.status == "ok"


def test_specs_judge_the_signals_the_objective_returns():
    def ramp(p):
        t = np.arange(20) * 0.1
        return {"x": p["slope"] * t, "y": np.full(20, p["level"])}

    space = {"slope": cegis.Range(0, 2, "m/s"), "level": cegis.Options([1, 3])}
    specs = {"low": "always (x <= 1.5 m)", "level": "always (y <= 2)"}
    result = cegis.falsify(ramp, space, specs=specs, dt=0.1, sampler="sobol", budget=8)
    for s in result.samples:
        signals = ramp(s.params)
        assert s.values["low"] == pytest.approx(1.5 - s.params["slope"] * 1.9)
        assert s.values["level"] == pytest.approx(2 - s.params["level"])
        assert s.robustness == min(s.values.values())
        if s.violated:
            np.testing.assert_allclose(s.trace.signals["x"], signals["x"])
        else:
            assert s.trace is None
    assert result.counterexamples and result.specs == ("low", "level")


def test_several_specs_by_name_and_units_in_and_out():
    seen = []

    def car(p):
        seen.append(p["v"])
        return {"fast": 24 - p["v"], "red": 1.0 if p["colour"] != "red" else -1.0}

    space = {"v": cegis.Range(15, 25, "km/h"), "colour": cegis.Options(["red", "blue"])}
    result = cegis.falsify(car, space, specs=["fast", "red"], sampler="random", budget=12)
    assert all(15 <= v <= 25 for v in seen)  # the objective reads km/h, not m/s
    assert [s.params["v"] for s in result.samples] == seen
    assert all(r.startswith(("v ", "colour ")) for r in result.rules)

    search = cegis.sampler("random", space, seed=0, specs=["fast", "red"])
    X = search.ask(12)
    assert X.dtype == object and X[:, 0].tolist() == seen
    search.tell(X, [car(dict(zip(search.names, row, strict=True))) for row in X])
    assert search.best_value_ == result.best.robustness
    search.tell([{"v": 24.5, "colour": "red"}], [{"fast": -2.0, "red": -1.0}])
    assert search.best_ == {"v": 24.5, "colour": "red"} and search.best_value_ == -2.0


def test_a_store_continues_an_interrupted_campaign_and_refuses_another(tmp_path):
    calls = []

    def interrupted(p):
        calls.append(1)
        if len(calls) == stop:
            raise KeyboardInterrupt
        return mean_input(p)

    stop = 6

    path = tmp_path / "store.sqlite"
    with pytest.raises(KeyboardInterrupt):
        cegis.falsify(interrupted, SPACE, sampler="bayesian", budget=16, store=path)
    calls.clear()
    stop = 0
    resumed = cegis.falsify(interrupted, SPACE, sampler="bayesian", budget=16, store=path)
    assert len(calls) == 11  # 5 samples came from the store
    whole = cegis.falsify(mean_input, SPACE, sampler="bayesian", budget=16)
    assert [s.values for s in resumed.samples] == [s.values for s in whole.samples]
    calls.clear()
    again = cegis.falsify(interrupted, SPACE, sampler="bayesian", budget=16, store=path)
    assert calls == [] and [s.values for s in again.samples] == [s.values for s in whole.samples]
    with pytest.raises(cegis.CegisError, match="differs in .*sampler"):
        cegis.falsify(interrupted, SPACE, sampler="random", budget=16, store=path)


def test_stop_at_first_ends_with_the_batch_of_the_first_counterexample():
    result = cegis.falsify(
        lambda p: p["x"] - 0.3,
        {"x": cegis.Range(0, 1)},
        sampler="halton",
        budget=64,
        batch=4,
        stop_at_first=True,
    )
    first = next(s.index for s in result.samples if s.violated)
    assert len(result.samples) == 4 * (first // 4 + 1) < 64


def test_to_pandas_is_optional(monkeypatch):
    result = cegis.falsify(mean_input, SPACE, sampler="random", budget=4)
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(cegis.CegisError, match="pip install pandas"):
        result.to_pandas()


def test_to_pandas_has_a_row_per_sample():
    pytest.importorskip("pandas")
    result = cegis.falsify(mean_input, SPACE, sampler="random", budget=4)
    frame = result.to_pandas()
    assert len(frame) == 4 and frame["rho_objective"].tolist() == [
        s.robustness for s in result.samples
    ]


@pytest.mark.parametrize(
    ("space", "message"),
    [
        ({}, "non-empty mapping"),
        ({"x": (0, 1)}, "is not a cegis.Range"),
        ({"x": cegis.Range(1, 0)}, "range is empty"),
        ({"x": cegis.Range(0, math.inf)}, "inf is not a finite number"),
        ({"x": cegis.Range(0, 1, "furlong")}, "unknown unit 'furlong'"),
        ({"x": cegis.Normal(0, 0, -1, 1)}, "standard deviation must be positive"),
        ("nowhere.scn", "no such scenario file"),
    ],
)
def test_a_bad_space_is_one_clear_error(space, message):
    with pytest.raises(cegis.CegisError, match=message):
        cegis.falsify(mean_input, space)


def test_bad_arguments_are_clear_errors():
    with pytest.raises(cegis.CegisError, match="unknown sampler 'bo'"):
        cegis.falsify(mean_input, SPACE, sampler="bo")
    with pytest.raises(cegis.CegisError, match="workers must be"):
        cegis.falsify(mean_input, SPACE, workers=0)
    with pytest.raises(cegis.CegisError, match="must be callable"):
        cegis.falsify(3, SPACE)
    search = cegis.sampler("random", SPACE)
    with pytest.raises(cegis.CegisError, match="one robustness per point"):
        search.tell(search.ask(2), [1.0])
    with pytest.raises(cegis.CegisError, match="outside"):
        search.tell([[2.0] * 14], [1.0])


def test_import_cegis_is_light_and_every_public_name_resolves():
    code = (
        "import sys, cegis\n"
        "heavy = {'torch', 'pybullet', 'scipy', 'sklearn'} & set(sys.modules)\n"
        "assert not heavy, heavy\n"
        "names = [getattr(cegis, n) for n in cegis.__all__]\n"
        "heavy = {'torch', 'pybullet'} & set(sys.modules)\n"
        "assert not heavy, heavy\n"
        "print(len(names))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout) == len(cegis.__all__)
    assert sorted(cegis.__all__) == cegis.__all__ and "falsify" in cegis.__all__
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert set(cegis.__all__) <= set(dir(cegis))


def test_a_timeout_it_cannot_enforce_is_said():
    import threading

    caught = []

    def run():
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            cegis.falsify(mean_input, SPACE, sampler="random", budget=2, timeout=1.0)
        caught.extend(str(w.message) for w in seen)

    worker = threading.Thread(target=run)
    worker.start()
    worker.join()
    assert any("only from its main thread" in m for m in caught)


def test_a_scenario_file_gives_the_space_in_its_declared_units():
    lane = Path(__file__).resolve().parents[2] / "scenarios" / "lane.scn"
    result = cegis.falsify(lambda p: 25 - p["v0"], lane, sampler="sobol", budget=8, seed=0)
    assert [set(s.params) for s in result.samples] == [{"d0", "theta0", "v0"}] * 8
    assert all(15 <= s.params["v0"] <= 25 for s in result.samples)  # km/h, as declared
    assert all(s.robustness == pytest.approx(25 - s.params["v0"]) for s in result.samples)


@pytest.mark.slow
def test_a_dask_cluster_gives_the_samples_of_this_process():
    # about 30 s: a loopback LocalCluster of two workers starts and stops
    one = cegis.falsify(mean_input, SPACE, sampler="bayesian", budget=16, seed=2)
    dask = cegis.falsify(
        mean_input, SPACE, sampler="bayesian", budget=16, seed=2, executor="dask", workers=2
    )
    assert [s.values for s in dask.samples] == [s.values for s in one.samples]
