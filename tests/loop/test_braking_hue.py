"""scenarios/braking_confused_hue.scn: the broken car's colour as a constant surrogate state that
the error model E(d, hue) reads (the simulator's `blockade.car_hue`), on a short world."""

import json
from pathlib import Path

import numpy as np
import pytest
from shipped import TINY_LOOP, shipped_scenario, with_setting_lines

from cegis.cli import main


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> Path:
    text = shipped_scenario("braking_confused_hue", {"terminate after 15 s": "terminate after 4 s"})
    path = tmp_path_factory.mktemp("hue") / "braking_confused_hue.scn"
    path.write_text(with_setting_lines(text, **TINY_LOOP))
    return path


def test_the_state_hue_is_the_cars_colour_at_every_step(scenario, capsys):
    main(["simulate", str(scenario), "--param", "d0=40,v0=11,car_hue=0.02", "--json"])
    record = json.loads(capsys.readouterr().out)
    hue = np.array(record["signals"]["hue"])
    assert len(hue) > 30 and np.all(hue == 0.02)


def test_the_error_is_learned_over_distance_and_colour(scenario, tmp_path):
    run, model = tmp_path / "run", tmp_path / "model.json"
    falsify = ["falsify", str(scenario), "--budget", "2", "--seed", "1", "--workers", "1"]
    assert main([*falsify, "--out", str(run)]) in (0, 1)
    fit = ["model", "fit", str(run), "--include-safe", "--out", str(model)]
    assert main(fit) == 0
    record = json.loads(model.read_text())
    output = record["outputs"]["d_hat"]
    assert output["inputs"] == ["d", "hue"]
    hues = [c["domain"]["corners"] for c in output["clusters"]]
    assert hues and all(0 <= corner[1] <= 1 for corners in hues for corner in corners)
