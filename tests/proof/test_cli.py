"""`cegis prove`: proof.json with exactly the issue's fields, the boxes' plot; exit 0 proved,
1 not proved, 2 bad input (one line)."""

import json

import pytest
from synth_helpers import HERE as SYNTH
from synth_helpers import band

from cegis.cli import main

TOY = str(SYNTH / "toy.scn")
FIELDS = {"status", "lower_bound", "unproved_share", "boxes", "perception", "time_s"}


def _record(out):
    return json.loads((out / "proof.json").read_text())


def test_a_proved_controller_exits_0_with_every_field(tmp_path, capsys):
    model = tmp_path / "model.json"
    band("x_hat", -0.05, 0.05).save(model)
    out = tmp_path / "proof"
    code = main(
        ["prove", TOY, "--controller", "p1=-3,p2=0", "--model", str(model), "--out", str(out)]
    )
    assert code == 0
    record = _record(out)
    assert set(record) == FIELDS
    assert record["status"] == "proved" and record["unproved_share"] == 0
    assert record["perception"] == "episode"
    assert record["lower_bound"]["overall"] > 0
    assert set(record["lower_bound"]["specs"]) == {"stays", "settles"}
    assert record["boxes"]["unproved"] == 0 and record["boxes"]["proved"] >= 1
    assert record["boxes"]["dimensions"][0] == {"name": "x0", "unit": "m", "low": -0.6, "high": 0.6}
    assert (out / "proof.png").stat().st_size > 10_000
    assert "proved" in capsys.readouterr().out


def test_a_violated_controller_exits_1_with_a_counterexample(tmp_path, capsys):
    out = tmp_path / "proof"
    code = main(
        [
            "prove",
            TOY,
            "--controller",
            "p1=1",
            "--perception",
            "step",
            "--budget",
            "3",
            "--out",
            str(out),
        ]
    )
    assert code == 1
    record = _record(out)
    assert set(record) == FIELDS | {"counterexample"}
    assert record["status"] == "not_proved" and record["perception"] == "step"
    assert 0 < record["unproved_share"] <= 1
    assert record["lower_bound"]["overall"] < 0
    example = record["counterexample"]
    assert example["robustness"][example["spec"]] < 0
    assert -0.6 <= example["params"]["x0"] <= 0.6
    assert "counterexample" in capsys.readouterr().out


@pytest.mark.parametrize(
    "extra",
    [
        ["--controller", "p9=1"],
        ["--controller", "p1=-3", "--budget", "0"],
        ["--controller", "p1=-3", "--budget", "nan"],
        ["--controller", "p1=-3", "--model", "missing.json"],
        ["--controller", "p1=-3", "--perception", "sometimes"],
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, extra):
    assert main(["prove", TOY, *extra, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err


def test_check_proves_the_final_controller_against_the_model_it_was_synthesized_for(tmp_path):
    """After a success in iteration 2, `check --prove` proves iteration 2's controller against
    iter-01/model.json; a band too wide to settle inside is not proved."""
    from synth_helpers import toy

    from cegis.commands.check import prove_final

    scenario = toy()
    result = {
        "iterations": [{"controller": {"p1": -1, "p2": 0.5}}, {"controller": {"p1": -3, "p2": 0}}]
    }
    (tmp_path / "iter-01").mkdir()
    band("x_hat", -0.05, 0.05).save(tmp_path / "iter-01" / "model.json")
    assert prove_final(scenario, tmp_path, result, 20.0)["status"] == "proved"
    assert _record(tmp_path)["status"] == "proved"
    band("x_hat", -0.3, 0.3).save(tmp_path / "iter-01" / "model.json")
    assert prove_final(scenario, tmp_path, result, 3.0)["status"] == "not_proved"


def test_check_refuses_a_negative_proof_budget(capsys):
    assert main(["check", TOY, "--prove", "-1"]) == 2
    assert "--prove" in capsys.readouterr().err


def test_the_report_of_a_run_shows_its_proof(tmp_path):
    """A run folder with proof.json and proof.png: report.html has the proof's section."""
    from cegis.runtime.report.html import write_report

    out = tmp_path / "proof"
    main(["prove", TOY, "--controller", "p1=-3", "--budget", "5", "--out", str(out)])
    result = {
        "format": "cegis-check",
        "name": "toy_line",
        "status": "success",
        "reason": "no_counterexample",
        "iterations": [],
        "simulations": 0,
        "counterexamples": 0,
        "controller": {"p1": -3.0, "p2": 0.5},
        "controller_units": {"p1": "1/m", "p2": ""},
        "scenario": str(SYNTH / "toy.scn"),
        "scenario_sha256": "0" * 64,
        "seed": 0,
        "max_iterations": 10,
    }
    (out / "result.json").write_text(json.dumps(result))
    from cegis.lang import load

    page = write_report(out, load(SYNTH / "toy.scn")).read_text()
    assert "Proof on the surrogate (cegis prove): proved" in page


def test_the_plot_title_breaks_only_after_a_comma():
    """A long controller fits the figure's width and keeps every value with its unit."""
    from cegis.runtime.report.plots import _wrapped

    title = "emergency_braking_confused_slope: p1 = 25 m, p2 = 7.49 m/s, p3 = 1.06 m, p4 = 35 m"
    lines = _wrapped(title)
    assert lines == [
        "emergency_braking_confused_slope: p1 = 25 m, p2 = 7.49 m/s,",
        "p3 = 1.06 m, p4 = 35 m",
    ]
    assert _wrapped("lane_keeping: p1 = -4.198, p2 = -0.2245") == [
        "lane_keeping: p1 = -4.198, p2 = -0.2245"
    ]
