"""The example plugin: installed with pip into a scratch folder, its perception module is
usable from a .scn file with no change to cegis."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PLUGIN = ROOT / "examples" / "plugins" / "cegis-edge-lane"


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory) -> Path:
    target = tmp_path_factory.mktemp("site")
    source = tmp_path_factory.mktemp("src") / PLUGIN.name  # pip builds in place: keep it clean
    shutil.copytree(PLUGIN, source, ignore=shutil.ignore_patterns("build", "*.egg-info"))
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(source),
        ],
        check=True,
        capture_output=True,
        timeout=300,
    )
    return target


def test_an_installed_plugin_runs_in_a_scenario(plugin_path, tmp_path):
    text = (ROOT / "scenarios" / "lane.scn").read_text()
    text = text.replace('import "../specs/lane.mtl"', f'import "{ROOT / "specs" / "lane.mtl"}"')
    text = text.replace("terminate after 4 s", "terminate after 0.5 s")
    text = text.replace("perception lane_camera -> d_hat", "perception edge_lane_camera -> d_hat")
    scenario = tmp_path / "edge.scn"
    scenario.write_text(text)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin_path), *sys.path])}
    run = subprocess.run(
        [sys.executable, "-m", "cegis", "simulate", str(scenario), "--param", "d0=0.3", "--json"],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    record = json.loads(run.stdout)
    # Exit 0: every spec holds over the half-second episode.
    assert run.returncode == 0 and min(record["robustness"].values()) >= 0, run.stderr
    d_hat = record["perception"]["d_hat"]
    assert d_hat["truth"] == "d"
    # The plugin's detector really measures the offset: 0.3 m at the start, within 0.15 m.
    assert abs(d_hat["values"][0] - 0.3) < 0.15


def test_without_the_plugin_the_name_is_unknown(tmp_path):
    text = (ROOT / "scenarios" / "lane.scn").read_text()
    text = text.replace('import "../specs/lane.mtl"', f'import "{ROOT / "specs" / "lane.mtl"}"')
    text = text.replace("perception lane_camera -> d_hat", "perception edge_lane_camera -> d_hat")
    scenario = tmp_path / "edge.scn"
    scenario.write_text(text)
    run = subprocess.run(
        [sys.executable, "-m", "cegis", "simulate", str(scenario)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 2
    assert "unknown perception module 'edge_lane_camera'" in run.stderr
