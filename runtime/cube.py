"""The unit cube every sampler searches: a ParamSpace <-> [0, 1]^d, one coordinate per parameter.

A range maps linearly, a truncated normal through its inverse CDF (so a uniform point in the cube
is a draw from the declared distribution), an Options parameter by option index (k equal cells).
Samplers that need numeric features (the Gaussian process) one-hot the categorical coordinates.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from scipy.stats import truncnorm

from cegis.runtime.scenario import Normal, Options, Param, ParamSpace, Range, Value


class CubeEncoding:
    """Maps assignments (SI values by parameter name) to points of [0, 1]^d and back."""

    def __init__(self, space: ParamSpace) -> None:
        self.space = space
        self.params: tuple[Param, ...] = space.params

    @property
    def dim(self) -> int:
        return len(self.params)

    @property
    def sizes(self) -> list[int | None]:
        """Number of options of each categorical coordinate, None for a continuous one."""
        return [
            len(p.distribution.values) if isinstance(p.distribution, Options) else None
            for p in self.params
        ]

    def decode(self, u: Sequence[float]) -> dict[str, Value]:
        """The assignment at cube point `u`."""
        return {p.name: _decode(p, float(x)) for p, x in zip(self.params, u, strict=True)}

    def decode_all(self, points: np.ndarray) -> list[dict[str, Value]]:
        return [self.decode(row) for row in np.atleast_2d(points)]

    def encode(self, assignment: Mapping[str, Value]) -> np.ndarray:
        """The cube point of `assignment` (a categorical value maps to its cell's centre)."""
        return np.array([_encode(p, assignment[p.name]) for p in self.params])

    def snap(self, points: np.ndarray) -> np.ndarray:
        """`points` clipped to the cube, categorical coordinates moved to their cell centres."""
        snapped = np.clip(np.array(points, dtype=float), 0.0, 1.0)
        for j, k in enumerate(self.sizes):
            if k is not None:
                snapped[:, j] = (np.minimum(np.floor(snapped[:, j] * k), k - 1) + 0.5) / k
        return snapped

    def features(self, points: np.ndarray) -> np.ndarray:
        """Numeric features for a regression model: continuous coordinates as they are,
        categorical ones one-hot (so option order carries no meaning)."""
        points = np.atleast_2d(points)
        columns = []
        for j, k in enumerate(self.sizes):
            if k is None:
                columns.append(points[:, j : j + 1])
            else:
                index = np.minimum(np.floor(points[:, j] * k), k - 1).astype(int)
                columns.append(np.eye(k)[index])
        return np.hstack(columns) if columns else np.zeros((len(points), 0))


def _decode(param: Param, u: float) -> Value:
    d = param.distribution
    u = min(max(u, 0.0), 1.0)
    if isinstance(d, Range):
        return float(d.low + u * (d.high - d.low))
    if isinstance(d, Normal):
        a, b = (d.low - d.mean) / d.std, (d.high - d.mean) / d.std
        value = float(truncnorm.ppf(u, a, b, loc=d.mean, scale=d.std))
        return min(max(value, d.low), d.high)
    k = len(d.values)
    return d.values[min(int(u * k), k - 1)]


def _encode(param: Param, value: Value) -> float:
    d = param.distribution
    if isinstance(d, Range):
        return 0.5 if d.high == d.low else (float(value) - d.low) / (d.high - d.low)
    if isinstance(d, Normal):
        a, b = (d.low - d.mean) / d.std, (d.high - d.mean) / d.std
        return float(truncnorm.cdf(float(value), a, b, loc=d.mean, scale=d.std))
    checked = param.check(value)
    return (d.values.index(checked) + 0.5) / len(d.values)
