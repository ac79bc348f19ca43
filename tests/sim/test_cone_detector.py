"""The CNN cone detectors: near cones found with a fair distance, far ones missed, errors that
depend on the scene and on the training data, a deterministic training run, and each registered
detector reading its own weights file."""

import math

import numpy as np
import pytest

from cegis.commands.train_perception import FRAMES
from cegis.runtime.builtins import BUILTINS
from cegis.runtime.registry import load_factory
from cegis.runtime.sim.camera import CameraSpec
from cegis.runtime.sim.perception.cone_detector import ConeModel, shipped_file, shipped_model
from cegis.runtime.sim.perception.cone_training import blockade_world, place_ego, train

CAMERA = CameraSpec(width=128, height=96)
DETECTORS = [m for m in BUILTINS.perception if m.name.startswith("cone_detector")]


def _estimate(model, world, distance):
    place_ego(world, distance, 0.0, 0.0)
    return model.read(world.render(CAMERA).rgb)


@pytest.mark.parametrize("info", DETECTORS, ids=lambda info: info.name)
def test_each_detector_reads_its_own_weights_and_records_the_command_that_remakes_them(info):
    (data,) = info.data
    weights = data.removeprefix("cegis.runtime.sim:weights/")
    module = load_factory(info.factory)({})
    assert module.weights == weights and module.model is shipped_model(weights)
    assert shipped_file(weights).is_file()
    # The file was made by train-perception with its defaults for this module: the command
    # recorded inside it is what `cegis train-perception NAME --replace-shipped` runs.
    assert module.model.info["command"] == (
        f"cegis train-perception {info.name} --seed 0 --frames {FRAMES[info.name]} "
        "--epochs 20 --threads 1"
    )


def test_the_400_frame_detector_reads_a_red_car_at_about_half_its_distance():
    # The colour confusion of the issue: a red broken car behind cones 20 m ahead reads at
    # 0.49-0.70 d with 400 training frames; the 2,000-frame detector reads it within the
    # quantisation of the box height.
    world = blockade_world(hue=0.02, yaw=0.0, traffic_shift=0.0)
    few = _estimate(shipped_model("cone_detector_400.pt"), world, 20.0)
    many = _estimate(shipped_model(), world, 20.0)
    assert 0.45 * 20 < few < 0.75 * 20 and 0.9 * 20 < many < 1.2 * 20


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
