"""Model files and `cegis model` inputs that are accepted but wrong (issue 23): a missing
key, a crossed band, a model of another scenario version, files past the size limits, the same
run given twice, a campaign without counterexamples. Each is one line and exit 2, or a note."""

import json
import sys
from pathlib import Path

import pytest
from test_model_cli import run_dir  # noqa: F401  (a fixture: a hand-made run folder)

from cegis.cli import main
from cegis.runtime.falsify.store import Sample, Store
from cegis.runtime.surrogate.error_model import (
    MAX_INPUTS,
    MAX_MODEL_BYTES,
    MAX_POINTS,
    MAX_REGIONS,
)

sys.path.insert(0, str(Path(__file__).parents[1] / "loop"))
from test_check import small_lane  # noqa: E402


@pytest.fixture
def model(run_dir, tmp_path):  # noqa: F811
    """A model file fitted to the hand-made run, as JSON."""
    path = tmp_path / "model.json"
    assert main(["model", "fit", str(run_dir), "--out", str(path)]) == 0
    return path


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def edited(model: Path, edit) -> Path:
    record = json.loads(model.read_text())
    edit(record["outputs"]["d_hat"])
    model.write_text(json.dumps(record))
    return model


def commands(model: Path, scenario: Path, out: Path) -> list[list[str]]:
    """Every command that reads a model file."""
    return [
        ["model", "show", str(model)],
        ["model", "plot", str(model), "--out", str(out / "plots")],
        ["synth", str(scenario), "--model", str(model), "--out", str(out / "synth")],
    ]


def test_a_model_without_its_clusters_is_corrupt_for_every_command(model, tmp_path, capsys):
    edited(model, lambda output: output.pop("clusters"))
    for argv in commands(model, small_lane(tmp_path), tmp_path):
        assert main(argv) == 2, argv
        line = one_line(capsys)
        assert line == f'{model}: corrupt error model (output d_hat has no "clusters" list)'
    assert not (tmp_path / "synth").exists()


def test_a_band_with_low_above_up_is_refused_for_every_command(model, tmp_path, capsys):
    def cross(output):
        cluster = output["clusters"][0]
        cluster["low"], cluster["up"] = cluster["up"], cluster["low"]
        cluster["low"]["bias"] += 1.0

    edited(model, cross)
    for argv in commands(model, small_lane(tmp_path), tmp_path):
        assert main(argv) == 2, argv
        line = one_line(capsys)
        assert line.startswith(f"{model}: output d_hat cluster 1: its band has low > up at (")


def test_a_model_of_another_scenario_version_is_noted_by_synth(model, tmp_path, capsys):
    scenario = small_lane(tmp_path)  # not the file the model was learned from
    out = tmp_path / "synth"
    assert main(["synth", str(scenario), "--model", str(model), "--out", str(out)]) in (0, 1)
    err = capsys.readouterr().err
    assert f"note: {model} was learned from another version of the scenario (differing: " in err
    assert str(scenario) in err and (out / "synthesis.json").is_file()


def test_model_files_past_the_limits_are_refused_before_they_are_built(model, capsys):
    def many(output):
        output["clusters"] = output["clusters"][:1] * (MAX_REGIONS + 1)

    edited(model, many)
    assert main(["model", "show", str(model)]) == 2
    assert one_line(capsys).endswith(
        f"{MAX_REGIONS + 1:,} clusters and miss regions, more than the {MAX_REGIONS} a model "
        "may have"
    )

    def polytope(output):
        corners = [[0.0, 0.0]] * (MAX_POINTS - 1)  # and two faces: one past the limit
        output["clusters"] = output["clusters"][:1]
        output["clusters"][0]["domain"] = {"A": [[1, 0], [-1, 0]], "b": [1, 1], "corners": corners}

    edited(model, polytope)
    assert main(["model", "show", str(model)]) == 2
    assert one_line(capsys).endswith(
        f"its domains have {MAX_POINTS + 1:,} corners and faces, more than the {MAX_POINTS:,} "
        "a model may have"
    )
    edited(model, lambda output: output.update(inputs=["d"] * (MAX_INPUTS + 1)))
    assert main(["model", "show", str(model)]) == 2
    assert f"has {MAX_INPUTS + 1} inputs, more than the {MAX_INPUTS}" in one_line(capsys)
    model.write_text(model.read_text() + " " * MAX_MODEL_BYTES)  # padded: never read whole
    assert main(["model", "show", str(model)]) == 2
    assert one_line(capsys) == (
        f"{model}: larger than {MAX_MODEL_BYTES:,} bytes, the limit for this kind of file"
    )


def test_the_same_run_twice_is_refused(run_dir, tmp_path, capsys, monkeypatch):  # noqa: F811
    out = tmp_path / "model.json"
    assert main(["model", "fit", str(run_dir), str(run_dir), "--out", str(out)]) == 2
    assert one_line(capsys) == f"run {run_dir} is given twice"
    monkeypatch.chdir(run_dir.parent)
    assert main(["model", "fit", "run", "./run/", "--out", str(out)]) == 2
    assert one_line(capsys) == "run ./run/ is given twice (also as run)"
    assert not out.exists()


def test_a_campaign_without_counterexamples_has_nothing_to_learn(run_dir, tmp_path, capsys):  # noqa: F811
    with Store(run_dir / "store.sqlite") as store:
        config = store.config()
    clean = tmp_path / "clean"
    with Store(clean / "store.sqlite") as store:
        store.set_config(config)
        store.record(Sample(0, {"d0": 0.0}, {"bounded": 0.2, "settles": 0.1}))
    out = tmp_path / "model.json"
    assert main(["model", "fit", str(clean), "--out", str(out)]) == 2
    assert one_line(capsys) == (
        f"{clean}: no counterexample traces, nothing to learn from (--include-safe also "
        "learns from the safe ones)"
    )
    assert not out.exists()


def test_wrong_out_paths_of_model_fit_and_plot(run_dir, model, tmp_path, capsys):  # noqa: F811
    folder = tmp_path / "folder"
    folder.mkdir()
    for out, words in [
        (folder, f"--out: {folder} is a folder; name a file in it"),
        (model / "x.json", f"--out: {model} is a file, not a folder"),
        ("", "--out: an empty path; name a file or folder"),
    ]:
        assert main(["model", "fit", str(run_dir), "--out", str(out)]) == 2
        assert one_line(capsys) == words
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")) == []
    for out, words in [
        (model, f"--out: {model} is a file, not a folder"),
        (model / "plots", f"--out: {model} is a file, not a folder"),
        ("", "--out: an empty path; name a file or folder"),
    ]:
        assert main(["model", "plot", str(model), "--out", str(out)]) == 2
        assert one_line(capsys) == words
