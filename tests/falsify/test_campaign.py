"""Campaigns on the local process pool and on Dask: complete, stored, and the same for a seed
whatever the engine or the number of workers."""

import json

import pytest
from falsify_helpers import Bowl

from cegis.diagnostics import CegisError
from cegis.runtime.falsify.campaign import Campaign, CampaignConfig
from cegis.runtime.falsify.executors import DaskEngine, LocalEngine, open_engine
from cegis.runtime.falsify.problems import ChasingCarsProblem
from cegis.runtime.falsify.store import Store
from cegis.runtime.scenario import FalsifySettings


def rows(samples):
    return [(s.index, s.params, s.robustness, s.status) for s in samples]


def run(problem, config, path, engine, **kw):
    with Store(path) as store:
        result = Campaign(problem, config, store).run(engine, **kw)
        return result, store.samples(), store.counterexamples()


def test_a_local_campaign_stores_every_sample_and_every_counterexample_trace(tmp_path):
    config = CampaignConfig(sampler="bayesian", budget=24, seed=4, batch=4)
    with LocalEngine(2) as engine:
        result, stored, traces = run(Bowl(), config, tmp_path / "a.sqlite", engine)
    assert len(result.samples) == 24 and rows(stored) == rows(result.samples)
    assert result.counterexamples, "the GP should reach one of the three narrow dips"
    assert len(traces) == len(result.counterexamples)
    assert [t.params for t in traces] == [s.params for s in result.counterexamples]
    assert result.min_robustness == min(min(s.robustness.values()) for s in stored)
    # The second spec ("far": x > 9.5) is searched in its own turns and counts as a violation.
    assert all(set(s.robustness) == {"near", "far"} for s in stored)
    with LocalEngine(1) as engine:
        single, _, _ = run(Bowl(), config, tmp_path / "b.sqlite", engine)
    assert rows(single.samples) == rows(result.samples)


def test_dask_cluster_on_loopback_gives_the_local_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    config = CampaignConfig(sampler="cross-entropy", budget=16, seed=2, batch=4)
    problem = ChasingCarsProblem("CC3")
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        with DaskEngine(cluster.scheduler_address) as engine:
            assert engine.capacity == 2
            on_dask, _, _ = run(problem, config, tmp_path / "dask.sqlite", engine)
    with LocalEngine(2) as engine:
        local, _, _ = run(problem, config, tmp_path / "local.sqlite", engine)
    assert rows(on_dask.samples) == rows(local.samples)


def test_a_store_is_never_overwritten_and_resume_refuses_another_config(tmp_path):
    path = tmp_path / "s.sqlite"
    config = CampaignConfig(sampler="random", budget=4, seed=1, batch=2)
    with LocalEngine(1) as engine:
        run(ChasingCarsProblem("CC1"), config, path, engine)
        with pytest.raises(CegisError, match="already holds a campaign; pass --resume"):
            run(ChasingCarsProblem("CC1"), config, path, engine)
        other = CampaignConfig(sampler="random", budget=4, seed=2, batch=2)
        with pytest.raises(CegisError, match=r"differs in seed \(stored: seed=1\)"):
            run(ChasingCarsProblem("CC1"), other, path, engine, resume=True)
        done, stored, _ = run(ChasingCarsProblem("CC1"), config, path, engine, resume=True)
    assert len(stored) == 4 and rows(done.samples) == rows(stored)
    assert json.loads(json.dumps(Store(path).config()))["problem"] == {
        "kind": "chasing_cars",
        "spec": "CC1",
    }


def test_engine_choices_are_checked():
    with pytest.raises(CegisError, match="--scheduler needs --executor dask"):
        open_engine("local", 1, "tcp://127.0.0.1:1")
    with pytest.raises(CegisError, match="unknown executor"):
        open_engine("ray")
    with pytest.raises(CegisError, match="at least 1"):
        CampaignConfig(budget=0)


def test_a_campaign_is_the_scenario_falsify_line_plus_how_it_runs():
    line = FalsifySettings(sampler="sobol", budget=5, seed=3)
    config = CampaignConfig.of(line, seed=None, budget=7, batch=2)
    assert (config.sampler, config.budget, config.seed, config.batch) == ("sobol", 7, 3, 2)
    assert (config.timeout, config.retries) == (300.0, 1)
    default = CampaignConfig()  # the defaults of a scenario without a falsify line
    assert (default.sampler, default.budget, default.seed) == ("bayesian", 200, 0)
    with pytest.raises(CegisError, match="--seed must be at least 0, not -1"):
        CampaignConfig.of(line, seed=-1)


def test_dask_workers_with_several_threads_are_refused():
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=1,
            threads_per_worker=2,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        pytest.raises(CegisError, match="--nthreads 1"),
    ):
        DaskEngine(cluster.scheduler_address)
