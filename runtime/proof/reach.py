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
from cegis.runtime.surrogate.error_model import Domain, Linear, OutputModel, Polytope
from cegis.runtime.surrogate.rollout import (
    RK4_SUBSTEPS,
    _compiled_dynamics,
    advance_state,
    apply_law,
    control_names,
    initial_state,
    integrate,
)
from cegis.runtime.synthesis.problem import Problem

_ALGEBRA = IntervalAlgebra()

#: Relative widening of each step's enclosure. The mean-value form encloses the step map in real
#: arithmetic; the float64 rollout of the numpy backend differs from it by rounding errors of a
#: few units in the last place of the step's intermediate values (about 1e-15 relative here),
#: which this covers, so that the enclosure holds the numpy rollout's own states too.
FLOAT_SLACK = 1e-12


def halfspaces(domain: Domain) -> tuple[np.ndarray, np.ndarray]:
    """The domain as A x <= b: a polytope's own faces; a box's rows are +e_i <= high_i and
    -e_i <= -low_i."""
    if isinstance(domain, Polytope):
        return np.asarray(domain.A, dtype=float), np.asarray(domain.b, dtype=float)
    k = len(domain.low)
    eye = np.eye(k)
    return np.vstack([eye, -eye]), np.concatenate([domain.high, -np.asarray(domain.low)])


def may_hold(domain: Domain, x: Interval) -> np.ndarray:
    """Whether the domain may hold a point of each box x [..., k]: min over the box of
    a . x <= b for every row (exact for a box domain; for a polytope a sound superset, which
    only adds values to h_M). Bool [...]."""
    a_x, b = _rows(domain, x)
    return (a_x.lo <= b).all(-1)


def holds_all(domain: Domain, x: Interval) -> np.ndarray:
    """Whether the domain holds every point of each box x [..., k]: max of a . x <= b for
    every row. Bool [...]."""
    a_x, b = _rows(domain, x)
    return (a_x.hi <= b).all(-1)


def _rows(domain: Domain, x: Interval) -> tuple[Interval, np.ndarray]:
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
    while RK4 integrates the step). The state set of each box is kept in two forms, intersected
    at every sample: a plain box, the step map x(i+1) = F(x(i), e(i), w(i)) evaluated on boxes;
    and a first-order form x = c + C eps + R over the q parameters' unit box eps in [-1, 1]^q
    (c a point, C a point matrix, R an interval remainder), carried by the mean-value form
    F(x) in F(c) + J (x - c) + J_e (e - e^) + J_w (w - w^) with J the interval Jacobian over the
    box (`Affine.step`). The first form keeps what plain intervals lose: a contracting loop
    contracts the set along C (for a linear system the form is exact up to rounding), and the
    initial states that share a parameter stay tied.

    A controller's state z(i) is carried as a box beside them: an input of the step map (its
    own Jacobian columns, like e and w), and z(i+1) the mean-value form of its update over the
    same variables intersected with the update evaluated on the boxes (`_next_state`). Sound,
    but z's tie to x is not kept from one step to the next."""
    with np.errstate(all="ignore"):  # inf - inf and the like: the whole line, no warning
        return _reach(problem, controller, params, position)


def _reach(
    problem: Problem,
    controller: Mapping[str, float],
    params: Mapping[str, Interval],
    position: Mapping[str, Interval],
) -> Reach:
    scenario = problem.scenario
    surrogate = scenario.surrogate
    states = surrogate.state
    batch = next(iter(params.values())).shape[0] if params else 1
    env: dict[str, Any] = {**params, **controller}
    z = {
        k: Interval.of(v).broadcast_to((batch,))
        for k, v in initial_state(scenario.controller, env, INTERVAL).items()
    }
    form = Affine.initial(surrogate, params, batch)
    box = form.box()
    active = {
        name: np.zeros((batch, len(m.clusters)), dtype=bool) for name, m in problem.models.items()
    }
    w = {s: Interval(lo, hi).broadcast_to((batch,)) for s, (lo, hi) in problem.disturbance.items()}
    controls = control_names(scenario)
    relations = {r.output: r for r in surrogate.perceive}
    series: dict[str, list[Interval]] = {}
    invalid = np.zeros(batch, dtype=bool)
    for i in range(scenario.steps):
        x = {s: box[..., k] for k, s in enumerate(states)}
        errors = {}
        for name, model in problem.models.items():
            inputs = relations[name].feature_values(x, INTERVAL)
            errors[name], may = error_set(model, inputs, position.get(name))
            active[name] |= may
        around = iv.hull(box, Interval(form.c))  # the Jacobian's box holds the centre
        variables = {
            **{("x", s): around[..., k] for k, s in enumerate(states)},
            **{("e", k): v for k, v in errors.items()},
            **{("w", s): v for s, v in w.items()},
            **{("z", k): v for k, v in z.items()},
        }
        seeded = _seed(variables)
        y, u, step = _step(problem, env, seeded, INTERVAL_DUAL, last=i + 1 == scenario.steps)
        for name, value in (*x.items(), *y.items(), *u.items(), *z.items()):
            series.setdefault(name, []).append(_value(value).broadcast_to((batch,)))
        for name in controls:
            invalid |= ~iv.isfinite(_value(u[name]))
        if step is None:
            break
        centres = {key: Interval(_centre(v)) for key, v in variables.items()}
        centres.update({("x", s): Interval(form.c[..., k]) for k, s in enumerate(states)})
        _, _, at_centre = _step(problem, env, centres, INTERVAL, last=False)
        z = {k: _next_state(step[k], at_centre[k], variables, centres) for k in z}
        plain = iv.stack([step[s].value for s in states])
        jacobian = iv.stack([step[s].grad for s in states], axis=-2)  # [B, n, m]
        plain = _guarded(problem, env, variables, plain, _jumps(problem, env, seeded))
        offsets = [variables[key] - centres[key] for key in list(variables)[len(states) :]]
        form = form.step(iv.stack([at_centre[s] for s in states]), jacobian, offsets)
        tied = form.box()
        box = Interval(np.maximum(plain.lo, tied.lo), np.minimum(plain.hi, tied.hi))
        form = form.reset_where(tied.width > 2 * box.width + 1e-300, box)
    signals = {k: iv.stack(v) for k, v in series.items()}
    for name in states:
        invalid = invalid | ~iv.isfinite(signals[name]).all(-1)
    return Reach(signals, invalid, active)


@dataclass
class Affine:
    """x in c + C eps + R for some eps in [-1, 1]^q: c [B, n], C [B, n, q] points, R [B, n] an
    interval."""

    c: np.ndarray
    C: np.ndarray
    R: Interval

    @staticmethod
    def initial(surrogate: Any, params: Mapping[str, Interval], batch: int) -> Affine:
        """X_M^0 of each box: the `init` equations by the mean-value form over the parameters'
        boxes (exact for init equations linear in the parameters)."""
        names = list(params)
        seeded = _seed({name: params[name].broadcast_to((batch,)) for name in names})
        centres = {name: Interval(_centre(params[name].broadcast_to((batch,)))) for name in names}
        radius = (
            np.stack(
                [
                    iv.up(np.maximum(v.hi - _centre(v), _centre(v) - v.lo))
                    for v in (params[n].broadcast_to((batch,)) for n in names)
                ],
                -1,
            )
            if names
            else np.zeros((batch, 0))
        )
        at_centre, grads = [], []
        for s in surrogate.state:
            value = iv.Dual.of(evaluate(surrogate.initial[s], seeded, INTERVAL_DUAL), len(names))
            at_centre.append(Interval.of(evaluate(surrogate.initial[s], centres, INTERVAL)))
            grads.append(value.grad.broadcast_to((batch, max(len(names), 1))))
        centre = iv.stack([a.broadcast_to((batch,)) for a in at_centre])
        jacobian = iv.stack(grads, axis=-2)[..., : len(names)]  # [B, n, q]
        scaled = jacobian * Interval(radius[:, None, :])
        c = _centre(centre)
        C = _centre(scaled) if names else np.zeros((batch, len(surrogate.state), 0))
        R = (centre - c) + _ball(scaled - C)
        return Affine(c, C, R)

    def box(self) -> Interval:
        """The interval hull [B, n]."""
        spread = iv.up(np.abs(self.C).sum(-1), 2 + self.C.shape[-1])
        return Interval(self.c) + Interval(-spread, spread) + self.R

    def step(self, at_centre: Interval, jacobian: Interval, offsets: list[Interval]) -> Affine:
        """F(x) for every x of the form, from F at (c, e^, w^) [B, n] and the interval Jacobian
        [B, n, m] over the box (columns: the n states, then the other variables, whose offsets
        from their centres are `offsets`)."""
        n = self.c.shape[-1]
        jx = jacobian[..., :n]
        middle = _centre(jx)
        product = _matmul(Interval(middle), self.C)  # [B, n, q]
        C = _centre(product) if self.C.shape[-1] else self.C
        c = _centre(at_centre)
        spread = iv.up(np.abs(self.C).sum(-1), 2 + self.C.shape[-1])
        R = (at_centre - c) + _ball(product - C) + _matvec(jx - middle, Interval(-spread, spread))
        R = R + _matvec(jx, self.R)
        for j, offset in enumerate(offsets):
            R = R + jacobian[..., n + j] * Interval(offset.lo[..., None], offset.hi[..., None])
        slack = FLOAT_SLACK * (1 + np.abs(c) + np.abs(C).sum(-1))
        return Affine(c, C, R + Interval(-slack, slack))

    def reset_where(self, mask: np.ndarray, box: Interval) -> Affine:
        """Boxes where the form is much wider than the plain box (an undecided `if` gives the
        mean-value form no derivative) start again from the box: c its centre, R the rest, C 0."""
        rows = np.asarray(mask).any(-1)
        if not rows.any():
            return self
        c = np.where(rows[:, None], _centre(box), self.c)
        C = np.where(rows[:, None, None], 0.0, self.C)
        rest = box - c
        R = Interval(
            np.where(rows[:, None], rest.lo, self.R.lo), np.where(rows[:, None], rest.hi, self.R.hi)
        )
        return Affine(c, C, R)


def _ball(m: Interval) -> Interval:
    """m [B, n, q] times eps in [-1, 1]^q: [-s, s] with s the rows' sums of |m|."""
    s = iv.up(np.maximum(np.abs(m.lo), np.abs(m.hi)).sum(-1), 2 + m.shape[-1])
    return Interval(-s, s)


def _matmul(a: Interval, b: np.ndarray) -> Interval:
    """a [B, n, n] times the point matrix b [B, n, q], outward rounded."""
    out = None
    for j in range(a.shape[-1]):
        term = Interval(a.lo[..., j, None], a.hi[..., j, None]) * b[:, None, j, :]
        out = term if out is None else out + term
    assert out is not None
    return out


def _matvec(a: Interval, v: Interval) -> Interval:
    """a [B, n, n] times v [B, n], outward rounded."""
    out = None
    for j in range(a.shape[-1]):
        term = a[..., j] * v[..., j, None]
        out = term if out is None else out + term
    assert out is not None
    return out


def _jumps(problem: Problem, env: Mapping[str, Any], seeded: Mapping[Any, iv.Dual]) -> np.ndarray:
    """[B, n]: the states along which the law or the dynamics may jump at the step's start (an
    undecided `if` reads them there: its derivative is not finite along them)."""
    scenario = problem.scenario
    states = scenario.surrogate.state
    n = len(states)
    x, _, u, scope = _act(problem, env, seeded, INTERVAL_DUAL)
    w = {s: seeded[("w", s)] for s in problem.disturbance}
    held, rhs = _compiled_dynamics(tuple(scenario.surrogate.dynamics), frozenset(x), INTERVAL_DUAL)
    base = {**scope, **{name: f(scope) for name, f in held}, **x}
    jumps = None
    for value in (*u.values(), *(f(base) for _, f in rhs), *w.values()):
        grad = iv.Dual.of(value).grad
        bad = ~(np.isfinite(grad.lo) & np.isfinite(grad.hi))[..., :n]
        jumps = bad if jumps is None else jumps | bad
    assert jumps is not None
    return jumps


def _guarded(
    problem: Problem,
    env: Mapping[str, Any],
    variables: Mapping[Any, Interval],
    plain: Interval,
    jumps: np.ndarray,
) -> Interval:
    """The plain step, intersected with the step sliced along each state it may jump along
    (`_sliced`), in the boxes where it may."""
    states = problem.scenario.surrogate.state
    if not jumps.any():
        return plain
    lo, hi = plain.lo.copy(), plain.hi.copy()
    for k, state in enumerate(states):
        rows = np.flatnonzero(jumps[:, k])
        if rows.size:
            sliced = _sliced(problem, env, variables, rows, state)
            lo[rows], hi[rows] = np.maximum(lo[rows], sliced.lo), np.minimum(hi[rows], sliced.hi)
    return Interval(lo, hi)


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
    return np.where(
        np.isfinite(mid), np.clip(mid, x.lo, x.hi), np.where(np.isfinite(x.lo), x.lo, x.hi)
    )


def _step(
    problem: Problem,
    env: Mapping[str, Any],
    variables: Mapping[Any, Any],
    backend: Any,
    last: bool,
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any] | None]:
    """y(i), u(i) and x(i+1) with z(i+1) (None at the last sample) from the state, the
    perception errors, the disturbances and the controller's state in `variables` (keys
    ("x", state), ("e", output), ("w", state), ("z", controller state))."""
    scenario = problem.scenario
    x, y, u, scope = _act(problem, env, variables, backend)
    if last:
        return y, u, None
    w = {s: variables[("w", s)] for s in problem.disturbance} or None
    step = integrate(scenario.surrogate.dynamics, x, scope, scenario.step, backend, w)
    return y, u, {**step, **advance_state(scenario.controller, scope, backend)}


def _act(
    problem: Problem, env: Mapping[str, Any], variables: Mapping[Any, Any], backend: Any
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any], dict[str, Any]]:
    """The state, y(i) = nominal + e, u(i) = pi(p, y(i), z(i)), and the scope the dynamics
    (and the controller state's updates) read."""
    scenario = problem.scenario
    x = {s: variables[("x", s)] for s in scenario.surrogate.state}
    z = {k: variables[("z", k)] for k in scenario.controller.state_names}
    y = {}
    for relation in scenario.surrogate.perceive:
        value = _nominal(relation.nominal, backend)({**env, **x})
        if relation.output in problem.models:
            value = value + variables[("e", relation.output)]
        y[relation.output] = value
    scope = {**env, **z, **y}
    u = apply_law(scenario.controller, scope, backend)
    return x, y, u, scope


def _next_state(
    value: Any, at_centre: Any, variables: Mapping[Any, Interval], centres: Mapping[Any, Interval]
) -> Interval:
    """z(i+1) [B] of a controller state: its update on the boxes (`value`, a Dual over
    `variables`) intersected, where it is finite, with the mean-value form F(c) + J (v - c)
    (widened by FLOAT_SLACK), which keeps a contracting filter from inflating its box."""
    dual = iv.Dual.of(value, len(variables))
    plain = dual.value
    batch = plain.shape
    grad = dual.grad.broadcast_to((*batch, len(variables)))
    form = Interval.of(at_centre).broadcast_to(batch)
    for j, key in enumerate(variables):
        form = form + grad[..., j] * (variables[key] - centres[key]).broadcast_to(batch)
    slack = FLOAT_SLACK * (1 + np.abs(_centre(form)))
    form = form + Interval(-slack, slack)
    finite = np.isfinite(form.lo) & np.isfinite(form.hi)
    lo = np.where(finite, np.maximum(plain.lo, form.lo), plain.lo)
    hi = np.where(finite, np.minimum(plain.hi, form.hi), plain.hi)
    return Interval(lo, hi)


#: An undecided `if` that reads a state (the law's threshold on d_hat, a `v > 0` stop in the
#: dynamics) gives the step no derivative along it; the plain step is then evaluated on this many
#: slices of the box along that state, and each RK4 substep again on as many slices of its
#: result, hulled: a slice on one side of the threshold takes one branch only.
SLICES = 4


def _sliced(
    problem: Problem,
    env: Mapping[str, Any],
    variables: Mapping[Any, Interval],
    rows: np.ndarray,
    state: str,
) -> Interval:
    """x(i+1) [len(rows), n] of the boxes `rows`, sliced along `state` (see SLICES)."""
    scenario = problem.scenario
    names = scenario.surrogate.state
    env = {k: v[rows] if isinstance(v, Interval) else v for k, v in env.items()}
    variables = {k: v[rows] for k, v in variables.items()}
    w = {s: variables[("w", s)] for s in problem.disturbance} or None
    h = scenario.step / RK4_SUBSTEPS
    out = None
    for piece in _slices(variables[("x", state)]):
        x, _, _, scope = _act(problem, env, {**variables, ("x", state): piece}, INTERVAL)
        for _ in range(RK4_SUBSTEPS):
            parts = [
                integrate(scenario.surrogate.dynamics, {**x, state: p}, scope, h, INTERVAL, w, 1)
                for p in _slices(x[state])
            ]
            x = {s: _hull_all([part[s] for part in parts]) for s in names}
        box = iv.stack([x[s] for s in names])
        out = box if out is None else iv.hull(out, box)
    assert out is not None
    return out


def _slices(x: Interval) -> list[Interval]:
    """x cut into SLICES equal pieces (their ends rounded outward, so they cover x)."""
    edges = [x.lo + (x.hi - x.lo) * (k / SLICES) for k in range(SLICES + 1)]
    edges[0], edges[-1] = x.lo, x.hi
    return [Interval(iv.down(edges[k]), iv.up(edges[k + 1])) for k in range(SLICES)]


def _hull_all(parts: list[Interval]) -> Interval:
    out = parts[0]
    for part in parts[1:]:
        out = iv.hull(out, part)
    return out


@cache
def _nominal(expr: Any, backend: Any) -> Any:
    return compile_expr(expr, backend)


def lower_bounds(problem: Problem, traces: Reach) -> np.ndarray:
    """A lower bound [B, K] on the robustness at t = 0 of each spec of phi_M over every trace
    each box holds; -inf for a box that may hold an invalid trace."""
    shape = next(iter(traces.signals.values())).shape
    out = []
    for spec in problem.specs:
        rho = robustness_signals(
            spec.formula, traces.signals, problem.scenario.step, _ALGEBRA, shape
        )
        out.append(np.where(traces.invalid, -math.inf, rho[spec.formula].lo[..., 0]))
    return np.stack(out, -1)
