"""Classic black-box test functions as falsification problems with a small violation region.

rho(x) = f(x) - threshold over the unit cube: negative only near the global minimum, so the
sampler has to search, not stumble. Dependency-light (numpy only, no cegis imports) like
chasing_cars, so a peer tool's environment can load it by path.
Branin (2-d, min 0.397887) and Hartmann-6 (6-d, min -3.32237) as in Dixon & Szego (1978).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

_HARTMANN_A = np.array(
    [
        [10, 3, 17, 3.5, 1.7, 8],
        [0.05, 10, 17, 0.1, 8, 14],
        [3, 3.5, 1.7, 10, 17, 8],
        [17, 8, 0.05, 10, 0.1, 14],
    ]
)
_HARTMANN_P = 1e-4 * np.array(
    [
        [1312, 1696, 5569, 124, 8283, 5886],
        [2329, 4135, 8307, 3736, 1004, 9991],
        [2348, 1451, 3522, 2883, 3047, 6650],
        [4047, 8828, 8732, 5743, 1091, 381],
    ]
)
_HARTMANN_ALPHA = np.array([1.0, 1.2, 3.0, 3.2])


def branin(u: Sequence[float]) -> float:
    """Branin on [-5, 10] x [0, 15], from unit-cube coordinates."""
    x1, x2 = -5 + 15 * u[0], 15 * u[1]
    b, c = 5.1 / (4 * math.pi**2), 5 / math.pi
    return (x2 - b * x1**2 + c * x1 - 6) ** 2 + 10 * (1 - 1 / (8 * math.pi)) * math.cos(x1) + 10


def hartmann6(u: Sequence[float]) -> float:
    """Hartmann-6 on [0, 1]^6."""
    x = np.asarray(u, dtype=float)
    inner = np.sum(_HARTMANN_A * (x - _HARTMANN_P) ** 2, axis=1)
    return float(-np.sum(_HARTMANN_ALPHA * np.exp(-inner)))


# name -> (function, dimension, threshold): violated where f(x) < threshold.
PROBLEMS: dict[str, tuple[Callable[[Sequence[float]], float], int, float]] = {
    "branin": (branin, 2, 0.6),
    "hartmann6": (hartmann6, 6, -2.8),
}


def robustness(name: str, u: Sequence[float]) -> float:
    function, _, threshold = PROBLEMS[name]
    return function(u) - threshold
