"""Positive control: against a model with a large perception error, the controller synthesized
for E = 0 is shown violating phi_M, and the one synthesized for the model differs and holds."""

import numpy as np
import pytest
from synth_helpers import ROOT, band, soundness, toy

from cegis.lang import load
from cegis.runtime.surrogate.error_model import load as load_model
from cegis.runtime.synthesis.search import synthesize


def _control(scenario, model):
    blind = synthesize(scenario, None, {})
    assert blind.status == "success", blind.reason
    # E = 0's controller, judged against the model: the soundness attack finds violations.
    assert soundness(scenario, model, blind.controller, seed=99) < 0
    aware = synthesize(scenario, model, blind.controller)
    assert aware.status == "success", aware.reason
    assert aware.controller != pytest.approx(blind.controller, abs=1e-3)
    assert soundness(scenario, model, aware.controller, seed=98) >= scenario.synthesize.margin
    return blind, aware


def test_a_biased_line_sensor():
    # The estimate reads 0.3 to 0.4 m high everywhere: the settling set is only 0.2 m wide.
    blind, aware = _control(toy(), band("x_hat", 0.3, 0.4))
    # The law learns to offset the bias: the rest point x = -e - p2 / p1 must lie within 0.2 m
    # for both ends of the band, so -p2 / p1 in [0.2, 0.5] m (E = 0 wanted it near 0).
    assert 0.2 < -aware.controller["p2"] / aware.controller["p1"] < 0.5
    assert abs(blind.controller["p2"] / blind.controller["p1"]) < 0.2


@pytest.mark.slow
def test_the_lane_detector_that_locks_onto_the_neighbouring_line():
    """bench/models/lane_5.json: |theta| >= 0.2 rad makes d_hat err by about 1.6 to 1.9 m."""
    lane = load(ROOT / "scenarios" / "lane.scn")
    model = load_model(ROOT / "bench" / "models" / "lane_5.json")
    blind, aware = _control(lane, model)
    assert blind.controller == pytest.approx({"p1": -0.5, "p2": -0.8})
    # The paper's insight: |p2| small against |p1| when d_hat errs.
    assert abs(aware.controller["p1"]) > 4 * abs(aware.controller["p2"])
    assert np.isfinite(aware.robustness)
