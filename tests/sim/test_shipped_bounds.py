"""The disturbance bounds shipped in scenarios/*.scn hold on fresh simulator samples.

The bounds were measured with `cegis identify` (seed 100, full-resolution camera); here a seed
they never saw, a small camera and short episodes give new transitions, and every one must lie
inside the declared `x' = rhs + [low, high]` of every state (within phi_M's safe set, the region
identify measures). A simulator change that makes f_M stop over-approximating f_S fails this.
"""

from pathlib import Path

import pytest

from cegis.lang import load
from cegis.runtime.sim.episode import EpisodeOptions
from cegis.runtime.sim.identify import identify

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.mark.parametrize(
    ("name", "episodes", "horizon"),
    [("lane", 4, 2.0), ("braking", 2, 8.0)],
)
def test_shipped_disturbance_bounds_hold_on_fresh_samples(name, episodes, horizon):
    scenario = load(SCENARIOS / f"{name}.scn")
    assert all(d.disturbance is not None for d in scenario.surrogate.dynamics)
    options = EpisodeOptions(camera_size=(64, 48), horizon=horizon)
    result = identify(scenario, episodes, seed=20261213, options=options)
    assert result.region.startswith("safe set of phi_M")
    assert result.transitions >= episodes * 10  # most of every short episode is counted
    for fit in result.states:
        assert fit.holds, f"{name}: {fit.state}' needs {fit.needed}, declared {fit.declared}"
