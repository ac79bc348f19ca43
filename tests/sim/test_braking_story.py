"""The world of case study II behaves as the paper tells it, on episodes of the shipped
scenarios/braking.scn (p3 at its initial 1.5 m): the paper's final controller (p1 = 16.5 m,
p2 = 7.6 m/s) stops in front of the cones without being rear-ended when the broken car is blue
(hue 0.6), while the first one (p1 = 25 m, p2 = 7.02 m/s), fooled by an orange broken car (the
detector reads it near the cones at 0.5-0.8 of their distance), stops early and is rear-ended
where with a blue car it is not: one of the first controller's counterexamples in run 4 of
docs/case-studies.md, rounded. Which controller the loop reaches on this world is
docs/case-studies.md's subject, not this file's."""

from pathlib import Path

import numpy as np
import pytest

from cegis.lang import load
from cegis.runtime.sim.episode import run_episode

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "braking.scn"


@pytest.fixture(scope="module")
def scenario():
    return load(SCENARIO)


def _episode(scenario, car_hue: float, gains: dict[str, float], **world: float):
    params = scenario.params.defaults()
    params.update(world, car_hue=car_hue)
    return run_episode(scenario, params, gains)


def test_the_final_controller_stops_between_the_cones_and_the_follower(scenario):
    trace = _episode(scenario, 0.6, {"p1": 16.5, "p2": 7.6})
    d, v, gap = trace.signals["d"], trace.signals["v"], trace.signals["d_car"]
    assert d.min() >= 0.5 and gap.min() >= 0.5  # no_collision and not_rear_ended
    assert 0.5 <= d[-1] <= 3.5  # where the follower expects the ego to stop
    last = slice(-20, None)  # the last 2 s: at rest, and the car holds still
    assert np.abs(v[last]).max() < 0.05 and np.ptp(d[last]) < 0.02


def test_the_first_controller_is_rear_ended_with_an_orange_broken_car(scenario):
    world = {"d0": 40.0, "v0": 7.9, "gap0": 10.0, "car_yaw": 0.1, "v_traffic": 9.1}
    first = {"p1": 25.0, "p2": 7.02}
    blue = _episode(scenario, 0.6, first, **world)
    assert blue.signals["d"].min() >= 0.5 and blue.signals["d_car"].min() >= 0.5
    orange = _episode(scenario, 0.07, first, **world)
    assert orange.signals["d"].min() >= 0.5  # it does stop before the cones...
    assert orange.signals["d_car"].min() < 0.5  # ...but too early for the follower
    assert orange.signals["d"][-1] > blue.signals["d"][-1] + 1.0
