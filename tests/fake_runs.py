"""A falsification run folder written directly to its store, for tests of what reads one
(`cegis model fit`, `cegis.learn`) without running a simulator."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from cegis.runtime.falsify.store import Sample, Store
from cegis.runtime.trace import PerceptionTrace, Trace


def lane_trace(rng: np.random.Generator) -> Trace:
    """A lane trace: the detector is right near theta = 0 and 1.7 m off beyond 0.2 rad."""
    n = 30
    theta = rng.uniform(-0.3, 0.3) + np.linspace(0, 0.05, n)
    d = rng.uniform(-0.8, 0.8) + np.linspace(0, 0.1, n)
    e = np.where(theta > 0.2, -1.7, 0.0) + rng.uniform(-0.02, 0.02, n)
    signals = {"d": d, "theta": theta, "v": np.full(n, 6.0)}
    return Trace(dt=0.05, signals=signals, perception={"d_hat": PerceptionTrace("d", d + e, d)})


def lane_run(folder: Path, scenario: Path) -> Path:
    """FOLDER as `cegis falsify` writes it for SCENARIO (a copy of lane.scn): config naming the
    scenario, 12 samples, 8 of them counterexamples with their traces."""
    problem = {
        "kind": "scenario",
        "scenario": str(scenario),
        "sha256": hashlib.sha256(scenario.read_bytes()).hexdigest(),
        "name": "lane_keeping",
        "controller": {"p1": -0.5, "p2": -0.8},
        "specs": ["bounded", "settles"],
        "camera_size": None,
        "horizon": None,
    }
    rng = np.random.default_rng(0)
    with Store(folder / "store.sqlite") as store:
        store.set_config({"sampler": "random", "budget": 12, "seed": 1, "problem": problem})
        for i in range(12):
            violated = i % 3 != 0
            robustness = {"bounded": -0.5 if violated else 0.2, "settles": 0.1}
            store.record(Sample(i, {"d0": 0.0}, robustness), lane_trace(rng) if violated else None)
    return folder
