"""Non-adaptive samplers: uniform random, the scrambled Halton and Sobol sequences, and corners
interleaved with Sobol points."""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.stats import qmc

from cegis.runtime.falsify.samplers.base import Sampler
from cegis.runtime.scenario import ParamSpace


def qmc_points(engine: qmc.QMCEngine, n: int) -> np.ndarray:
    """The next `n` points of a low-discrepancy sequence, without Sobol's warning for a count
    that is not a power of two (the sequence is still valid, only less balanced)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return engine.random(n)


class RandomSampler(Sampler):
    """Independent draws from the declared distributions (uniform in the cube)."""

    def _propose_points(self, n: int) -> np.ndarray:
        return self.rng_.random((n, self.encoding_.dim))


class _QmcSampler(Sampler):
    """A scrambled low-discrepancy sequence, continued across calls."""

    def _engine(self) -> qmc.QMCEngine:
        raise NotImplementedError

    def _propose_points(self, n: int) -> np.ndarray:
        if not hasattr(self, "engine_"):
            self.engine_ = self._engine()
        return qmc_points(self.engine_, n)


class HaltonSampler(_QmcSampler):
    """Scrambled Halton points: even coverage for any number of samples."""

    def _engine(self) -> qmc.QMCEngine:
        return qmc.Halton(d=self.encoding_.dim, scramble=True, seed=self.rng_)


class SobolSampler(_QmcSampler):
    """Scrambled Sobol points (most even at powers of two)."""

    def _engine(self) -> qmc.QMCEngine:
        return qmc.Sobol(d=self.encoding_.dim, scramble=True, seed=self.rng_)


class CornersSampler(Sampler):
    """Corners of the box first, as Breach's default falsifier tests them before its
    quasi-random phase: worst cases of input-driven systems are often bang-bang (every input at
    one of its bounds), so a corner violates far more often than a uniform point does (on the
    chasing cars, a random corner violates CC1 26%, CC2 11% and CC3 64% of the time; a uniform
    point 1-3%). A share `share` of the proposals (the first, then evenly spread) are distinct
    random corners: every continuous coordinate at 0 or 1 of the cube (the declared bounds), a
    categorical one at a random option; the others are scrambled Sobol points, which carry on
    alone once every corner has been proposed."""

    def __init__(
        self, space: ParamSpace, seed: int | np.random.Generator = 0, share: float = 0.5
    ) -> None:
        super().__init__(space, seed)
        self.share = share

    def _start(self) -> None:
        if not hasattr(self, "sobol_"):
            if not 0.0 <= self.share <= 1.0:
                raise ValueError(f"share must lie in [0, 1], got {self.share}")
            self.sobol_ = qmc.Sobol(d=self.encoding_.dim, scramble=True, seed=self.rng_)
            self.corners_: set[tuple[int, ...]] = set()
            self.proposed_ = 0

    def _propose_points(self, n: int) -> np.ndarray:
        self._start()
        sizes = [2 if k is None else k for k in self.encoding_.sizes]
        points = []
        for _ in range(n):
            i = self.proposed_
            self.proposed_ += 1
            due = _ceil(self.share * (i + 1)) > _ceil(self.share * i)
            if due and len(self.corners_) < math.prod(sizes):
                points.append(self._new_corner(sizes))
                continue
            points.append(qmc_points(self.sobol_, 1)[0])
        return np.array(points)

    def _new_corner(self, sizes: list[int]) -> np.ndarray:
        while True:
            cells = tuple(int(self.rng_.integers(k)) for k in sizes)
            if cells not in self.corners_:
                self.corners_.add(cells)
                break
        options = self.encoding_.sizes
        point = [c if k is None else (c + 0.5) / k for c, k in zip(cells, options, strict=True)]
        return np.array(point, dtype=float)


def _ceil(x: float) -> int:
    """ceil, robust to the float error in share * i (0.1 * 30 = 3.0000000000000004)."""
    return math.ceil(round(x, 9))
