"""How much of a run's perception lies inside the learned h_M (the paper's Eq. 3 on any data).

On the training traces every point is inside by construction; on traces not used for fitting the
fraction inside says whether more data would change the model. `held_out` measures it without a
fresh campaign: k-fold cross-validation over whole traces (the points of one trace are not
independent, so a trace is held out whole). `held_out_score` scores the same folds by the
interval score, which weighs how much a model allows against how far it misses, and
`held_out_widening` turns their distances into the conformal widening of `learn calibrate`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.learning.data import modelled, point_sets
from cegis.runtime.scenario import Scenario
from cegis.runtime.surrogate.error_model import ErrorModel, OutputModel
from cegis.runtime.trace import Trace


def check_matches(model: ErrorModel, scenario: Scenario) -> None:
    """A CegisError unless the model has exactly the scenario's `E(...)` outputs and inputs."""
    wanted = {r.output: tuple(r.error_inputs or ()) for r in modelled(scenario)}
    have = {name: m.inputs for name, m in model.outputs.items()}
    if wanted != have:
        shown = lambda table: ", ".join(  # noqa: E731
            f"{o}({', '.join(i)})" for o, i in table.items()
        )
        raise CegisError(
            f"the error model is for {shown(have) or 'no output'}, but scenario "
            f"{scenario.name} learns {shown(wanted) or 'no output'}"
        )


def coverage(
    model: ErrorModel,
    scenario: Scenario,
    traces: Sequence[Trace],
    region: str = "safe",
    labels: Sequence[str] | None = None,
) -> dict[str, tuple[int, int]]:
    """output -> (points inside h_M, points) over `traces` in `region` (see `data.points`)."""
    check_matches(model, scenario)
    sets = point_sets(scenario, traces, region, labels)
    return {
        name: (int(model.outputs[name].contains(s.X, s.e).sum()), len(s))
        for name, s in sets.items()
    }


def held_out(
    fit: Callable[[Sequence[Trace]], ErrorModel],
    scenario: Scenario,
    traces: Sequence[Trace],
    folds: int = 5,
    region: str = "safe",
    seed: int = 0,
) -> dict[str, tuple[int, int]]:
    """output -> (held-out points inside h_M, held-out points): the traces split at random
    (from `seed`) into `folds` groups, each group's points checked against the model `fit`
    learns from the other groups. Fewer than 2 traces: (0, 0)."""
    found = _cross_validated(fit, scenario, traces, folds, region, seed, _inside)
    return {name: (int(rows.sum()), len(rows)) for name, rows in found.items()}


def held_out_score(
    fit: Callable[[Sequence[Trace]], ErrorModel],
    scenario: Scenario,
    traces: Sequence[Trace],
    coverage: float,
    folds: int = 5,
    region: str = "safe",
    seed: int = 0,
) -> dict[str, tuple[float, int, int]]:
    """output -> (mean interval score, held-out points inside h_M, held-out points) over the
    finite errors of the folds of `held_out` (same split for the same `seed`). The score of a
    held-out error e at x is the length of E(x) plus 2 / (1 - coverage) times the distance from
    e to E(x) (Gneiting and Raftery's interval score at level `coverage`): a model that allows
    less is better, unless it misses; missing by a metre costs 2 / (1 - coverage) metres of
    width. No held-out point: nan."""
    penalty = 2 / (1 - coverage)
    found = _cross_validated(
        fit, scenario, traces, folds, region, seed, lambda m, X, e: _score(m, X, e, penalty)
    )
    return {
        name: (
            float(rows[:, 0].mean()) if len(rows) else math.nan,
            int(rows[:, 1].sum()),
            len(rows),
        )
        for name, rows in found.items()
    }


def held_out_widening(
    fit: Callable[[Sequence[Trace]], ErrorModel],
    scenario: Scenario,
    traces: Sequence[Trace],
    coverage: float,
    folds: int = 5,
    region: str = "safe",
    seed: int = 0,
) -> dict[str, tuple[int, int, float | None]]:
    """output -> (held-out points inside h_M, held-out points, widening) over the folds of
    `held_out` (same split for the same `seed`). The widening is the conformal quantile at level
    `coverage` of the distances from the held-out finite errors to E(x): bands moved out by it
    on both sides hold that share of them (cross-validated, so about that share of a fresh
    campaign's). It is 0 when that share already lies inside, and None when the traces are too
    few for any quantile at the level (`conformal_rank` of the number of traces): the held-out
    traces are the exchangeable units, their points are not independent."""
    found = _cross_validated(fit, scenario, traces, folds, region, seed, _inside_and_distance)
    enough = conformal_rank(len(traces), coverage) is not None
    table: dict[str, tuple[int, int, float | None]] = {}
    for name, rows in found.items():
        distances = np.sort(rows[np.isfinite(rows[:, 1]), 1])
        rank = conformal_rank(len(distances), coverage)
        widening = float(distances[rank - 1]) if enough and rank is not None else None
        table[name] = (int(rows[:, 0].sum()), len(rows), widening)
    return table


def conformal_rank(n: int, level: float) -> int | None:
    """The rank ceil((n + 1) * level) of the split-conformal quantile of n scores at `level`,
    or None when it exceeds n (fewer than level / (1 - level) scores: no finite quantile)."""
    rank = math.ceil((n + 1) * level - 1e-9)
    return rank if 1 <= rank <= n else None


def interval_score(model: OutputModel, X: np.ndarray, e: np.ndarray, penalty: float) -> np.ndarray:
    """Per point (X [n, k], finite e [n]): the length of the union E(x) plus `penalty` times
    the distance from e to it (0 inside)."""
    low, up = _active_intervals(model, X)
    order = np.argsort(low, axis=-1)
    low, up = np.take_along_axis(low, order, -1), np.take_along_axis(up, order, -1)
    reach = np.maximum.accumulate(up, axis=-1)
    before = np.concatenate([np.full((len(X), 1), -np.inf), reach[:, :-1]], axis=-1)
    pieces = np.where(np.isfinite(low), np.maximum(up - np.maximum(low, before), 0.0), 0.0)
    return pieces.sum(-1) + penalty * _gap(low, up, e)


def distance(model: OutputModel, X: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Per point (X [n, k], finite e [n]): the distance from e to the union E(x) (0 inside)."""
    return _gap(*_active_intervals(model, X), e)


def _active_intervals(model: OutputModel, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """E(x)'s intervals [n, J + 1], the inactive ones as empty [inf, -inf]."""
    found = model.intervals(X)
    active = np.asarray(found.active)
    return np.where(active, found.low, np.inf), np.where(active, found.up, -np.inf)


def _gap(low: np.ndarray, up: np.ndarray, e: np.ndarray) -> np.ndarray:
    return np.maximum(np.maximum(low - e[:, None], e[:, None] - up), 0.0).min(-1)


def _inside(model: OutputModel, X: np.ndarray, e: np.ndarray) -> np.ndarray:
    """[n, 1]: whether each point lies in h_M."""
    return model.contains(X, e)[:, None]


def _inside_and_distance(model: OutputModel, X: np.ndarray, e: np.ndarray) -> np.ndarray:
    """[n, 2]: whether each point lies in h_M, and its finite error's distance to E(x) (nan for
    a missed detection)."""
    finite = np.isfinite(e)
    gap = np.full(len(e), np.nan)
    gap[finite] = distance(model, X[finite], e[finite])
    return np.column_stack([model.contains(X, e), gap])


def _score(model: OutputModel, X: np.ndarray, e: np.ndarray, penalty: float) -> np.ndarray:
    """[n, 2] over the finite errors: the interval score and whether the point lies in h_M."""
    finite = np.isfinite(e)
    X, e = X[finite], e[finite]
    return np.column_stack([interval_score(model, X, e, penalty), model.contains(X, e)])


def _cross_validated(
    fit: Callable[[Sequence[Trace]], ErrorModel],
    scenario: Scenario,
    traces: Sequence[Trace],
    folds: int,
    region: str,
    seed: int,
    measure: Callable[[OutputModel, np.ndarray, np.ndarray], np.ndarray],
) -> dict[str, np.ndarray]:
    """output -> the rows `measure` gives for every fold's held-out points (see `held_out`)."""
    folds = min(folds, len(traces))
    found: dict[str, list[np.ndarray]] = {r.output: [] for r in modelled(scenario)}
    if folds < 2:
        return {name: np.zeros((0, 2)) for name in found}
    group = np.random.default_rng(seed).permutation(len(traces)) % folds
    for f in range(folds):
        train = [t for t, g in zip(traces, group, strict=True) if g != f]
        test = [t for t, g in zip(traces, group, strict=True) if g == f]
        model = fit(train)
        check_matches(model, scenario)
        for name, points in point_sets(scenario, test, region).items():
            found[name].append(measure(model.outputs[name], points.X, points.e))
    return {name: np.concatenate(rows) for name, rows in found.items()}
