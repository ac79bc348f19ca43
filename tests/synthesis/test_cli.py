"""`cegis synth`: synthesis.json with exactly the issue's fields; exit 0, 1, 2; one-line errors."""

import json

import pytest
from synth_helpers import HERE, band

from cegis.cli import main

FIELDS = {
    "status",
    "reason",
    "controller",
    "robustness",
    "worst_case",
    "objective",
    "disturbance",
    "perception",
    "inner_iterations",
    "scenarios",
    "seed",
    "time_s",
}
TOY = str(HERE / "toy.scn")


def _record(out):
    return json.loads((out / "synthesis.json").read_text())


def test_success_writes_every_field_in_declared_units(tmp_path, capsys):
    model = tmp_path / "model.json"
    band("x_hat", 0.1, 0.2).save(model)
    out = tmp_path / "run"
    code = main(
        [
            "synth",
            TOY,
            "--model",
            str(model),
            "--controller",
            "p1=-1",
            "--seed",
            "7",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    record = _record(out)
    assert set(record) == FIELDS
    assert record["status"] == "success" and record["seed"] == 7
    assert set(record["controller"]) == {"p1", "p2"}
    assert record["robustness"]["overall"] == min(record["robustness"]["specs"].values())
    assert record["robustness"]["overall"] >= record["objective"]["margin"]
    assert (
        record["objective"]["select"] == "nearest" and record["objective"]["reference"]["p1"] == -1
    )
    assert record["perception"] == "episode" and record["disturbance"] == "nominal"
    assert set(record["worst_case"]) >= {"initial_state", "perception", "origin"}
    assert record["worst_case"]["initial_state"]["x"]["unit"] == "m"
    assert record["scenarios"]["checked"] > 0
    assert "success" in capsys.readouterr().out


def test_exit_1_on_failure_with_the_best_p_found(tmp_path):
    model = tmp_path / "model.json"
    band("x_hat", -0.25, 0.25).save(model)
    out = tmp_path / "run"
    assert main(["synth", TOY, "--model", str(model), "--out", str(out)]) == 1
    record = _record(out)
    assert record["status"] == "failure" and "margin" in record["reason"]
    assert record["robustness"]["overall"] < record["objective"]["margin"]


def _foreign(tmp_path):
    path = tmp_path / "foreign.json"
    path.write_text(json.dumps({"format": "something-else", "outputs": {}}))
    return path


def _other_scenario(tmp_path):
    path = tmp_path / "other.json"
    band("d_hat", 0.0, 0.1).save(path)  # an output the toy does not have
    return path


@pytest.mark.parametrize(
    "extra, message",
    [
        (lambda t: ["--model", str(t / "missing.json")], "no such model file"),
        (lambda t: ["--model", str(_foreign(t))], "not a cegis error model"),
        (lambda t: ["--model", str(_other_scenario(t))], "a model of another scenario?"),
        (lambda t: ["--bogus"], "unrecognized arguments: --bogus"),
        (lambda t: ["--seed", "-1"], "--seed must be a whole number >= 0"),
        (lambda t: ["--controller", "p9=1"], "has no parameter 'p9'"),
        (lambda t: ["--controller", "p1=5"], "outside"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, extra, message):
    out = tmp_path / "run"
    assert main(["synth", TOY, *extra(tmp_path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (out / "synthesis.json").exists()


def test_out_must_be_a_folder(tmp_path, capsys):
    path = tmp_path / "file"
    path.write_text("x")
    assert main(["synth", TOY, "--out", str(path)]) == 2
    assert capsys.readouterr().err == f"--out: {path} is a file, not a folder\n"
