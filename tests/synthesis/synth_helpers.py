"""Small synthesis problems for the tests: the toy scenario, hand-made error models, and the
soundness attack every success is put to (fresh scenarios, a seed the search never used)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from cegis.lang import load
from cegis.runtime.scenario import Scenario, SynthesizeSettings
from cegis.runtime.surrogate.error_model import Box, Cluster, ErrorModel, Linear, OutputModel
from cegis.runtime.surrogate.rollout import rollout
from cegis.runtime.synthesis.attack import pairs
from cegis.runtime.synthesis.problem import compile_problem
from cegis.runtime.synthesis.scenarios import Scenarios, random, structured
from cegis.runtime.trace import PerceptionTrace, Trace

HERE = Path(__file__).parent
ROOT = HERE.parents[1]


def toy(tmp_path: Path | None = None, replace: dict[str, str] | None = None) -> Scenario:
    """tests/synthesis/toy.scn, with text replacements if given (written under tmp_path)."""
    path = HERE / "toy.scn"
    if replace:
        text = path.read_text()
        for old, new in replace.items():
            assert old in text, old
            text = text.replace(old, new)
        path = tmp_path / "toy.scn"
        path.write_text(text.replace('import "toy.mtl"', f'import "{HERE / "toy.mtl"}"'))
    return load(path)


# The toy's law with an integral and a low-pass filter whose gain p4 is tuned: p3 and p4 reach
# the loop only through the state.
PI_FILTER = {
    "controller line(p1 in [-3, 1] 1/m = -1, p2 in [-1, 1] = 0.5)\n"
    "  steer = clip(p1 * x_hat + p2, -1 rad, 1 rad)": (
        "controller line(p1 in [-3, 1] 1/m = -1, p2 in [-1, 1] = 0.5, "
        "p3 in [-3, 0] 1/m/s = -0.5, p4 in [0, 1] = 0.3)\n"
        "  state integral : m*s = 0\n"
        "  state x_filt : m = 0\n"
        "  steer = clip(p1 * x_filt + p3 * integral + p2, -1 rad, 1 rad)\n"
        "  next integral = integral + x_hat * 100 ms\n"
        "  next x_filt = x_filt + (x_hat - x_filt) * p4"
    )
}


def surrogate_trace(
    scenario: Scenario,
    errors: np.ndarray,
    controller: dict[str, float],
    controls: tuple[str, ...] = ("steer",),
) -> Trace:
    """A trace the toy surrogate itself produced from x0 = 0.5, perceived with `errors`, shaped
    like a simulator's (its `controls` series as the law's record)."""
    out = rollout(
        scenario,
        dict(controller),
        {"x": 0.5},
        lambda i, x: {"x_hat": x["x"] + errors[i]},
        strict=True,
    )
    x = np.asarray(out.signals["x"], dtype=float)
    return Trace(
        dt=scenario.step,
        signals={"x": x},
        perception={"x_hat": PerceptionTrace("x", np.asarray(out.signals["x_hat"]), x)},
        controls={k: np.asarray(out.signals[k], dtype=float) for k in controls},
        params={"x0": 0.5},
        controller=dict(controller),
    )


def band(output: str, low: float, high: float, domain=(-2.0, 2.0)) -> ErrorModel:
    """One cluster over the whole state range of a 1-input output: e in [low, high]."""
    cluster = Cluster(Box((domain[0],), (domain[1],)), Linear((0.0,), low), Linear((0.0,), high))
    return ErrorModel({output: OutputModel(output, ("x",), (cluster,))})


def with_settings(scenario: Scenario, **changes) -> Scenario:
    return dataclasses.replace(
        scenario, synthesize=dataclasses.replace(scenario.synthesize, **changes)
    )


def soundness(
    scenario: Scenario,
    model: ErrorModel | None,
    controller: dict[str, float],
    seed: int,
    n: int = 10_000,
    settings: SynthesizeSettings | None = None,
) -> float:
    """The lowest exact robustness of phi_M for `controller` over `n` fresh random scenarios
    and the structured ones (interval ends, all-low, all-high, alternating, inf), from `seed`."""
    problem = compile_problem(scenario, model, settings or scenario.synthesize)
    rng = np.random.default_rng(seed)
    fresh = Scenarios.concat([structured(problem, rng), random(problem, n, rng)])
    p = np.array([[controller[c.name] for c in problem.controller]])
    return float(pairs(problem, p, fresh).min())
