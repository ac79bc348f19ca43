"""The attack on candidate controllers: the adversary's worst scenario for each, exactly judged.

Structured scenarios (corners of X_M^0 with interval ends, all-low, all-high, alternating,
inf), random ones, then gradient descent of the exact robustness on the continuous choices
(initial state, band positions, worst-case pushes) from each candidate's worst few scenarios,
every step judged exactly on numpy. The same `Attack` serves the search, the brute-force grid
and the benches, so their figures compare; the search's takes the descent's gradients from a
coarser integration (`closed_loop.GRADIENT_SUBSTEPS`), its values exact all the same.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from cegis.runtime.expr import torch_backend
from cegis.runtime.surrogate.rollout import RK4_SUBSTEPS
from cegis.runtime.synthesis import closed_loop
from cegis.runtime.synthesis.problem import Problem
from cegis.runtime.synthesis.scenarios import Scenarios, random, structured

#: Scenarios a candidate's gradient descent starts from, and the step sizes tried each step
#: (in the unit cube of each choice).
STARTS = 4
STEP_SIZES = (0.3, 0.1, 0.03)


def pairs(problem: Problem, controllers: np.ndarray, scenarios: Scenarios) -> np.ndarray:
    """Exact robustness [R, N, K] of every candidate (rows of SI values) on every scenario."""
    r, n = len(controllers), len(scenarios)
    rows = np.repeat(controllers, n, axis=0)
    table = scenarios.take(np.tile(np.arange(n), r))
    return closed_loop.exact(problem, rows, table).reshape(r, n, -1)


@dataclass
class Found:
    """Per candidate: the exact robustness per spec [R, K], each the minimum over every
    scenario tried against it, the scenario where the overall robustness (the minimum over
    specs) is lowest, and how many scenarios were tried in all."""

    robustness: np.ndarray
    worst: Scenarios
    tried: int

    @property
    def overall(self) -> np.ndarray:
        return self.robustness.min(-1)

    def row(self, r: int) -> Found:
        return Found(self.robustness[r : r + 1], self.worst.take([r]), 0)


def judge(rho: np.ndarray, scenarios: Scenarios) -> Found:
    """Found from the robustness [R, N, K] of R candidates on N scenarios."""
    worst = rho.min(-1).argmin(-1)
    return Found(rho.min(1), scenarios.take(worst), rho.shape[0] * rho.shape[1])


def merge(a: Found, b: Found) -> Found:
    """The worse of two findings, per candidate and spec."""
    take_b = b.overall < a.overall
    worst = [b.worst.take([r]) if take_b[r] else a.worst.take([r]) for r in range(len(take_b))]
    return Found(np.minimum(a.robustness, b.robustness), Scenarios.concat(worst), a.tried + b.tried)


class Attack:
    """attack(controllers, rng): each candidate's worst scenario among the structured ones,
    `attack` random ones drawn from `rng`, and `attack_steps` gradient steps from its worst few
    (gradients from rollouts of `substeps` RK4 substeps a step)."""

    def __init__(
        self, problem: Problem, structured_rng: np.random.Generator, substeps: int = RK4_SUBSTEPS
    ) -> None:
        self.problem = problem
        self.substeps = substeps
        self.structured = structured(problem, structured_rng)
        self.size = problem.settings.attack
        self.steps = problem.settings.attack_steps

    def __call__(self, controllers: np.ndarray, rng: np.random.Generator) -> Found:
        pool = Scenarios.concat([self.structured, random(self.problem, self.size, rng)])
        rho = pairs(self.problem, controllers, pool)
        found = judge(rho, pool)
        r, k = len(controllers), min(STARTS, len(pool))
        order = np.argsort(rho.min(-1), axis=1, kind="stable")[:, :k]
        starts = pool.take(order.reshape(-1))
        values = np.take_along_axis(rho, order[..., None], 1).reshape(r * k, -1)
        rows = np.repeat(controllers, k, axis=0)
        for _ in range(self.steps):
            starts, values, tried = self._descend(rows, starts, values)
            per = values.reshape(r, k, -1)
            best = per.min(-1).argmin(-1)
            descent = Found(per.min(1), starts.take(np.arange(r) * k + best), tried)
            found = merge(found, descent)
        return found

    def _descend(
        self, rows: np.ndarray, scenarios: Scenarios, values: np.ndarray
    ) -> tuple[Scenarios, np.ndarray, int]:
        """One signed-gradient step of the exact robustness on the continuous choices, at each
        of STEP_SIZES; a scenario moves only where the step lowers its robustness."""
        grads = self._gradients(rows, scenarios)
        tries = []
        for size in STEP_SIZES:
            moved = scenarios.take(np.arange(len(scenarios)))
            moved.start = np.clip(moved.start - size * np.sign(grads["start"]), 0, 1)
            for name in moved.position:
                step = size * np.sign(grads["position"][name])
                moved.position[name] = np.clip(moved.position[name] - step, 0, 1)
            if moved.push is not None and grads["push"] is not None:
                moved.push = np.clip(moved.push - size * np.sign(grads["push"]), 0, 1)
            moved.origin = [_gradient_origin(o) for o in moved.origin]
            tries.append(moved)
        batch = Scenarios.concat(tries)
        rho = closed_loop.exact(self.problem, np.tile(rows, (len(tries), 1)), batch)
        rho = rho.reshape(len(tries), len(scenarios), -1)
        candidates = np.concatenate([values[None], rho])  # [1 + sizes, B, K]
        pick = candidates.min(-1).argmin(0)
        chosen = [
            scenarios.take([b]) if pick[b] == 0 else tries[pick[b] - 1].take([b])
            for b in range(len(scenarios))
        ]
        return Scenarios.concat(chosen), candidates[pick, np.arange(len(scenarios))], len(batch)

    def _gradients(self, rows: np.ndarray, scenarios: Scenarios) -> dict:
        """d(exact robustness, min over specs)/d(choices) for each pair (row b, scenario b)."""
        arrays = closed_loop.tensors(scenarios)
        arrays["start"].requires_grad_(True)
        for value in arrays["position"].values():
            value.requires_grad_(True)
        moves_push = arrays["push"] is not None and self.problem.settings.disturbance == "worst"
        if moves_push:
            arrays["push"].requires_grad_(True)
        backend = torch_backend()
        signals, invalid = closed_loop.closed_loop(
            self.problem, torch.as_tensor(rows), arrays, backend, substeps=self.substeps
        )
        rho = closed_loop.monitor(self.problem, signals, invalid, None).min(-1).values
        finite = torch.isfinite(rho)
        torch.where(finite, rho, torch.zeros_like(rho)).sum().backward()

        def grad(t: torch.Tensor) -> np.ndarray:
            g = t.grad
            return np.zeros(tuple(t.shape)) if g is None else np.nan_to_num(g.numpy())

        return {
            "start": grad(arrays["start"]),
            "position": {k: grad(v) for k, v in arrays["position"].items()},
            "push": grad(arrays["push"]) if moves_push else None,
        }


def _gradient_origin(origin: str) -> str:
    return origin if origin.endswith("+ gradient") else f"{origin} + gradient"
