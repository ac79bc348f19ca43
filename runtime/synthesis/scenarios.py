"""Batches of the adversary's choices (docs/synthesis.md, "The adversary"), and how to draw them.

One scenario is
- `start` [q] in [0, 1]: the continuous parameters of X_M^0 (0 is a parameter's low end),
  `options` [c]: the index of each categorical one;
- per output with an error model, `position` [T, J] in [0, 1] (where in each cluster's band:
  0 its low end, 1 its up end), `priority` [T, J] (of the clusters whose domain holds x, the one
  with the highest priority gives the error) and `miss` [T, M] (whether each miss region, where it
  holds x, reports +inf); T is the number of samples under the `step` adversary and 1 under
  `episode` (one choice for the whole trace: the error is a function of the state);
- `push` [T - 1, n] in [0, 1]: the disturbance position in each declared box (None: nominal).
`origin` says how each scenario was made (structured pattern, random, gradient).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cegis.runtime.synthesis.problem import Problem

#: Structured start points at most (corners of X_M^0 beyond this are sampled).
MAX_CORNERS = 32


@dataclass
class Scenarios:
    start: np.ndarray  # [N, q]
    options: np.ndarray  # [N, c] int
    position: dict[str, np.ndarray]  # output -> [N, T, J]
    priority: dict[str, np.ndarray]  # output -> [N, T, J]
    miss: dict[str, np.ndarray]  # output -> [N, T, M] bool
    push: np.ndarray | None  # [N, S, n] or None
    origin: list[str]

    def __len__(self) -> int:
        return len(self.origin)

    def take(self, index: Sequence[int] | np.ndarray) -> Scenarios:
        """The scenarios at `index` (repeats allowed), in that order."""
        i = np.asarray(index, dtype=int)
        return Scenarios(
            self.start[i],
            self.options[i],
            {k: v[i] for k, v in self.position.items()},
            {k: v[i] for k, v in self.priority.items()},
            {k: v[i] for k, v in self.miss.items()},
            None if self.push is None else self.push[i],
            [self.origin[j] for j in i],
        )

    @staticmethod
    def concat(parts: Sequence[Scenarios]) -> Scenarios:
        first = parts[0]
        return Scenarios(
            np.concatenate([p.start for p in parts]),
            np.concatenate([p.options for p in parts]),
            {k: np.concatenate([p.position[k] for p in parts]) for k in first.position},
            {k: np.concatenate([p.priority[k] for p in parts]) for k in first.priority},
            {k: np.concatenate([p.miss[k] for p in parts]) for k in first.miss},
            None if first.push is None else np.concatenate([p.push for p in parts]),
            [o for p in parts for o in p.origin],
        )


def _empty(problem: Problem, n: int, origin: str) -> Scenarios:
    """`n` scenarios at the centre of X_M^0, every band at its middle, the first cluster
    preferred, no miss, no push."""
    t = problem.choice_steps
    position, priority, miss = {}, {}, {}
    for name, model in problem.models.items():
        j, m = len(model.clusters), len(model.miss_regions)
        position[name] = np.full((n, t, j), 0.5)
        priority[name] = np.broadcast_to(-np.arange(j, dtype=float), (n, t, j)).copy()
        miss[name] = np.zeros((n, t, m), dtype=bool)
    push = None
    if problem.disturbance:
        push = np.full((n, problem.samples - 1, len(problem.disturbance)), 0.5)
    return Scenarios(
        np.full((n, len(problem.continuous)), 0.5),
        np.zeros((n, len(problem.categorical)), dtype=int),
        position,
        priority,
        miss,
        push,
        [origin] * n,
    )


def _patterns(problem: Problem) -> list[tuple[str, float | np.ndarray, bool | np.ndarray, bool]]:
    """(name, band position [T] or scalar, miss [T] or scalar, last cluster first) of the
    structured perception attacks: interval ends, all-low, all-high, alternating, inf."""
    t = problem.choice_steps
    if not problem.models:
        return [("exact", 0.5, False, False)]
    ends: list[tuple[str, float | np.ndarray]] = [("low", 0.0), ("high", 1.0)]
    if t > 1:
        alternate = np.arange(t) % 2.0
        half = (np.arange(t) >= t // 2).astype(float)
        ends += [
            ("alternating", alternate),
            ("alternating'", 1 - alternate),
            ("low-then-high", half),
            ("high-then-low", 1 - half),
        ]
    misses: list[tuple[str, bool]] = [("", False)]
    if any(m.miss_regions for m in problem.models.values()):
        misses.append((", inf", True))
    orders = [("", False)]
    if any(len(m.clusters) > 1 for m in problem.models.values()):
        orders.append((", last cluster first", True))
    return [
        (f"{end}{miss_name}{order_name}", position, miss, reverse)
        for (end, position), (miss_name, miss), (order_name, reverse) in itertools.product(
            ends, misses, orders
        )
    ]


def structured(problem: Problem, rng: np.random.Generator) -> Scenarios:
    """Corners (and the centre) of X_M^0 crossed with the structured perception patterns and,
    for `disturbance worst`, constant pushes at the ends of the declared boxes."""
    q = len(problem.continuous)
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=q))).reshape(-1, q)
    if len(corners) > MAX_CORNERS:
        corners = corners[rng.choice(len(corners), MAX_CORNERS, replace=False)]
    starts = np.vstack([corners, np.full((1, q), 0.5)])
    options = _option_grid(problem)
    pushes: list[tuple[str, np.ndarray | None]] = [("", None)]
    if problem.settings.disturbance == "worst":
        names = list(problem.disturbance)
        pushes = [
            (
                ", pushes "
                + ", ".join(
                    f"{s}' {'high' if e else 'low'}" for s, e in zip(names, ends, strict=True)
                ),
                np.array(ends, dtype=float),
            )
            for ends in itertools.product((0, 1), repeat=len(names))
        ]
    parts = []
    for (name, position, miss, reverse), (push_name, push) in itertools.product(
        _patterns(problem), pushes
    ):
        for option in options:
            part = _empty(problem, len(starts), f"structured: {name}{push_name}")
            part.start[:] = starts
            part.options[:] = option
            for output in problem.models:
                part.position[output][:] = np.reshape(position, (1, -1, 1))
                part.miss[output][:] = np.reshape(miss, (1, -1, 1))
                if reverse:
                    part.priority[output] = -part.priority[output]
            if push is not None and part.push is not None:
                part.push[:] = push
            elif part.push is not None and problem.settings.disturbance == "random":
                part.push[:] = rng.uniform(size=part.push.shape)
            parts.append(part)
    return Scenarios.concat(parts)


def random(problem: Problem, n: int, rng: np.random.Generator, origin: str = "random") -> Scenarios:
    """`n` random scenarios: starts uniform in X_M^0; band positions at a random end for half of
    them and uniform in the band for the rest; random cluster priorities and misses (under
    `step`, a third of the scenarios keep their first choice for the whole trace, as `episode`
    would); pushes uniform (at random ends for half of them under `worst`)."""
    out = _empty(problem, n, origin)
    out.start = rng.uniform(size=out.start.shape)
    sizes = [len(p.distribution.values) for p in problem.categorical]  # type: ignore[union-attr]
    out.options = np.stack([rng.integers(0, k, n) for k in sizes], -1) if sizes else out.options
    ends = rng.uniform(size=n) < 0.5
    steady = rng.uniform(size=n) < 1 / 3  # under `step`, a third hold one choice throughout
    for name in problem.models:
        shape = out.position[name].shape
        position = rng.uniform(size=shape)
        position[ends] = np.round(position[ends])
        priority = rng.uniform(size=shape)
        miss = rng.uniform(size=out.miss[name].shape) < 0.5
        for table in (position, priority, miss):
            table[steady] = table[steady][:, :1]
        out.position[name], out.priority[name], out.miss[name] = position, priority, miss
    if out.push is not None:
        push = rng.uniform(size=out.push.shape)
        if problem.settings.disturbance == "worst":
            push[ends] = np.round(push[ends])
        out.push = push
    return out


def _option_grid(problem: Problem) -> list[np.ndarray]:
    sizes = [len(p.distribution.values) for p in problem.categorical]  # type: ignore[union-attr]
    combos = list(itertools.product(*(range(k) for k in sizes)))
    return [np.array(c, dtype=int) for c in combos[:MAX_CORNERS]]
