"""Full-size cars: PyBullet's racecar (car.urdf: its links without the sensors) scaled to a 2.5 m
wheelbase, with real mass and motors.

A `Car` is driven only through its actuators, which track their commands within a few physics
steps, as a production car's do: `steer` sets the front steering hinges (position control, at
the Ackermann angles), `brake` (a commanded deceleration, m/s^2 >= 0) sets wheel-motor torques
that realise it at once and hold the car once stopped, and with no brake the rear wheels (with
a differential) run a speed hold on the chassis speed. The chassis pose, speed and so every
observable come from PyBullet's physics, never from a kinematic model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources

from cegis.runtime.sim.client import pybullet

RACECAR_WHEELBASE = 0.325  # m, in racecar.urdf and car.urdf
WHEELBASE = 2.5  # m, the full-size car
SCALE = WHEELBASE / RACECAR_WHEELBASE
WHEEL_RADIUS = 0.05 * SCALE
MASS = 1500.0  # kg, a mid-size car
LENGTH = 4.4  # m, bumper to bumper
REAR_OVERHANG = 0.9  # m, from the rear axle (the car's reference point) to the rear bumper
FRONT_OVERHANG = LENGTH - REAR_OVERHANG - WHEELBASE  # m, front axle to front bumper
TRACK = 0.2 * SCALE  # m between the left and right wheels
MAX_STEER = 0.6  # rad, the steering hinges' travel
STEER_GAIN = 0.6  # steering hinges settle within about 25 ms (6 physics steps)
STEER_TORQUE = 8000.0  # N m at each steering hinge
MAX_BRAKE = 10.0  # m/s^2, about what the tyres' friction allows
MAX_DRIVE = 3.0  # m/s^2, a mid-size car's acceleration at low speed
DRIVE_TORQUE = MASS * MAX_DRIVE * WHEEL_RADIUS / 2  # N m at each rear wheel
# m/s^2 the tyres' contacts cost a rolling car: measured 0.5-0.6 at 3-13 m/s, falling to 0.1 at
# 0.7 m/s and nothing at 0.3 m/s (taken as a ramp from 0.5 to 1.5 m/s)
ROLLING_DRAG = 0.5
SPEED_HOLD_P = 3.0  # proportional gain of the speed hold
SPEED_HOLD_I = 20.0  # 1/s, its integral gain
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
    path = resources.files("cegis.runtime.sim").joinpath("car.urdf")
    return p.loadURDF(
        str(path),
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
# s rolling at the initial speed before t = 0: right after a launch the brakes lag (measured:
# 3.8 m/s^2 instead of 7.7 in the first 0.1 s, then an overshoot), after 0.3 s they do not
ROLL_TIME = 0.3
# A car held still (braking, or holding speed 0) below STILL_SPEED for STILL_TIME is put to
# sleep: it stays stopped (the speed hold's reference drops to 0 when it brakes, and cars never
# collide), and its held brakes would cost the solver as much as a moving car at every step.
# Bullet's own rule waits 2 s; after 0.25 s the tyres have settled to within millimetres.
STILL_SPEED = 0.01  # m/s
STILL_TIME = 0.25  # s


class Car:
    """A physics car in the current world, driven by `steer` (rad) and `brake` (m/s^2).

    It is created standing; the world lets it settle for SETTLE_TIME, `launch`es it at its
    initial speed (a car dropped in moving would coast for ~0.1 s before its brakes grip) and
    lets it roll for ROLL_TIME, so that at t = 0 it is a car in motion on established tyres."""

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
        self._hold_error = 0.0  # m/s, the speed hold's integral term
        self._hold_push = 0.0  # m/s, its proportional term
        self._drag = 0.0  # m/s^2, the rolling drag at the current speed
        self._sent_wheels: tuple | None = None  # the wheel motors' last settings
        self._sent_curvature: float | None = None  # the steering's last setting
        self._still = 0.0  # s held still so far
        self.asleep = False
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
        self._sent_wheels = None  # resetJointState may have touched the wheel motors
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
                # Per wheel, per m/s^2: decelerating the car's mass and spinning down the wheel.
                self._brake_torque_per_decel = (MASS * r + len(_WHEELS) * inertia[2] / r) / len(
                    _WHEELS
                )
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
                **(_TYRE if link in _WHEELS else {"lateralFriction": 1.0}),
                physicsClientId=self.cid,
            )
        # Damping is a property of the whole body, set on its base alone: given with a link's
        # mass, PyBullet would put that mass on the base. Its default would act as a drag of
        # about 0.5 m/s^2 at 12 m/s.
        # Sleeping: a sleeping car is left out of the physics until something wakes it (see
        # `before_step` for when a car is put to sleep).
        p.changeDynamics(
            self.body,
            -1,
            linearDamping=0.0,
            angularDamping=0.0,
            activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING,
            physicsClientId=self.cid,
        )

    def command(self, steer: float = 0.0, brake: float = 0.0) -> None:
        """Set the actuators for the next control period (clipped to what the car can do)."""
        self.steer_command = min(max(float(steer), -MAX_STEER), MAX_STEER)
        self.brake_command = min(max(float(brake), 0.0), MAX_BRAKE)

    def before_step(self, dt: float) -> None:
        """The low-level loops, once per physics step: the brakes, or the speed hold (a PI
        loop on the chassis speed, which the tyres' slip in turns would otherwise let drop)."""
        if self.asleep:
            return
        speed = self.speed()
        self._drag = ROLLING_DRAG * min(max((speed - 0.5) / 1.0, 0.0), 1.0)
        held = self.brake_command > 0 or self.reference_speed <= 0
        if held:
            self.reference_speed = max(0.0, speed) if self.brake_command > 0 else 0.0
            self._hold_error = self._hold_push = 0.0
        else:
            error = self.reference_speed - speed
            self._hold_error += SPEED_HOLD_I * error * dt
            self._hold_push = SPEED_HOLD_P * error
        self._drive()
        self._still = self._still + dt if held and abs(speed) < STILL_SPEED else 0.0
        if self._still >= STILL_TIME:
            p = pybullet()
            p.changeDynamics(
                self.body, -1, activationState=p.ACTIVATION_STATE_SLEEP, physicsClientId=self.cid
            )
            self.asleep = True

    def _drive(self) -> None:
        """Steering: the hinges at the Ackermann angles of the commanded mean angle (each front
        wheel rolls round the same centre). Braking: each wheel's motor aims at standstill with
        at most the torque that, with the rolling drag, realises the commanded deceleration
        (so it acts at once, and holds the car once stopped).
        Otherwise rear-wheel drive holds the reference speed and the front wheels roll freely."""
        p = pybullet()
        curvature = math.tan(self.steer_command) / WHEELBASE
        if self.brake_command > 0:
            decel = max(self.brake_command - self._drag, 0.0)
            torque = decel * self._brake_torque_per_decel
            targets = [0.0] * len(_WHEELS)
            forces = [torque] * len(_WHEELS)
        else:
            wheel_speed = (self.reference_speed + self._hold_push + self._hold_error) / WHEEL_RADIUS
            spread = TRACK / 2 * curvature  # a differential: the inner wheel turns slower
            targets = [wheel_speed * (1 - spread), wheel_speed * (1 + spread), 0.0, 0.0]
            forces = [DRIVE_TORQUE, DRIVE_TORQUE, 0.0, 0.0]
        # PyBullet keeps motor settings from step to step: send only what changed (the steering
        # changes once per control period, the brakes' torques rarely).
        wheels = (tuple(targets), tuple(forces))
        if wheels != self._sent_wheels:
            p.setJointMotorControlArray(
                self.body,
                _WHEELS,
                p.VELOCITY_CONTROL,
                targetVelocities=targets,
                forces=forces,
                physicsClientId=self.cid,
            )
            self._sent_wheels = wheels
        if curvature != self._sent_curvature:
            p.setJointMotorControlArray(
                self.body,
                _STEERING,
                p.POSITION_CONTROL,
                targetPositions=_ackermann(curvature),
                forces=[STEER_TORQUE] * 2,
                positionGains=[STEER_GAIN] * 2,
                physicsClientId=self.cid,
            )
            self._sent_curvature = curvature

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


def _ackermann(curvature: float) -> list[float]:
    """The left and right steering hinge angles that turn about one centre at `curvature`
    (1/m, positive to the left) from the rear axle's centre."""
    half = TRACK / 2
    return [
        math.atan(WHEELBASE * curvature / (1 - half * curvature)),
        math.atan(WHEELBASE * curvature / (1 + half * curvature)),
    ]
