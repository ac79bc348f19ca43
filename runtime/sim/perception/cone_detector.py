"""`cone_detector`: the front camera image -> a small CNN that finds cone pixels -> the bounding
box of the detected pixels -> distance to the cones from the box height; +inf when the network
finds no cone (too far, too small, or simply missed).

The distance comes from the box height h (rows) through h = a / (d + c) + e (pinhole geometry:
a = focal length x cone height, c the camera's distance behind the bumper, e the rounding of a
box to whole rows), fitted on the training frames' true boxes. The network decides which
pixels are cones, so anything cone-coloured near the cones (an orange broken-down car) can
stretch the box and shorten d_hat: errors that come from the images, as in the paper's case
study II.

Two trained detectors ship, the same network and scene distribution on different amounts of
data: `cone_detector` (2,000 frames) and `cone_detector_400` (400 frames, which reads red and
orange broken cars at about half their distance at every range; docs/case-studies.md).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.sim.camera import CameraSpec
from cegis.runtime.sim.perception.base import CameraModule, Sensors

MIN_PIXELS = 3  # fewer detected pixels than this is no detection
MIN_BOX_HEIGHT = 2  # px: a box one row tall has no size to measure a distance from


@dataclass
class ConeModel:
    """A trained detector: the network, the box-to-distance fit, and how it was trained."""

    net: object  # ConeNet
    distance: tuple[float, float, float]  # (a, c, e): box height h = a / (d + c) + e
    reference_height: int  # image height the fit was made at; box heights scale with it
    threshold: float = 0.5
    info: dict = field(default_factory=dict)

    def box(self, rgb: np.ndarray) -> tuple[int, int, int, int] | None:
        """(top, left, bottom, right) of the detected cone pixels, or None."""
        import torch

        from cegis.runtime.sim.perception.cone_net import to_tensor

        with torch.no_grad():
            logits = self.net(to_tensor(rgb))[0].numpy()
        mask = logits > math.log(self.threshold / (1 - self.threshold))
        if mask.sum() < MIN_PIXELS:
            return None
        rows = np.flatnonzero(mask.any(axis=1))
        cols = np.flatnonzero(mask.any(axis=0))
        if rows[-1] - rows[0] + 1 < MIN_BOX_HEIGHT:
            return None
        return int(rows[0]), int(cols[0]), int(rows[-1]), int(cols[-1])

    def read(self, rgb: np.ndarray) -> float:
        """d_hat of one image (m, from the ego's front bumper to the cone line), or +inf."""
        box = self.box(rgb)
        if box is None:
            return math.inf
        top, _, bottom, _ = box
        return self.distance_of(bottom - top + 1, rgb.shape[0])

    def distance_of(self, box_height: float, image_height: int) -> float:
        """The distance at which the cones would make a box `box_height` rows tall."""
        a, c, e = self.distance
        h = box_height * self.reference_height / image_height
        return max(a / (h - e) - c, 0.0) if h > e else math.inf

    def save(self, path: Path) -> None:
        import torch

        torch.save(
            {
                "state_dict": self.net.state_dict(),
                "channels": list(self.net_channels()),
                "distance": list(self.distance),
                "reference_height": self.reference_height,
                "threshold": self.threshold,
                "info": self.info,
            },
            path,
        )

    def net_channels(self) -> tuple[int, ...]:
        convs = [m for m in self.net.layers if hasattr(m, "out_channels")]
        return tuple(m.out_channels for m in convs[:-1])

    @classmethod
    def load(cls, source: Path | Traversable) -> ConeModel:
        import torch

        from cegis.runtime.sim.perception.cone_net import ConeNet

        with source.open("rb") as stream:
            record = torch.load(stream, weights_only=True)
        net = ConeNet(tuple(record["channels"]))
        net.load_state_dict(record["state_dict"])
        net.eval()
        return cls(
            net,
            tuple(record["distance"]),
            int(record["reference_height"]),
            float(record["threshold"]),
            dict(record["info"]),
        )


def shipped_file(weights: str) -> Traversable:
    """The package's weights file of that name (runtime/sim/weights/)."""
    return resources.files("cegis.runtime.sim").joinpath("weights", weights)


@cache
def shipped_model(weights: str = "cone_detector.pt") -> ConeModel:
    """Shipped weights (a file in runtime/sim/weights/), loaded once per process."""
    import torch

    torch.set_num_threads(1)  # episodes run in parallel worker processes: one thread each
    try:
        return ConeModel.load(shipped_file(weights))
    except (OSError, KeyError, RuntimeError) as error:
        raise CegisError(f"cannot load the cone detector weights {weights}: {error}") from error


class ConeDetector(CameraModule):
    """d_hat (m, from the ego's front bumper to the cone line) or +inf, by the weights named in
    `weights`."""

    default_camera = CameraSpec(width=128, height=96)
    weights = "cone_detector.pt"

    def __init__(self, options: Mapping[str, float] | None = None) -> None:
        super().__init__(options)
        self.model = shipped_model(self.weights)

    def estimate(self, sensors: Sensors) -> float:
        return self.model.read(sensors.frame.rgb)


class ConeDetector400(ConeDetector):
    """`cone_detector_400`: the same detector trained on 400 frames (the colour-confused one)."""

    weights = "cone_detector_400.pt"
