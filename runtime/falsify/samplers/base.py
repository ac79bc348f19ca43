"""The one sampler interface, in the style of scikit-learn estimators.

A sampler takes its parameters in `__init__` (and does nothing else there), proposes assignments
with `propose(n)` and learns from `observe(assignments, robustness)`; learned state carries a
trailing underscore and is created on first use. All randomness flows from `seed` (an int or a
numpy Generator). Active samplers minimise the robustness they observe; a robustness of NaN marks
a sample whose episode failed and must be ignored. Observed assignments need not be the
sampler's own proposals (a per-spec search shares every simulation with every sampler). A
campaign calls propose and observe alternately with fixed batch sizes, so a sampler may assume
nothing about workers or timing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import ClassVar

import numpy as np

from cegis.runtime.cube import CubeEncoding
from cegis.runtime.scenario import ParamSpace, Value

Assignment = dict[str, Value]


class Sampler:
    """Base class: subclasses implement `_propose_points(n)` in the unit cube and, if they are
    adaptive, `_observe_points(points, values)`."""

    #: Whether observations change later proposals (a per-spec search runs one per spec).
    adaptive: ClassVar[bool] = False

    def __init__(self, space: ParamSpace, seed: int | np.random.Generator = 0) -> None:
        self.space = space
        self.seed = seed

    @property
    def encoding_(self) -> CubeEncoding:
        if not hasattr(self, "_encoding"):
            self._encoding = CubeEncoding(self.space)
        return self._encoding

    @property
    def rng_(self) -> np.random.Generator:
        if not hasattr(self, "_rng"):
            self._rng = (
                self.seed
                if isinstance(self.seed, np.random.Generator)
                else np.random.default_rng(self.seed)
            )
        return self._rng

    def propose(self, n: int) -> list[Assignment]:
        """`n` new assignments (SI values by parameter name)."""
        if n <= 0:
            return []
        points = self.encoding_.snap(np.atleast_2d(self._propose_points(n)))
        return self.encoding_.decode_all(points)

    def observe(
        self, assignments: Sequence[Mapping[str, Value]], robustness: Sequence[float]
    ) -> None:
        """Learn from evaluated assignments; NaN robustness marks a failed episode."""
        if len(assignments) != len(robustness):
            raise ValueError("observe needs one robustness per assignment")
        if not assignments:
            return
        points = np.array([self.encoding_.encode(a) for a in assignments])
        values = np.array(robustness, dtype=float)
        self._observe_points(points, values)

    def _propose_points(self, n: int) -> np.ndarray:
        raise NotImplementedError

    def _observe_points(self, points: np.ndarray, values: np.ndarray) -> None:
        """Non-adaptive samplers ignore observations."""
