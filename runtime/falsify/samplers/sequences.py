"""Non-adaptive samplers: uniform random and the scrambled Halton and Sobol sequences."""

from __future__ import annotations

import warnings

import numpy as np
from scipy.stats import qmc

from cegis.runtime.falsify.samplers.base import Sampler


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
        with warnings.catch_warnings():
            # Sobol's balance warning for n not a power of two: the sequence is still valid.
            warnings.simplefilter("ignore", UserWarning)
            return self.engine_.random(n)


class HaltonSampler(_QmcSampler):
    """Scrambled Halton points: even coverage for any number of samples."""

    def _engine(self) -> qmc.QMCEngine:
        return qmc.Halton(d=self.encoding_.dim, scramble=True, seed=self.rng_)


class SobolSampler(_QmcSampler):
    """Scrambled Sobol points (most even at powers of two)."""

    def _engine(self) -> qmc.QMCEngine:
        return qmc.Sobol(d=self.encoding_.dim, scramble=True, seed=self.rng_)
