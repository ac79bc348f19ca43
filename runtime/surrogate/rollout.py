"""The one surrogate rollout: the scenario's step, zero-order hold of the controls, RK4.

Three users share it, so the surrogate is the same wherever it is run:
- `cegis identify` integrates f_M over one step from each simulator transition (`integrate`);
- the simulator episode, the surrogate and the proof apply the control law through `apply_law`,
  start the controller's state with `initial_state` and advance it with `advance_state`, and
  check the actuators' values with `check_controls`;
- synthesis runs batches of closed loops x_M(i+1) = f_M(x_M(i), u(i)) + w(i), y(i) in h_M(x_M(i)),
  u(i) = pi(p, y(i)) (`rollout`, on numpy arrays or torch tensors), and the loop replays a
  simulator trace's own perception errors on the surrogate (`replay`).

A step holds u(i) (and w(i)) for the scenario step and integrates with `RK4_SUBSTEPS` classical
Runge-Kutta substeps; a sample is taken every step, t = 0 .. horizon, like the simulator's.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.expr import (
    NUMPY,
    Backend,
    Binary,
    Call,
    Compare,
    Compiled,
    Expr,
    IfElse,
    Logic,
    Name,
    Num,
    Unary,
    compile_expr,
    evaluate,
    free_names,
)
from cegis.runtime.registry import registry
from cegis.runtime.scenario import ControllerState, ControllerTemplate, Dynamics, Scenario
from cegis.runtime.trace import PerceptionTrace, Trace, numeric, perception_error

RK4_SUBSTEPS = 4


def apply_law(
    template: ControllerTemplate, env: dict[str, Any], backend: Backend = NUMPY
) -> dict[str, Any]:
    """pi(p, y): the law's assignments in order, each written into `env` (later ones read the
    earlier ones); returns the values assigned. `env` holds the parameters and estimates."""
    values = {}
    for name, law in _compiled_law(template.law, backend):
        env[name] = values[name] = law(env)
    return values


@cache
def _compiled_law(
    law: tuple[tuple[str, Expr], ...], backend: Backend
) -> tuple[tuple[str, Compiled], ...]:
    return tuple((name, compile_expr(expr, backend)) for name, expr in law)


def initial_state(
    template: ControllerTemplate, env: Mapping[str, Any], backend: Backend = NUMPY
) -> dict[str, Any]:
    """z(0): each controller state's initial value, from the controller parameters in `env`
    ({} for a memoryless law). The law reads z(i) from its env by the states' names."""
    return {z.name: f(env) for z, f in _compiled_state(template.state, "initial", backend)}


def advance_state(
    template: ControllerTemplate, env: Mapping[str, Any], backend: Backend = NUMPY
) -> dict[str, Any]:
    """z(i+1) from `env` as `apply_law` left it at step i (parameters, estimates, z(i) and the
    law's assignments): every update is evaluated before any is written, so each reads the old
    values of all the states ({} for a memoryless law)."""
    return {z.name: f(env) for z, f in _compiled_state(template.state, "update", backend)}


@cache
def _compiled_state(
    state: tuple[ControllerState, ...], part: str, backend: Backend
) -> tuple[tuple[ControllerState, Compiled], ...]:
    return tuple((z, compile_expr(getattr(z, part), backend)) for z in state)


def law_names(template: ControllerTemplate) -> tuple[str, ...]:
    """What a trace records of the law at each step (`Trace.controls`): its assignments u(i),
    then the value z(i) of each state it read."""
    return (*(name for name, _ in template.law), *template.state_names)


def control_names(scenario: Scenario) -> tuple[str, ...]:
    """The law's assignments that drive the ego (its actuators); every assignment if the ego's
    kind is not registered."""
    targets = tuple(name for name, _ in scenario.controller.law)
    kinds = {agent.kind for agent in scenario.agents if agent.name == "ego"}
    table = registry().agent_kinds
    if len(kinds) != 1 or next(iter(kinds)) not in table:
        return targets
    actuators = {q.name for q in table[next(iter(kinds))].actuators}
    return tuple(name for name in targets if name in actuators)


def check_controls(values: Mapping[str, Any], names: Sequence[str], time: float) -> None:
    """A CegisError naming the first actuator whose value is not a finite number: such a control
    cannot be applied, and treating it as 0 would let an undefined law pass."""
    for name in names:
        value = float(values[name])
        if not math.isfinite(value):
            raise CegisError(
                f"control {name} is {value} at t = {time:g} s: the control law must give a "
                "finite value (check divisions and large exponents)"
            )


def integrate(
    dynamics: Sequence[Dynamics],
    state: Mapping[str, Any],
    env: Mapping[str, Any],
    dt: float,
    backend: Backend = NUMPY,
    disturbance: Mapping[str, Any] | None = None,
    substeps: int = RK4_SUBSTEPS,
) -> dict[str, Any]:
    """x(t + dt) from x(t) = `state` under f_M, with `env` (controls, estimates, parameters) and
    the disturbance w (added to each state's right-hand side) held over the step, in `substeps`
    RK4 substeps."""
    held, rhs = _compiled_dynamics(tuple(dynamics), frozenset(state), backend)
    base = {**env, **{key: value(env) for key, value in held}}
    names = tuple(name for name, _ in rhs)
    h = dt / substeps

    def derivative(point: Mapping[str, Any]) -> dict[str, Any]:
        scope = {**base, **point}
        out = {name: value(scope) for name, value in rhs}
        if disturbance is not None:
            out = {s: out[s] + disturbance[s] if s in disturbance else out[s] for s in names}
        return out

    x = dict(state)
    for _ in range(substeps):
        k1 = derivative(x)
        k2 = derivative({s: x[s] + h / 2 * k1[s] for s in names})
        k3 = derivative({s: x[s] + h / 2 * k2[s] for s in names})
        k4 = derivative({s: x[s] + h * k3[s] for s in names})
        x = {s: x[s] + h / 6 * (k1[s] + 2 * k2[s] + 2 * k3[s] + k4[s]) for s in names}
    return x


@cache
def _compiled_dynamics(
    dynamics: tuple[Dynamics, ...], states: frozenset[str], backend: Backend
) -> tuple[tuple[tuple[str, Compiled], ...], tuple[tuple[str, Compiled], ...]]:
    """`_held_apart`'s two parts compiled against `backend`."""
    held, rhs = _held_apart(dynamics, states)
    return (
        tuple((name, compile_expr(expr, backend)) for name, expr in held),
        tuple((name, compile_expr(expr, backend)) for name, expr in rhs),
    )


@cache
def _held_apart(
    dynamics: tuple[Dynamics, ...], states: frozenset[str]
) -> tuple[tuple[tuple[str, Expr], ...], tuple[tuple[str, Expr], ...]]:
    """The right-hand sides with each largest subexpression that reads no state replaced by a
    name ("held 0", ...), and those subexpressions: they are evaluated once per step, since
    everything but the state is held over it (same operations on the same values, fewer)."""
    held: list[tuple[str, Expr]] = []

    def split(expr: Expr) -> Expr:
        if not free_names(expr) & states:
            if isinstance(expr, Num | Name):
                return expr
            held.append((f"held {len(held)}", expr))
            return Name(held[-1][0])
        match expr:
            case Unary(op, arg):
                return Unary(op, split(arg))
            case Binary(op, left, right):
                return Binary(op, split(left), split(right))
            case Compare(op, left, right):
                return Compare(op, split(left), split(right))
            case Logic(op, left, right):
                return Logic(op, split(left), split(right))
            case Call(fn, args):
                return Call(fn, tuple(split(a) for a in args))
            case IfElse(cond, then, otherwise):
                return IfElse(split(cond), split(then), split(otherwise))
        return expr

    rhs = tuple((d.state, split(d.rhs)) for d in dynamics)
    return tuple(held), rhs


#: y(i) for every perception output, from the step index and the model state x_M(i).
Perceive = Callable[[int, Mapping[str, Any]], Mapping[str, Any]]
#: w(i) per state (or None: nominal dynamics), from the step index.
Disturb = Callable[[int], Mapping[str, Any] | None]


@dataclass
class Rollout:
    """A batch of surrogate traces: every series shaped [..., samples] (states, perception
    outputs, controls, the controller's state), and `invalid` [...]: a trace whose actuators
    took a non-finite value (held at 0 from then on in the dynamics; its robustness is -inf)."""

    signals: dict[str, Any]
    invalid: Any


def rollout(
    scenario: Scenario,
    env: Mapping[str, Any],
    initial: Mapping[str, Any],
    perceive: Perceive,
    disturb: Disturb | None = None,
    backend: Backend = NUMPY,
    law_backend: Backend | None = None,
    samples: int | None = None,
    strict: bool = False,
    substeps: int = RK4_SUBSTEPS,
) -> Rollout:
    """Closed loops of the surrogate from x_M(0) = `initial`, with controller and world
    parameters in `env` (scalars or arrays of the batch's shape), for `samples` samples (the
    scenario's by default). The law and its state's updates run on `law_backend` (a smooth one
    for gradients), all else on `backend`; a state's update reads the controls as the dynamics
    do (a non-finite actuator value as 0). `strict` (a single trace): a non-finite actuator
    value is an error. `substeps`: RK4 substeps per step (fewer: a cheaper, coarser
    integration)."""
    surrogate = scenario.surrogate
    law_backend = law_backend or backend
    controls = control_names(scenario)
    samples = scenario.steps if samples is None else samples
    x = dict(initial)
    z = initial_state(scenario.controller, env, law_backend)
    series: dict[str, list[Any]] = {}
    invalid: Any = False
    for i in range(samples):
        y = perceive(i, x)
        scope = {**env, **z, **y}
        u = apply_law(scenario.controller, scope, law_backend)
        for name, value in (*x.items(), *y.items(), *u.items(), *z.items()):
            series.setdefault(name, []).append(value)
        if strict:
            check_controls(u, controls, i * scenario.step)
        for name in controls:
            finite = backend.isfinite(u[name])
            invalid = invalid | ~finite
            scope[name] = backend.where(finite, u[name], 0.0)
        if i + 1 == samples:
            break
        z = advance_state(scenario.controller, scope, law_backend)
        w = disturb(i) if disturb is not None else None
        x = integrate(surrogate.dynamics, x, scope, scenario.step, backend, w, substeps)
    return Rollout({k: backend.stack(v) for k, v in series.items()}, invalid)


def replay(scenario: Scenario, trace: Trace, controller: Mapping[str, float]) -> Trace:
    """The surrogate from x_M(0) = alpha(x_S(0)) driven by `trace`'s own perception errors:
    for an output with an E term, y(i) = nominal(x_M(i)) + e(i), e(i) = recorded y(i) minus
    nominal(alpha(x_S(i))) (+inf where the recorded value is inf); exact outputs come from the
    surrogate state; nominal dynamics; `controller` (SI) in the law. phi_M can be monitored on
    the result, which has the recorded trace's length."""
    surrogate = scenario.surrogate
    n = trace.length
    for state in surrogate.state:
        if state not in trace.signals:
            raise CegisError(f"the trace has no signal {state!r} (alpha of the surrogate)")
    params = numeric(trace.params)
    recorded_state = {s: np.asarray(trace.signals[s], dtype=float) for s in surrogate.state}
    errors: dict[str, np.ndarray] = {}
    for relation in surrogate.perceive:
        if relation.error_inputs is None:
            continue
        if relation.output not in trace.perception:
            raise CegisError(f"the trace has no perception output {relation.output!r}")
        recorded = np.asarray(trace.perception[relation.output].values, dtype=float)
        with np.errstate(all="ignore"):
            nominal = np.broadcast_to(
                evaluate(relation.nominal, {**params, **recorded_state}), (n,)
            )
            errors[relation.output] = perception_error(recorded, nominal)

    nominals = {r.output: compile_expr(r.nominal) for r in surrogate.perceive}

    def perceive(i: int, x: Mapping[str, Any]) -> dict[str, Any]:
        scope = {**params, **x}
        out = {}
        for relation in surrogate.perceive:
            value = nominals[relation.output](scope)
            if relation.output in errors:
                value = value + errors[relation.output][i]
            out[relation.output] = float(value)
        return out

    gains = {**scenario.controller.initial(), **controller}
    initial = {s: float(recorded_state[s][0]) for s in surrogate.state}
    with np.errstate(all="ignore"):
        result = rollout(scenario, {**params, **gains}, initial, perceive, samples=n, strict=True)
    signals = {s: np.asarray(result.signals[s], dtype=float) for s in surrogate.state}
    perception = {
        r.output: PerceptionTrace(
            r.truth,
            np.asarray(result.signals[r.output], dtype=float),
            signals[r.truth] if r.truth in signals else np.full(n, math.nan),
        )
        for r in surrogate.perceive
    }
    law = law_names(scenario.controller)
    return Trace(
        dt=scenario.step,
        signals=signals,
        perception=perception,
        controls={k: np.asarray(result.signals[k], dtype=float) for k in law},
        params=dict(trace.params),
        controller=dict(gains),
    )
