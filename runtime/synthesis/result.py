"""The synthesis record: what `synthesize` returns and `cegis synth` writes as synthesis.json."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cegis.runtime.expr import NUMPY, evaluate
from cegis.runtime.scenario import Scenario
from cegis.runtime.synthesis import closed_loop
from cegis.runtime.synthesis.problem import Problem
from cegis.runtime.synthesis.scenarios import Scenarios


@dataclass(frozen=True)
class WorstCase:
    """The scenario that sets a controller's worst robustness: its initial state (SI), the
    parameters of X_M^0 it came from, how it was found, and a summary per perceived output of
    the errors the adversary chose along the trace (and of the pushes, if any)."""

    initial_state: dict[str, float]
    params: dict[str, float]
    origin: str
    perception: dict[str, dict[str, Any]]
    disturbance: dict[str, dict[str, float]] | None
    spec: str  # the spec with the lowest robustness there
    fails: dict[str, Any] | None = None  # where that spec is violated: time, predicate, state

    def to_json(self, scenario: Scenario) -> dict[str, Any]:
        units = scenario.surrogate.units
        return {
            "initial_state": {
                k: {"value": _number(v), "unit": units.get(k, "")}
                for k, v in self.initial_state.items()
            },
            "params": {k: _number(scenario.params[k].to_unit(v)) for k, v in self.params.items()},
            "origin": self.origin,
            "spec": self.spec,
            "perception": self.perception,
            "disturbance": self.disturbance,
            "fails": self.fails,
        }


@dataclass(frozen=True)
class SynthesisResult:
    """Algorithm 1's control synthesis: `status` "success" (a p whose worst case found reaches
    the margin) or "failure" (none does: `controller` is then the best p found). Robustness
    values are exact, per spec of phi_M and `robustness` overall (their minimum)."""

    status: str
    reason: str
    controller: dict[str, float]  # SI
    robustness: float
    spec_robustness: dict[str, float]
    worst_case: WorstCase
    objective: dict[str, Any]
    disturbance: str
    perception: str
    inner_iterations: int
    scenarios: dict[str, int]
    seed: int
    time_s: float
    history: list[dict[str, Any]] = field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.status == "success"

    def to_json(self, scenario: Scenario) -> dict[str, Any]:
        """The synthesis.json record; values in the declared units of the scenario, infinite
        robustness as the strings "inf" and "-inf"."""
        params = {p.name: p for p in scenario.controller.params}
        return {
            "status": self.status,
            "reason": self.reason,
            "controller": {
                name: _number(params[name].in_unit(value))
                for name, value in self.controller.items()
            },
            "robustness": {
                "overall": _number(self.robustness),
                "specs": {k: _number(v) for k, v in self.spec_robustness.items()},
            },
            "worst_case": self.worst_case.to_json(scenario),
            "objective": self.objective,
            "disturbance": self.disturbance,
            "perception": self.perception,
            "inner_iterations": self.inner_iterations,
            "scenarios": self.scenarios,
            "seed": self.seed,
            "time_s": round(self.time_s, 3),
        }


def worst_case_lines(worst: dict[str, Any]) -> list[str]:
    """A synthesis.json `worst_case` in words, for the terminal: the failing spec, when and
    why, and the model's clusters the adversary played along the trace."""
    out = [f"worst case ({worst['origin']}): {worst['spec']}"]
    fails = worst.get("fails")
    if fails:
        state = ", ".join(f"{k} = {v:.4g}" for k, v in fails["state"].items())
        out[0] += (
            f" violated from t = {fails['time_s']:g} s ({fails['predicate']} at t = "
            f"{fails['cause_time_s']:g} s: {state})"
        )
    for output, record in (worst.get("perception") or {}).items():
        for seg in record.get("segments", []):
            where = (
                "exact (no cluster holds)"
                if seg["cluster"] is None
                else f"cluster {seg['cluster']}"
            )
            if seg.get("miss"):
                where = "no detection (miss region)"
            text = f"  {output}: t = {seg['from_s']:g}..{seg['to_s']:g} s, {where}"
            if seg.get("band") is not None:
                low, up = seg["band"]
                text += f", band {low:.3g}..{up:.3g} at position {seg['position']:.2f}"
            out.append(text)
    return out


def _number(value: float) -> float | str:
    value = float(value)
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return value


def summary(values: np.ndarray) -> dict[str, Any]:
    """min, max and mean of the finite values of a series, and how many were +inf."""
    finite = values[np.isfinite(values)]
    out: dict[str, Any] = {"inf_steps": int(np.sum(values == math.inf))}
    if finite.size:
        out.update(
            {
                "min": float(finite.min()),
                "max": float(finite.max()),
                "mean": float(finite.mean()),
            }
        )
    return out


def describe(problem: Problem, p: np.ndarray, scenario: Scenarios, spec: str) -> WorstCase:
    """The worst case in words and numbers: initial state, errors chosen per output, pushes."""
    arrays = closed_loop.arrays(scenario)
    with np.errstate(all="ignore"):
        signals, _ = closed_loop.closed_loop(problem, p[None], arrays, NUMPY)
    surrogate = problem.scenario.surrogate
    states = {s: signals[s][0] for s in surrogate.state}
    perception = {}
    for relation in surrogate.perceive:
        if relation.output not in problem.models:
            continue
        with np.errstate(all="ignore"):
            nominal = np.broadcast_to(
                evaluate(relation.nominal, states), states[surrogate.state[0]].shape
            )
            errors = np.where(
                signals[relation.output][0] == math.inf,
                math.inf,
                signals[relation.output][0] - nominal,
            )
        perception[relation.output] = {
            "error": summary(errors),
            "segments": _segments(problem, relation, states, arrays, errors),
        }
    params = closed_loop.params_of(problem, scenario.start, scenario.options, False)
    disturbance = None
    if scenario.push is not None:
        disturbance = {}
        for j, (s, (lo, hi)) in enumerate(problem.disturbance.items()):
            w = lo + scenario.push[0, :, j] * (hi - lo)
            disturbance[s] = {"min": float(w.min()), "max": float(w.max()), "mean": float(w.mean())}
    return WorstCase(
        initial_state={s: float(v[0]) for s, v in states.items()},
        params={k: float(np.asarray(v).reshape(-1)[0]) for k, v in params.items()},
        origin=scenario.origin[0],
        perception=perception,
        disturbance=disturbance,
        spec=spec,
        fails=_fails(problem, signals, spec),
    )


def _segments(
    problem: Problem,
    relation: Any,
    states: dict[str, np.ndarray],
    arrays: dict[str, Any],
    errors: np.ndarray,
) -> list[dict[str, Any]]:
    """The trace cut where the adversary's cluster changes: each piece's times, the cluster
    played (None: no cluster holds, E = {0}), its band at the piece's start and the position
    in it the adversary chose (fixed per episode, or per step)."""
    model = problem.models[relation.output]
    inputs = relation.feature_values(states)
    bands = model.bands(inputs)
    output = relation.output
    position, priority, miss = (
        np.asarray(arrays[k][output])[0] for k in ("position", "priority", "miss")
    )
    n = len(errors)
    chosen = np.full(n, -1)
    if model.clusters:
        score = np.where(bands.active, priority if priority.shape[0] == n else priority[0], -np.inf)
        chosen = np.where(bands.active.any(-1), np.argmax(score, -1), -1)
    missed = np.isinf(errors)
    segments = []
    start = 0
    for i in range(1, n + 1):
        if i < n and chosen[i] == chosen[start] and missed[i] == missed[start]:
            continue
        j = int(chosen[start])
        seg: dict[str, Any] = {
            "from_s": start * problem.scenario.step,
            "to_s": (i - 1) * problem.scenario.step,
            "cluster": None if j < 0 else j,
            "miss": bool(missed[start]),
        }
        if j >= 0 and not missed[start]:
            row = position[start] if position.shape[0] == n else position[0]
            seg["band"] = [float(bands.low[start, j]), float(bands.up[start, j])]
            seg["position"] = float(row[j])
        segments.append(seg)
        start = i
    return segments


def _fails(problem: Problem, signals: dict[str, np.ndarray], spec: str) -> dict[str, Any] | None:
    """Where `spec` is violated on the worst case: the first time it is seen, the predicate
    that sets its robustness and the time of that, and the state there (None if it holds)."""
    from cegis.runtime.mtl.explain import explain
    from cegis.runtime.mtl.formula import to_text

    formula = next(s.formula for s in problem.specs if s.name == spec)
    trace = {k: np.asarray(v[0], dtype=float) for k, v in signals.items()}
    with np.errstate(all="ignore"):
        found = explain(formula, trace, problem.scenario.step)
    if found.holds or found.first_violation is None:
        return None
    step = problem.scenario.step
    at = found.cause.index
    return {
        "time_s": found.first_violation * step,
        "predicate": to_text(found.cause.predicate) if found.cause.predicate else found.cause.note,
        "cause_time_s": at * step,
        "state": {s: float(trace[s][at]) for s in problem.scenario.surrogate.state},
    }
