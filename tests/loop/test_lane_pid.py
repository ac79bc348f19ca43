"""scenarios/lane_pid.scn, the lane controller with an integral state, under `cegis simulate`,
`falsify`, `synth` and `check` on a small world (1 s, a 64x48 camera, tiny budgets), and a bad
state line refused in one line with exit 2."""

import json
from pathlib import Path

import pytest
from shipped import SMALL_LANE, TINY_LOOP, shipped_scenario, with_setting_lines

from cegis.cli import main
from cegis.runtime.falsify.store import Store


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> Path:
    text = shipped_scenario("lane_pid", SMALL_LANE)
    text = with_setting_lines(text, **TINY_LOOP)
    path = tmp_path_factory.mktemp("pid") / "lane_pid.scn"
    path.write_text(text)
    return path


def test_simulate_shows_the_integral(scenario, capsys):
    main(["simulate", str(scenario), "--param", "d0=0.3", "--controller", "p3=-1", "--json"])
    record = json.loads(capsys.readouterr().out)
    assert record["controller"] == {"p1": -0.5, "p2": -0.8, "p3": -1.0}
    integral = record["controls"]["integral"]
    assert len(integral) == 21 and integral[0] == 0 and integral[-1] != 0


def test_falsify_stores_traces_with_the_state(scenario, tmp_path):
    out = tmp_path / "falsify"
    code = main(
        [
            "falsify",
            str(scenario),
            "--budget",
            "2",
            "--seed",
            "1",
            "--out",
            str(out),
            "--workers",
            "1",
        ]
    )
    assert code in (0, 1)
    with Store(out / "store.sqlite") as store:
        trace = store.trace(next(iter(store.samples())).index)
    assert set(trace.controls) == {"steer", "integral"}


def test_synth_tunes_the_three_gains(scenario, tmp_path):
    out = tmp_path / "synth"
    assert main(["synth", str(scenario), "--out", str(out)]) in (0, 1)
    record = json.loads((out / "synthesis.json").read_text())
    assert set(record["controller"]) == {"p1", "p2", "p3"}
    assert -2 <= record["controller"]["p3"] <= 0


def test_check_runs_an_iteration(scenario, tmp_path):
    out = tmp_path / "check"
    code = main(
        ["check", str(scenario), "--max-iterations", "1", "--out", str(out), "--workers", "1"]
    )
    result = json.loads((out / "result.json").read_text())
    assert code == {"success": 0, "failure": 1}[result["status"]]
    (iteration,) = result["iterations"]
    assert set(iteration["controller"]) == {"p1", "p2", "p3"}
    assert iteration["falsification"]["simulations"] == 2


def test_a_bad_state_declaration_is_one_line_with_its_position_and_exit_2(
    scenario, tmp_path, capsys
):
    bad = tmp_path / "bad.scn"
    bad.write_text(scenario.read_text().replace("next integral =", "next integrl ="))
    assert main(["simulate", str(bad)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"{bad}:24:8: error[E223]: 'integrl' is not a state")
