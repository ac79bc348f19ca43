"""Simulated annealing: a random walk in the cube that accepts worse points less as it cools."""

from __future__ import annotations

import math

import numpy as np

from cegis.runtime.falsify.samplers.base import Sampler
from cegis.runtime.scenario import ParamSpace


class AnnealingSampler(Sampler):
    """Proposes Gaussian steps (`step` cube units, shrinking with the temperature) around the
    current point; a categorical coordinate jumps to a random option with probability
    `categorical_jump`. Each observed point replaces the current one by the Metropolis rule on
    robustness normalised by its observed spread; the temperature falls by `cooling` per sample.
    The first batch is uniform random and starts the walk at its best point.

    Restarts: after `patience` samples in a row without improving on the best robustness of the
    current walk, the temperature (and so the step) returns to its start and a new walk begins,
    from the best point of the walk so far (`restart_from` "best") or from the best point of a
    fresh uniform random batch ("random"); patience None disables restarts."""

    adaptive = True

    def __init__(
        self,
        space: ParamSpace,
        seed: int | np.random.Generator = 0,
        temperature: float = 1.0,
        cooling: float = 0.97,
        step: float = 0.25,
        min_step: float = 0.02,
        categorical_jump: float = 0.2,
        patience: int | None = 20,
        restart_from: str = "best",
    ) -> None:
        super().__init__(space, seed)
        self.temperature = temperature
        self.cooling = cooling
        self.step = step
        self.min_step = min_step
        self.categorical_jump = categorical_jump
        self.patience = patience
        self.restart_from = restart_from

    def _propose_points(self, n: int) -> np.ndarray:
        dim = self.encoding_.dim
        if getattr(self, "current_", None) is None:
            return self.rng_.random((n, dim))
        scale = max(self.min_step, self.step * self.temperature_ / self.temperature)
        points = self.current_ + scale * self.rng_.standard_normal((n, dim))
        points = np.abs(points)  # reflect at 0 and 1
        points = np.where(points > 1, 2 - points, points)
        for j, k in enumerate(self.encoding_.sizes):
            if k is not None:
                jump = self.rng_.random(n) < self.categorical_jump
                points[:, j] = np.where(jump, self.rng_.random(n), self.current_[j])
        return np.clip(points, 0.0, 1.0)

    def _observe_points(self, points: np.ndarray, values: np.ndarray) -> None:
        if not hasattr(self, "seen_"):
            if self.restart_from not in ("best", "random"):
                raise ValueError(
                    f"restart_from must be 'best' or 'random', not {self.restart_from!r}"
                )
            self.seen_ = np.zeros(0)
            self.current_ = None
            self.current_value_ = math.inf
            self.temperature_ = self.temperature
            self.best_, self.best_value_ = None, math.inf  # the current walk's best
            self.stall_ = 0  # samples since the current walk's best last improved
            self.restarts_ = 0
        finite = values[np.isfinite(values)]
        self.seen_ = np.concatenate([self.seen_, finite])
        spread = float(np.std(self.seen_)) if len(self.seen_) > 1 else 1.0
        spread = spread if spread > 0 else 1.0
        valid = ~np.isnan(values)
        best = int(np.argmin(np.where(valid, values, np.inf))) if valid.any() else None
        if best is not None and values[best] < self.best_value_:
            self.best_, self.best_value_ = points[best].copy(), float(values[best])
            self.stall_ = 0
        else:
            self.stall_ += len(values)
        if self.current_ is None:
            if best is not None:
                self.current_, self.current_value_ = points[best].copy(), float(values[best])
            return
        for point, value in zip(points, values, strict=True):
            if not np.isnan(value):
                delta = (value - self.current_value_) / (spread * self.temperature_)
                if delta <= 0 or self.rng_.random() < math.exp(-delta):
                    self.current_, self.current_value_ = point.copy(), float(value)
            self.temperature_ *= self.cooling
        if self.patience is not None and self.stall_ >= self.patience:
            self.temperature_ = self.temperature
            self.stall_ = 0
            self.restarts_ += 1
            if self.restart_from == "best" and self.best_ is not None:
                self.current_, self.current_value_ = self.best_.copy(), self.best_value_
            else:
                self.current_, self.current_value_ = None, math.inf
                self.best_, self.best_value_ = None, math.inf
