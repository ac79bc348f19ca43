"""Training a cone detector on rendered frames (`cegis train-perception cone_detector`, or
`cone_detector_400`: the same training on fewer frames).

Scene distribution (all from one seed), per world: the broken car's hue ~ U(0, 1) and yaw ~
U(-0.6, 0.6) rad, traffic shifted along its lane by ~ U(0, 30) m; per frame in that world: the
ego's distance to the cones ~ U(2, 70) m, lateral offset ~ U(-0.4, 0.4) m, heading ~ U(-0.04,
0.04) rad. Labels are PyBullet's segmentation mask (the cones' body ids): pixel-exact, free.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.sim import client
from cegis.runtime.sim.camera import CameraSpec
from cegis.runtime.sim.perception.cone_detector import MIN_BOX_HEIGHT, ConeModel
from cegis.runtime.sim.vehicle import FRONT_OVERHANG, WHEELBASE
from cegis.runtime.sim.world import AgentSetup
from cegis.runtime.sim.worlds import ConeBlockade

FRAMES_PER_WORLD = 4
DISTANCE = (2.0, 70.0)


@dataclass
class Frames:
    images: np.ndarray  # (N, H, W, 3) uint8
    masks: np.ndarray  # (N, H, W) bool: cone pixels
    distances: np.ndarray  # (N,) m, front bumper to cone line


def blockade_world(hue: float, yaw: float, traffic_shift: float) -> ConeBlockade:
    cid = client.reset(ConeBlockade.physics_dt)
    agents = [
        AgentSetup("ego", "Car", {"lane": 0, "speed": 0.0}),
        AgentSetup("blockade", "Blockade", {"car_hue": hue, "car_yaw": yaw}, ("ahead", "ego", 50)),
    ]
    world = ConeBlockade(cid, {"traffic_speed": 1.0}, agents)
    world.advance(traffic_shift)  # the traffic moves 1 m/s: shifts it by traffic_shift m
    return world


def place_ego(world: ConeBlockade, distance: float, offset: float, heading: float) -> None:
    p = client.pybullet()
    x = world.cone_x - distance - WHEELBASE - FRONT_OVERHANG
    y = world.road.lane_center(0) + offset
    p.resetBasePositionAndOrientation(
        world.ego.body,
        (x, y, 0.0),
        p.getQuaternionFromEuler((0, 0, heading)),
        physicsClientId=world.cid,
    )


def render_frames(
    seed: int, frames: int, camera: CameraSpec, progress: Callable[[int, int], None] | None = None
) -> Frames:
    rng = np.random.default_rng(seed)
    images, masks, distances = [], [], []
    while len(images) < frames:
        world = blockade_world(
            float(rng.uniform(0, 1)), float(rng.uniform(-0.6, 0.6)), float(rng.uniform(0, 30))
        )
        cones = np.asarray(world.cone_bodies)
        for _ in range(min(FRAMES_PER_WORLD, frames - len(images))):
            distance = float(rng.uniform(*DISTANCE))
            place_ego(
                world, distance, float(rng.uniform(-0.4, 0.4)), float(rng.uniform(-0.04, 0.04))
            )
            frame = world.render(camera)
            images.append(frame.rgb)
            masks.append(np.isin(frame.segmentation & ((1 << 24) - 1), cones))
            distances.append(distance)
            if progress:
                progress(len(images), frames)
    return Frames(np.stack(images), np.stack(masks), np.asarray(distances))


def fit_distance(frames: Frames) -> tuple[float, float, float]:
    """(a, c, e) of the box height model h = a / (d + c) + e from the frames' true boxes: a
    pinhole camera sees a cone of height H at depth z as f H / z pixels, the camera sits c m
    behind the bumper, and a box counted in whole rows is e rows taller on average. c is chosen
    on a grid, a and e by least squares; boxes cut by the image border or shorter than
    MIN_BOX_HEIGHT are left out."""
    heights, distances = [], []
    for mask, distance in zip(frames.masks, frames.distances, strict=True):
        rows = np.flatnonzero(mask.any(axis=1))
        if rows.size and rows[-1] < mask.shape[0] - 1 and rows[-1] - rows[0] + 1 >= MIN_BOX_HEIGHT:
            heights.append(rows[-1] - rows[0] + 1)
            distances.append(distance)
    if len(set(distances)) < 3:
        raise CegisError("too few training frames show cones to fit the box-to-distance model")
    h, d = np.asarray(heights, dtype=float), np.asarray(distances)
    best = None
    for c in np.linspace(0.0, 6.0, 61):
        design = np.stack([1.0 / (d + c), np.ones_like(d)], axis=1)
        (a, e), *_ = np.linalg.lstsq(design, h, rcond=None)
        error = float(np.sum((design @ (a, e) - h) ** 2))
        if best is None or error < best[0]:
            best = (error, float(a), float(c), float(e))
    return best[1], best[2], best[3]


def train(
    module: str = "cone_detector",
    seed: int = 0,
    frames: int = 400,
    epochs: int = 20,
    camera: CameraSpec | None = None,
    channels: tuple[int, ...] | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> ConeModel:
    """Render `frames` frames, train the network on them, fit the distance; deterministic.
    `module` is the registered name the result is for (its recorded command names it)."""
    import torch

    from cegis.runtime.sim.perception.cone_net import CHANNELS, ConeNet, to_tensor

    camera = camera or CameraSpec(width=128, height=96)
    data = render_frames(
        seed, frames, camera, (lambda i, n: progress("render", i, n)) if progress else None
    )
    torch.manual_seed(seed)
    net = ConeNet(channels or CHANNELS)
    images = to_tensor(data.images)
    targets = torch.from_numpy(data.masks.astype(np.float32))
    positive = float(targets.mean())
    loss_fn = torch.nn.BCEWithLogitsLoss(
        pos_weight=torch.tensor(min(20.0, 0.1 / max(positive, 1e-6)))
    )
    optimiser = torch.optim.Adam(net.parameters(), lr=3e-3)
    order = torch.Generator().manual_seed(seed)
    batch = 16
    for epoch in range(epochs):
        permutation = torch.randperm(len(images), generator=order)
        for start in range(0, len(images), batch):
            index = permutation[start : start + batch]
            optimiser.zero_grad()
            loss = loss_fn(net(images[index]), targets[index])
            loss.backward()
            optimiser.step()
        if progress:
            progress("train", epoch + 1, epochs)
    net.eval()
    info = {
        "seed": seed,
        "frames": frames,
        "epochs": epochs,
        "camera": {
            "width": camera.width,
            "height": camera.height,
            "fov": camera.fov,
            "pitch": camera.pitch,
        },
        "distribution": {
            "car_hue": [0, 1],
            "car_yaw_rad": [-0.6, 0.6],
            "traffic_shift_m": [0, 30],
            "distance_m": list(DISTANCE),
            "offset_m": [-0.4, 0.4],
            "heading_rad": [-0.04, 0.04],
        },
        "final_loss": float(loss.detach()),
        # The last bits of the weights depend on torch's build, its thread count (sums are split
        # by thread) and the CPU's instruction set (kernels are chosen by it).
        "torch": str(torch.__version__),
        "threads": torch.get_num_threads(),
        "command": f"cegis train-perception {module} --seed {seed} --frames {frames} "
        f"--epochs {epochs} --threads {torch.get_num_threads()}",
    }
    return ConeModel(net, fit_distance(data), camera.height, 0.5, info)
