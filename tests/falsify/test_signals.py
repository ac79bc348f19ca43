"""A campaign stopped by a signal leaves nothing on the terminal or the disk (issue 23): no
"leaked semaphore" warning from multiprocessing's resource tracker after kill -9 or SIGTERM, no
Dask scratch-space folders after Ctrl-C; and it resumes as before."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cegis.runtime.falsify.store import Store

sys.path.insert(0, str(Path(__file__).parents[1] / "loop"))
from test_check import small_lane  # noqa: E402


def stored(path: Path) -> int:
    try:
        with Store(path) as store:
            return len(store.samples())
    except Exception:  # being created right now
        return 0


def start(scenario: Path, out: Path, tmp: Path, *more: str) -> tuple[subprocess.Popen, Path]:
    """`cegis falsify` in a process of its own, its stderr in a file, its temporary files in
    `tmp`; returns once its store holds a sample."""
    err = out.parent / "stderr.txt"
    command = [sys.executable, "-m", "cegis", "falsify", str(scenario), "--budget", "40"]
    child = subprocess.Popen(
        [*command, "--out", str(out), *more],
        stdout=subprocess.DEVNULL,
        stderr=err.open("w"),
        env={**os.environ, "TMPDIR": str(tmp)},
        start_new_session=True,
    )
    deadline = time.monotonic() + 240
    while stored(out / "store.sqlite") < 1 and child.poll() is None:
        assert time.monotonic() < deadline, "no sample stored in time"
        time.sleep(0.1)
    assert child.poll() is None, err.read_text()
    return child, err


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM], ids=("kill-9", "SIGTERM"))
def test_a_killed_campaign_leaves_no_warning(tmp_path, how):
    scenario = small_lane(tmp_path)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    child, err = start(scenario, tmp_path / "run", tmp, "--workers", "1")
    child.send_signal(how)
    child.wait()
    time.sleep(3)  # the resource tracker notices the death and cleans up
    assert "leaked" not in err.read_text() and "Traceback" not in err.read_text()


@pytest.mark.slow
def test_ctrl_c_on_a_local_dask_cluster_leaves_no_scratch_space(tmp_path):
    scenario = small_lane(tmp_path)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    child, err = start(scenario, tmp_path / "run", tmp, "--executor", "dask", "--workers", "1")
    child.send_signal(signal.SIGINT)
    assert child.wait(timeout=60) == 130, err.read_text()
    assert "interrupted" in err.read_text()
    assert [p.name for p in tmp.iterdir() if "dask" in p.name] == []
