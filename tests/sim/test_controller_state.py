"""A controller with state on the simulator (scenarios/lane_pid.scn): the episode starts the
state afresh, records it beside the controls for specs to read, `identify` takes it from the
trace, and a state the law does not read changes nothing else."""

from pathlib import Path

import numpy as np
import pytest
from shipped import shipped_scenario

from cegis.lang import load
from cegis.runtime.mtl.monitor import evaluate_specs
from cegis.runtime.sim.episode import EpisodeOptions, run_episode
from cegis.runtime.sim.identify import _transitions, sample_traces, summarize

ROOT = Path(__file__).resolve().parents[2]
SMALL = EpisodeOptions(camera_size=(64, 48), horizon=1.0)


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    """lane_pid.scn requiring a spec on the integral as well."""
    folder = tmp_path_factory.mktemp("pid")
    mtl = (ROOT / "specs" / "lane.mtl").read_text()
    mtl += "\nsignal integral : m*s\nspec wound = always (abs(integral) <= 0.02 m * 1 s)\n"
    (folder / "lane.mtl").write_text(mtl)
    text = (ROOT / "scenarios" / "lane_pid.scn").read_text()
    text = text.replace('import "../specs/lane.mtl"', 'import "lane.mtl"')
    text = text.replace("\nrequire bounded, settles ", "\nrequire bounded, settles, wound ")
    (folder / "lane_pid.scn").write_text(text)
    return load(folder / "lane_pid.scn")


@pytest.fixture(scope="module")
def trace(scenario):
    return run_episode(scenario, scenario.params.complete({"d0": 0.3}), {"p3": -0.5}, SMALL)


def test_the_episode_records_the_state_the_law_read_at_each_step(trace):
    assert set(trace.controls) == {"steer", "integral"}
    integral, d_hat = trace.controls["integral"], trace.perception["d_hat"].values
    assert len(integral) == trace.length == 21 and integral[0] == 0.0
    np.testing.assert_array_equal(integral[1:], integral[:-1] + d_hat[:-1] * 0.05)
    steer = np.clip(
        -0.5 * trace.perception["theta_hat"].values - 0.8 * d_hat - 0.5 * integral, -0.5, 0.5
    )
    np.testing.assert_allclose(trace.controls["steer"], steer, rtol=0, atol=1e-15)


def test_a_spec_reads_the_state(trace, scenario):
    robustness = evaluate_specs(scenario.specs, trace)
    worst = np.abs(trace.controls["integral"]).max()
    assert robustness["wound"] == pytest.approx(0.02 - worst)
    assert worst > 0.02  # the integral winds up past the bound within the second


def test_every_episode_starts_from_the_initial_state(scenario, trace):
    again = run_episode(scenario, scenario.params.complete({"d0": 0.3}), {"p3": -0.5}, SMALL)
    np.testing.assert_array_equal(again.controls["integral"], trace.controls["integral"])
    other = run_episode(scenario, scenario.params.complete({"d0": -0.2}), {}, SMALL)
    assert other.controls["integral"][0] == 0.0


def test_identify_reads_the_state_along_the_trace(scenario):
    traces = sample_traces(scenario, episodes=1, seed=3, options=SMALL)
    _, _, env = _transitions(scenario, traces, ())
    n = traces[0].length - 1
    np.testing.assert_array_equal(env["integral"], traces[0].controls["integral"][:n])
    result = summarize(scenario, traces, seed=3, restrict=False)
    assert result.transitions == n and [s.state for s in result.states] == ["d", "theta", "v"]


def test_a_state_the_law_does_not_read_leaves_the_episode_bit_identical(tmp_path):
    """scenarios/lane.scn with and without a state beside its law: the same trace, bit for bit,
    but for the state's own series."""
    law = "  steer = clip(p1 * theta_hat + p2 * d_hat, -0.5 rad, 0.5 rad)\n"
    update = "  next seen = seen + d_hat * 50 ms\n"
    text = shipped_scenario("lane")
    kept = shipped_scenario("lane", {law: "  state seen : m*s = 0\n" + law + update})
    (tmp_path / "lane.scn").write_text(text)
    (tmp_path / "kept.scn").write_text(kept)
    memoryless, with_state = (load(tmp_path / name) for name in ("lane.scn", "kept.scn"))
    traces = [
        run_episode(s, s.params.complete({"d0": 0.3}), {}, SMALL) for s in (memoryless, with_state)
    ]
    a, b = (t.to_json() for t in traces)
    assert set(b["controls"]) - set(a["controls"]) == {"seen"}
    del b["controls"]["seen"]
    assert a == b
