"""Full-size cars: PyBullet's racecar scaled to a 2.5 m wheelbase, with real mass and motors.

A `Car` is driven only through its actuators: `steer` sets the front steering hinges (position
control), and the four wheel motors (velocity control) run a low-level speed loop: the reference
speed holds still unless `brake` (a commanded deceleration, m/s^2 >= 0) lowers it. The chassis
pose, speed and so every observable come from PyBullet's physics, never from a kinematic model.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import pybullet_data
from cegis.runtime.sim.client import pybullet

RACECAR_WHEELBASE = 0.325  # m, in racecar.urdf
WHEELBASE = 2.5  # m, the full-size car
SCALE = WHEELBASE / RACECAR_WHEELBASE
WHEEL_RADIUS = 0.05 * SCALE
MASS = 1500.0  # kg, a mid-size car
LENGTH = 4.4  # m, bumper to bumper
REAR_OVERHANG = 0.9  # m, from the rear axle (the car's reference point) to the rear bumper
FRONT_OVERHANG = LENGTH - REAR_OVERHANG - WHEELBASE  # m, front axle to front bumper
MAX_STEER = 0.6  # rad, the steering hinges' travel
STEER_GAIN = 0.6  # steering hinges settle within about 25 ms (6 physics steps)
STEER_TORQUE = 8000.0  # N m at each steering hinge (more would yaw the body by reaction)
MAX_BRAKE = 10.0  # m/s^2, about what the tyres' friction allows
_WHEELS = (2, 3, 5, 7)
_STEERING = (4, 6)
_CHASSIS = 1
# Tyres: a stiff, damped contact (PyBullet's default lets the heavy car bounce and the wheels
# slip) and a high friction coefficient: PyBullet's rigid-cylinder contact at mu = 1 gives half
# a real tyre's cornering response; at 2 a full-lock turn at 6 m/s yaws 85% as fast as the
# kinematic bicycle says.
_TYRE = {"contactStiffness": 3e6, "contactDamping": 3e4, "lateralFriction": 2.0}


@dataclass(frozen=True)
class Pose:
    """A planar pose: the rear axle centre (x, y) and the yaw (rad, 0 along +x)."""

    x: float
    y: float
    yaw: float


def load_body(cid: int, pose: Pose, fixed: bool = False) -> int:
    """A full-size racecar body at `pose` (a fixed one for parked cars and scripted traffic)."""
    p = pybullet()
    path = os.path.join(pybullet_data.getDataPath(), "racecar", "racecar.urdf")
    return p.loadURDF(
        path,
        (pose.x, pose.y, 0.0),
        p.getQuaternionFromEuler((0, 0, pose.yaw)),
        useFixedBase=fixed,
        globalScaling=SCALE,
        physicsClientId=cid,
    )


def paint(cid: int, body: int, rgba: tuple[float, float, float, float]) -> None:
    """Colour every link of a car but its wheels; alpha 0 hides the whole car from cameras
    (the ego's own body must not enter its camera: its white parts look like lane paint)."""
    p = pybullet()
    for link in range(-1, p.getNumJoints(body, physicsClientId=cid)):
        colour = rgba if link not in _WHEELS or rgba[3] == 0 else (0.1, 0.1, 0.1, 1.0)
        p.changeVisualShape(body, link, rgbaColor=colour, physicsClientId=cid)


SETTLE_TIME = 0.1  # s standing still before t = 0, so that the tyres' contacts are established


class Car:
    """A physics car in the current world, driven by `steer` (rad) and `brake` (m/s^2).

    It is created standing; the world lets it settle for SETTLE_TIME and then `launch`es it at
    its initial speed (a car dropped in moving would coast for ~0.1 s before its brakes grip)."""

    def __init__(
        self,
        cid: int,
        pose: Pose,
        speed: float,
        rgba: tuple[float, float, float, float] | None = None,
    ) -> None:
        p = pybullet()
        self.cid = cid
        self.body = load_body(cid, pose)
        self._scale_dynamics()
        if rgba is not None:
            paint(cid, self.body, rgba)
        self.initial_speed = speed
        self._yaw = pose.yaw
        self.reference_speed = 0.0
        self.steer_command = 0.0
        self.brake_command = 0.0
        for joint in range(p.getNumJoints(self.body, physicsClientId=cid)):
            p.setJointMotorControl2(
                self.body, joint, p.VELOCITY_CONTROL, targetVelocity=0, force=0, physicsClientId=cid
            )
        self._drive()

    def launch(self) -> None:
        """Give the (settled, standing) car its initial speed along its heading."""
        p = pybullet()
        speed = self.initial_speed
        yaw = self.pose().yaw
        direction = (math.cos(yaw) * speed, math.sin(yaw) * speed, 0.0)
        p.resetBaseVelocity(self.body, direction, (0, 0, 0), physicsClientId=self.cid)
        for joint in _WHEELS:
            p.resetJointState(self.body, joint, 0.0, speed / WHEEL_RADIUS, physicsClientId=self.cid)
        self.reference_speed = speed
        self._drive()

    def _scale_dynamics(self) -> None:
        """globalScaling scales geometry only: give the links a full-size car's mass (in
        proportion to the racecar's) and the inertia of their shapes (cylinder wheels, a box
        body, small balls for the rest), so that motors and tyres see realistic loads."""
        p = pybullet()
        links = range(-1, p.getNumJoints(self.body, physicsClientId=self.cid))
        masses = {
            link: p.getDynamicsInfo(self.body, link, physicsClientId=self.cid)[0] for link in links
        }
        factor = MASS / sum(masses.values())
        for link in links:
            mass = masses[link] * factor
            if link in _WHEELS:
                r, w = WHEEL_RADIUS, 0.045 * SCALE
                across = mass * (3 * r * r + w * w) / 12
                inertia = (across, across, mass * r * r / 2)
            elif link == _CHASSIS:
                a, b, c = LENGTH, 1.8, 0.6
                inertia = (
                    mass * (b * b + c * c) / 12,
                    mass * (a * a + c * c) / 12,
                    mass * (a * a + b * b) / 12,
                )
            else:  # small parts (steering hinges, sensors): a 0.2 m ball
                inertia = (0.4 * mass * 0.04,) * 3
            p.changeDynamics(
                self.body,
                link,
                mass=mass,
                localInertiaDiagonal=inertia,
                linearDamping=0.0,  # PyBullet's default damping would act as a drag of
                angularDamping=0.0,  # about 0.5 m/s^2 at 12 m/s
                **(_TYRE if link in _WHEELS else {"lateralFriction": 1.0}),
                physicsClientId=self.cid,
            )

    def command(self, steer: float = 0.0, brake: float = 0.0) -> None:
        """Set the actuators for the next control period (clipped to what the car can do)."""
        self.steer_command = min(max(float(steer), -MAX_STEER), MAX_STEER)
        self.brake_command = min(max(float(brake), 0.0), MAX_BRAKE)

    def before_step(self, dt: float) -> None:
        """The low-level loop, once per physics step: lower the reference speed by the brake
        command and drive the wheel motors and steering hinges towards it."""
        self.reference_speed = max(0.0, self.reference_speed - self.brake_command * dt)
        self._drive()

    def _drive(self) -> None:
        """Rear-wheel drive holds the reference speed; the front wheels roll freely (locked to
        the same speed they would scrub in turns) except under braking, when all four brake."""
        p = pybullet()
        wheel_speed = self.reference_speed / WHEEL_RADIUS
        torque = MASS * MAX_BRAKE * 1.5 * WHEEL_RADIUS / len(_WHEELS)
        front = torque if self.brake_command > 0 else 0.0
        p.setJointMotorControlArray(
            self.body,
            _WHEELS,
            p.VELOCITY_CONTROL,
            targetVelocities=[wheel_speed] * len(_WHEELS),
            forces=[torque, torque, front, front],
            physicsClientId=self.cid,
        )
        p.setJointMotorControlArray(
            self.body,
            _STEERING,
            p.POSITION_CONTROL,
            targetPositions=[self.steer_command] * 2,
            forces=[STEER_TORQUE] * 2,
            positionGains=[STEER_GAIN] * 2,
            physicsClientId=self.cid,
        )

    def pose(self) -> Pose:
        """The pose now; the yaw is continuous (not wrapped to [-pi, pi]) so that a car that
        turns round reads 3.3 rad, not -2.98."""
        p = pybullet()
        position, orientation = p.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)
        yaw = p.getEulerFromQuaternion(orientation)[2]
        yaw += 2 * math.pi * round((self._yaw - yaw) / (2 * math.pi))
        self._yaw = yaw
        return Pose(position[0], position[1], yaw)

    def speed(self) -> float:
        """Forward speed (m/s): the chassis velocity along its heading."""
        p = pybullet()
        velocity, _ = p.getBaseVelocity(self.body, physicsClientId=self.cid)
        yaw = self.pose().yaw
        return velocity[0] * math.cos(yaw) + velocity[1] * math.sin(yaw)
