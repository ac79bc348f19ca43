"""The error model's queries (the paper's Eq. 4) and its JSON file."""

import json
import math

import numpy as np
import pytest
import torch

from cegis.diagnostics import CegisError
from cegis.runtime.surrogate.error_model import (
    Box,
    Cluster,
    ErrorModel,
    Linear,
    MissRegion,
    OutputModel,
    load,
)


def _model() -> OutputModel:
    """Two overlapping clusters over d in [0, 2] and [1, 3] and a miss region beyond 4 m."""
    return OutputModel(
        "d_hat",
        ("d",),
        (
            Cluster(Box((0.0,), (2.0,)), Linear((0.0,), -0.1), Linear((0.0,), 0.1), 10),
            Cluster(Box((1.0,), (3.0,)), Linear((-0.5,), 0.0), Linear((0.0,), 0.0), 5),
        ),
        (MissRegion(Box((4.0,), (9.0,)), 3),),
    )


def test_error_is_zero_outside_every_cluster_and_a_union_inside():
    model = _model()
    x = np.array([[3.5], [0.5], [1.5], [5.0]])
    bands = model.bands(x)
    assert bands.exact.tolist() == [True, False, False, False]
    assert bands.active.tolist() == [[False, False], [True, False], [True, True], [False, False]]
    assert bands.may_miss.tolist() == [False, False, False, True]
    # at d = 1.5 both bands hold: [-0.1, 0.1] and [-0.75, 0]
    assert bands.low[2].tolist() == pytest.approx([-0.1, -0.75])
    inside = model.contains(x, np.array([0.0, 0.05, -0.7, math.inf]))
    assert inside.tolist() == [True, True, True, True]
    outside = model.contains(x, np.array([0.01, 0.2, -0.8, 0.0]))
    assert outside.tolist() == [False, False, False, False]


def test_torch_queries_equal_numpy_ones():
    model = _model()
    x = np.linspace(-1, 10, 50)[:, None]
    a, b = model.bands(x), model.bands(torch.tensor(x))
    for name in ("low", "up", "active", "miss"):
        assert np.array_equal(np.asarray(getattr(a, name)), getattr(b, name).numpy())


def test_json_round_trip_is_exact(tmp_path):
    model = ErrorModel({"d_hat": _model()}, {"scenario": {"name": "x"}, "seed": 3})
    path = tmp_path / "model.json"
    model.save(path)
    again = load(path)
    assert again == model
    assert json.loads(path.read_text())["format"] == "cegis-error-model"


@pytest.mark.parametrize(
    "text, words",
    [
        ("not json", "not JSON"),
        ('{"format": "other"}', "not a cegis error model"),
        ('{"format": "cegis-error-model", "version": 99, "outputs": {}}', "version 99"),
        ('{"format": "cegis-error-model", "version": 1, "outputs": {"y": {}}}', "corrupt"),
    ],
)
def test_a_foreign_or_corrupt_file_is_one_clear_error(tmp_path, text, words):
    path = tmp_path / "model.json"
    path.write_text(text)
    with pytest.raises(CegisError, match=words) as info:
        load(path)
    assert "\n" not in str(info.value)


def test_intervals_are_the_union_with_the_exact_case_as_a_last_column():
    model = _model()
    x = np.array([[3.5], [1.5], [5.0]])
    got = model.intervals(x)
    assert got.active.tolist() == [[False, False, True], [True, True, False], [False, False, False]]
    assert got.low[1].tolist() == pytest.approx([-0.1, -0.75, 0.0])
    assert got.may_miss.tolist() == [False, False, True]
    again = model.intervals(torch.tensor(x))
    for name in ("low", "up", "active", "may_miss"):
        assert np.array_equal(np.asarray(getattr(got, name)), getattr(again, name).numpy())
