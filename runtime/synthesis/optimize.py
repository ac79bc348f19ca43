"""Gradient-based search for p against a finite set of scenarios, from random restarts.

Each restart is a trust-region sequential linear program on the max-min problem: the exact
robustness v_n of its lowest scenarios (numpy), their gradients g_n with respect to p (torch:
the smooth control law, so that thresholds such as braking's p1 get one), then the LP

    robust:   maximise t              subject to  v_n + g_n . d >= t
    nearest:  minimise |p + d - p_ref|_1 + C s   subject to  v_n + g_n . d >= margin - s, s >= 0

inside the trust region |d| <= radius and the controller box. The step is kept only if the
exact merit of the rule improves on every scenario of the set (the radius doubles), else the
radius shrinks. A ridge, where the worst scenario switches with p, is what plain gradient
ascent zig-zags on and what the LP follows. Where the LP's linearisation fails (a rugged
landscape: the thresholds of a law make the exact robustness jump between nearby p), a compass
search on the exact merit polishes each restart. All coordinates are in the unit cube of the box.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import torch
from scipy.stats import qmc

from cegis.runtime.expr import torch_backend
from cegis.runtime.synthesis import closed_loop
from cegis.runtime.synthesis.attack import pairs
from cegis.runtime.synthesis.problem import Problem
from cegis.runtime.synthesis.scenarios import Scenarios

#: Points screened exactly before the restarts start (besides the current controller).
SCREEN = 64
#: Lowest scenarios of each restart linearised at each step.
ACTIVE = 16
#: Trust region (unit cube): initial, largest, and the radius at which a restart stops.
RADIUS = (0.1, 0.5, 1e-3)
#: Weight of the margin's shortfall against distance in the `nearest` LP.
SHORTFALL = 1e3


class Rule:
    """The selection rule: `robust` maximises the worst-case robustness; `nearest` minimises
    the distance (unit cube of the controller box) to the current controller among the p whose
    worst case reaches the margin."""

    def __init__(self, problem: Problem, current: np.ndarray) -> None:
        self.name = problem.settings.select
        self.margin = problem.settings.margin
        self.reference = problem.to_unit(current)
        self.limit = len(current) + 1.0  # beyond any distance in the unit cube

    def merit(self, units: np.ndarray, worst: np.ndarray) -> np.ndarray:
        """Higher is better; under `nearest` every feasible p beats every infeasible one."""
        if self.name == "robust":
            return worst
        distance = np.abs(units - self.reference).sum(-1)
        shortfall = np.clip(self.margin - worst, 0, None)
        return np.where(worst >= self.margin, -distance, -self.limit - shortfall)


def judged(
    problem: Problem, rule: Rule, units: np.ndarray, scenarios: Scenarios
) -> tuple[np.ndarray, np.ndarray]:
    """Each unit point's exact robustness [R, N, K] on each scenario and spec, and its merit
    under the rule (from its worst case over them all)."""
    rho = pairs(problem, problem.to_box(units), scenarios)
    return rho, rule.merit(units, rho.min(-1).min(-1))


def screen(
    problem: Problem,
    rule: Rule,
    current: np.ndarray,
    kept: Scenarios,
    rng: np.random.Generator,
) -> np.ndarray:
    """The restarts' starting points: the current controller and the best of SCREEN random
    (scrambled Sobol) points of the box, judged exactly on the scenario set."""
    sobol = qmc.Sobol(len(current), scramble=True, seed=rng).random(SCREEN)
    units = np.vstack([problem.to_unit(current)[None], sobol])
    _, merit = judged(problem, rule, units, kept)
    order = [int(i) for i in np.argsort(-merit, kind="stable") if i != 0]
    return units[[0] + order[: problem.settings.restarts - 1]]


def refine(
    problem: Problem, rule: Rule, units: np.ndarray, kept: Scenarios
) -> tuple[np.ndarray, np.ndarray]:
    """Up to `steps` trust-region LP steps of every restart on the scenario set `kept`; the
    restarts and their exact robustness [R, N, K] on `kept` (the search judges them from it,
    without rolling them out again)."""
    units = units.copy()
    rho, merit = judged(problem, rule, units, kept)
    radius = np.full(len(units), RADIUS[0])
    lp = _LinearProgram(rule, len(problem.controller), min(ACTIVE, len(kept)))
    for _ in range(problem.settings.steps):
        active = np.flatnonzero(radius >= RADIUS[2])
        if active.size == 0:
            break
        values = rho[active].min(-1)
        lowest = np.argsort(values, axis=1, kind="stable")[:, : lp.m]
        grads = _gradients(problem, units[active], kept, lowest)
        v = np.take_along_axis(values, lowest, 1)
        steps = lp.solve(units[active], v, grads, radius[active])
        trial = np.clip(units[active] + steps, 0, 1)
        trial_rho, trial_merit = judged(problem, rule, trial, kept)
        for a, r in enumerate(active):
            if trial_merit[a] > merit[r] + 1e-12:
                units[r], rho[r], merit[r] = trial[a], trial_rho[a], trial_merit[a]
                radius[r] = min(2 * radius[r], RADIUS[1])
            else:
                radius[r] /= 4
    return units, rho


def polish(
    problem: Problem, rule: Rule, units: np.ndarray, rho: np.ndarray, kept: Scenarios
) -> tuple[np.ndarray, np.ndarray]:
    """Up to `steps` polls of a compass search on the exact merit from each restart (robustness
    [R, N, K] on `kept`): each poll tries a step of its size along +-every axis and moves to the
    best trial that improves the merit, else halves the size, from the trust region's initial
    radius to its smallest. Derivative-free, so it climbs where the LP's linearisation fails
    (jumps); the trials of all restarts are rolled out in one batch."""
    units, rho = units.copy(), rho.copy()
    merit = rule.merit(units, rho.min(-1).min(-1))
    k = units.shape[1]
    axes = np.vstack([np.eye(k), -np.eye(k)])
    size = np.full(len(units), RADIUS[0])
    for _ in range(problem.settings.steps):
        active = np.flatnonzero(size >= RADIUS[2])
        if active.size == 0:
            break
        trial = np.clip(units[active, None] + size[active, None, None] * axes, 0, 1)
        trial = trial.reshape(-1, k)
        trial_rho, trial_merit = judged(problem, rule, trial, kept)
        trial_merit = trial_merit.reshape(len(active), -1)
        best = np.argmax(trial_merit, axis=1)
        for a, r in enumerate(active):
            if trial_merit[a, best[a]] > merit[r] + 1e-12:
                t = a * len(axes) + best[a]
                units[r], rho[r], merit[r] = trial[t], trial_rho[t], trial_merit[a, best[a]]
            else:
                size[r] /= 2
    return units, rho


def _gradients(
    problem: Problem, units: np.ndarray, kept: Scenarios, lowest: np.ndarray
) -> np.ndarray:
    """d(robustness, minimum over specs)/d(unit point) [A, m, k] of each restart on its
    lowest scenarios: one smooth-law rollout with a copy of p per (restart, scenario) row."""
    a, m = lowest.shape
    arrays = closed_loop.tensors(kept.take(lowest.reshape(-1)))
    low, high = torch.as_tensor(problem.low), torch.as_tensor(problem.high)
    q = torch.tensor(np.repeat(units, m, axis=0), dtype=torch.float64, requires_grad=True)
    signals, invalid = closed_loop.closed_loop(
        problem,
        low + q * (high - low),
        arrays,
        torch_backend(),
        torch_backend(problem.settings.temperature),
        substeps=closed_loop.GRADIENT_SUBSTEPS,
    )
    rho = closed_loop.monitor(problem, signals, invalid, None).min(-1).values
    torch.where(torch.isfinite(rho), rho, torch.zeros_like(rho)).sum().backward()
    return np.nan_to_num(q.grad.numpy()).reshape(a, m, -1)


class _LinearProgram:
    """The step LPs of all active restarts as one cvxpy problem per number of restarts."""

    def __init__(self, rule: Rule, k: int, m: int) -> None:
        self.rule, self.k, self.m = rule, k, m
        self.problems: dict[int, tuple] = {}

    def _build(self, a: int) -> tuple:
        k, m = self.k, self.m
        g = [cp.Parameter((m, k)) for _ in range(a)]
        v = [cp.Parameter(m) for _ in range(a)]
        lo, hi = cp.Parameter((a, k)), cp.Parameter((a, k))
        offset = cp.Parameter((a, k))  # unit point minus the reference (nearest)
        d = cp.Variable((a, k))
        constraints = [d >= lo, d <= hi]
        if self.rule.name == "robust":
            t = cp.Variable(a)
            constraints += [v[r] + g[r] @ d[r] >= t[r] for r in range(a)]
            objective = cp.Maximize(cp.sum(t))
        else:
            s = cp.Variable(a, nonneg=True)
            margin = self.rule.margin
            constraints += [v[r] + g[r] @ d[r] >= margin - s[r] for r in range(a)]
            objective = cp.Minimize(cp.sum(cp.abs(offset + d)) + SHORTFALL * cp.sum(s))
        return cp.Problem(objective, constraints), g, v, lo, hi, offset, d

    def solve(
        self, units: np.ndarray, v: np.ndarray, grads: np.ndarray, radius: np.ndarray
    ) -> np.ndarray:
        a = len(units)
        if a not in self.problems:
            self.problems[a] = self._build(a)
        problem, g, vp, lo, hi, offset, d = self.problems[a]
        finite = np.isfinite(v)
        for r in range(a):
            g[r].value = np.where(finite[r][:, None], grads[r], 0.0)
            vp[r].value = np.where(finite[r], v[r], 1e9)  # an undefined value is no constraint
        lo.value = np.maximum(-radius[:, None], -units)
        hi.value = np.minimum(radius[:, None], 1 - units)
        offset.value = units - self.rule.reference
        try:
            problem.solve(solver=cp.HIGHS)
        except cp.SolverError:
            return np.zeros_like(units)
        if d.value is None:
            return np.zeros_like(units)
        return np.asarray(d.value)
