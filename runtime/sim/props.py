"""Scenery that only needs to be seen: traffic cones and parked or scripted cars built from a few
primitive shapes (cheap for TinyRenderer, which has no culling). None of it collides."""

from __future__ import annotations

import os

import pybullet_data

from cegis.runtime.sim.client import pybullet
from cegis.runtime.sim.meshes import mesh_file, prism
from cegis.runtime.sim.vehicle import LENGTH, REAR_OVERHANG, WHEELBASE, Pose

CONE_SCALE = 4.5  # cone.obj is 0.17 m tall: a 0.77 m traffic cone
CONE_HEIGHT = 0.17 * CONE_SCALE
CONE_RGBA = (1.0, 0.42, 0.0, 1.0)  # traffic orange, hue about 0.07
_BODY = (LENGTH, 1.8, 0.75)  # m: length, width, height of the body box
_CLEARANCE = 0.3
_CABIN = (2.3, 1.6, 0.55)
_WHEEL_RADIUS = 0.33
_WHEEL_WIDTH = 0.25
_WHEEL_SIDES = 12


def cone_shape(cid: int) -> int:
    """The visual shape of a traffic cone (share it between all cones of a world)."""
    p = pybullet()
    mesh = os.path.join(pybullet_data.getDataPath(), "racecar", "meshes", "cone.obj")
    return p.createVisualShape(
        p.GEOM_MESH,
        fileName=mesh,
        meshScale=[CONE_SCALE] * 3,
        rgbaColor=CONE_RGBA,
        physicsClientId=cid,
    )


def add_cone(cid: int, shape: int, x: float, y: float) -> int:
    return pybullet().createMultiBody(0, -1, shape, (x, y, 0.0), physicsClientId=cid)


def add_car(cid: int, pose: Pose, rgb: tuple[float, float, float]) -> int:
    """A car-shaped body (body box, cabin, four wheels) whose rear axle is at `pose`."""
    p = pybullet()
    centre = LENGTH / 2 - REAR_OVERHANG  # from the rear axle to the middle of the body
    half = _BODY[1] / 2
    wheel = str(mesh_file("wheel", prism(_WHEEL_RADIUS, _WHEEL_WIDTH, _WHEEL_SIDES)))
    cabin = tuple(c * 0.55 for c in rgb)
    wheels = [
        (0.0, half - 0.2),
        (0.0, -half + 0.2),
        (WHEELBASE, half - 0.2),
        (WHEELBASE, -half + 0.2),
    ]
    shape = p.createVisualShapeArray(
        [p.GEOM_BOX, p.GEOM_BOX] + [p.GEOM_MESH] * 4,
        halfExtents=[[s / 2 for s in _BODY], [s / 2 for s in _CABIN]] + [[0, 0, 0]] * 4,
        fileNames=["", ""] + [wheel] * 4,
        meshScales=[[1, 1, 1]] * 6,
        rgbaColors=[(*rgb, 1.0), (*cabin, 1.0)] + [(0.08, 0.08, 0.08, 1.0)] * 4,
        visualFramePositions=[
            (centre, 0, _CLEARANCE + _BODY[2] / 2),
            (centre - 0.3, 0, _CLEARANCE + _BODY[2] + _CABIN[2] / 2),
        ]
        + [(x, y, _WHEEL_RADIUS) for x, y in wheels],
        physicsClientId=cid,
    )
    orientation = p.getQuaternionFromEuler((0, 0, pose.yaw))
    return p.createMultiBody(0, -1, shape, (pose.x, pose.y, 0.0), orientation, physicsClientId=cid)


def move(cid: int, body: int, pose: Pose) -> None:
    p = pybullet()
    orientation = p.getQuaternionFromEuler((0, 0, pose.yaw))
    p.resetBasePositionAndOrientation(body, (pose.x, pose.y, 0.0), orientation, physicsClientId=cid)
