"""Brute force over the controller box: every point of a regular grid, each judged by the same
attack the search uses. Ground truth for tests and the bench (how many p are feasible, the most
robust grid point), never part of `synthesize`."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from cegis.runtime.synthesis.attack import Attack
from cegis.runtime.synthesis.problem import Problem


@dataclass(frozen=True)
class Grid:
    """Grid points (SI) [P, k], their exact worst-case robustness [P] under the attack, and
    which reach the margin."""

    points: np.ndarray
    worst: np.ndarray
    margin: float

    @property
    def feasible(self) -> np.ndarray:
        return self.worst >= self.margin

    @property
    def best(self) -> int:
        return int(np.argmax(self.worst))


def grid(problem: Problem, attack: Attack, seed: int, n: int = 21, chunk: int = 8) -> Grid:
    """The `n`-per-side grid over the controller box, attacked `chunk` points at a time (the
    search's batch of restarts); each chunk's random scenarios from `seed`."""
    axes = [np.linspace(p.low, p.high, n) for p in problem.controller]
    points = np.array(list(itertools.product(*axes)))
    worst = np.empty(len(points))
    for first in range(0, len(points), chunk):
        rows = points[first : first + chunk]
        found = attack(rows, np.random.default_rng(seed))
        worst[first : first + chunk] = found.overall
    return Grid(points, worst, problem.settings.margin)
