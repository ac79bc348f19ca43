"""The runtime reads every property through the same declaration lint checks against: a value
that reaches it without lint (a Scenario built in Python) is refused with lint's own words."""

import dataclasses
from pathlib import Path

import pytest
from sim_scenarios import braking_scenario, lane_scenario

from cegis.diagnostics import CegisError
from cegis.lang import analyze
from cegis.runtime.expr import Num
from cegis.runtime.scenario import MAX_EPISODE_STEPS, WorldSpec
from cegis.runtime.sim.episode import run_episode

ROOT = Path(__file__).resolve().parents[2]


def _world(scenario, **values):
    props = {**scenario.world.properties, **{k: Num(v) for k, v in values.items()}}
    return dataclasses.replace(scenario, world=WorldSpec(scenario.world.name, props))


def _ego(scenario, **values):
    ego = scenario.agents[0]
    props = {**ego.properties, **{k: Num(v) for k, v in values.items()}}
    return dataclasses.replace(
        scenario, agents=(dataclasses.replace(ego, properties=props), *scenario.agents[1:])
    )


def _lint(old, new, shipped="lane.scn", spec="lane.mtl"):
    text = (ROOT / "scenarios" / shipped).read_text().replace(old, new)
    text = text.replace(f'"../specs/{spec}"', f'"{ROOT / "specs" / spec}"')
    (error,) = [d for d in analyze(text, f"/w/{shipped}").diagnostics if d.is_error]
    return error.message


CASES = [
    ("lanes-0", lambda: _world(lane_scenario(), lanes=0), ("with lanes 3", "with lanes 0")),
    (
        "lane-width",
        lambda: _world(lane_scenario(), lane_width=-3.5),
        ("lane_width 3.5 m", "lane_width -3.5 m"),
    ),
    ("lane-3-of-3", lambda: _ego(lane_scenario(), lane=3), ("with lane 1,", "with lane 3,")),
    (
        "camera-width",
        lambda: lane_scenario({"width": 64.5}),
        ("-> d_hat ", "-> d_hat with width 64.5 "),
    ),
    (
        "blockade-lanes",
        lambda: _world(braking_scenario(), lanes=2),
        ("traffic_speed v_traffic", "traffic_speed v_traffic, with lanes 2"),
    ),
]


@pytest.mark.parametrize(("name", "scenario", "edit"), CASES, ids=[c[0] for c in CASES])
def test_the_runtime_refuses_what_lint_refuses_in_the_same_words(name, scenario, edit):
    shipped = ("braking.scn", "braking.mtl") if name.startswith("blockade") else ()
    lint = _lint(*edit, *shipped)
    built = scenario()
    params = built.params.defaults()
    with pytest.raises(CegisError) as error:
        run_episode(built, params, {})
    assert lint in str(error.value)


def test_an_episode_too_long_for_a_run_is_refused_when_the_scenario_is_made():
    with pytest.raises(CegisError, match=f"at most {MAX_EPISODE_STEPS:,} steps"):
        dataclasses.replace(lane_scenario(), step=0.001, horizon=100.0)
    with pytest.raises(CegisError, match="at most 3600 s"):
        dataclasses.replace(lane_scenario(), horizon=1e9)
