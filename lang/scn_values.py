"""Values a run would refuse, found by lint: a property or option value checked against its
declared Quantity (cegis.runtime.registry) over the parameter space.

A value may read parameters (`with speed v0`), so it is evaluated over a grid of the
parameters it reads: every option, and points spread over each range with both ends included
(so an expression that is monotonic in each parameter is checked at its extremes exactly).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping

import numpy as np

from cegis.runtime import expr as rx
from cegis.runtime import scenario as sc
from cegis.runtime.plugin import Quantity

GRID_POINTS = 4096  # at most this many parameter combinations per checked value
MOST_PER_RANGE = 9


def parameter_grid(params: Mapping[str, sc.Param]) -> list[dict[str, sc.Value]]:
    """Combinations (SI) of `params` that span their supports."""
    options = [p for p in params.values() if p.categorical]
    ranges = [p for p in params.values() if not p.categorical]
    choices = math.prod(len(p.distribution.values) for p in options)  # type: ignore[union-attr]
    per_range = MOST_PER_RANGE
    if ranges:
        per_range = int((GRID_POINTS / max(choices, 1)) ** (1 / len(ranges)))
        per_range = min(MOST_PER_RANGE, max(2, per_range))
    axes = []
    for p in params.values():
        d = p.distribution
        if isinstance(d, sc.Options):
            axes.append(d.values)
        else:
            axes.append(tuple(np.linspace(d.low, d.high, per_range)))  # type: ignore[union-attr]
    return [dict(zip(params, point, strict=True)) for point in itertools.product(*axes)]


def first_refusal(
    quantity: Quantity,
    value: rx.Expr,
    params: Mapping[str, sc.Param],
    limits: Mapping[str, rx.Expr] | None = None,
) -> str | None:
    """Why a run would refuse `value` for `quantity` at some parameter combination ("must lie in
    [1, 8], not 0 when n = 0"), or None. `limits` are the expressions of the properties that
    the quantity's `below` names. Names other than parameters are not checked (they are
    unknown names, reported elsewhere)."""
    limits = dict(limits or {})
    names = rx.free_names(value).union(*(rx.free_names(e) for e in limits.values()))
    names -= set(rx.CONSTANTS)
    if not names <= set(params):
        return None
    used = {n: params[n] for n in params if n in names}
    grid = parameter_grid(used)
    values = _evaluate(value, grid)
    bounds = {k: _evaluate(e, grid) for k, e in limits.items()}
    for i, point in enumerate(grid):
        at = {k: v[i] for k, v in bounds.items() if not isinstance(v[i], str)}
        why = quantity.problem(values[i], at)
        if why is not None:
            where = ", ".join(f"{n} = {used[n].show(point[n])}" for n in used)
            return f"{why} when {where}" if where else why
    return None


def _evaluate(value: rx.Expr, grid: list[dict[str, sc.Value]]) -> list[sc.Value]:
    """`value` at every point of the grid: vectorised over the numbers, one point at a time
    when a parameter takes names."""
    if not grid:
        return []
    numeric = all(not isinstance(v, str) for point in grid for v in point.values())
    with np.errstate(all="ignore"):
        if numeric:
            env = {n: np.array([float(p[n]) for p in grid]) for n in grid[0]}
            out = np.broadcast_to(np.asarray(rx.evaluate(value, env), dtype=float), len(grid))
            return [float(x) for x in out]
        return [_point(value, point) for point in grid]


def _point(value: rx.Expr, point: Mapping[str, sc.Value]) -> sc.Value:
    try:
        out = rx.evaluate(value, point)
    except (TypeError, ValueError):  # arithmetic on a name: the name is what is refused
        return next(v for v in point.values() if isinstance(v, str))
    return out if isinstance(out, str) else float(out)
