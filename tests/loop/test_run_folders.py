"""A check run folder as a new user handles it: edited inputs, two processes, another working
folder, a moved copy, a corrupt result.json, a resume of a finished run, bad execution flags
(issue 23). One short run (one iteration of the small lane world) serves every test."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cegis.cli import main
from cegis.files import FolderLock

sys.path.insert(0, str(Path(__file__).parent))
from test_check import small_lane  # noqa: E402


def argv(scenario: Path, out: Path, *more: str) -> list[str]:
    options = ["--seed", "3", "--max-iterations", "1", "--out", str(out)]
    return ["check", str(scenario), *options, *more]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """(scenario, run folder, its result.json) of one finished one-iteration run."""
    folder = tmp_path_factory.mktemp("project")
    scenario = small_lane(folder)
    out = folder / "run"
    assert main(argv(scenario, out)) == 1  # max_iterations: a counterexample in iteration 1
    return scenario, out, json.loads((out / "result.json").read_text())


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_a_resume_of_a_finished_run_keeps_every_measured_time(run):
    scenario, out, result = run
    assert main(argv(scenario, out, "--resume")) == 1
    again = json.loads((out / "result.json").read_text())
    assert again == result  # the times included: elapsed_s, falsification_s, time_s
    (it,) = again["iterations"]
    assert it["falsification"]["elapsed_s"] > 0.5 and it["times"]["falsification_s"] > 0.5
    assert again["time_s"] == pytest.approx(sum(it["times"].values()), abs=1e-3)


def test_an_edited_import_is_refused_on_resume_naming_the_file(run, capsys):
    scenario, out, _ = run
    mtl = scenario.parent / "lane.mtl"
    text = mtl.read_text()
    try:
        mtl.write_text(text.replace("abs(d) <= 1.0 m", "abs(d) <= 0.9 m"))
        assert main(argv(scenario, out, "--resume")) == 2
        line = one_line(capsys)
        assert line.startswith(f"{out}: cannot resume, the stored run differs in inputs")
        assert line.endswith("(changed since it started: lane.mtl)")  # named from the .scn
    finally:
        mtl.write_text(text)


def test_a_campaign_resumed_after_an_edited_import_is_refused(tmp_path, capsys):
    scenario = small_lane(tmp_path)
    out = tmp_path / "campaign"
    base = ["falsify", str(scenario), "--budget", "2", "--workers", "1", "--out", str(out)]
    assert main(base) in (0, 1)
    mtl = tmp_path / "lane.mtl"
    mtl.write_text(mtl.read_text().replace("abs(d) <= 1.0 m", "abs(d) <= 0.9 m"))
    capsys.readouterr()
    assert main([*base, "--resume"]) == 2
    assert "cannot resume" in one_line(capsys)
    model = tmp_path / "model.json"
    main(["model", "fit", str(out), "--out", str(model)])  # exit 0 or 2 (no counterexample)
    assert f"{mtl} changed since run {out}" in capsys.readouterr().err


HOLD = (
    "import sys, time; from cegis.files import FolderLock; "
    "locks = [FolderLock(f).acquire() for f in sys.argv[1:]]; "
    "print('held', flush=True); time.sleep(120)"
)


def test_a_second_process_is_refused_and_a_killed_ones_lock_is_not_one(run, capsys):
    scenario, out, _ = run
    campaign = out / "iter-01" / "falsify"
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(out), str(campaign)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        assert main(argv(scenario, out, "--resume")) == 2
        assert one_line(capsys) == f"{out}: run folder in use by process {holder.pid}"
        assert main(["falsify", str(scenario), "--out", str(campaign), "--resume"]) == 2
        assert one_line(capsys) == f"{campaign}: run folder in use by process {holder.pid}"
    finally:
        holder.kill()
        holder.wait()
    capsys.readouterr()
    with FolderLock(out):  # the killed process left its file, and no lock
        pass
    assert main(argv(scenario, out, "--resume")) == 1


def test_the_report_renders_from_any_folder_and_after_the_run_is_moved(run, tmp_path, capsys):
    _, out, _ = run
    moved = tmp_path / "elsewhere" / "project"
    shutil.copytree(out.parent, moved)  # the run and its scenario, moved together
    (out.parent / "lane.scn").rename(out.parent / "lane.scn.away")
    cwd = Path.cwd()
    try:
        os.chdir(tmp_path)
        assert main(["report", str(moved / "run")]) == 0
        os.chdir(moved / "run")
        assert main(["report", "."]) == 0
        assert main(["report", str(out)]) == 2  # its scenario is gone from both places
        assert "scenario file is gone (pass --scenario)" in capsys.readouterr().err
    finally:
        os.chdir(cwd)
        (out.parent / "lane.scn.away").rename(out.parent / "lane.scn")
    assert (moved / "run" / "report.html").stat().st_size > 10_000


def test_report_notes_a_scenario_other_than_the_runs(run, tmp_path, capsys):
    scenario, out, _ = run
    other = tmp_path / "lane.scn"
    other.write_text(scenario.read_text() + "# another version\n")
    assert main(["report", str(out), "--scenario", str(other)]) == 0
    err = capsys.readouterr().err
    assert err.startswith(f"note: the run {out} was made with other inputs than {other}")
    assert main(["report", str(out)]) == 0
    assert "note" not in capsys.readouterr().err


@pytest.mark.parametrize(
    "content, words",
    [
        ("{}", 'no "format": "cegis-check"'),
        ("[]", 'no "format": "cegis-check"'),
        ('{"format": "cegis-check"}', "'name' missing or wrong"),
        ("drop:iterations", "'iterations' missing or wrong"),
        ("iterations:[1]", "iteration 1 is not an iteration record"),
        ("iterations:[{}]", "iteration 1 is not an iteration record"),
        ("drop:controller_units", "'controller_units' missing or wrong"),
        ("falsification:x", "wrong shape"),
    ],
)
def test_a_result_of_the_wrong_shape_is_one_line(run, tmp_path, capsys, content, words):
    _, out, result = run
    copy = tmp_path / "run"
    shutil.copytree(out, copy)
    if content.startswith("drop:"):
        result = {k: v for k, v in result.items() if k != content[5:]}
        content = json.dumps(result)
    elif content.startswith("iterations:"):
        content = json.dumps({**result, "iterations": json.loads(content[11:])})
    elif content == "falsification:x":
        (it,) = result["iterations"]
        content = json.dumps({**result, "iterations": [{**it, "falsification": "x"}]})
    (copy / "result.json").write_text(content)
    assert main(["report", str(copy), "--scenario", result["scenario"]]) == 2
    line = one_line(capsys)
    assert line.startswith(str(copy / "result.json")) and words in line


def test_execution_flags_are_checked_before_any_work(tmp_path, capsys):
    scenario = small_lane(tmp_path)
    out = tmp_path / "empty"
    out.mkdir()
    given = ["check", str(scenario), "--out", str(out)]
    assert main([*given, "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert one_line(capsys) == "--scheduler needs --executor dask"
    dask = ["--executor", "dask", "--scheduler", "tcp://127.0.0.1:9"]
    assert main([*given, *dask]) == 2
    err = capsys.readouterr().err
    assert "cannot reach 'tcp://127.0.0.1:9'" in err and "synthesis" not in err  # none ran
    assert list(out.iterdir()) == []  # the empty folder given stays empty
