"""Bayesian optimisation: a Gaussian process over the cube predicts (warped) robustness; the
next points maximise an acquisition (expected improvement below the best, or a lower
confidence bound) over many random and local candidates."""

from __future__ import annotations

import warnings

import numpy as np
from scipy.stats import norm, qmc
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel
from threadpoolctl import threadpool_limits

from cegis.runtime.falsify.samplers.base import Sampler
from cegis.runtime.falsify.samplers.sequences import qmc_points
from cegis.runtime.scenario import ParamSpace

#: Standard deviations (cube units) of the local candidates' steps, drawn in equal shares.
LOCAL_STEPS = (0.02, 0.06, 0.2)


class BayesianSampler(Sampler):
    """Until `initial` points have been observed, proposals come from a scrambled Sobol
    sequence. Then a GP (Matern 5/2 with one length scale per feature, a noise term, normalised
    targets; hyperparameters re-tuned, warm-started, whenever the data grew by the factor
    `retune`) is fitted on the warped robustness w(r) = s asinh(r / s), s the median |r| seen:
    linear within about s of the falsification threshold 0 and logarithmic beyond, so large
    safe values do not dominate the fit (the warp is monotone: it keeps every minimiser).
    Infinite robustness is clipped to the observed finite range first; categorical parameters
    are one-hot features. A failed sample (NaN robustness) joins the fit at the worst warped
    value seen: left out, it would leave the GP most uncertain, and so EI most attracted,
    exactly where the episodes fail.
    `candidates` points are scored by the acquisition ("ei" with `xi`, or "lcb" with `kappa`):
    half uniform in the cube, half local steps from the five best points so far (each step
    moves a random subset of about 20 coordinates, at least one, by a normal step of one of
    LOCAL_STEPS); a batch is filled by the kriging believer (each chosen point joins the data at
    its predicted mean before the next is chosen)."""

    adaptive = True

    def __init__(
        self,
        space: ParamSpace,
        seed: int | np.random.Generator = 0,
        initial: int = 10,
        candidates: int = 2000,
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
            self.design_ = qmc.Sobol(d=self.encoding_.dim, scramble=True, seed=self.rng_)

    def _propose_points(self, n: int) -> np.ndarray:
        self._start()
        valid = ~np.isnan(self.values_)
        first = max(0, min(n, self.initial - len(self.values_)))
        if valid.sum() < 2:
            first = n
        chosen = []
        if first:
            chosen.append(qmc_points(self.design_, first))
        if n - first:
            # The matrices are tiny: BLAS threads only contend with the episodes' workers.
            with threadpool_limits(limits=1):
                chosen.append(self._optimise(n - first, valid))
        return np.vstack(chosen)

    def _targets(self, valid: np.ndarray) -> np.ndarray:
        """The warped robustness of the valid points (see the class docstring)."""
        y = self.values_[valid]
        finite = y[np.isfinite(y)]
        if len(finite) == 0:
            return np.zeros_like(y)
        low, high = float(finite.min()), float(finite.max())
        y = np.clip(y, low - (high - low), high + (high - low))
        scale = float(np.median(np.abs(finite)))
        if not scale > 0:
            scale = float(np.mean(np.abs(finite))) or 1.0
        return scale * np.arcsinh(y / scale)

    def _optimise(self, n: int, valid: np.ndarray) -> np.ndarray:
        encoding = self.encoding_
        x = encoding.features(self.points_)
        y = np.empty(len(self.values_))
        y[valid] = self._targets(valid)
        y[~valid] = y[valid].max()  # failed: as bad as the worst seen, never a lure
        seed = int(self.rng_.integers(2**31))
        if not hasattr(self, "gp_"):
            kernel = ConstantKernel(1.0, (1e-3, 1e3)) * Matern(
                length_scale=np.full(x.shape[1], 0.5), length_scale_bounds=(5e-3, 2e1), nu=2.5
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
        half = self.candidates // 2
        wide = self.rng_.random((self.candidates - half, dim))
        order = np.argsort(self.values_[valid], kind="stable")[:5]
        centres = self.points_[valid][order]
        local = centres[self.rng_.integers(len(centres), size=half)]
        scale = np.array(LOCAL_STEPS)[self.rng_.integers(len(LOCAL_STEPS), size=(half, 1))]
        step = scale * self.rng_.standard_normal((half, dim))
        move = self.rng_.random((half, dim)) < min(1.0, 20.0 / dim)
        still = ~move.any(axis=1)
        move[still, self.rng_.integers(dim, size=int(still.sum()))] = True
        local = np.clip(local + np.where(move, step, 0.0), 0.0, 1.0)
        return np.vstack([wide, local])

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
