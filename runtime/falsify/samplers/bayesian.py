"""Bayesian optimisation: a Gaussian process over the cube predicts robustness; the next points
maximise an acquisition (expected improvement below the best, or a lower confidence bound)."""

from __future__ import annotations

import warnings

import numpy as np
from scipy.stats import norm, qmc
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel
from threadpoolctl import threadpool_limits

from cegis.runtime.falsify.samplers.base import Sampler
from cegis.runtime.scenario import ParamSpace


class BayesianSampler(Sampler):
    """Until `initial` points have been observed, proposals come from a scrambled Halton
    sequence. Then a GP (Matern 5/2 with one length scale per feature, a noise term, normalised
    targets; hyperparameters re-tuned, warm-started, whenever the data grew by the factor
    `retune`) is fitted on the observed robustness, with inputs in the unit cube and
    categorical parameters one-hot.
    `candidates` random points plus Gaussian perturbations of the best points so far are scored
    by the acquisition ("ei" or "lcb" with `kappa`); a batch is filled by the kriging believer
    (each chosen point joins the data at its predicted mean before the next is chosen).
    Infinite robustness is clipped to the observed finite range so the GP stays well posed."""

    adaptive = True

    def __init__(
        self,
        space: ParamSpace,
        seed: int | np.random.Generator = 0,
        initial: int = 10,
        candidates: int = 1000,
        acquisition: str = "ei",
        kappa: float = 2.0,
        xi: float = 0.01,
        retune: float = 1.25,
    ) -> None:
        super().__init__(space, seed)
        self.initial = initial
        self.candidates = candidates
        self.acquisition = acquisition
        self.kappa = kappa
        self.xi = xi
        self.retune = retune

    def _start(self) -> None:
        if not hasattr(self, "points_"):
            if self.acquisition not in ("ei", "lcb"):
                raise ValueError(f"unknown acquisition {self.acquisition!r} (ei or lcb)")
            self.points_ = np.zeros((0, self.encoding_.dim))
            self.values_ = np.zeros(0)
            self.halton_ = qmc.Halton(d=self.encoding_.dim, scramble=True, seed=self.rng_)

    def _propose_points(self, n: int) -> np.ndarray:
        self._start()
        valid = ~np.isnan(self.values_)
        first = max(0, min(n, self.initial - len(self.values_)))
        if valid.sum() < 2:
            first = n
        chosen = [self.halton_.random(first)] if first else []
        if n - first:
            # The matrices are tiny: BLAS threads only contend with the episodes' workers.
            with threadpool_limits(limits=1):
                chosen.append(self._optimise(n - first, valid))
        return np.vstack(chosen)

    def _targets(self, valid: np.ndarray) -> np.ndarray:
        y = self.values_[valid]
        finite = y[np.isfinite(y)]
        if len(finite) == 0:
            return np.zeros_like(y)
        low, high = float(finite.min()), float(finite.max())
        return np.clip(y, low - (high - low), high + (high - low))

    def _optimise(self, n: int, valid: np.ndarray) -> np.ndarray:
        encoding = self.encoding_
        x = encoding.features(self.points_[valid])
        y = self._targets(valid)
        seed = int(self.rng_.integers(2**31))
        if not hasattr(self, "gp_"):
            kernel = ConstantKernel(1.0, (1e-3, 1e3)) * Matern(
                length_scale=np.full(x.shape[1], 0.3), length_scale_bounds=(1e-2, 1e2), nu=2.5
            ) + WhiteKernel(1e-4, (1e-8, 1e-1))
            gp = GaussianProcessRegressor(
                kernel, normalize_y=True, n_restarts_optimizer=2, random_state=seed
            )
            self.tuned_at_ = len(y)
        elif len(y) >= self.retune * self.tuned_at_:  # warm start from the last fit
            gp = GaussianProcessRegressor(self.gp_.kernel_, normalize_y=True, random_state=seed)
            self.tuned_at_ = len(y)
        else:  # keep the hyperparameters, condition on the new data
            gp = GaussianProcessRegressor(self.gp_.kernel_, normalize_y=True, optimizer=None)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            gp.fit(x, y)
        self.gp_ = gp
        pool = encoding.snap(self._candidates(valid))
        features = encoding.features(pool)
        fixed = GaussianProcessRegressor(gp.kernel_, normalize_y=True, optimizer=None)
        data_x, data_y = x, y
        model = gp
        picked: list[np.ndarray] = []
        for _ in range(n):
            mean, std = model.predict(features, return_std=True)
            score = self._score(mean, std, float(data_y.min()))
            best = int(np.argmax(score))
            picked.append(pool[best])
            data_x = np.vstack([data_x, features[best : best + 1]])
            data_y = np.append(data_y, mean[best])
            pool = np.delete(pool, best, axis=0)
            features = np.delete(features, best, axis=0)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                model = fixed.fit(data_x, data_y)
        return np.array(picked)

    def _candidates(self, valid: np.ndarray) -> np.ndarray:
        dim = self.encoding_.dim
        wide = self.rng_.random((self.candidates, dim))
        order = np.argsort(self.values_[valid], kind="stable")[:5]
        centres = self.points_[valid][order]
        local = centres[self.rng_.integers(len(centres), size=self.candidates)]
        local = local + 0.05 * self.rng_.standard_normal((self.candidates, dim))
        return np.vstack([wide, np.clip(local, 0.0, 1.0)])

    def _score(self, mean: np.ndarray, std: np.ndarray, best: float) -> np.ndarray:
        std = np.maximum(std, 1e-12)
        if self.acquisition == "lcb":
            return -(mean - self.kappa * std)
        gain = best - mean - self.xi * max(1.0, abs(best))
        z = gain / std
        return gain * norm.cdf(z) + std * norm.pdf(z)

    def _observe_points(self, points: np.ndarray, values: np.ndarray) -> None:
        self._start()
        self.points_ = np.vstack([self.points_, points])
        self.values_ = np.concatenate([self.values_, values])
