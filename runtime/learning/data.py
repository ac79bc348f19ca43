"""The data the error model is learned from: points (x, e) of every perception output with an
`E(...)` term, taken from closed-loop traces.

x is the E inputs of alpha(x_S(t)) (the model states named in the `E(...)` call, SI) and
e = y(t) - nominal(alpha(x_S(t))), +inf where the module detected nothing. With region "safe"
(the default) a trace contributes its samples up to its first exit from phi_M's safe set (the
same region `cegis identify` counts, see `cegis.runtime.surrogate.safe_set`): past it phi_M
is already violated, and a car that has left its lane says little about the detector on the
lane. Region "all" keeps every sample.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.expr import evaluate
from cegis.runtime.scenario import PerceptionRelation, Scenario
from cegis.runtime.surrogate.error_model import ErrorModel, OutputModel
from cegis.runtime.surrogate.safe_set import counted, safe_set
from cegis.runtime.trace import Trace, numeric, perception_error

REGIONS = ("safe", "all")


@dataclass(frozen=True)
class PointSet:
    """One output's points: inputs X [n, k] (SI), errors e [n] (+inf: no detection), the
    outputs y [n] themselves, and where each came from (the trace's position in the list and the
    sample index in it)."""

    output: str
    inputs: tuple[str, ...]
    X: np.ndarray
    e: np.ndarray
    y: np.ndarray
    trace: np.ndarray  # [n] int
    step: np.ndarray  # [n] int

    def __len__(self) -> int:
        return len(self.e)


def modelled(scenario: Scenario) -> tuple[PerceptionRelation, ...]:
    """The perception relations with an `E(...)` term, in `perceive` order."""
    return tuple(r for r in scenario.surrogate.perceive if r.error_inputs is not None)


def exact_model(scenario: Scenario) -> ErrorModel:
    """The paper's initial guess h*_M: every `E(...)` output with no cluster (E = {0})."""
    return ErrorModel(
        {r.output: OutputModel(r.output, tuple(r.error_inputs or ())) for r in modelled(scenario)}
    )


def kept_samples(scenario: Scenario, trace: Trace, region: str = "safe") -> int:
    """How many leading samples of `trace` count in `region`: all of them, or (safe) those
    before its first state outside phi_M's safe set (a trace starting outside keeps one)."""
    _check_region(region)
    if region == "all" or trace.length == 0:
        return trace.length
    return counted(scenario, trace, safe_set(scenario)) + 1


def point_sets(
    scenario: Scenario,
    traces: Sequence[Trace],
    region: str = "safe",
    labels: Sequence[str] | None = None,
) -> dict[str, PointSet]:
    """Every modelled output's points from `traces` (see the module docstring). `labels` name
    the traces in error messages (default "trace N"). A NaN or -inf output, a non-finite input
    or a missing series is a CegisError naming the trace and the step."""
    _check_region(region)
    names = list(labels) if labels is not None else [f"trace {i}" for i in range(len(traces))]
    sets = {}
    for relation in modelled(scenario):
        inputs = tuple(relation.error_inputs or ())
        X, e, y = [np.zeros((0, len(inputs)))], [np.zeros(0)], [np.zeros(0)]
        source, step = [np.zeros(0, dtype=int)], [np.zeros(0, dtype=int)]
        for i, trace in enumerate(traces):
            _check_series(scenario, relation.output, trace, names[i])
            n = kept_samples(scenario, trace, region)
            xs, es, ys = _trace_points(scenario, relation, trace, n, names[i])
            X.append(xs)
            e.append(es)
            y.append(ys)
            source.append(np.full(n, i))
            step.append(np.arange(n))
        sets[relation.output] = PointSet(
            relation.output,
            inputs,
            np.concatenate(X),
            np.concatenate(e),
            np.concatenate(y),
            np.concatenate(source),
            np.concatenate(step),
        )
    return sets


def points(
    scenario: Scenario,
    traces: Sequence[Trace],
    region: str = "safe",
    labels: Sequence[str] | None = None,
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """output -> (X [n, k], e [n]) for every output with an `E(...)` term (see `point_sets`)."""
    return {k: (s.X, s.e) for k, s in point_sets(scenario, traces, region, labels).items()}


def _check_region(region: str) -> None:
    if region not in REGIONS:
        raise CegisError(f"region must be one of {', '.join(REGIONS)}, not {region!r}")


def _check_series(scenario: Scenario, output: str, trace: Trace, name: str) -> None:
    if output not in trace.perception:
        raise CegisError(f"{name}: the trace has no perception output {output!r}")
    missing = [s for s in scenario.surrogate.state if s not in trace.signals]
    if missing:
        raise CegisError(
            f"{name}: the trace has no model state {', '.join(missing)} (made by another scenario?)"
        )


def _trace_points(
    scenario: Scenario, relation: PerceptionRelation, trace: Trace, n: int, name: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    output = relation.output
    states = {s: np.asarray(trace.signals[s], dtype=float)[:n] for s in scenario.surrogate.state}
    numbers = numeric(trace.params)
    with np.errstate(all="ignore"):
        X = np.broadcast_to(relation.feature_values(states), (n, len(relation.features or ())))
    y = np.asarray(trace.perception[output].values, dtype=float)[:n]
    with np.errstate(all="ignore"):
        nominal = np.broadcast_to(evaluate(relation.nominal, {**numbers, **states}), (n,))
    bad_x = ~np.isfinite(X).all(axis=-1)
    if bad_x.any():
        i = int(np.argmax(bad_x))
        raise CegisError(
            f"{name}, step {i} (t = {i * trace.dt:g} s): an E input of {output} is {X[i].tolist()}"
        )
    bad_y = np.isnan(y) | (y == -math.inf) | ~np.isfinite(nominal)
    if bad_y.any():
        i = int(np.argmax(bad_y))
        raise CegisError(
            f"{name}, step {i} (t = {i * trace.dt:g} s): {output} = {float(y[i])!r} "
            f"(nominal {float(nominal[i])!r}); "
            "only finite values and +inf (no detection) can be learned"
        )
    return X, perception_error(y, nominal), y
