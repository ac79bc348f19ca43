"""The built-in worlds: pybullet.straight_road (case study I) and pybullet.cone_blockade (II)."""

from __future__ import annotations

import colorsys
import math
from collections.abc import Mapping, Sequence

from cegis.diagnostics import CegisError
from cegis.runtime.builtins import BLOCKADE, CAR, CONE_BLOCKADE, FOLLOWER, STRAIGHT_ROAD
from cegis.runtime.plugin import AgentKindInfo, Quantity, WorldInfo, placement_words
from cegis.runtime.scenario import Value
from cegis.runtime.sim import props
from cegis.runtime.sim.camera import CameraSpec, Frame, render
from cegis.runtime.sim.client import pybullet
from cegis.runtime.sim.road import GROUND_GROUP, Road
from cegis.runtime.sim.vehicle import (
    FRONT_OVERHANG,
    LENGTH,
    REAR_OVERHANG,
    ROLL_TIME,
    SETTLE_TIME,
    WHEELBASE,
    Car,
    Pose,
    paint,
)
from cegis.runtime.sim.world import AgentSetup, World, agent_of_kind, the_ego

_INVISIBLE = (1.0, 1.0, 1.0, 0.0)
_CAR_GROUP = 2  # cars collide with the ground, never with each other


def _declared(kind: AgentKindInfo, name: str) -> Quantity:
    return next(q for q in kind.properties if q.name == name)


class StraightRoad(World):
    """A straight road along +x with `lanes` lanes; cars start at x = 0 (or where placed).
    Its properties and its agents' are read through their declarations in `info` (ranges and
    defaults: cegis.runtime.builtins)."""

    info: WorldInfo = STRAIGHT_ROAD
    physics_dt = STRAIGHT_ROAD.physics_dt

    def __init__(self, cid: int, properties: Mapping[str, Value], agents: Sequence[AgentSetup]):
        super().__init__(cid, properties, agents)
        self.road = Road(
            lanes=int(self._property("lanes")),
            lane_width=self._property("lane_width"),
            light=self._property("light"),
            asphalt=self._property("asphalt"),
        )
        self.road.build(cid)
        self.time = 0.0
        self.ego_name = the_ego(agents).name
        self.cars: dict[str, Car] = {}
        self.lanes: dict[str, int] = {}
        self.start_poses: dict[str, Pose] = {}  # where each car is at t = 0
        for agent in agents:
            if agent.kind == "Car":
                self._add_car(agent)
        self.ego = self.cars[self.ego_name]
        paint(cid, self.ego.body, _INVISIBLE)
        self.launched = False

    def _property(self, name: str) -> float:
        """A world property by its declaration (a subclass's, else the straight road's)."""
        declared = self.info.quantity(name) or STRAIGHT_ROAD.quantity(name)
        assert declared is not None, name
        return declared.value(self.properties, f"world {self.info.name}")

    def launch(self) -> None:
        """Let every car settle standing, give each its initial speed and let it roll into its
        starting pose (time stays 0)."""
        self._physics_steps(SETTLE_TIME)
        for car in self.cars.values():
            car.launch()
        self._physics_steps(ROLL_TIME)
        self.launched = True

    def _physics_steps(self, duration: float) -> int:
        p = pybullet()
        steps = max(1, int(round(duration / self.physics_dt)))
        for _ in range(steps):
            for car in self.cars.values():
                car.before_step(self.physics_dt)
            p.stepSimulation(physicsClientId=self.cid)
        return steps

    def _add_car(self, agent: AgentSetup, x: float = 0.0) -> Car:
        def car(name: str) -> float:
            limits = {"lanes": self.road.lanes}
            return _declared(CAR, name).value(agent.properties, agent.name, limits)

        lane = int(car("lane"))
        pose = Pose(x, self.road.lane_center(lane) + car("lane_offset"), car("heading"))
        speed = car("speed")
        self.start_poses[agent.name] = pose
        # Created ROLL_TIME of travel behind its starting pose: `launch` rolls it there.
        back = speed * ROLL_TIME
        spawn = Pose(
            pose.x - back * math.cos(pose.yaw), pose.y - back * math.sin(pose.yaw), pose.yaw
        )
        car = Car(self.cid, spawn, speed)
        _only_ground(self.cid, car.body)
        self.cars[agent.name] = car
        self.lanes[agent.name] = lane
        return car

    def apply(self, controls: Mapping[str, float]) -> None:
        self.ego.command(steer=controls.get("steer", 0.0), brake=controls.get("brake", 0.0))

    def advance(self, duration: float) -> None:
        if not self.launched:
            self.launch()
        self.time += self._physics_steps(duration) * self.physics_dt

    def observables(self) -> dict[str, float]:
        if not self.launched:
            self.launch()
        values = {"road.heading": 0.0}
        for name, car in self.cars.items():
            pose = car.pose()
            values[f"{name}.lane_offset"] = pose.y - self.road.lane_center(self.lanes[name])
            values[f"{name}.heading"] = pose.yaw
            values[f"{name}.speed"] = car.speed()
            values[f"{name}.x"] = pose.x
            values[f"{name}.y"] = pose.y
        return values

    def render(self, camera: CameraSpec) -> Frame:
        return render(self.cid, camera, self.ego.pose())


class ConeBlockade(StraightRoad):
    """Cones across lanes 0 and 1 with a broken-down car behind them, traffic at a constant speed
    in the free lanes, and a follower behind the ego that brakes for the cones.

    The follower knows where the cones are and does not react to the ego: it brakes optimally
    (the paper's words), from the start with the constant deceleration that stops its front
    bumper `FOLLOWER_STOP` m before the cone line, recomputed every control step. So the ego
    must stop between 0.5 m and `FOLLOWER_STOP - LENGTH - 0.5` = 3.5 m before the cones, and
    slowing down much earlier or harder than the follower does gets it rear-ended, while
    braking too late hits the cones (the point of case study II).
    """

    # The base class's 1/240 s physics step: at 1/120 s the braking tyres judder (deceleration
    # off by up to 5 m/s^2 in a 0.1 s step), for a saving of 0.2 CPU-s per episode.
    FOLLOWER_STOP = LENGTH + 4.0  # m
    CONES = 6
    CAR_BEHIND_CONES = 7.0  # m from the cone line to the broken car's centre
    TRAFFIC_SPACING = 30.0  # m between the cars of the free lanes

    info = CONE_BLOCKADE

    def __init__(self, cid: int, properties: Mapping[str, Value], agents: Sequence[AgentSetup]):
        super().__init__(cid, properties, agents)
        ego = self.start_poses[self.ego_name]
        self.blockade = agent_of_kind(agents, "Blockade")
        distance = _placed(self.blockade, BLOCKADE, 50.0)
        self.cone_x = ego.x + WHEELBASE + FRONT_OVERHANG + distance
        self._add_cones(cid)
        blockade = self.blockade.properties if self.blockade else {}
        name = self.blockade.name if self.blockade else "blockade"
        hue = _declared(BLOCKADE, "car_hue").value(blockade, name)
        yaw = _declared(BLOCKADE, "car_yaw").value(blockade, name)
        self._add_broken_car(cid, hue, yaw)
        self.car_hue = hue
        self.follower_name: str | None = None
        follower = agent_of_kind(agents, "Follower")
        if follower is not None:
            gap = _placed(follower, FOLLOWER, 10.0)
            x = ego.x - REAR_OVERHANG - gap - FRONT_OVERHANG - WHEELBASE
            setup = AgentSetup(
                follower.name, "Car", {"lane": self.lanes[self.ego_name], **follower.properties}
            )
            self._add_car(setup, x)
            paint(cid, self.cars[follower.name].body, _INVISIBLE)  # no camera looks back
            self.follower_name = follower.name
        self.traffic_speed = self._property("traffic_speed")
        self.traffic: list[tuple[int, float, float]] = []  # body, x at t = 0, y
        for lane in range(2, self.road.lanes):
            for k in range(-1, 3):
                x0 = ego.x + k * self.TRAFFIC_SPACING + 9.0 * lane
                pose = Pose(x0, self.road.lane_center(lane), 0.0)
                body = props.add_car(cid, pose, _TRAFFIC_RGB[(k + lane) % len(_TRAFFIC_RGB)])
                self.traffic.append((body, x0, pose.y))

    def _add_cones(self, cid: int) -> None:
        shape = props.cone_shape(cid)
        width = 2 * self.road.lane_width
        self.cone_bodies = [
            props.add_cone(cid, shape, self.cone_x, 0.4 + i * (width - 0.8) / (self.CONES - 1))
            for i in range(self.CONES)
        ]

    def _add_broken_car(self, cid: int, hue: float, yaw: float) -> None:
        pose = Pose(self.cone_x + self.CAR_BEHIND_CONES, self.road.lane_width * 0.8, yaw)
        self.broken_car = props.add_car(cid, pose, colorsys.hsv_to_rgb(hue, 0.85, 0.9))

    def apply(self, controls: Mapping[str, float]) -> None:
        super().apply(controls)
        if self.follower_name is not None:
            self._drive_follower()

    def _drive_follower(self) -> None:
        follower = self.cars[self.follower_name]
        front = follower.pose().x + WHEELBASE + FRONT_OVERHANG
        room = self.cone_x - self.FOLLOWER_STOP - front
        speed = max(follower.speed(), 0.0)
        follower.command(brake=speed * speed / (2 * room) if room > 0 else math.inf)

    def advance(self, duration: float) -> None:
        super().advance(duration)
        for body, x0, y in self.traffic:
            x = x0 + self.traffic_speed * self.time
            props.move(self.cid, body, Pose(x, y, 0.0))

    def observables(self) -> dict[str, float]:
        values = super().observables()
        ego = self.ego.pose()
        front = ego.x + (WHEELBASE + FRONT_OVERHANG) * math.cos(ego.yaw)
        name = self.blockade.name if self.blockade else "blockade"
        values[f"{name}.distance"] = self.cone_x - front
        values[f"{name}.car_hue"] = self.car_hue
        if self.follower_name is not None:
            follower = self.cars[self.follower_name].pose()
            rear = ego.x - REAR_OVERHANG * math.cos(ego.yaw)
            values[f"{self.follower_name}.gap"] = rear - (
                follower.x + (WHEELBASE + FRONT_OVERHANG) * math.cos(follower.yaw)
            )
        return values


_TRAFFIC_RGB = ((0.15, 0.25, 0.7), (0.85, 0.85, 0.85), (0.3, 0.3, 0.32))


def _placed(agent: AgentSetup | None, kind: AgentKindInfo, default: float) -> float:
    """The distance of `agent`'s placement (as its kind declares it), or `default`."""
    if agent is None or agent.placement is None:
        return default
    rel, ref, distance = agent.placement
    if kind.placed is not None and (rel, ref) != kind.placed:
        raise CegisError(
            f"{agent.name} must be placed {placement_words(*kind.placed)}, "
            f"not {placement_words(rel, ref)}"
        )
    return distance


def _only_ground(cid: int, body: int) -> None:
    p = pybullet()
    for link in range(-1, p.getNumJoints(body, physicsClientId=cid)):
        p.setCollisionFilterGroupMask(body, link, _CAR_GROUP, GROUND_GROUP, physicsClientId=cid)
