"""Every built-in registry entry's factory loads and builds (the registry cannot drift from the
code it names)."""

import pytest

from cegis.diagnostics import CegisError
from cegis.runtime.builtins import BUILTINS
from cegis.runtime.registry import load_factory
from cegis.runtime.sim import client
from cegis.runtime.sim.perception.base import PerceptionModule, Sensors
from cegis.runtime.sim.world import AgentSetup

AGENTS = {
    "Car": AgentSetup("ego", "Car", {"lane": 0, "speed": 5.0}),
    "Blockade": AgentSetup("blockade", "Blockade", {"car_hue": 0.5}, ("ahead", "ego", 30.0)),
    "Follower": AgentSetup("follower", "Follower", {"speed": 5.0}, ("behind", "ego", 10.0)),
}

# How far each module's estimate may lie from its truth on the default world (m, rad, m/s):
# the camera modules measure, the others read the simulator.
TOLERANCE = {
    "lane_camera": 0.05,
    "compass": 1e-9,
    "speedometer": 1e-9,
    "cone_detector": 1.5,
    "cone_detector_400": 1.5,
}


@pytest.mark.parametrize("info", BUILTINS.worlds, ids=lambda info: info.name)
def test_every_world_builds_and_offers_its_declared_observables(info):
    world_class = load_factory(info.factory)
    cid = client.reset(world_class.physics_dt)
    world = world_class(cid, {}, [AGENTS[kind] for kind in info.agent_kinds])
    values = world.observables()
    for quantity in info.observables:
        assert quantity.name in values
    for kind in info.agent_kinds:
        agent = AGENTS[kind]
        declared = next(k for k in BUILTINS.agent_kinds if k.name == kind).observables
        for quantity in declared:
            assert f"{agent.name}.{quantity.name}" in values


@pytest.mark.parametrize("info", BUILTINS.perception, ids=lambda info: info.name)
def test_every_perception_module_builds_and_estimates(info):
    module = load_factory(info.factory)({})
    assert isinstance(module, PerceptionModule)
    world_name = info.worlds[0] if info.worlds else "pybullet.straight_road"
    world_info = next(w for w in BUILTINS.worlds if w.name == world_name)
    world_class = load_factory(world_info.factory)
    cid = client.reset(world_class.physics_dt)
    world = world_class(cid, {}, [AGENTS[kind] for kind in world_info.agent_kinds])
    frame = world.render(module.camera) if module.camera is not None else None
    module.reset()
    observables = world.observables()
    value = module.estimate(Sensors(frame, observables))
    truth = observables[info.estimates if "." in info.estimates else f"ego.{info.estimates}"]
    assert isinstance(value, float) and abs(value - truth) <= TOLERANCE[info.name]


def test_unknown_module_options_are_rejected():
    lane_camera = load_factory(
        next(p for p in BUILTINS.perception if p.name == "lane_camera").factory
    )
    with pytest.raises(CegisError, match="unknown option 'zoom'"):
        lane_camera({"zoom": 2.0})
