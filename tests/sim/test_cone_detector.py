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


def test_an_orange_car_behind_near_cones_changes_the_estimate():
    # The paper's insight (a): a broken car of the cones' colour confuses the detector (the
    # shipped one within about 6 m, docs/case-studies.md), here by more than a metre at 4 m.
    model = shipped_model()
    blue = _estimate(model, blockade_world(0.6, 0.0, 0.0), 4.0)
    orange = _estimate(model, blockade_world(0.07, 0.0, 0.0), 4.0)
    assert orange < blue - 1.0


def test_tiny_training_run_is_deterministic_and_loads_back(tmp_path):
    import torch

    from cegis.runtime.sim.perception.cone_net import to_tensor

    first = train(seed=5, frames=8, epochs=1, channels=(4, 4))
    again = train(seed=5, frames=8, epochs=1, channels=(4, 4))
    for key, value in first.net.state_dict().items():
        np.testing.assert_array_equal(value.numpy(), again.net.state_dict()[key].numpy())
    assert first.distance == again.distance
    path = tmp_path / "cones.pt"
    first.save(path)
    loaded = ConeModel.load(path)
    # The loaded network computes what the trained one does, on a real frame with cones in it.
    world = blockade_world(hue=0.6, yaw=0.0, traffic_shift=0.0)
    place_ego(world, 8.0, 0.0, 0.0)
    rgb = world.render(CAMERA).rgb
    with torch.no_grad():
        trained, back = first.net(to_tensor(rgb)), loaded.net(to_tensor(rgb))
    assert float(trained.std()) > 0 and torch.equal(trained, back)
    assert (loaded.distance, loaded.reference_height, loaded.threshold) == (
        first.distance,
        first.reference_height,
        first.threshold,
    )
    assert loaded.info["seed"] == 5 and loaded.info["threads"] == torch.get_num_threads()
    # The shipped detector keeps its detection through a save and a load.
    shipped_model().save(tmp_path / "shipped.pt")
    box = shipped_model().box(rgb)
    assert box is not None and ConeModel.load(tmp_path / "shipped.pt").box(rgb) == box
