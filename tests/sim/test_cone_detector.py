"""The CNN cone detector: near cones found with a fair distance, far ones missed, errors that
depend on the scene, and a deterministic training run."""

import math

import numpy as np

from cegis.runtime.sim.camera import CameraSpec
from cegis.runtime.sim.perception.cone_detector import ConeModel, shipped_model
from cegis.runtime.sim.perception.cone_training import blockade_world, place_ego, train

CAMERA = CameraSpec(width=128, height=96)


def _estimate(model, world, distance):
    place_ego(world, distance, 0.0, 0.0)
    box = model.box(world.render(CAMERA).rgb)
    return math.inf if box is None else model.distance_of(box[2] - box[0] + 1, CAMERA.height)


def test_near_cones_are_found_and_far_ones_missed():
    model = shipped_model()
    world = blockade_world(hue=0.6, yaw=0.0, traffic_shift=0.0)
    for distance in (4.0, 8.0, 15.0):
        assert abs(_estimate(model, world, distance) - distance) < 0.35 * distance
    assert _estimate(model, world, 90.0) == math.inf


def test_an_orange_car_behind_the_cones_changes_the_estimate():
    model = shipped_model()
    blue = _estimate(model, blockade_world(0.6, 0.0, 0.0), 10.0)
    orange = _estimate(model, blockade_world(0.07, 0.0, 0.0), 10.0)
    assert orange < blue - 1.0


def test_tiny_training_run_is_deterministic_and_loads_back(tmp_path):
    first = train(seed=5, frames=8, epochs=1, channels=(4, 4))
    again = train(seed=5, frames=8, epochs=1, channels=(4, 4))
    for key, value in first.net.state_dict().items():
        np.testing.assert_array_equal(value.numpy(), again.net.state_dict()[key].numpy())
    assert first.distance == again.distance
    path = tmp_path / "cones.pt"
    first.save(path)
    loaded = ConeModel.load(path)
    rgb = np.zeros((48, 64, 3), np.uint8)
    assert loaded.box(rgb) == first.box(rgb)
    assert loaded.info["seed"] == 5
