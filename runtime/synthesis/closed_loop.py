"""Robustness of phi_M on batches of surrogate closed loops: candidate controllers paired with
scenarios of the adversary, on numpy (exact: every decision) or torch (gradients for the search
and the attack). One code path for both, through `cegis.runtime.surrogate.rollout`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from cegis.runtime.expr import NUMPY, Backend, compile_expr, evaluate
from cegis.runtime.mtl import torch_monitor
from cegis.runtime.surrogate.error_model import OutputModel
from cegis.runtime.surrogate.rollout import RK4_SUBSTEPS, rollout
from cegis.runtime.synthesis.problem import Problem
from cegis.runtime.synthesis.scenarios import Scenarios

Array = Any  # numpy array or torch tensor

#: RK4 substeps of the torch rollouts the search takes its gradients from (the search's LP
#: steps and its attack's descent): a quarter of the RK4 evaluations (a braking gradient 3.4
#: times faster), gradients within 0.2% of the 4-substep ones on 95% of braking's (controller,
#: scenario) pairs (the rest at kinks, where the worst time switches), the attack's signs the
#: same on 99 to 100% of the choices. Every value the search compares stays exact.
GRADIENT_SUBSTEPS = 1


def exact(problem: Problem, controllers: np.ndarray, scenarios: Scenarios) -> np.ndarray:
    """Exact robustness [B, K] of each spec of phi_M for controller row b (SI) on scenario b."""
    with np.errstate(all="ignore"):
        signals, invalid = closed_loop(problem, controllers, arrays(scenarios), NUMPY)
    table = {k: torch.from_numpy(np.ascontiguousarray(v, dtype=float)) for k, v in signals.items()}
    return monitor(problem, table, torch.from_numpy(np.asarray(invalid)), None).numpy()


def tensors(scenarios: Scenarios) -> dict[str, Any]:
    """The scenarios' choices as torch tensors (float64; options stay integer indices)."""
    real = lambda v: torch.as_tensor(v, dtype=torch.float64)  # noqa: E731
    return {
        "start": real(scenarios.start),
        "options": torch.as_tensor(scenarios.options),
        "position": {k: real(v) for k, v in scenarios.position.items()},
        "priority": {k: real(v) for k, v in scenarios.priority.items()},
        "miss": {k: torch.as_tensor(v) for k, v in scenarios.miss.items()},
        "push": None if scenarios.push is None else real(scenarios.push),
    }


def arrays(scenarios: Scenarios) -> dict[str, Any]:
    """The scenarios' choices as the mapping `closed_loop` reads (numpy arrays)."""
    return {
        "start": scenarios.start,
        "options": scenarios.options,
        "position": scenarios.position,
        "priority": scenarios.priority,
        "miss": scenarios.miss,
        "push": scenarios.push,
    }


def closed_loop(
    problem: Problem,
    controllers: Array,
    arrays: Mapping[str, Any],
    backend: Backend,
    law_backend: Backend | None = None,
    substeps: int = RK4_SUBSTEPS,
) -> tuple[dict[str, Array], Array]:
    """The rollouts' signals [B, samples] and the invalid mask [B] (a non-finite actuator value
    or state) for controller rows [B, k] paired with the scenario arrays (numpy or torch), each
    step integrated in `substeps` RK4 substeps."""
    torch_mode = isinstance(controllers, torch.Tensor)
    scenario = problem.scenario
    surrogate = scenario.surrogate
    start = arrays["start"]
    batch = start.shape[0]
    params = params_of(problem, start, arrays["options"], torch_mode)
    env = dict(params)
    for j, p in enumerate(problem.controller):
        env[p.name] = controllers[:, j]
    zeros = torch.zeros(batch, dtype=torch.float64) if torch_mode else np.zeros(batch)
    initial = {s: evaluate(surrogate.initial[s], params, backend) + zeros for s in surrogate.state}
    relations = [(r, compile_expr(r.nominal, backend)) for r in surrogate.perceive]

    def perceive(i: int, x: Mapping[str, Array]) -> dict[str, Array]:
        out = {}
        for relation, nominal in relations:
            value = nominal(x) + zeros
            model = problem.models.get(relation.output)
            if model is not None:
                inputs = relation.feature_values(x, backend)
                value = _perceived(model, value, inputs, arrays, relation.output, i, torch_mode)
            out[relation.output] = value
        return out

    disturb = None
    if arrays["push"] is not None:
        push = arrays["push"]
        boxes = [(s, problem.disturbance[s]) for s in problem.disturbance]

        def disturb(i: int) -> dict[str, Array]:
            return {s: lo + push[:, i, j] * (hi - lo) for j, (s, (lo, hi)) in enumerate(boxes)}

    result = rollout(
        scenario, env, initial, perceive, disturb, backend, law_backend, substeps=substeps
    )
    invalid = (zeros != 0) | result.invalid
    for name in surrogate.state:
        values = result.signals[name]
        bad = ~(torch.isfinite(values) if torch_mode else np.isfinite(values))
        invalid = invalid | (bad.any(-1))
    return result.signals, invalid


def monitor(
    problem: Problem, signals: Mapping[str, Array], invalid: Array, temperature: float | None
) -> torch.Tensor:
    """Robustness at t = 0 [B, K] of each spec of phi_M (exact, or smooth with a temperature);
    -inf for an invalid trace."""
    clean = {}
    for name, values in signals.items():
        rows = invalid.reshape(-1, *([1] * (values.ndim - 1)))
        clean[name] = torch.where(rows & ~torch.isfinite(values), torch.zeros_like(values), values)
    out = []
    for spec in problem.specs:
        rho = torch_monitor.robustness(spec.formula, clean, problem.scenario.step, temperature)
        out.append(torch.where(invalid, torch.full_like(rho[..., 0], -math.inf), rho[..., 0]))
    return torch.stack(out, -1)


def params_of(problem: Problem, start: Array, options: Array, torch_mode: bool) -> dict[str, Array]:
    """The parameters of X_M^0 (SI) at the scenarios' start points and option indices."""
    low, high = problem.support()
    if torch_mode:
        low, high = torch.as_tensor(low), torch.as_tensor(high)
    values = low + start * (high - low)
    params = {p.name: values[:, j] for j, p in enumerate(problem.continuous)}
    for j, p in enumerate(problem.categorical):
        table = np.asarray(p.distribution.values, dtype=float)  # type: ignore[union-attr]
        index = options[:, j]
        params[p.name] = torch.as_tensor(table)[index] if torch_mode else table[index]
    return params


def _perceived(
    model: OutputModel,
    nominal: Array,
    inputs: Array,
    arrays: Mapping[str, Any],
    output: str,
    i: int,
    torch_mode: bool,
) -> Array:
    """nominal + e, e the adversary's choice in E at the features `inputs` [B, k] of step i
    (+inf for a miss)."""
    where = torch.where if torch_mode else np.where
    bands = model.bands(inputs)
    position, priority, miss = (arrays[k][output] for k in ("position", "priority", "miss"))
    t = i if position.shape[1] > 1 else 0
    active = bands.active
    any_active = active.any(-1)
    if model.clusters:
        errors = bands.low + position[:, t] * (bands.up - bands.low)
        score = where(active, priority[:, t], -math.inf)
        if torch_mode:
            chosen = torch.argmax(score, -1, keepdim=True)
            error = torch.gather(errors, -1, chosen)[..., 0]
        else:
            chosen = np.argmax(score, -1)[..., None]
            error = np.take_along_axis(errors, chosen, -1)[..., 0]
        value = where(any_active, nominal + error, nominal)
    else:
        value = nominal
    if model.miss_regions:
        missed = (bands.miss & miss[:, t]).any(-1) | (bands.miss.any(-1) & ~any_active)
        value = where(missed, math.inf, value)
    return value
