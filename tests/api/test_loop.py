"""The loop's steps from Python return what the commands write: cegis.simulate is
`cegis simulate --json`, cegis.synthesize synthesis.json, cegis.learn the model file of
`cegis model fit`, cegis.check result.json (the commands are wrappers over them)."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from fake_runs import lane_run
from shipped import shipped_scenario

import cegis
from cegis.cli import main

ROOT = Path(__file__).resolve().parents[2]
LANE = ROOT / "scenarios" / "lane.scn"


def json_fields(cls):
    return [f.name for f in dataclasses.fields(cls) if f.metadata.get("json", True)]


def toy(folder: Path, spec: str | None = None) -> Path:
    """The synthesis tests' toy scenario (a point steered on a line, 1 s), copied into
    `folder`, with a phi_M-only spec added if given."""
    source = ROOT / "tests" / "synthesis"
    text = (source / "toy.scn").read_text()
    mtl = (source / "toy.mtl").read_text()
    if spec:
        mtl += f"\n{spec}\n"
        text = text.replace(
            "  require stays, settles", f"  require stays, settles, {spec.split()[1]}"
        )
    (folder / "toy.mtl").write_text(mtl)
    path = folder / "toy.scn"
    path.write_text(text)
    return path


def test_simulate_gives_the_json_of_cegis_simulate(tmp_path, capsys):
    scenario = toy(tmp_path)
    argv = ["simulate", str(scenario), "--param", "x0=0.3", "--controller", "p1=-2", "--json"]
    code = main(argv)
    printed = json.loads(capsys.readouterr().out)
    episode = cegis.simulate(scenario, params={"x0": 0.3}, controller={"p1": -2})
    assert json.loads(json.dumps(episode.to_json())) == printed
    assert list(printed) == json_fields(cegis.Simulation)
    assert code == (1 if episode.violated else 0)
    assert episode.params == {"x0": 0.3} and episode.controller == {"p1": -2.0, "p2": 0.5}
    np.testing.assert_array_equal(episode.trace.signals["x"], printed["signals"]["x"])


def test_synthesize_gives_the_record_cegis_synth_writes(tmp_path):
    scenario = toy(tmp_path)
    argv = ["synth", str(scenario), "--controller", "p1=-1.5", "--seed", "4"]
    assert main([*argv, "--out", str(tmp_path / "cli")]) in (0, 1)
    written = json.loads((tmp_path / "cli" / "synthesis.json").read_text())
    record = cegis.synthesize(scenario, controller={"p1": -1.5}, seed=4, out=tmp_path / "api")
    assert list(written) == json_fields(cegis.SynthesisRecord)
    again = json.loads((tmp_path / "api" / "synthesis.json").read_text())
    assert again == json.loads(json.dumps(record.to_json()))
    for kept in (written, again):
        kept.pop("time_s")
    assert again == written and record.success == (written["status"] == "success")
    assert record.objective["reference"]["p1"] == -1.5 and record.seed == 4


def test_check_returns_result_json_typed(tmp_path):
    # phi_M asks |x| <= 1 cm from t = 0 while X_M^0 starts up to 60 cm off: infeasible at once.
    scenario = toy(tmp_path, spec="spec centred = always (abs(x) <= 0.01 m)")
    result = cegis.check(scenario, seed=0, out=tmp_path / "run")
    written = json.loads((tmp_path / "run" / "result.json").read_text())
    assert result.to_json() == written and list(written) == json_fields(cegis.CheckResult)
    assert (result.status, result.reason, result.simulations) == (
        "failure",
        "synthesis_infeasible",
        0,
    )
    assert result.out == tmp_path / "run" and (result.out / "report.html").is_file()


def test_learn_gives_the_model_cegis_model_fit_writes(tmp_path, capsys):
    scenario = tmp_path / "lane.scn"
    scenario.write_text(shipped_scenario("lane"))
    folder = lane_run(tmp_path / "run", scenario)
    assert main(["model", "fit", str(folder), "--out", str(tmp_path / "cli.json")]) == 0
    model = cegis.learn([folder], out=tmp_path / "api.json")
    written = json.loads((tmp_path / "cli.json").read_text())
    assert json.loads((tmp_path / "api.json").read_text()) == written
    assert json.loads(json.dumps(model.to_json())) == written


def test_a_missing_scenario_is_one_clear_error():
    with pytest.raises(cegis.CegisError, match="nowhere.scn: no such scenario file"):
        cegis.simulate("nowhere.scn")
    with pytest.raises(cegis.CegisError, match="has no parameter 'p9'"):
        cegis.simulate(LANE, controller={"p9": 1})
