"""The ego's front camera: a pinhole camera on the roof, rendered by TinyRenderer (CPU).

A `CameraSpec` is what a perception module asks for; `render` returns a `Frame` with the RGB
image and PyBullet's segmentation mask (the body id of every pixel: free ground truth for
training detectors, never given to a detector at run time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cegis.runtime.sim.client import pybullet
from cegis.runtime.sim.vehicle import Pose


@dataclass(frozen=True)
class CameraSpec:
    """Image size (pixels), vertical field of view (deg), mount height (m) above the road, how
    far ahead of the rear axle (m), and pitch (deg, positive looks down)."""

    width: int = 160
    height: int = 120
    fov: float = 45.0
    mount_height: float = 1.3
    mount_ahead: float = 1.6
    pitch: float = 8.0
    near: float = 0.3
    far: float = 300.0

    def resized(self, width: int, height: int) -> CameraSpec:
        return CameraSpec(
            width,
            height,
            self.fov,
            self.mount_height,
            self.mount_ahead,
            self.pitch,
            self.near,
            self.far,
        )

    @property
    def focal(self) -> float:
        """Focal length in pixels (same horizontally and vertically: square pixels)."""
        return self.height / 2 / math.tan(math.radians(self.fov) / 2)


@dataclass
class Frame:
    """One rendered image: rgb (H, W, 3) uint8 and segmentation (H, W) int body ids."""

    rgb: np.ndarray
    segmentation: np.ndarray
    camera: CameraSpec


def render(cid: int, camera: CameraSpec, pose: Pose) -> Frame:
    """The image the camera on a car at `pose` sees."""
    p = pybullet()
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    eye = (pose.x + camera.mount_ahead * c, pose.y + camera.mount_ahead * s, camera.mount_height)
    pitch = math.radians(camera.pitch)
    forward = (c * math.cos(pitch), s * math.cos(pitch), -math.sin(pitch))
    target = tuple(e + f for e, f in zip(eye, forward, strict=True))
    up = (c * math.sin(pitch), s * math.sin(pitch), math.cos(pitch))
    view = p.computeViewMatrix(eye, target, up, physicsClientId=cid)
    projection = p.computeProjectionMatrixFOV(
        camera.fov, camera.width / camera.height, camera.near, camera.far, physicsClientId=cid
    )
    _, _, rgba, _, seg = p.getCameraImage(
        camera.width,
        camera.height,
        view,
        projection,
        shadow=0,
        renderer=p.ER_TINY_RENDERER,
        physicsClientId=cid,
    )
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)[:, :, :3]
    return Frame(
        rgb.copy(), np.asarray(seg, dtype=np.int32).reshape(camera.height, camera.width), camera
    )
