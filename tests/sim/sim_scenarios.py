"""Hand-built Scenario objects mirroring scenarios/lane.scn and scenarios/braking.scn, so the
simulator's tests do not depend on the language front end."""

from __future__ import annotations

import math
from pathlib import Path

from cegis.runtime.expr import Binary, Call, Compare, IfElse, Name, Num
from cegis.runtime.mtl.formula import Always, Interval, Predicate, Spec
from cegis.runtime.scenario import (
    AgentSpec,
    ControllerParam,
    ControllerTemplate,
    Dynamics,
    Param,
    ParamSpace,
    PerceptionBinding,
    PerceptionRelation,
    Placement,
    Range,
    Scenario,
    Surrogate,
    WorldSpec,
)


def _n(name: str) -> Name:
    return Name(name)


def lane_scenario(options: dict | None = None) -> Scenario:
    camera = {k: Num(v) for k, v in (options or {}).items()}
    bounded = Spec("bounded", Always(Predicate(Call("abs", (_n("d"),)), "<=", Num(1.0))))
    return Scenario(
        name="lane_keeping",
        source=Path("scenarios/lane.scn"),
        world=WorldSpec("pybullet.straight_road", {"lanes": Num(3), "lane_width": Num(3.5)}),
        step=0.05,
        horizon=4.0,
        params=ParamSpace(
            (
                Param("d0", Range(-0.4, 0.4), "m"),
                Param("theta0", Range(-0.25, 0.25), "rad"),
                Param("v0", Range(15 / 3.6, 25 / 3.6), "km/h", 1 / 3.6),
            )
        ),
        agents=(
            AgentSpec(
                "ego",
                "Car",
                {
                    "lane": Num(1),
                    "lane_offset": _n("d0"),
                    "heading": _n("theta0"),
                    "speed": _n("v0"),
                },
            ),
        ),
        perception=(
            PerceptionBinding("lane_camera", "d_hat", camera),
            PerceptionBinding("compass", "theta_hat"),
            PerceptionBinding("speedometer", "v_hat"),
        ),
        controller=ControllerTemplate(
            "lane_feedback",
            (ControllerParam("p1", -6, 0, -0.5), ControllerParam("p2", -6, 0, -0.8)),
            (
                (
                    "steer",
                    Call(
                        "clip",
                        (
                            Binary(
                                "+",
                                Binary("*", _n("p1"), _n("theta_hat")),
                                Binary("*", _n("p2"), _n("d_hat")),
                            ),
                            Num(-0.5),
                            Num(0.5),
                        ),
                    ),
                ),
            ),
        ),
        surrogate=Surrogate(
            state=("d", "theta", "v"),
            alpha={
                "d": _n("ego.lane_offset"),
                "theta": Binary("-", _n("ego.heading"), _n("road.heading")),
                "v": _n("ego.speed"),
            },
            initial={"d": _n("d0"), "theta": _n("theta0"), "v": _n("v0")},
            dynamics=(
                Dynamics("d", Binary("*", _n("v"), Call("sin", (_n("theta"),))), (-0.45, 0.45)),
                Dynamics(
                    "theta",
                    Binary("*", Binary("/", _n("v"), Num(2.5)), Call("tan", (_n("steer"),))),
                    (-3.25, 3.25),
                ),
                Dynamics("v", Num(0.0), (-18.0, 15.0)),
            ),
            perceive=(
                PerceptionRelation("d_hat", _n("d"), (_n("d"), _n("theta"))),
                PerceptionRelation("theta_hat", _n("theta")),
                PerceptionRelation("v_hat", _n("v")),
            ),
            specs=(bounded,),
        ),
        specs=(bounded,),
        observe={},
        signal_units={"d": "m", "theta": "rad"},
    )


def braking_scenario(options: dict | None = None) -> Scenario:
    camera = {k: Num(v) for k, v in (options or {}).items()}
    no_collision = Spec("no_collision", Always(Predicate(_n("d"), ">=", Num(0.5))))
    not_rear_ended = Spec(
        "not_rear_ended", Always(Predicate(_n("d_car"), ">=", Num(0.5)), Interval())
    )
    d_hat, v_hat = _n("d_hat"), _n("v_hat")
    room = Call("max", (Binary("-", d_hat, Num(1.5)), Num(0.1)))
    law = IfElse(
        Compare("<=", d_hat, _n("p1")),
        Call(
            "min",
            (
                Binary(
                    "+",
                    Binary("/", Binary("^", v_hat, Num(2)), Binary("*", Num(2), room)),
                    Num(0.3),
                ),
                Num(8.0),
            ),
        ),
        IfElse(
            Compare("<", d_hat, _n("inf")),
            Call("clip", (Binary("/", Binary("-", v_hat, _n("p2")), Num(1.0)), Num(0), Num(8))),
            Num(0.0),
        ),
    )
    return Scenario(
        name="emergency_braking",
        source=Path("scenarios/braking.scn"),
        world=WorldSpec("pybullet.cone_blockade", {"traffic_speed": _n("v_traffic")}),
        step=0.1,
        horizon=15.0,
        params=ParamSpace(
            (
                Param("d0", Range(40, 60), "m"),
                Param("v0", Range(10, 14), "m/s"),
                Param("gap0", Range(8, 16), "m"),
                Param("car_hue", Range(0, 1)),
                Param("car_yaw", Range(-math.pi / 6, math.pi / 6), "deg", math.pi / 180),
                Param("v_traffic", Range(8, 16), "m/s"),
            )
        ),
        agents=(
            AgentSpec("ego", "Car", {"lane": Num(0), "speed": _n("v0")}),
            AgentSpec(
                "blockade",
                "Blockade",
                {"car_hue": _n("car_hue"), "car_yaw": _n("car_yaw")},
                Placement("ahead", "ego", _n("d0")),
            ),
            AgentSpec(
                "follower", "Follower", {"speed": _n("v0")}, Placement("behind", "ego", _n("gap0"))
            ),
        ),
        perception=(
            PerceptionBinding("cone_detector", "d_hat", camera),
            PerceptionBinding("speedometer", "v_hat"),
        ),
        controller=ControllerTemplate(
            "emergency_brake",
            (ControllerParam("p1", 5, 40, 25, "m"), ControllerParam("p2", 0, 15, 7.02, "m/s")),
            (("brake", law),),
        ),
        surrogate=Surrogate(
            state=("d", "v"),
            alpha={"d": _n("blockade.distance"), "v": _n("ego.speed")},
            initial={"d": _n("d0"), "v": _n("v0")},
            dynamics=(
                Dynamics("d", Binary("-", Num(0), _n("v")), (-0.2, 0.2)),
                Dynamics(
                    "v",
                    IfElse(Compare(">", _n("v"), Num(0)), Binary("-", Num(0), _n("brake")), Num(0)),
                    (-2.6, 2.6),
                ),
            ),
            perceive=(
                PerceptionRelation("d_hat", _n("d"), (_n("d"),)),
                PerceptionRelation("v_hat", _n("v")),
            ),
            specs=(no_collision,),
        ),
        specs=(no_collision, not_rear_ended),
        observe={"d_car": _n("follower.gap")},
        signal_units={"d": "m", "d_car": "m"},
    )


def short_lane_trace(params: dict):
    """A 1 s lane episode with a 64x48 camera (module-level: spawn workers import it)."""
    from cegis.runtime.sim.episode import EpisodeOptions, run_episode

    scenario = lane_scenario()
    options = EpisodeOptions(camera_size=(64, 48), horizon=1.0)
    return run_episode(scenario, scenario.params.complete(params), {}, options)
