"""Kill a real campaign process with SIGKILL mid-run, resume it, and get exactly the store an
uninterrupted campaign with the same seed writes."""

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from falsify_helpers import KILL_CONFIG, Bowl, kill_problem

from cegis.runtime.falsify.campaign import Campaign, CampaignConfig
from cegis.runtime.falsify.executors import LocalEngine
from cegis.runtime.falsify.progress import PlainProgress
from cegis.runtime.falsify.store import Store

HELPERS = Path(__file__).with_name("falsify_helpers.py")
CONFIG = CampaignConfig(**KILL_CONFIG)


def snapshot(path):
    with Store(path) as store:
        samples = [(s.index, s.params, s.robustness, s.status, s.error) for s in store.samples()]
        traces = [t.to_json() for t in store.counterexamples()]
        return samples, traces, store.config()


def _count(path):
    if not path.exists():
        return 0
    try:
        with Store(path) as store:
            return len(store.samples())
    except Exception:  # the store is being created right now
        return 0


def test_sigkill_then_resume_equals_an_uninterrupted_run(tmp_path):
    killed = tmp_path / "killed.sqlite"
    child = subprocess.Popen(
        [sys.executable, str(HELPERS), str(killed), "0.15", "fresh"],
        start_new_session=True,  # its own process group: the kill takes its workers too
    )
    deadline = time.monotonic() + 120
    try:
        # Kill inside a batch (some of its samples stored, some running) after a few batches.
        while child.poll() is None and time.monotonic() < deadline:
            count = _count(killed)
            if count >= 10 and count % CONFIG.batch:
                break
            time.sleep(0.02)
    finally:
        os.killpg(child.pid, signal.SIGKILL)
        child.wait()
    done_before = _count(killed)
    assert 10 <= done_before < CONFIG.budget, "the kill must land mid-campaign"
    assert done_before % CONFIG.batch, "the kill must land inside a batch"

    with LocalEngine(2) as engine, Store(killed) as store:
        Campaign(kill_problem(0.0), CONFIG, store).run(engine, resume=True)
    reference = tmp_path / "reference.sqlite"
    with LocalEngine(2) as engine, Store(reference) as store:
        Campaign(kill_problem(0.0), CONFIG, store).run(engine)

    resumed, expected = snapshot(killed), snapshot(reference)
    assert len(resumed[0]) == CONFIG.budget
    assert resumed == expected
    assert expected[1], "the campaign must have found counterexamples to compare traces"


def test_a_resumed_finished_campaign_keeps_its_measured_time(tmp_path):
    config = CampaignConfig(budget=6, batch=3)
    path = tmp_path / "store.sqlite"
    with LocalEngine(1) as engine, Store(path) as store:
        first = Campaign(Bowl(), config, store).run(engine)
    stream = io.StringIO()
    progress = PlainProgress(config.budget, stream)
    with LocalEngine(1) as engine, Store(path) as store:
        again = Campaign(Bowl(), config, store, progress).run(engine, resume=True)
    progress.close()
    assert again.elapsed == first.elapsed > 0  # not the replay's few milliseconds
    assert (
        stream.getvalue()
        .strip()
        .endswith(
            "6/6 samples, 0 counterexamples, 0 errors, "
            f"best robustness {again.min_robustness:.4g}, stored"
        )
    )
