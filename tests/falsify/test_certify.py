"""The statistical certificate: its statistics against known values, its record, `cegis certify`
end to end on a short low-resolution lane world (both controllers on the same worlds), a
certificate killed with SIGKILL that resumes to the same record, and bad input."""

import contextlib
import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from scipy.stats import beta, binom, binomtest

from cegis.cli import main
from cegis.runtime.falsify.analysis import clopper_pearson_upper, mcnemar_exact
from cegis.runtime.falsify.campaign import CampaignResult
from cegis.runtime.falsify.certify import CertifyConfig, certificate, certificate_seed
from cegis.runtime.falsify.store import Sample, Store
from cegis.runtime.loop.algorithm import derived_seed

ROOT = Path(__file__).resolve().parents[2]
FIELDS = {"n", "violations", "errors", "confidence", "upper_bound", "specs", "seed", "against"}
CONTROL_FIELDS = {"controller", "violations", "paired", "mcnemar_p"}


@pytest.mark.parametrize(
    "k, n, confidence",
    [(0, 1000, 0.95), (0, 10, 0.99), (3, 50, 0.95), (17, 200, 0.9), (49, 50, 0.95), (1, 2, 0.5)],
)
def test_the_upper_bound_is_the_exact_one_sided_clopper_pearson_bound(k, n, confidence):
    bound = clopper_pearson_upper(k, n, confidence)
    assert bound == pytest.approx(beta.ppf(confidence, k + 1, n - k), rel=1e-12)
    # Its definition: at p = bound, seeing k or fewer violations has probability 1 - confidence.
    assert binom.cdf(k, n, bound) == pytest.approx(1 - confidence, rel=1e-9)


def test_the_bound_of_no_violation_is_the_closed_form_and_the_edges_are_one():
    assert clopper_pearson_upper(0, 1000, 0.95) == pytest.approx(1 - 0.05 ** (1 / 1000))
    assert clopper_pearson_upper(0, 1000, 0.95) <= 0.003  # 0 of 1,000 at 95%: at most 0.3%
    assert clopper_pearson_upper(0, 10, 0.9) == pytest.approx(1 - 0.1 ** (1 / 10))
    assert clopper_pearson_upper(7, 7, 0.95) == 1.0 and clopper_pearson_upper(0, 0, 0.95) == 1.0


@pytest.mark.parametrize("b, c", [(0, 1), (0, 10), (1, 9), (3, 7), (5, 5), (12, 30), (215, 0)])
def test_mcnemar_is_the_exact_binomial_test_on_the_discordant_pairs(b, c):
    assert mcnemar_exact(b, c) == pytest.approx(binomtest(b, b + c, 0.5).pvalue, rel=1e-12)
    assert mcnemar_exact(b, c) == mcnemar_exact(c, b)


def test_mcnemar_known_values():
    assert mcnemar_exact(0, 10) == 2 / 1024
    assert mcnemar_exact(1, 9) == 2 * 11 / 1024
    assert mcnemar_exact(5, 5) == 1.0 and mcnemar_exact(0, 0) == 1.0
    assert 0 < mcnemar_exact(0, 215) < 1e-60


def _sample(i, robustness=None, status="ok"):
    return Sample(i, {"x": float(i)}, robustness or {}, status, None if status == "ok" else "x")


def test_a_record_counts_errors_as_violations_in_the_bound_and_pairs_the_worlds():
    ok = {"a": 1.0, "b": 1.0}
    mine = [_sample(i, ok) for i in range(10)]
    mine[2] = _sample(2, {"a": -0.1, "b": 1.0})
    mine[5] = _sample(5, status="timeout")
    theirs = [_sample(i, ok) for i in range(10)]
    for i in (2, 5, 7, 8):
        theirs[i] = _sample(i, {"a": 1.0, "b": -1.0})
    theirs[9] = _sample(9, status="error")
    summary = {"controller": {"p1": -0.5, "p2": -0.8}}
    config = CertifyConfig(n=10, confidence=0.9, seed=11)
    record = certificate(
        CampaignResult(mine, 1.0), ["a", "b"], config, (CampaignResult(theirs, 1.0), summary)
    )
    assert set(record) == FIELDS and set(record["against"]) == CONTROL_FIELDS
    assert (record["n"], record["violations"], record["errors"]) == (10, 1, 1)
    assert record["upper_bound"] == clopper_pearson_upper(2, 10, 0.9)  # 1 violation + 1 error
    assert record["specs"] == {"a": 1, "b": 0}
    assert record["confidence"] == 0.9 and record["seed"] == 11
    control = record["against"]
    assert control["controller"] == {"p1": -0.5, "p2": -0.8} and control["violations"] == 4
    # worlds 2 and 5 (an error of the certified controller counts as its violation) are shared
    assert control["paired"] == {"both": 2, "controller_only": 0, "against_only": 2, "neither": 6}
    assert control["mcnemar_p"] == mcnemar_exact(0, 2) == 0.5
    alone = certificate(CampaignResult(mine, 1.0), ["a", "b"], config)
    assert set(alone) == FIELDS and alone["against"] is None


def test_the_certificate_stream_is_no_campaign_of_the_loop():
    seeds = [certificate_seed(s) for s in range(200)]
    assert all(2**32 <= s < 2**33 for s in seeds) and len(set(seeds)) == len(seeds)
    assert certificate_seed(5) == certificate_seed(5)
    loop = {derived_seed(s, k, step) for s in range(200) for k in range(1, 11) for step in (
        "synthesize", "falsify", "learn")}  # fmt: skip
    assert max(loop) < 2**32 and not loop & set(seeds)


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    """scenarios/lane.scn with a 1 s horizon, its import made absolute."""
    text = (ROOT / "scenarios" / "lane.scn").read_text()
    text = text.replace('import "../specs/lane.mtl"', f'import "{ROOT / "specs" / "lane.mtl"}"')
    text = text.replace("terminate after 4 s", "terminate after 1 s")
    path = tmp_path_factory.mktemp("scn") / "lane_short.scn"
    path.write_text(text)
    return path


def certify_argv(scenario, out, *extra):
    return [
        "certify", str(scenario), "--controller", "p1=-3.23,p2=-0.229", "--against",
        "p1=-0.5,p2=-0.8", "--n", "12", "--seed", "7", "--workers", "2", "--camera", "32x24",
        "--out", str(out), *extra,
    ]  # fmt: skip


@pytest.fixture(scope="module")
def certified(scenario, tmp_path_factory):
    """One uninterrupted certificate: (folder, exit code, certificate.json, stdout)."""
    out = tmp_path_factory.mktemp("certify") / "run"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        code = main(certify_argv(scenario, out))
    return out, code, json.loads((out / "certificate.json").read_text()), printed.getvalue()


def _rows(folder):
    return list(csv.DictReader((folder / "samples.csv").read_text().splitlines()))


def test_both_controllers_run_on_the_same_iid_worlds_and_the_record_says_what_they_did(certified):
    out, code, record, printed = certified
    assert set(record) == FIELDS and set(record["against"]) == CONTROL_FIELDS
    assert record["n"] == 12 and record["seed"] == 7 and record["confidence"] == 0.95
    mine, theirs = _rows(out / "controller"), _rows(out / "against")
    worlds = ["d0 [m]", "theta0 [rad]", "v0 [km/h]"]
    assert [[r[w] for w in worlds] for r in mine] == [[r[w] for w in worlds] for r in theirs]
    assert len({r["d0 [m]"] for r in mine}) == 12  # drawn, not repeated
    for folder in ("controller", "against"):
        summary = json.loads((out / folder / "falsification.json").read_text())
        assert (summary["sampler"], summary["seed"], summary["budget"]) == ("random", 7, 12)
    violated = [r["violated"] == "1" for r in mine]
    failed = [r["status"] != "ok" for r in mine]
    assert record["violations"] == sum(violated) and record["errors"] == sum(failed)
    for spec, count in record["specs"].items():
        assert count == sum(r[f"rho_{spec}"] != "" and float(r[f"rho_{spec}"]) < 0 for r in mine)
    bad = [v or f for v, f in zip(violated, failed, strict=True)]
    assert record["upper_bound"] == clopper_pearson_upper(sum(bad), 12, 0.95)
    control = record["against"]
    theirs_bad = [r["violated"] == "1" for r in theirs]
    assert control["controller"] == {"p1": -0.5, "p2": -0.8}
    assert control["violations"] == sum(theirs_bad)
    pairs = list(zip(bad, theirs_bad, strict=True))
    assert control["paired"] == {
        "both": pairs.count((True, True)),
        "controller_only": pairs.count((True, False)),
        "against_only": pairs.count((False, True)),
        "neither": pairs.count((False, False)),
    }
    paired = control["paired"]
    assert control["mcnemar_p"] == mcnemar_exact(paired["controller_only"], paired["against_only"])
    assert code == (1 if record["violations"] else 3 if record["errors"] else 0)
    assert f"{record['violations']} violations of 12 worlds" in printed
    assert "failed simulations counted as violations" in printed
    assert f"positive control (p1=-0.5, p2=-0.8): {control['violations']} violations" in printed


def _stored(path: Path) -> int:
    if not path.exists():
        return 0
    try:
        with Store(path) as store:
            return len(store.samples())
    except Exception:  # being created right now
        return 0


def test_a_killed_certificate_resumes_to_the_same_record(scenario, certified, tmp_path):
    out = tmp_path / "run"
    command = [sys.executable, "-m", "cegis", *certify_argv(scenario, out)]
    child = subprocess.Popen(
        command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    store = out / "controller" / "store.sqlite"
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
    assert not (out / "certificate.json").exists()
    assert main(certify_argv(scenario, out)) == 2  # refused without --resume
    assert main(certify_argv(scenario, out, "--resume")) == certified[1]
    assert json.loads((out / "certificate.json").read_text()) == certified[2]


@pytest.mark.parametrize(
    "argv, words",
    [
        (["nowhere.scn", "--controller", "p1=-1"], "nowhere.scn: no such scenario file"),
        (["{scenario}"], "--controller"),
        (["{scenario}", "--controller", "p1=-1", "--n", "0"], "--n must be at least 1, not 0"),
        (["{scenario}", "--controller", "p1=-1", "--confidence", "1.5"], "--confidence must be"),
        (["{scenario}", "--controller", "p9=-1"], "has no parameter 'p9'"),
        (["{scenario}", "--controller", "p1=-1", "--against", "p1=x"], "p1='x' is not a number"),
        (["{scenario}", "--controller", "p1=-1", "--seed", "-1"], "--seed"),
        (["{scenario}", "--controller", "p1=-1", "--resume"], "--resume needs --out"),
        (["{scenario}", "--controller", "p1=-1", "--resume", "--out", "{tmp}"], "no certificate"),
        (["{scenario}", "--controller", "p1=-1", "--camera", "big"], "--camera"),
        (
            ["{off}", "--controller", "p1=-1"],
            "its certify line sets n 0 (no certificate); pass --n",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(scenario, tmp_path, capsys, argv, words):
    off = tmp_path / "off.scn"
    off.write_text(scenario.read_text().replace("certify n 1000", "certify n 0"))
    argv = ["certify", *(a.format(scenario=scenario, tmp=tmp_path, off=off) for a in argv)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err


def test_cegis_certify_from_python_gives_the_record_the_command_writes(
    scenario, certified, tmp_path
):
    import cegis

    _, _, written, _ = certified
    result = cegis.certify(
        scenario,
        {"p1": -3.23, "p2": -0.229},
        against={"p1": -0.5, "p2": -0.8},
        n=12,
        seed=7,
        workers=2,
        camera=(32, 24),
        out=tmp_path / "api",
    )
    assert isinstance(result, cegis.Certificate)
    assert result.to_json() == written
    assert json.loads((tmp_path / "api" / "certificate.json").read_text()) == written
