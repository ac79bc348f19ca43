"""The exact numpy algebra: sliding windows by doubling (short ones) or scipy's linear-time
min/max filters (long ones)."""

from __future__ import annotations

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from cegis.runtime.expr import NUMPY
from cegis.runtime.mtl.formula import Predicate
from cegis.runtime.mtl.semantics import Algebra, undefined

# Short windows: log2(width) <= 6 vectorised passes beat the filters' per-sample bookkeeping.
_DOUBLING_UP_TO = 64


def _doubling(x: np.ndarray, width: int, op: np.ufunc) -> np.ndarray:
    """out[j] = op over x[j .. j+width-1] (cut at the end) by doubling windows of 1, 2, 4, ..."""
    n = x.shape[-1]

    def widen(m: np.ndarray, k: int) -> np.ndarray:  # window of m's width + k
        if k >= n:
            return m
        return np.concatenate((op(m[..., : n - k], m[..., k:]), m[..., n - k :]), axis=-1)

    m, span = x, 1
    while 2 * span <= width:
        m, span = widen(m, span), 2 * span
    return widen(m, width - span) if width > span else m


class NumpyAlgebra(Algebra):
    """Exact robustness on float64 numpy arrays; +-inf are real infinities."""

    backend = NUMPY
    inf = np.inf

    def max2(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.maximum(a, b)

    def min2(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.minimum(a, b)

    def window_max(self, x: np.ndarray, width: int) -> np.ndarray:
        if width <= _DOUBLING_UP_TO:
            return _doubling(x, width, np.maximum)
        # origin -(width // 2) turns scipy's centred window into the forward one [j, j+width-1].
        return maximum_filter1d(
            x, width, axis=-1, mode="constant", cval=-np.inf, origin=-(width // 2)
        )

    def window_min(self, x: np.ndarray, width: int) -> np.ndarray:
        if width <= _DOUBLING_UP_TO:
            return _doubling(x, width, np.minimum)
        return minimum_filter1d(
            x, width, axis=-1, mode="constant", cval=np.inf, origin=-(width // 2)
        )

    def suffix_max(self, x: np.ndarray) -> np.ndarray:
        return np.maximum.accumulate(x[..., ::-1], axis=-1)[..., ::-1]

    def suffix_min(self, x: np.ndarray) -> np.ndarray:
        return np.minimum.accumulate(x[..., ::-1], axis=-1)[..., ::-1]

    def full(self, shape: tuple[int, ...], value: float) -> np.ndarray:
        return np.full(shape, value, dtype=float)

    def cat(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.concatenate((a, b), axis=-1)

    def flip(self, x: np.ndarray) -> np.ndarray:
        return x[..., ::-1]

    def interleave(self, even: np.ndarray, odd: np.ndarray) -> np.ndarray:
        return np.stack((even, odd), axis=-1).reshape(*even.shape[:-1], -1)

    def predicate(self, value: np.ndarray, shape: tuple[int, ...], source: Predicate) -> np.ndarray:
        value = np.broadcast_to(np.asarray(value, dtype=float), shape)
        bad = np.isnan(value)
        if bad.any():
            index = int(np.flatnonzero(bad.reshape(-1))[0]) % shape[-1]
            raise undefined(source, index)
        return value
