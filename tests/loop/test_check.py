"""`cegis check`: Algorithm 1 end to end on a small lane-keeping world (64x48 camera, a short
campaign, a light synthesis budget: the same code paths as the case study), its run folder,
its report, its exits, and a run killed with SIGKILL that resumes to the same result."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import replace
from html.parser import HTMLParser
from pathlib import Path

import pytest

from cegis.cli import main
from cegis.lang import load
from cegis.runtime.expr import Call, Name, Num
from cegis.runtime.falsify.analysis import clopper_pearson_upper
from cegis.runtime.falsify.certify import certificate_seed
from cegis.runtime.falsify.run import Execution
from cegis.runtime.falsify.store import Store
from cegis.runtime.learning.data import exact_model
from cegis.runtime.learning.learn import fit_model
from cegis.runtime.loop.algorithm import CheckOptions, _Iteration
from cegis.runtime.loop.classify import CLASSES, classify
from cegis.runtime.loop.record import IterationRecord
from cegis.runtime.loop.rundir import RunDir
from cegis.runtime.mtl.formula import Always, Predicate, Spec

ROOT = Path(__file__).resolve().parents[2]
WALL_CLOCK = {"time_s", "elapsed_s", "times", "synthesis_s", "falsification_s", "learning_s"}


def small_lane(folder: Path, perceive: str | None = None, spec: str | None = None) -> Path:
    """scenarios/lane.scn with a 64x48 camera, a 12-sample random campaign, a light synthesis
    budget and a 6-world certificate; `perceive` replaces d_hat's relation, `spec` adds a
    phi_M-only spec."""
    text = (ROOT / "scenarios" / "lane.scn").read_text()
    text = text.replace('import "../specs/lane.mtl"', f'import "{folder / "lane.mtl"}"')
    mtl = (ROOT / "specs" / "lane.mtl").read_text()
    if spec:
        mtl += f"\n{spec}\n"
        name = spec.split()[1]
        text = text.replace("  require bounded, settles", f"  require bounded, settles, {name}")
    (folder / "lane.mtl").write_text(mtl)
    text = text.replace(
        "perception lane_camera -> d_hat ",
        "perception lane_camera -> d_hat with width 64, with height 48 ",
    )
    if perceive is not None:
        text = re.sub(r"^    d_hat     = .*$", f"    d_hat     = {perceive}", text, flags=re.M)
    text = re.sub(r"^falsify .*$", "falsify sampler random, budget 12, seed 0", text, flags=re.M)
    text = re.sub(
        r"^synthesize .*$",
        "synthesize restarts 2, steps 20, iterations 3, attack 32, checks 200, seed 0",
        text,
        flags=re.M,
    )
    text = re.sub(r"^certify .*$", "certify n 6, confidence 0.9", text, flags=re.M)
    path = folder / "lane.scn"
    path.write_text(text)
    return path


def strip_wall_clock(record):
    """`record` without the fields that measure wall-clock time."""
    if isinstance(record, dict):
        return {k: strip_wall_clock(v) for k, v in record.items() if k not in WALL_CLOCK}
    if isinstance(record, list):
        return [strip_wall_clock(v) for v in record]
    return record


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> Path:
    """The reference run's world: it keeps the model class its figures were recorded with
    (E(d, theta), gmm clusters with hull domains, lane.scn's before run 6), whose second
    controller the light synthesis budget still finds."""
    path = small_lane(tmp_path_factory.mktemp("scenario"), perceive="d + E(d, theta)")
    learn = "learn method gmm, domain hull, max_clusters 20, bound 0.5, margin 0, region safe"
    path.write_text(re.sub(r"^learn .*$", learn + ", seed 0", path.read_text(), flags=re.M))
    return path


def run_argv(scenario: Path, out: Path) -> list[str]:
    """The command of the reference run: seed 3, at most 2 iterations."""
    return ["check", str(scenario), "--seed", "3", "--max-iterations", "2", "--out", str(out)]


@pytest.fixture(scope="module")
def finished(scenario, tmp_path_factory):
    """One uninterrupted run: (folder, exit code, result)."""
    out = tmp_path_factory.mktemp("check") / "run"
    code = main(run_argv(scenario, out))
    return out, code, json.loads((out / "result.json").read_text())


def test_a_run_follows_algorithm_1_and_records_every_step(finished):
    out, code, result = finished
    # Seed 3 on this small world: the first controller fails once, the second (after learning
    # from that counterexample) five times, and the loop reaches its cap of 2 iterations.
    assert (result["status"], result["reason"], code) == ("failure", "max_iterations", 1)
    assert (result["simulations"], result["counterexamples"]) == (24, 6)
    assert len(result["iterations"]) == 2
    first, second = result["iterations"]
    assert first["synthesis"]["status"] == "success"  # h*_M: the initial controller holds
    assert first["controller"] == pytest.approx({"p1": -0.5, "p2": -0.8})
    assert first["falsification"]["simulations"] == 12
    assert first["counterexamples"] == {"new": 1, "total": 1}
    assert second["counterexamples"] == {"new": 5, "total": 6}
    # Each campaign's counterexamples left the model synthesis played against (class a).
    assert first["classification"] == {**dict.fromkeys(CLASSES, 0), "outside_model": 1}
    assert second["classification"] == {**dict.fromkeys(CLASSES, 0), "outside_model": 5}
    assert first["changed"] is True and second["changed"] is True
    assert first["model"]["outputs"]["d_hat"]["clusters"] >= 1
    assert (out / first["model"]["path"]).is_file()
    assert second["synthesis"]["objective"]["reference"] == pytest.approx(first["controller"])
    for k, it in enumerate(result["iterations"], 1):
        assert it["iteration"] == k and (out / f"iter-{k:02d}" / "iteration.json").is_file()
        stored = json.loads((out / f"iter-{k:02d}" / "iteration.json").read_text())
        assert stored == it
    seeds = [it["falsification"]["seed"] for it in result["iterations"]]
    assert len(set(seeds)) == len(seeds)  # every campaign its own derived seed
    assert result["simulations"] == sum(
        it["falsification"]["simulations"] for it in result["iterations"]
    )
    assert result["scenario_sha256"] and result["seed"] == 3


def test_classify_applies_its_rules_in_order(finished):
    out, _, result = finished
    scenario = load(result["scenario"])
    template = scenario.controller
    first = result["iterations"][0]
    controller = {p.name: p.from_unit(first["controller"][p.name]) for p in template.params}
    with Store(out / "iter-01" / "falsify" / "store.sqlite") as store:
        (sample,) = [s for s in store.samples() if s.violated]
        trace = store.trace(sample.index)
    assert sample.violated_specs == ["bounded", "settles"]
    region = "all"  # every perception sample counts, whatever phi_M's safe set
    learned = fit_model(scenario, [trace], replace(scenario.learn, region=region))  # holds it

    def judged(violated, model, on=scenario):
        return classify(on, trace, violated, model, controller, region)

    # (a) against h*_M (no error at all) the camera's error leaves the model,
    assert judged(sample.violated_specs, exact_model(scenario)) == "outside_model"
    # (d) inside the learned model, but violating no spec phi_M requires,
    assert judged([], learned) == "spec_not_modelled"
    # (b) its replay on the surrogate, with its own perception errors, violates phi_M,
    assert judged(sample.violated_specs, learned) == "synthesis_missed"
    # (c) a phi_M the replay satisfies (|d| <= 100 m): the surrogate disagrees with PyBullet.
    loose = Spec("loose", Always(Predicate(Call("abs", (Name("d"),)), "<=", Num(100.0))))
    relaxed = replace(scenario, surrogate=replace(scenario.surrogate, specs=(loose,)))
    assert judged(["loose"], learned, relaxed) == "dynamics_mismatch"


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.references = [], []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img":
            self.images.append(attrs.get("src", ""))
        for key in ("href", "src"):
            if key in attrs and tag != "img":
                self.references.append(attrs[key])


def test_the_report_is_one_self_contained_page(finished):
    out, _, _ = finished
    for path in (out / "report.html", _rerendered(out)):
        page = _Page()
        text = path.read_text()
        page.feed(text)
        assert len(page.images) >= 4  # progress, first controller's traces, model (2 figures)
        assert all(src.startswith("data:image/png;base64,") for src in page.images)
        assert not page.references and "http://" not in text and "https://" not in text


def _rerendered(out: Path) -> Path:
    (out / "report.html").unlink()
    assert main(["report", str(out)]) == 0
    return out / "report.html"


def test_a_killed_run_resumes_to_the_same_result(scenario, finished, tmp_path):
    out = tmp_path / "run"
    command = [sys.executable, "-m", "cegis", *run_argv(scenario, out)]
    child = subprocess.Popen(
        command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    store = out / "iter-01" / "falsify" / "store.sqlite"
    deadline = time.monotonic() + 180
    try:
        while child.poll() is None and time.monotonic() < deadline:
            if _stored(store) >= 4:
                break
            time.sleep(0.05)
    finally:
        os.killpg(child.pid, signal.SIGKILL)
        child.wait()
    assert 4 <= _stored(store) < 12, "the kill must land inside the first campaign"
    assert not (out / "result.json").exists()
    assert main(run_argv(scenario, out)) == 2  # an unfinished run is refused without --resume
    assert main([*run_argv(scenario, out), "--resume"]) == finished[1]
    result = json.loads((out / "result.json").read_text())
    assert strip_wall_clock(result) == strip_wall_clock(finished[2])


def _stored(path: Path) -> int:
    if not path.exists():
        return 0
    try:
        with Store(path) as store:
            return len(store.samples())
    except Exception:  # being created right now
        return 0


CERTIFICATE_FIELDS = {"n", "violations", "errors", "confidence", "upper_bound", "specs", "seed"}


def test_a_success_ends_with_a_certificate_in_result_json_and_the_report(tmp_path, capsys):
    # The case study's final controller as the initial one: the first campaign finds nothing.
    scenario = small_lane(tmp_path)
    text = scenario.read_text().replace(
        "= -0.5, p2 in [-6, 0] = -0.8", "= -3.23, p2 in [-6, 0] = -0.229"
    )
    scenario.write_text(text)
    out = tmp_path / "run"
    assert main(["check", str(scenario), "--seed", "3", "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["status"] == "success" and len(result["iterations"]) == 1
    certificate = result["certificate"]
    assert set(certificate) == CERTIFICATE_FIELDS | {"against"}
    assert (certificate["n"], certificate["confidence"]) == (6, 0.9)  # the certify line
    assert certificate["seed"] == certificate_seed(3)
    assert certificate["seed"] != result["iterations"][0]["falsification"]["seed"]
    assert certificate["against"] is None  # the first controller is the final one
    assert certificate == result["iterations"][0]["certificate"]
    assert certificate == json.loads(
        (out / "iter-01" / "certificate" / "certificate.json").read_text()
    )
    bad = certificate["violations"] + certificate["errors"]
    assert certificate["upper_bound"] == pytest.approx(clopper_pearson_upper(bad, 6, 0.9))
    printed = capsys.readouterr().out
    assert f"certificate: {certificate['violations']} violations of 6 worlds" in printed
    page = (out / "report.html").read_text()
    assert "<h2>Certificate</h2>" in page and f"<b>{certificate['violations']} of 6</b>" in page

    off = tmp_path / "off"
    assert main(["check", str(scenario), "--seed", "3", "--out", str(off), "--certify", "0"]) == 0
    assert json.loads((off / "result.json").read_text())["certificate"] is None
    assert not (off / "iter-01" / "certificate").exists()


def test_a_certificate_that_finds_a_violation_sends_the_loop_on(tmp_path, capsys):
    # A one-sample campaign misses what the first controller's 6-world certificate finds: the
    # certificate's violating worlds are the iteration's counterexamples, learned from.
    scenario = small_lane(tmp_path)
    text = re.sub(
        r"^falsify .*$",
        "falsify sampler random, budget 1, seed 0",
        scenario.read_text(),
        flags=re.M,
    )
    scenario.write_text(text)
    out = tmp_path / "run"
    argv = ["check", str(scenario), "--seed", "1", "--max-iterations", "1", "--out", str(out)]
    assert main(argv) == 1
    result = json.loads((out / "result.json").read_text())
    (it,) = result["iterations"]
    certificate = it["certificate"]
    assert it["falsification"]["counterexamples"] == 0 and certificate["violations"] == 2
    assert certificate["seed"] == certificate_seed(1) and certificate["against"] is None
    assert it["counterexamples"] == {"new": 2, "total": 2} and it["changed"] is True
    assert (out / "iter-01" / "model.json").is_file()
    assert result["reason"] == "max_iterations" and result["certificate"] is None
    assert (result["simulations"], result["counterexamples"]) == (1 + 6, 2)
    assert "certificate: 2 of 6 violate" in capsys.readouterr().out
    assert "<td>2 / 6</td>" in (out / "report.html").read_text()


def test_a_clean_certificate_takes_the_first_controller_as_its_control(tmp_path):
    scenario = load(small_lane(tmp_path))
    final = {"p1": -3.23, "p2": -0.229}
    first = {"p1": -0.5, "p2": -0.8}  # iteration 1's controller (SI)
    record = IterationRecord(2, final, {})
    run = RunDir(tmp_path / "run")
    options = CheckOptions(seed=4, execution=Execution(workers=2, progress=False), certify=3)
    step = _Iteration(scenario, run, 2, options, lambda *_: None)
    assert step.certification(final, record, attempt=1, first=first) == []
    certificate = record.certificate
    assert certificate["n"] == 3 and certificate["violations"] == 0
    assert certificate["seed"] == certificate_seed(4, 1) != certificate_seed(4)
    assert certificate["against"]["controller"] == {"p1": -0.5, "p2": -0.8}
    assert sum(certificate["against"]["paired"].values()) == 3
    for folder in ("controller", "against"):
        path = run.certificate(2) / folder / "falsification.json"
        summary = json.loads(path.read_text())
        assert summary["seed"] == certificate_seed(4, 1) and summary["sampler"] == "random"


def test_a_model_that_cannot_change_ends_the_loop(tmp_path):
    # d_hat is declared exact: there is nothing to learn, so the first counterexample ends it.
    scenario = small_lane(tmp_path, perceive="d")
    out = tmp_path / "run"
    assert main(["check", str(scenario), "--seed", "3", "--out", str(out)]) == 1
    result = json.loads((out / "result.json").read_text())
    assert result["reason"] == "model_unchanged" and len(result["iterations"]) == 1
    assert result["iterations"][0]["changed"] is False


def test_an_infeasible_synthesis_stops_at_once(tmp_path):
    # phi_M asks |d| <= 1 cm from t = 0, while X_M^0 starts up to 40 cm off the lane centre.
    scenario = small_lane(tmp_path, spec="spec centred = always (abs(d) <= 0.01 m)")
    out = tmp_path / "run"
    assert main(["check", str(scenario), "--out", str(out)]) == 1
    result = json.loads((out / "result.json").read_text())
    assert result["reason"] == "synthesis_infeasible" and result["simulations"] == 0
    assert not (out / "iter-01" / "falsify").exists()


@pytest.mark.parametrize(
    "argv, words",
    [
        (["check", "nowhere.scn"], "nowhere.scn: no such scenario file"),
        (["check", "{scenario}", "--resume"], "--resume needs --out"),
        (["check", "{scenario}", "--seed", "-1"], "--seed"),
        (["check", "{scenario}", "--max-iterations", "0"], "--max-iterations"),
        (["check", "{scenario}", "--certify", "-1"], "--certify must be at least 0, not -1"),
        (["check", "{broken}"], "error[E"),
        (["check", "{no_surrogate}"], "surrogate"),
        (["report", "{tmp}/none"], "no such run folder"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, words):
    scenario = small_lane(tmp_path)
    broken = tmp_path / "broken.scn"
    text = scenario.read_text()
    broken.write_text(text.replace("surrogate\n", "surrogate(\n"))
    no_surrogate = tmp_path / "no_surrogate.scn"
    no_surrogate.write_text(
        text[: text.index("surrogate\n")] + text[text.index("require bounded") :]
    )
    argv = [
        a.format(scenario=scenario, broken=broken, no_surrogate=no_surrogate, tmp=tmp_path)
        for a in argv
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]


def test_a_run_that_cannot_start_its_campaign_leaves_nothing_behind(scenario, tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["check", str(scenario), "--out", str(out), "--executor", "dask", "--scheduler"]
    assert main([*argv, "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "cannot reach" in err[-1] and not out.exists()
