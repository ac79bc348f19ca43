"""`lane_camera`: a classical lane-boundary detector on the front camera image and a regression
from what it detects to the offset from the lane centre (d_hat).

Per image: a paint mask (pixels much brighter than the asphalt), per image row the nearest paint
run left and right of the image centre, each projected onto the road plane through the known
camera (inverse perspective), a robust straight-line fit per side, and their common direction
(the vanishing point on the horizon, the heading cue). d is nearly linear in (left offset,
right offset, direction); the regression is a trimmed least-squares fit on rendered frames
(`lane_calibration.calibrate`, recorded seed); any resolution works. Near d = theta = 0 the
error is millimetres to centimetres; far out (large heading or offset) the boundary tracker
loses a side or follows the neighbour lane's line and the estimate jumps by half or a whole
lane width: the failures a surrogate must learn.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.sim.camera import CameraSpec, Frame
from cegis.runtime.sim.perception.base import CameraModule, Sensors

WEIGHTS = "lane_camera.json"
MIN_POINTS = 4  # rows needed to fit a boundary line
NEAR, FAR = 2.0, 25.0  # m: the stretch of road whose paint is used
TRACK_TOLERANCE = 0.5  # m: how far a boundary may move from one image row to the next


@dataclass(frozen=True)
class Boundary:
    """A fitted boundary on the road plane, in the camera's frame (X forward, Y left, m):
    Y = offset + slope * X. `slope` is the tangent of the line's direction, i.e. where its
    vanishing point lies on the horizon."""

    offset: float
    slope: float
    points: int


@dataclass(frozen=True)
class LaneFeatures:
    left: Boundary | None
    right: Boundary | None

    def vector(self, side: str) -> np.ndarray | None:
        """The regression inputs of model `side` ("both", "left", "right"), None if missing."""
        if side == "both" and self.left and self.right:
            vanishing = (self.left.slope + self.right.slope) / 2
            return np.array([1.0, self.left.offset, self.right.offset, vanishing])
        line = self.left if side == "left" else self.right if side == "right" else None
        if line is None:
            return None
        return np.array([1.0, line.offset, line.slope])


def detect(frame: Frame) -> LaneFeatures:
    """The left and right boundaries of the ego lane as seen in `frame`."""
    camera = frame.camera
    gray = frame.rgb.astype(np.float32).mean(axis=2)
    f = camera.focal
    pitch = math.radians(camera.pitch)
    v = (np.arange(camera.height) + 0.5 - camera.height / 2) / f
    u = (np.arange(camera.width) + 0.5 - camera.width / 2) / f
    down = v * math.cos(pitch) + math.sin(pitch)  # of each row's ray, per unit of depth
    forward = math.cos(pitch) - v * math.sin(pitch)
    rows = np.flatnonzero(down > 1e-6)
    distance = np.full(camera.height, np.inf)
    distance[rows] = camera.mount_height * forward[rows] / down[rows]
    rows = rows[(distance[rows] >= NEAR) & (distance[rows] <= FAR)]
    if rows.size == 0:
        return LaneFeatures(None, None)
    ground = gray[rows]
    road = float(np.median(ground))
    brightest = float(ground.max())
    if brightest - road < 40:
        return LaneFeatures(None, None)
    mask = ground > road + 0.45 * (brightest - road)
    # Lateral position of each run: the ray through (u, v) meets the road at depth x.
    run_rows, centres = _run_centres(mask, u)
    lateral = (-centres * camera.mount_height / down[rows][run_rows]).tolist()
    per_row: list[list[float]] = [[] for _ in rows]
    for i, y in zip(run_rows.tolist(), lateral, strict=True):
        per_row[i].append(y)
    tracks: dict[str, list[tuple[float, float]]] = {"left": [], "right": []}
    depths = distance[rows].tolist()
    for i in range(len(rows) - 1, -1, -1):  # from near to far
        x, candidates = depths[i], per_row[i]
        for side, points in tracks.items():
            candidate = _follow(points, x, candidates, side)
            if candidate is not None:
                points.append((x, candidate))
    return LaneFeatures(_fit(tracks["left"]), _fit(tracks["right"]))


def _follow(
    points: list[tuple[float, float]], x: float, lateral: list[float], side: str
) -> float | None:
    """The run of this row that continues a boundary track: at first the nearest run on the
    track's side of the image centre, then the run nearest to the track's extrapolation (the
    sliding-window tracking of classical lane finders), if it lies close enough."""
    if not lateral:
        return None
    if not points:
        if side == "left":
            own = [y for y in lateral if y > 0]
            return min(own) if own else None
        own = [y for y in lateral if y <= 0]
        return max(own) if own else None
    predicted = points[-1][1]
    if len(points) >= 3:  # extrapolate the least-squares line through the last few points
        xs = [p[0] for p in points[-8:]]
        ys = [p[1] for p in points[-8:]]
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        sxx = sum([(a - mx) ** 2 for a in xs])
        if sxx > 0:
            slope = sum([(a - mx) * (b - my) for a, b in zip(xs, ys, strict=True)]) / sxx
            predicted = my + slope * (x - mx)
    nearest = min(lateral, key=lambda y: abs(y - predicted))
    return nearest if abs(nearest - predicted) <= TRACK_TOLERANCE else None


def _run_centres(mask: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The runs of True in the mask's rows, as (row index, centre in normalised u) in row
    order, leaving out runs cut by the image border (their centre is not the stripe's)."""
    edges = np.diff(np.pad(mask, ((0, 0), (1, 1))).astype(np.int8), axis=1)
    rows, starts = np.nonzero(edges == 1)
    _, ends = np.nonzero(edges == -1)
    ends = ends - 1
    inside = (starts > 0) & (ends < mask.shape[1] - 1)
    return rows[inside], (cols[starts[inside]] + cols[ends[inside]]) / 2


def _fit(points: list[tuple[float, float]]) -> Boundary | None:
    """Weighted least-squares line Y = a + b X (weights 1/X: a pixel spans more road far away),
    refitted without the points far off the first fit."""
    if len(points) < MIN_POINTS:
        return None
    data = np.asarray(points)
    x, y = data[:, 0], data[:, 1]
    for _ in range(3):
        w = 1.0 / x
        design = np.stack([np.ones_like(x), x], axis=1) * w[:, None]
        (a, b), *_ = np.linalg.lstsq(design, y * w, rcond=None)
        residual = np.abs(y - (a + b * x)) * w
        keep = residual <= max(3 * float(np.median(residual)), 0.01)
        if keep.all() or keep.sum() < MIN_POINTS:
            break
        x, y = x[keep], y[keep]
    return Boundary(float(a), float(b), int(len(x)))


@dataclass(frozen=True)
class Calibration:
    """Least-squares weights of the three regressions and how they were obtained."""

    weights: Mapping[str, tuple[float, ...]]
    info: Mapping[str, object]

    def predict(self, features: LaneFeatures) -> float | None:
        for side in ("both", "left", "right"):
            x = features.vector(side)
            if x is not None and side in self.weights:
                return float(x @ np.asarray(self.weights[side]))
        return None

    def to_json(self) -> dict:
        return {"weights": {k: list(v) for k, v in self.weights.items()}, **self.info}

    @classmethod
    def load(cls, path: Path | None = None) -> Calibration:
        if path is None:
            text = resources.files("cegis.runtime.sim").joinpath("weights", WEIGHTS).read_text()
        else:
            text = Path(path).read_text()
        record = json.loads(text)
        weights = {k: tuple(float(x) for x in v) for k, v in record.pop("weights").items()}
        return cls(weights, record)


class LaneCamera(CameraModule):
    """d_hat from the front camera; holds its last estimate when it sees no boundary at all
    (0 before the first detection). Option `calibration`: not supported from a scenario; the
    shipped calibration is in weights/lane_camera.json."""

    default_camera = CameraSpec(width=128, height=96)

    def __init__(self, options: Mapping[str, float] | None = None) -> None:
        super().__init__(options)
        try:
            self.calibration = Calibration.load()
        except (OSError, KeyError, ValueError) as error:
            raise CegisError(f"lane_camera: cannot read its calibration: {error}") from error
        self.last = 0.0

    def reset(self) -> None:
        self.last = 0.0

    def estimate(self, sensors: Sensors) -> float:
        value = self.calibration.predict(detect(sensors.frame))
        if value is not None:
            self.last = value
        return self.last
