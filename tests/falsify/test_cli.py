"""`cegis falsify` end to end on a short, low-resolution lane-keeping scenario, and its errors."""

import csv
import json
from pathlib import Path

import pytest

from cegis.cli import main

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    """scenarios/lane.scn with a 0.5 s horizon, its import made absolute."""
    text = (ROOT / "scenarios" / "lane.scn").read_text()
    text = text.replace('import "../specs/lane.mtl"', f'import "{ROOT / "specs" / "lane.mtl"}"')
    text = text.replace("terminate after 4 s", "terminate after 0.5 s")
    path = tmp_path_factory.mktemp("scn") / "lane_short.scn"
    path.write_text(text)
    return path


def falsify(scenario, out, *extra):
    return main(
        ["falsify", str(scenario), "--budget", "6", "--seed", "3", "--out", str(out)]
        + ["--workers", "2", "--camera", "32x24", "--batch", "3", *extra]
    )


def test_a_campaign_writes_its_summary_table_and_store_and_resumes(scenario, tmp_path, capsys):
    out = tmp_path / "run"
    code = falsify(scenario, out, "--sampler", "halton", "--controller", "p1=-0.6,p2=-1")
    summary = json.loads((out / "falsification.json").read_text())
    assert code == (1 if summary["counterexamples"] else 0)
    assert summary["simulations"] == 6 and summary["sampler"] == "halton"
    assert summary["seed"] == 3 and summary["controller"] == {"p1": -0.6, "p2": -1.0}
    assert summary["param_units"]["v0"] == "km/h" and "declared" in summary["units"]
    rows = list(csv.DictReader((out / "samples.csv").read_text().splitlines()))
    assert len(rows) == 6
    speeds = [float(r["v0 [km/h]"]) for r in rows]
    assert all(15 <= v <= 25 for v in speeds)  # shown in the declared unit, not m/s
    assert sum(int(r["violated"]) for r in rows) == summary["counterexamples"]
    for cex in summary["counterexample_samples"]:
        assert 15 <= cex["params"]["v0"] <= 25 and cex["violated"]
    lowest = min(float(r[k]) for r in rows for k in ("rho_bounded", "rho_settles"))
    assert summary["min_robustness"] == pytest.approx(lowest)
    assert "pybullet build time" not in capsys.readouterr().out  # workers keep stdout clean

    again = falsify(scenario, out, "--sampler", "halton", "--controller", "p1=-0.6,p2=-1")
    assert again == 2 and "pass --resume" in capsys.readouterr().err
    resumed = falsify(
        scenario, out, "--sampler", "halton", "--controller", "p1=-0.6,p2=-1", "--resume"
    )
    assert resumed == code
    assert "6/6 samples" in capsys.readouterr().err
    assert (
        json.loads((out / "falsification.json").read_text())["counterexamples"]
        == (summary["counterexamples"])
    )
    other = falsify(
        scenario, out, "--sampler", "random", "--controller", "p1=-0.6,p2=-1", "--resume"
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert other == 2 and len(err) == 1 and "differs in sampler" in err[0]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--controller", "p3=1"], "has no parameter 'p3' (p1, p2)"),
        (["--controller", "p1=2"], "controller parameter p1: 2 is outside [-6, 0]"),
        (["--controller", "p1"], "'p1' is not NAME=VALUE"),
        (["--controller", "p1=abc"], "p1='abc' is not a number"),
        (["--sampler", "bo"], "unknown sampler 'bo'"),
        (["--budget", "0"], "--budget must be at least 1"),
        (["--workers", "0"], "--workers must be at least 1"),
        (["--camera", "big"], "is not WIDTHxHEIGHT"),
        (["--resume"], "no campaign to resume"),
        (["--executor", "local", "--scheduler", "tcp://127.0.0.1:1"], "--scheduler needs"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(scenario, tmp_path, capsys, args, message):
    assert falsify(scenario, tmp_path / "bad", *args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_a_missing_scenario_is_exit_2(tmp_path, capsys):
    assert main(["falsify", str(tmp_path / "nope.scn"), "--out", str(tmp_path / "o")]) == 2
    assert "no such scenario file" in capsys.readouterr().err


def _stored(path):
    from cegis.runtime.falsify.store import Store

    if not path.exists():
        return []
    try:
        with Store(path) as store:
            return [(s.index, s.params, s.robustness, s.status) for s in store.samples()]
    except Exception:  # being created right now
        return []


def test_cli_campaign_killed_with_sigkill_resumes_to_the_uninterrupted_result(scenario, tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    args = ["--sampler", "annealing", "--budget", "12", "--batch", "3", "--seed", "5"]
    args += ["--workers", "2", "--camera", "32x24", "--controller", "p1=-2,p2=-1"]
    killed = tmp_path / "killed"
    child = subprocess.Popen(
        [sys.executable, "-m", "cegis", "falsify", str(scenario), "--out", str(killed), *args],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 300
    try:
        while child.poll() is None and time.monotonic() < deadline:
            if len(_stored(killed / "store.sqlite")) >= 4:
                break
            time.sleep(0.05)
    finally:
        os.killpg(child.pid, signal.SIGKILL)
        child.wait()
    assert 4 <= len(_stored(killed / "store.sqlite")) < 12
    resumed = main(["falsify", str(scenario), "--out", str(killed), "--resume", *args])
    fresh = tmp_path / "fresh"
    uninterrupted = main(["falsify", str(scenario), "--out", str(fresh), *args])
    assert _stored(killed / "store.sqlite") == _stored(fresh / "store.sqlite")
    summary = json.loads((killed / "falsification.json").read_text())
    reference = json.loads((fresh / "falsification.json").read_text())
    # Exit 1: the campaign found counterexamples (p1=-2, p2=-1 leaves the lane), 0: none.
    assert resumed == uninterrupted == (1 if reference["counterexamples"] else 0)
    for key in ("simulations", "counterexamples", "min_robustness", "counterexample_samples"):
        assert summary[key] == reference[key]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "-1"], "argument --seed: a seed must be at least 0, not -1"),
        (["--seed", "1.5"], "argument --seed: '1.5' is not a whole number"),
        (["--camera", "100000x100000"], "--camera: width must be a whole number in [16, 1024]"),
        (["--timeout", "nan"], "--timeout must be a positive number of seconds"),
        (["--timeout", "inf"], "--timeout must be a positive number of seconds"),
        (["--timeout", "1e12"], "at most 604800 (a week)"),
        (["--workers", "1000"], "--workers: at most"),
        (["--executor", "dask", "--scheduler", "bogus"], "--executor dask: cannot reach 'bogus'"),
    ],
)
def test_a_failed_start_is_one_line_exit_2_and_leaves_no_run_folder(
    scenario, tmp_path, capsys, args, message
):
    out = tmp_path / "runs" / "first"
    assert falsify(scenario, out, *args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "runs").exists()  # nothing that would refuse the next run


def test_after_a_failed_start_the_same_folder_takes_the_campaign(scenario, tmp_path, capsys):
    out = tmp_path / "run"
    assert falsify(scenario, out, "--executor", "dask", "--scheduler", "bogus") == 2
    code = falsify(scenario, out, "--budget", "2")
    summary = json.loads((out / "falsification.json").read_text())
    assert summary["simulations"] == 2
    assert code == (1 if summary["counterexamples"] else 0)


def test_an_out_folder_that_is_a_file_is_exit_2(scenario, tmp_path, capsys):
    (tmp_path / "taken").write_text("")
    assert falsify(scenario, tmp_path / "taken") == 2
    assert "is a file, not a folder" in capsys.readouterr().err


def test_a_campaign_whose_every_simulation_failed_is_no_verdict_exit_3(scenario, tmp_path, capsys):
    # alpha reads log of a negative number: every trace is NaN, every episode an error
    text = scenario.read_text().replace(
        "d     = ego.lane_offset", "d     = ego.lane_offset + log(ego.speed / (1 m/s) - 100) * 1 m"
    )
    broken = tmp_path / "broken.scn"
    broken.write_text(text)
    out = tmp_path / "run"
    assert falsify(broken, out, "--budget", "2", "--workers", "1") == 3
    printed = capsys.readouterr().out
    assert "no verdict: every simulation failed" in printed and "None" not in printed
    summary = json.loads((out / "falsification.json").read_text())
    assert summary["verdict"] == "no verdict" and summary["errors"] == 2
    rows = list(csv.DictReader((out / "samples.csv").read_text().splitlines()))
    assert all("signal 'd' is NaN" in row["error"] for row in rows)


def _children(pid):
    """The pids whose parent is `pid` (Linux /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def _alive(pid):
    """Running (not gone, not a zombie waiting for a reaper)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")
def test_kill_9_of_a_local_campaign_takes_its_workers_and_resource_tracker_with_it(
    scenario, tmp_path
):
    import os
    import signal
    import subprocess
    import sys
    import time

    args = ["--budget", "60", "--workers", "2", "--camera", "32x24", "--sampler", "random"]
    child = subprocess.Popen(
        [sys.executable, "-m", "cegis", "falsify", str(scenario), "--out", str(tmp_path / "r")]
        + args,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 120
        kids = []
        while time.monotonic() < deadline and len(kids) < 3:  # 2 workers, 1 resource tracker
            time.sleep(0.1)
            kids = _children(child.pid)
        assert len(kids) >= 3, kids
        os.kill(child.pid, signal.SIGKILL)  # the command only, as a user's kill -9 would
        child.wait()
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and any(_alive(k) for k in kids):
            time.sleep(0.1)
        assert [k for k in kids if _alive(k)] == []
    finally:
        os.killpg(child.pid, signal.SIGKILL)  # whatever survived a failing test
