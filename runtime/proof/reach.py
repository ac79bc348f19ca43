"""Sound interval reachability of the surrogate closed loop, and lower bounds on phi_M from it.

One batch of boxes at a time: each box is a sub-box of X_M^0's parameters (and, under the
`episode` perception, of the band positions), and one run of the surrogate rollout
(cegis.runtime.surrogate.rollout, RK4 with zero-order hold) on the interval backend encloses
every closed loop started in it: the dynamics, the law, the perception relation and the declared
disturbances (under `disturbance worst` or `random`: the whole box at every step) all act on
intervals, rounding outward. The robustness of each spec over the interval traces (the interval
algebra of the one MTL semantics) then bounds every such trace's robustness from below.

The perception relation h_M over an interval state X, for an output with a learned model:
- a cluster j may give the error where its domain may hold a point of X (`may_hold`); its band
  there is [low_j(X).lo, up_j(X).hi] under `step` (any value of the band at every step, the
  paper's semantics), and the band at the box's positions P_j, (1 - P_j) low_j(x) + P_j up_j(x),
  under `episode` (one position per cluster for the whole trace, as the synthesizer plays it;
  the cluster that gives the error may still change along the trace);
- a miss region that may hold a point of X adds +inf;
- the error may be 0 unless X lies inside one domain (no cluster and no miss region may hold a
  point of X otherwise);
and the value perceived is the nominal plus the hull of those.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from cegis.runtime import interval as iv
from cegis.runtime.expr import INTERVAL, INTERVAL_DUAL, compile_expr, evaluate
from cegis.runtime.interval import Interval
from cegis.runtime.mtl.interval_algebra import IntervalAlgebra
from cegis.runtime.mtl.semantics import robustness_signals
from cegis.runtime.surrogate.error_model import Box, Linear, OutputModel
from cegis.runtime.surrogate.rollout import apply_law, control_names, integrate
from cegis.runtime.synthesis.problem import Problem

_ALGEBRA = IntervalAlgebra()


def halfspaces(domain: Box) -> tuple[np.ndarray, np.ndarray]:
    """The domain as A x <= b: a box's rows are +e_i <= high_i and -e_i <= -low_i."""
    k = len(domain.low)
    eye = np.eye(k)
    return np.vstack([eye, -eye]), np.concatenate([domain.high, -np.asarray(domain.low)])


def may_hold(domain: Box, x: Interval) -> np.ndarray:
    """Whether the domain may hold a point of each box x [..., k]: min over the box of
    a . x <= b for every row (exact for a box domain; for a polytope a sound superset, which
    only adds values to h_M). Bool [...]."""
    a_x, b = _rows(domain, x)
    return (a_x.lo <= b).all(-1)


def holds_all(domain: Box, x: Interval) -> np.ndarray:
    """Whether the domain holds every point of each box x [..., k]: max of a . x <= b for
    every row. Bool [...]."""
    a_x, b = _rows(domain, x)
    return (a_x.hi <= b).all(-1)


def _rows(domain: Box, x: Interval) -> tuple[Interval, np.ndarray]:
    """a . x over x for every row of the domain's halfspaces: [..., rows], outward rounded."""
    a, b = halfspaces(domain)
    out = None
    for i in range(a.shape[1]):
        term = x[..., i, None] * a[:, i]
        out = term if out is None else out + term
    assert out is not None
    return out, b


def linear(f: Linear, x: Interval) -> Interval:
    """a . x + b over the boxes x [..., k]."""
    out = Interval.of(f.bias)
    for i, c in enumerate(f.coef):
        out = out + x[..., i] * c
    return out


def error_set(model: OutputModel, x: Interval, position: Interval | None) -> tuple[Interval, Any]:
    """The hull of E(x) over the boxes x [..., k] (see the module docstring): an interval [...]
    (+inf as its upper end where a miss region may hold), and which clusters may give the error
    [..., J]. `position` [..., J] are the episode band positions; None under `step`."""
    shape = x.shape[:-1]
    lo, hi = np.full(shape, np.inf), np.full(shape, -np.inf)
    covered = np.zeros(shape, dtype=bool)
    active = np.zeros((*shape, len(model.clusters)), dtype=bool)
    for j, cluster in enumerate(model.clusters):
        may = may_hold(cluster.domain, x)
        covered |= holds_all(cluster.domain, x)
        active[..., j] = may
        low, up = linear(cluster.low, x), linear(cluster.up, x)
        band = Interval(low.lo, up.hi)
        if position is not None:
            p = position[..., j]
            chosen = (1 - p) * low + p * up
            band = Interval(np.maximum(band.lo, chosen.lo), np.minimum(band.hi, chosen.hi))
        lo = np.where(may, np.minimum(lo, band.lo), lo)
        hi = np.where(may, np.maximum(hi, band.hi), hi)
    for region in model.miss_regions:
        covered |= holds_all(region.domain, x)
        hi = np.where(may_hold(region.domain, x), np.inf, hi)
    lo = np.where(covered, lo, np.minimum(lo, 0.0))
    hi = np.where(covered, hi, np.maximum(hi, 0.0))
    return Interval(lo, hi), active


@dataclass
class Reach:
    """Interval traces of a batch of boxes: signals [B, samples], `invalid` [B] (an actuator or
    a state may be non-finite), and which clusters of each modelled output may have given the
    error at some step [B, J]."""

    signals: dict[str, Interval]
    invalid: np.ndarray
    active: dict[str, np.ndarray]


def reach(
    problem: Problem,
    controller: Mapping[str, float],
    params: Mapping[str, Interval],
    position: Mapping[str, Interval],
) -> Reach:
    """The interval closed loops of the boxes: `params` the X_M^0 parameters of each box [B]
    (SI), `controller` SI values, `position` per modelled output its band positions [B, J]
    (episode; an empty mapping under step).

    The loop of `rollout` (a sample every step: y(i) from h_M, u(i) from the law, both held
    while RK4 integrates the step), with the step map x(i+1) = F(x(i), e(i), w(i)) enclosed
    twice and the two intersected: plainly on the boxes, and by the mean-value form
    F(c) + J (V - c), J the interval Jacobian of F over the boxes V of the state, the perception
    errors e (each anywhere in its hull of E(x(i))) and the disturbances w, c their centres."""
    scenario = problem.scenario
    surrogate = scenario.surrogate
    batch = next(iter(params.values())).shape[0] if params else 1
    env: dict[str, Any] = {**params, **controller}
    x = {
        s: Interval.of(evaluate(surrogate.initial[s], params, INTERVAL)).broadcast_to((batch,))
        for s in surrogate.state
    }
    active = {
        name: np.zeros((batch, len(m.clusters)), dtype=bool) for name, m in problem.models.items()
    }
    w = {s: Interval(lo, hi) for s, (lo, hi) in problem.disturbance.items()}
    controls = control_names(scenario)
    series: dict[str, list[Interval]] = {}
    invalid = np.zeros(batch, dtype=bool)
    for i in range(scenario.steps):
        errors = {}
        for name, model in problem.models.items():
            inputs = iv.stack([x[n] for n in model.inputs])
            errors[name], may = error_set(model, inputs, position.get(name))
            active[name] |= may
        variables = {**{("x", s): v for s, v in x.items()}, **{("e", k): v for k, v in errors.items()}}
        variables.update({("w", s): v.broadcast_to((batch,)) for s, v in w.items()})
        seeded = _seed(variables)
        y, u, step = _step(problem, env, seeded, INTERVAL_DUAL, last=i + 1 == scenario.steps)
        for name, value in (*x.items(), *y.items(), *u.items()):
            series.setdefault(name, []).append(_value(value).broadcast_to((batch,)))
        for name in controls:
            invalid |= ~iv.isfinite(_value(u[name]))
        if step is None:
            break
        centres = {k: Interval(_centre(v)) for k, v in variables.items()}
        _, _, at_centre = _step(problem, env, centres, INTERVAL, last=False)
        names = list(variables)
        x = {}
        for s, dual in step.items():
            form = at_centre[s]
            for j, key in enumerate(names):
                form = form + dual.grad[..., j] * (variables[key] - centres[key])
            plain = dual.value
            x[s] = Interval(np.maximum(plain.lo, form.lo), np.minimum(plain.hi, form.hi))
    signals = {k: iv.stack(v) for k, v in series.items()}
    for name in surrogate.state:
        invalid = invalid | ~iv.isfinite(signals[name]).all(-1)
    return Reach(signals, invalid, active)


def _value(x: Any) -> Interval:
    return x.value if isinstance(x, iv.Dual) else Interval.of(x)


def _seed(variables: Mapping[Any, Interval]) -> dict[Any, iv.Dual]:
    """Each variable as a Dual whose derivative is its unit vector."""
    m = len(variables)
    out = {}
    for j, (key, value) in enumerate(variables.items()):
        grad = np.zeros((*value.shape, m))
        grad[..., j] = 1.0
        out[key] = iv.Dual(value, Interval(grad))
    return out


def _centre(x: Interval) -> np.ndarray:
    """A point of each interval: its midpoint (an infinite end: the other end)."""
    mid = x.lo / 2 + x.hi / 2
    return np.where(np.isfinite(mid), np.clip(mid, x.lo, x.hi), np.where(np.isfinite(x.lo), x.lo, x.hi))


def _step(
    problem: Problem,
    env: Mapping[str, Any],
    variables: Mapping[Any, Any],
    backend: Any,
    last: bool,
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any] | None]:
    """y(i), u(i) and x(i+1) (None at the last sample) from the state, the perception errors
    and the disturbances in `variables` (keys ("x", state), ("e", output), ("w", state))."""
    scenario = problem.scenario
    x = {s: variables[("x", s)] for s in scenario.surrogate.state}
    y = {}
    for relation in scenario.surrogate.perceive:
        value = _nominal(relation.nominal, backend)({**env, **x})
        if relation.output in problem.models:
            value = value + variables[("e", relation.output)]
        y[relation.output] = value
    scope = {**env, **y}
    u = apply_law(scenario.controller, scope, backend)
    if last:
        return y, u, None
    w = {s: variables[("w", s)] for s in problem.disturbance} or None
    return y, u, integrate(scenario.surrogate.dynamics, x, scope, scenario.step, backend, w)


@cache
def _nominal(expr: Any, backend: Any) -> Any:
    return compile_expr(expr, backend)


def lower_bounds(problem: Problem, traces: Reach) -> np.ndarray:
    """A lower bound [B, K] on the robustness at t = 0 of each spec of phi_M over every trace
    each box holds; -inf for a box that may hold an invalid trace."""
    shape = next(iter(traces.signals.values())).shape
    out = []
    for spec in problem.specs:
        rho = robustness_signals(spec.formula, traces.signals, problem.scenario.step, _ALGEBRA, shape)
        out.append(np.where(traces.invalid, -math.inf, rho[spec.formula].lo[..., 0]))
    return np.stack(out, -1)
