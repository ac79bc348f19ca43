"""Ask/tell over any registered sampler: `cegis.sampler(name, space, seed=0)`.

The object drives the very search a campaign runs (cegis.runtime.falsify.search.PerSpecSearch,
seeded the same way), so asking in batches of `--batch` and telling the robustness back gives
the points `cegis falsify` and `cegis.falsify` give for the same seed. Points are in the
space's declared units: `ask(n)` an (n, d) array in parameter order (an object array when some
option is a name), `ask_dicts(n)` one mapping per point.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from cegis.api.space import Space, param_space, read, shown
from cegis.diagnostics import CegisError
from cegis.runtime.falsify.search import PerSpecSearch
from cegis.runtime.scenario import ParamSpace, Value

#: The name of the one spec of an objective that returns a single robustness.
OBJECTIVE = "objective"


class AskTell:
    """A seeded search over `space` you feed yourself: `ask`, evaluate, `tell`, repeat.

    Learned state, estimator style: `points_` (every told point, (m, d), declared units),
    `values_` (their robustness: the least over the specs; NaN for a failed evaluation),
    `best_` (the told point of least robustness, as a mapping) and `best_value_`.
    """

    def __init__(
        self,
        name: str,
        space: Space,
        seed: int = 0,
        specs: Sequence[str] = (OBJECTIVE,),
        **params: Any,
    ) -> None:
        self.name = name
        self.space: ParamSpace = param_space(space)
        self.specs = tuple(specs)
        self.seed = seed
        self.search = PerSpecSearch(name, self.space, self.specs, seed, params)
        self._asked: dict[tuple[Value, ...], dict[str, Value]] = {}
        self._points: list[list[Value]] = []
        self._values: list[float] = []

    @property
    def names(self) -> tuple[str, ...]:
        """The parameter names, in the order of an array's columns."""
        return self.space.names

    def ask_dicts(self, n: int) -> list[dict[str, Value]]:
        """`n` new points, one mapping of parameter values (declared units) each."""
        if n < 1:
            raise CegisError(f"ask needs a number of points of at least 1, not {n}")
        proposals = self.search.propose(n)
        points = [shown(self.space, a) for a in proposals]
        for point, proposal in zip(points, proposals, strict=True):
            self._asked[tuple(point[k] for k in self.names)] = proposal
        return points

    def ask(self, n: int) -> np.ndarray:
        """`n` new points as an (n, d) array in the space's units and parameter order."""
        return self._array([[p[k] for k in self.names] for p in self.ask_dicts(n)])

    def tell(
        self,
        points: np.ndarray | Sequence[Mapping[str, Value]] | Sequence[Sequence[Value]],
        robustness: Sequence[float | None | Mapping[str, float]] | np.ndarray,
    ) -> AskTell:
        """Feed back the robustness of `points` (rows or mappings, declared units; they need
        not be points asked). A robustness is a number (one spec), a mapping by spec, or
        None/NaN for an evaluation that failed; with several specs an (n, k) array works too."""
        rows = list(points) if not isinstance(points, np.ndarray) else list(np.atleast_2d(points))
        values = list(robustness)
        if len(rows) != len(values):
            raise CegisError(
                f"tell needs one robustness per point: {len(rows)} points, {len(values)} values"
            )
        assignments = [self._assignment(row) for row in rows]
        judged = [self._by_spec(v) for v in values]
        self.search.observe(assignments, judged)
        for a, r in zip(assignments, judged, strict=True):
            self._points.append([shown(self.space, a)[k] for k in self.names])
            self._values.append(math.nan if r is None else min(r.values()))
        return self

    @property
    def points_(self) -> np.ndarray:
        return self._array(self._points).reshape(len(self._points), len(self.names))

    @property
    def values_(self) -> np.ndarray:
        return np.array(self._values, dtype=float)

    @property
    def best_(self) -> dict[str, Value] | None:
        index = self._best()
        return None if index is None else dict(zip(self.names, self._points[index], strict=True))

    @property
    def best_value_(self) -> float:
        index = self._best()
        return math.nan if index is None else self._values[index]

    def _best(self) -> int | None:
        valid = [i for i, v in enumerate(self._values) if not math.isnan(v)]
        return min(valid, key=lambda i: self._values[i]) if valid else None

    def _array(self, rows: list[list[Value]]) -> np.ndarray:
        numeric = all(not isinstance(v, str) for row in rows for v in row)
        return np.array(rows, dtype=float if numeric else object)

    def _assignment(self, row: Any) -> dict[str, Value]:
        """The SI assignment of a told point: exactly the one proposed when it was asked (no
        unit round trip), else read from the declared units."""
        values = [row.get(k) for k in self.names] if isinstance(row, Mapping) else list(row)
        if len(values) == len(self.names) and (
            not isinstance(row, Mapping) or len(row) == len(self.names)
        ):
            try:
                proposal = self._asked.get(tuple(values))
            except TypeError:  # an unhashable value: not one we proposed
                proposal = None
            if proposal is not None:
                return proposal
        return read(self.space, row if isinstance(row, Mapping) else values)

    def _by_spec(self, value: Any) -> dict[str, float] | None:
        if isinstance(value, Mapping):
            missing = [s for s in self.specs if s not in value]
            if missing:
                raise CegisError(f"tell: no robustness for {', '.join(missing)}")
            scores = {s: float(value[s]) for s in self.specs}
        elif value is None:
            return None
        else:
            array = np.atleast_1d(np.asarray(value, dtype=float))
            if len(array) != len(self.specs):
                raise CegisError(
                    f"tell: {len(array)} robustness values for {len(self.specs)} specs "
                    f"({', '.join(self.specs)})"
                )
            scores = dict(zip(self.specs, map(float, array), strict=True))
        return None if any(math.isnan(v) for v in scores.values()) else scores


def sampler(
    name: str, space: Space, seed: int = 0, specs: Sequence[str] = (OBJECTIVE,), **params: Any
) -> AskTell:
    """An ask/tell search by the registered sampler `name` (random, halton, sobol, corners,
    cross-entropy, annealing, bayesian, or one of yours) over `space`, seeded by `seed`;
    `specs` names the specs a told robustness mapping holds; `params` go to the sampler
    (`initial=10` for bayesian, ...)."""
    return AskTell(name, space, seed, specs, **params)
