"""A campaign survives episodes that raise, hang or kill their worker: each is retried once,
recorded as an error, and the other samples are unaffected."""

from falsify_helpers import Faulty, Stuck

from cegis.runtime.falsify.campaign import Campaign, CampaignConfig
from cegis.runtime.falsify.executors import LocalEngine
from cegis.runtime.falsify.store import Store


def test_crashing_hanging_and_raising_episodes_are_errors_and_never_stop_it(tmp_path):
    config = CampaignConfig(sampler="random", budget=16, seed=18, batch=8, timeout=1.0)
    with LocalEngine(2) as engine, Store(tmp_path / "s.sqlite") as store:
        result = Campaign(Faulty(), config, store).run(engine)
        stored = store.samples()
    assert len(stored) == 16
    kinds = {"raise": [], "hang": [], "crash": [], "ok": []}
    for s in stored:
        x = s.params["x"]
        kind = "raise" if x < 0.1 else "hang" if x < 0.15 else "crash" if x < 0.2 else "ok"
        kinds[kind].append(s)
    assert all(kinds[k] for k in ("raise", "hang", "crash")), "seed 18 must hit every fault"
    for s in kinds["raise"]:
        assert (s.status, s.attempts) == ("error", 2) and "RuntimeError: broken episode" in s.error
    for s in kinds["hang"]:
        assert (s.status, s.attempts) == ("timeout", 2) and "time limit" in s.error
    for s in kinds["crash"]:
        assert (s.status, s.attempts) == ("error", 2) and "died" in s.error
    for s in kinds["ok"]:
        assert s.status == "ok" and s.robustness == {"spec": s.params["x"] - 0.5}
    assert len(result.errors) == 16 - len(kinds["ok"])


def test_an_episode_stuck_beyond_the_alarm_is_cut_off_by_the_driver(tmp_path):
    config = CampaignConfig(sampler="random", budget=6, seed=1, batch=6, timeout=0.5)
    with LocalEngine(2) as engine, Store(tmp_path / "s.sqlite") as store:
        Campaign(Stuck(), config, store).run(engine)
        stored = store.samples()
    stuck = [s for s in stored if s.params["x"] < 0.3]
    assert len(stored) == 6 and 0 < len(stuck) < 6, "seed 1 must hit the stuck band"
    for s in stored:
        if s.params["x"] < 0.3:
            assert (s.status, s.attempts) == ("timeout", 2) and "no answer in" in s.error
        else:  # killed with the stuck worker's pool, rerun, and not charged for it
            assert (s.status, s.attempts) == ("ok", 1)
