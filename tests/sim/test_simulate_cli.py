"""`cegis simulate` and `cegis identify` on scenario files: JSON, exit codes, units, errors."""

import json
from pathlib import Path

import pytest
from shipped import SMALL_LANE, shipped_scenario

from cegis.cli import main


def _short_lane(tmp_path: Path, extra: str = "") -> Path:
    """scenarios/lane.scn cut to 1 s with a 64x48 camera (same world, detector, controller)."""
    path = tmp_path / "lane_short.scn"
    path.write_text(shipped_scenario("lane", SMALL_LANE) + extra)
    return path


def test_json_output_has_every_field_and_units_of_the_declaration(tmp_path, capsys):
    path = _short_lane(tmp_path)
    code = main(["simulate", str(path), "--param", "v0=18", "--controller", "p1=-1", "--json"])
    out = capsys.readouterr().out
    record = json.loads(out)
    assert set(record) >= {
        "scenario",
        "params",
        "controller",
        "dt",
        "robustness",
        "signals",
        "perception",
    }
    assert record["params"] == {"d0": 0.0, "theta0": 0.0, "v0": pytest.approx(18.0)}
    assert record["controller"] == {"p1": -1.0, "p2": -0.8}
    assert record["dt"] == 0.05
    assert set(record["robustness"]) == {"bounded", "settles"}
    # 18 km/h, not 18 m/s; within 1%: the car rolls into its start on its speed hold
    assert record["signals"]["v"][0] == pytest.approx(18 / 3.6, rel=1e-2)
    assert len(record["signals"]["d"]) == 21
    d_hat = record["perception"]["d_hat"]
    assert d_hat["truth"] == "d" and len(d_hat["values"]) == 21 == len(d_hat["true_values"])
    holds = all(value is None or value >= 0 for value in record["robustness"].values())
    assert code == (0 if holds else 1)


def test_a_violation_exits_1(tmp_path, capsys):
    path = _short_lane(tmp_path)
    # Steering away from the centre (p2 = 0, p1 = 0 leaves the initial heading): the car leaves
    # the lane within the second.
    code = main(
        [
            "simulate",
            str(path),
            "--param",
            "theta0=0.25",
            "--param",
            "d0=0.4",
            "--controller",
            "p1=0,p2=0",
        ]
    )
    out = capsys.readouterr().out
    assert code == 1
    assert "VIOLATED" in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--param", "d0=0.5"], "parameter d0: 0.5 m is outside [-0.4 m, 0.4 m]"),
        (["--param", "wind=3"], "unknown parameter 'wind'"),
        (["--param", "v0"], "is not NAME=VALUE"),
        (["--param", "v0=fast"], "'fast' is not a number"),
        (["--controller", "p1=1"], "controller parameter p1: 1 is outside [-6, 0]"),
        (["--controller", "p9=1"], "has no parameter 'p9'"),
        (["--gif", "/no/such/folder/view.gif"], "--gif: no folder /no/such/folder"),
    ],
)
def test_bad_values_are_one_line_errors_with_exit_2(tmp_path, capsys, args, message):
    path = _short_lane(tmp_path)
    assert main(["simulate", str(path), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_gif_records_the_camera(tmp_path, capsys):
    path = _short_lane(tmp_path)
    gif = tmp_path / "view.gif"
    main(["simulate", str(path), "--gif", str(gif)])
    from PIL import Image

    with Image.open(gif) as image:
        assert image.size == (128, 96) and image.n_frames == 21


def test_identify_reports_each_state_and_checks_declared_bounds(tmp_path, capsys):
    path = _short_lane(tmp_path)
    assert main(["identify", str(path), "--episodes", "2", "--json"]) == 0  # shipped bounds
    record = json.loads(capsys.readouterr().out)
    assert record["transitions"] + record["excluded_transitions"] == 40
    assert record["region"] == "safe set of phi_M: (abs(d) <= 1)"
    assert set(record["states"]) == {"d", "theta", "v"}
    for state in record["states"].values():
        low, high = state["needed_disturbance"]
        assert low <= 0 <= high and state["max_error"] >= state["p99_error"] >= 0
        assert state["declared_disturbance"] is not None and state["outside_declared"] == 0
    unbounded = path.read_text().replace("+ [-3.25, 3.25]", "")
    path.write_text(unbounded)
    assert main(["identify", str(path), "--episodes", "2", "--region", "all", "--json"]) == 1
    record = json.loads(capsys.readouterr().out)
    assert record["region"] == "everywhere" and record["excluded_transitions"] == 0
    assert record["states"]["theta"]["declared_disturbance"] is None


def test_an_episode_that_ends_in_an_error_is_no_verdict_exit_3(tmp_path, capsys):
    path = _short_lane(tmp_path)
    text = path.read_text().replace(
        "d     = ego.lane_offset", "d     = ego.lane_offset + log(ego.speed / (1 m/s) - 100) * 1 m"
    )
    path.write_text(text)
    assert main(["simulate", str(path)]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["cegis simulate: no verdict: signal 'd' is NaN at index 0"]


def test_params_are_given_as_a_list_too(tmp_path, capsys):
    path = _short_lane(tmp_path)
    assert main(["simulate", str(path), "--param", "theta0=0.1,d0=0.2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["params"]["d0"] == 0.2


def test_a_gif_names_a_file_and_is_a_gif_whatever_its_name(tmp_path, capsys):
    path = _short_lane(tmp_path)
    assert main(["simulate", str(path), "--gif", str(tmp_path)]) == 2
    assert "is a folder; name a file in it" in capsys.readouterr().err
    out = tmp_path / "view.png"
    assert main(["simulate", str(path), "--gif", str(out)]) == 0
    assert out.read_bytes()[:6] == b"GIF89a"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["identify", "{scn}", "--seed", "-1"], "argument --seed: a seed must be at least 0"),
        (["train-perception", "lane_camera", "--seed", "-1", "--out", "x.json"], "at least 0"),
        (["train-perception", "lane_camera"], "one of the arguments --out --replace-shipped"),
        (["train-perception", "cone_detector", "--out", "{tmp}"], "is a folder"),
        (["train-perception", "cone_detector", "--frames", "1000000", "--out", "x.pt"], "--frames"),
        (["train-perception", "cone_detector", "--threads", "0", "--out", "x.pt"], "--threads"),
    ],
)
def test_seeds_and_outputs_of_identify_and_training_are_checked_first(
    tmp_path, capsys, args, message
):
    path = _short_lane(tmp_path)
    args = [a.format(scn=path, tmp=tmp_path) for a in args]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_identify_with_no_transition_to_judge_is_no_verdict_exit_3(tmp_path, capsys):
    path = _short_lane(tmp_path)
    path.write_text(
        path.read_text().replace("d     = ego.lane_offset", "d     = ego.lane_offset + 5 m")
    )
    assert main(["identify", str(path), "--episodes", "1", "--json"]) == 3
    err = capsys.readouterr().err
    assert "no verdict: no transition counted in safe set of phi_M" in err
