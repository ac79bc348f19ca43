"""Traces built by hand for the learner's tests: one sample per point, on lane_dtheta.scn's
surrogate (lane.scn before run 6: states d, theta, v; d_hat = d + E(d, theta)) or braking.scn's
(d, v; d_hat = d + E(d))."""

from pathlib import Path

import numpy as np

from cegis.lang import load
from cegis.runtime.trace import PerceptionTrace, Trace

ROOT = Path(__file__).resolve().parents[2]
LANE = load(Path(__file__).with_name("lane_dtheta.scn"))
BRAKING = load(ROOT / "scenarios" / "braking.scn")


def point_traces(X: np.ndarray, e: np.ndarray, per_trace: int = 1) -> list[Trace]:
    """Traces whose samples are the points (X [n, k] over the E inputs, e [n]; inf: no
    detection), `per_trace` consecutive points in each; other states are 1."""
    scenario = LANE if X.shape[1] == 2 else BRAKING
    inputs = next(r for r in scenario.surrogate.perceive if r.error_inputs).error_inputs
    traces = []
    for start in range(0, len(e), per_trace):
        rows = slice(start, start + per_trace)
        n = len(e[rows])
        signals = {s: np.ones(n) for s in scenario.surrogate.state}
        signals.update({name: X[rows, i].astype(float) for i, name in enumerate(inputs)})
        y = np.where(np.isinf(e[rows]), np.inf, signals["d"] + e[rows])
        traces.append(
            Trace(
                dt=scenario.step,
                signals=signals,
                perception={"d_hat": PerceptionTrace("d", y, signals["d"].copy())},
            )
        )
    return traces
