"""Cross-entropy search: a per-coordinate histogram pulled toward the lowest-robustness samples."""

from __future__ import annotations

import numpy as np

from cegis.runtime.falsify.samplers.base import Sampler
from cegis.runtime.scenario import ParamSpace


class CrossEntropySampler(Sampler):
    """Each cube coordinate is split into `buckets` cells (an Options parameter: one cell per
    option) with a categorical distribution over them, uniform at first. The distribution
    stays uniform until `population` samples have been observed (an elite of a handful of
    samples would pin it to noise). From then on, after each observed batch, the cells of the
    elite (the `elite_fraction` lowest robustness seen so far, at least `min_elite` samples) get
    a share of the mass: `smoothing` per `population` samples, i.e. 1 - (1 - smoothing)^(m /
    population) for a batch of m, so the learning rate does not depend on the batch size.
    `floor` keeps every cell possible so the search never stops exploring."""

    adaptive = True

    def __init__(
        self,
        space: ParamSpace,
        seed: int | np.random.Generator = 0,
        buckets: int = 10,
        elite_fraction: float = 0.1,
        smoothing: float = 0.5,
        floor: float = 0.02,
        population: int = 10,
        min_elite: int = 4,
    ) -> None:
        super().__init__(space, seed)
        self.buckets = buckets
        self.elite_fraction = elite_fraction
        self.smoothing = smoothing
        self.floor = floor
        self.population = population
        self.min_elite = min_elite

    def _cells(self) -> list[int]:
        return [k if k is not None else self.buckets for k in self.encoding_.sizes]

    def _start(self) -> None:
        if not hasattr(self, "probabilities_"):
            self.probabilities_ = [np.full(k, 1.0 / k) for k in self._cells()]
            self.points_ = np.zeros((0, self.encoding_.dim))
            self.values_ = np.zeros(0)

    def _propose_points(self, n: int) -> np.ndarray:
        self._start()
        points = np.empty((n, self.encoding_.dim))
        for j, p in enumerate(self.probabilities_):
            cells = self.rng_.choice(len(p), size=n, p=p)
            points[:, j] = (cells + self.rng_.random(n)) / len(p)
        return points

    def _observe_points(self, points: np.ndarray, values: np.ndarray) -> None:
        self._start()
        self.points_ = np.vstack([self.points_, points])
        self.values_ = np.concatenate([self.values_, values])
        valid = ~np.isnan(self.values_)
        if valid.sum() < self.population:
            return
        order = np.argsort(self.values_[valid], kind="stable")
        count = max(self.min_elite, int(np.ceil(self.elite_fraction * valid.sum())))
        elite = self.points_[valid][order[:count]]
        rate = 1.0 - (1.0 - self.smoothing) ** (len(values) / self.population)
        for j, p in enumerate(self.probabilities_):
            k = len(p)
            cells = np.minimum(np.floor(elite[:, j] * k), k - 1).astype(int)
            histogram = np.bincount(cells, minlength=k) / len(cells)
            mixed = (1 - rate) * p + rate * histogram
            mixed = np.maximum(mixed, self.floor / k)
            self.probabilities_[j] = mixed / mixed.sum()
