"""scenarios/braking_confused_slope.scn, the braking law with state of the confused detector's
case study, under `cegis simulate`, `falsify`, `synth` and `check` on a short world (4 s, tiny
budgets)."""

import json
from pathlib import Path

import numpy as np
import pytest
from shipped import TINY_LOOP, shipped_scenario, with_setting_lines

from cegis.cli import main
from cegis.runtime.falsify.store import Store

STATE = {"d_first", "travelled"}


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> Path:
    text = shipped_scenario(
        "braking_confused_slope", {"terminate after 15 s": "terminate after 4 s"}
    )
    text = with_setting_lines(text, **TINY_LOOP)
    path = tmp_path_factory.mktemp("slope") / "braking_confused_slope.scn"
    path.write_text(text)
    return path


def test_simulate_measures_the_slope_from_the_first_reading_below_p4(scenario, capsys):
    main(["simulate", str(scenario), "--param", "d0=40,v0=11,car_hue=0.02", "--json"])
    record = json.loads(capsys.readouterr().out)
    controls = {k: np.array(v) for k, v in record["controls"].items()}
    assert set(controls) >= STATE
    d_first, travelled, reading = controls["d_first"], controls["travelled"], controls["reading"]
    assert d_first[0] == 100 and travelled[0] == 0
    started = np.flatnonzero(d_first < 100)
    assert started.size, "the cones are read within 35 m in 4 s"
    first = started[0]
    assert d_first[first] == reading[first - 1] <= 35
    assert np.all(d_first[first:] == d_first[first])
    assert np.all(np.diff(travelled[first - 1 :]) > 0)
    np.testing.assert_allclose(controls["d_est"], reading / controls["scale"])


def test_falsify_finds_a_spec_on_the_state_violated_and_stores_the_state(scenario, tmp_path):
    (tmp_path / "drive.mtl").write_text(
        "signal travelled : m\nspec short_drive = always (travelled <= 5 m)\n"
    )
    text = scenario.read_text()
    text = text.replace('braking.mtl"\n', 'braking.mtl"\nimport "drive.mtl"\n', 1)
    text = text.replace(
        "require no_collision, not_rear_ended    # phi_S",
        "require no_collision, not_rear_ended, short_drive",
    )
    path = tmp_path / "drive.scn"
    path.write_text(text)
    out = tmp_path / "falsify"
    args = ["falsify", str(path), "--budget", "2", "--seed", "1", "--workers", "1"]
    assert main([*args, "--out", str(out)]) == 1
    with Store(out / "store.sqlite") as store:
        (sample, *_) = store.samples()
        trace = store.trace(sample.index)
    assert set(trace.controls) >= STATE and trace.controls["travelled"].max() > 5


def test_synth_tunes_the_four_parameters(scenario, tmp_path):
    out = tmp_path / "synth"
    assert main(["synth", str(scenario), "--out", str(out)]) in (0, 1)
    record = json.loads((out / "synthesis.json").read_text())
    assert set(record["controller"]) == {"p1", "p2", "p3", "p4"}
    assert 10 <= record["controller"]["p4"] <= 60


def test_check_runs_an_iteration(scenario, tmp_path):
    out = tmp_path / "check"
    args = ["check", str(scenario), "--max-iterations", "1", "--workers", "1"]
    code = main([*args, "--out", str(out)])
    result = json.loads((out / "result.json").read_text())
    assert code == {"success": 0, "failure": 1}[result["status"]]
    (iteration,) = result["iterations"]
    assert set(iteration["controller"]) == {"p1", "p2", "p3", "p4"}
    assert iteration["falsification"]["simulations"] == 2
