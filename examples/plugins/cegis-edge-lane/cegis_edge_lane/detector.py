"""The gradient-edge lane detector of the edge_lane plugin."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from cegis.runtime.sim.perception.base import CameraModule, Sensors
from cegis_edge_lane import LOOK_AHEAD


class EdgeLaneCamera(CameraModule):
    """d_hat: minus the mean lateral position of the nearest strong brightness edge on each side
    of the image centre (the inner edges of the two boundary stripes), in a band of rows
    `look_ahead` metres ahead; camera geometry only, no regression. Holds its last value when
    a side is missing."""

    known_options = ("width", "height", "look_ahead")

    def __init__(self, options: Mapping[str, float] | None = None) -> None:
        super().__init__(options)
        self.look_ahead = LOOK_AHEAD.value(self.options, "edge_lane_camera")
        self.last = 0.0

    def reset(self) -> None:
        self.last = 0.0

    def estimate(self, sensors: Sensors) -> float:
        camera = sensors.frame.camera
        gray = sensors.frame.rgb.astype(np.float32).mean(axis=2)
        pitch = math.radians(camera.pitch)
        f = camera.focal
        # The image row that sees the road `look_ahead` m ahead, and a band of 3 rows around it.
        angle = math.atan2(camera.mount_height, self.look_ahead) - pitch
        row = int(round(camera.height / 2 + f * math.tan(angle)))
        band = gray[max(row - 1, 0) : min(row + 2, camera.height)].mean(axis=0)
        edges = np.diff(band)
        u = (np.arange(camera.width - 1) + 1.0 - camera.width / 2) / f
        down = (row + 0.5 - camera.height / 2) / f * math.cos(pitch) + math.sin(pitch)
        lateral = -u * camera.mount_height / down
        strength = np.abs(edges)
        strong = strength > 0.5 * max(float(strength.max()), 1.0)
        left = lateral[strong & (lateral > 0)]
        right = lateral[strong & (lateral < 0)]
        if left.size == 0 or right.size == 0:
            return self.last
        self.last = float(-(left.min() + right.max()) / 2)
        return self.last
