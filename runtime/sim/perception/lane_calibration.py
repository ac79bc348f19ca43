"""Calibrating `lane_camera`'s regression on rendered frames (`cegis train-perception lane_camera`).

Scene distribution (all from one seed): the ego in a random lane of a 3-lane road of 3.5 m
lanes, offset d ~ U(-0.6, 0.6) m, heading theta ~ U(-0.15, 0.15) rad, position along the road
~ U(0, 150) m (the phase of the dashes), light ~ U(0.8, 1.2) (one world per light level).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from cegis.runtime.sim import client
from cegis.runtime.sim.camera import CameraSpec
from cegis.runtime.sim.perception.lane_camera import Calibration, LaneFeatures, detect
from cegis.runtime.sim.vehicle import Pose
from cegis.runtime.sim.world import AgentSetup
from cegis.runtime.sim.worlds import StraightRoad

D_RANGE = 0.6
THETA_RANGE = 0.15
LIGHTS = 4


def render_lane_frame(
    world: StraightRoad, camera: CameraSpec, lane: int, x: float, d: float, theta: float
):
    """The frame the ego camera sees with the ego's rear axle at (x, lane centre + d), yaw theta."""
    pose = Pose(x, world.road.lane_center(lane) + d, theta)
    p = client.pybullet()
    p.resetBasePositionAndOrientation(
        world.ego.body,
        (pose.x, pose.y, 0.0),
        p.getQuaternionFromEuler((0, 0, pose.yaw)),
        physicsClientId=world.cid,
    )
    return world.render(camera)


def lane_world(light: float) -> StraightRoad:
    cid = client.reset(StraightRoad.physics_dt)
    ego = AgentSetup("ego", "Car", {"lane": 1})
    return StraightRoad(cid, {"lanes": 3, "lane_width": 3.5, "light": light}, [ego])


def calibrate(
    seed: int = 0,
    frames: int = 400,
    camera: CameraSpec | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Calibration:
    """Fit the three regressions (both boundaries, left only, right only) to rendered frames."""
    camera = camera or CameraSpec(width=128, height=96)
    rng = np.random.default_rng(seed)
    rows: dict[str, list[np.ndarray]] = {"both": [], "left": [], "right": []}
    targets: dict[str, list[float]] = {"both": [], "left": [], "right": []}
    per_light = -(-frames // LIGHTS)
    done = 0
    for light in rng.uniform(0.8, 1.2, LIGHTS):
        world = lane_world(float(light))
        for _ in range(min(per_light, frames - done)):
            lane = int(rng.integers(0, 3))
            d = float(rng.uniform(-D_RANGE, D_RANGE))
            theta = float(rng.uniform(-THETA_RANGE, THETA_RANGE))
            x = float(rng.uniform(0, 150))
            features: LaneFeatures = detect(render_lane_frame(world, camera, lane, x, d, theta))
            for side in rows:
                vector = features.vector(side)
                if vector is not None:
                    rows[side].append(vector)
                    targets[side].append(d)
            done += 1
            if progress:
                progress(done, frames)
    weights, residuals = {}, {}
    for side, data in rows.items():
        if len(data) >= 10:
            solution, rms = trimmed_least_squares(np.asarray(data), np.asarray(targets[side]))
            weights[side] = tuple(float(w) for w in solution)
            residuals[side] = rms
    info = {
        "seed": seed,
        "frames": frames,
        "camera": {
            "width": camera.width,
            "height": camera.height,
            "fov": camera.fov,
            "pitch": camera.pitch,
            "mount_height": camera.mount_height,
        },
        "distribution": {
            "d": [-D_RANGE, D_RANGE],
            "theta": [-THETA_RANGE, THETA_RANGE],
            "x": [0, 150],
            "light": [0.8, 1.2],
            "lanes": 3,
            "lane_width": 3.5,
        },
        "samples": {side: len(data) for side, data in rows.items()},
        "inlier_rms_m": residuals,
        "command": f"cegis train-perception lane_camera --seed {seed} --frames {frames}",
    }
    return Calibration(weights, info)


def trimmed_least_squares(
    x: np.ndarray, y: np.ndarray, keep: float = 0.85
) -> tuple[np.ndarray, float]:
    """Least squares refitted on the `keep` fraction of best-fitting samples (frames where the
    detector locked onto the wrong line would otherwise drag the fit); returns the weights and
    the inliers' RMS error."""
    chosen = np.arange(len(y))
    for _ in range(3):
        solution, *_ = np.linalg.lstsq(x[chosen], y[chosen], rcond=None)
        residual = np.abs(x @ solution - y)
        chosen = np.argsort(residual)[: max(len(solution), int(keep * len(y)))]
    rms = float(np.sqrt(np.mean((x[chosen] @ solution - y[chosen]) ** 2)))
    return solution, rms


def error_grid(
    offsets: Sequence[float],
    headings: Sequence[float],
    positions: Sequence[float] = (10.0, 31.0, 52.0, 73.0),
    camera: CameraSpec | None = None,
    calibration: Calibration | None = None,
) -> np.ndarray:
    """Worst absolute error of d_hat (m) over a few positions along the road (dash phases), per
    (heading, offset): rows follow `headings`, columns `offsets`; lane 1, light 1."""
    camera = camera or CameraSpec(width=128, height=96)
    calibration = calibration or Calibration.load()
    world = lane_world(1.0)
    table = np.zeros((len(headings), len(offsets)))
    for i, theta in enumerate(headings):
        for j, d in enumerate(offsets):
            errors = []
            for x in positions:
                features = detect(render_lane_frame(world, camera, 1, x, d, theta))
                estimate = calibration.predict(features)
                errors.append(math.inf if estimate is None else abs(estimate - d))
            table[i, j] = max(errors)
    return table
