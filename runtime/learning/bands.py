"""One cluster's local error model: its domain box D_j and its band low_j(x) <= e <= up_j(x).

The band is the paper's linear program (solved with cvxpy): linear ends a . x + b, the least total
width over the cluster's points, every point inside, and low <= up at every vertex of D_j so that
the band never crosses inside its box. Exact reductions keep the LP small whatever the number of
points: the total width of linear ends is the width at the points' weighted mean, and a plane lies
below (above) every point iff it lies below (above) every vertex of their convex hull in (x, e).

The smallest box and the tightest band hold the training points and nothing more: a fresh point
from the same distribution lands outside them about as often as a training point lands outside
the model fitted without it (about once in n per box side and band end for n points). With a
`margin` m > 0 both are widened by m times their leave-one-out margins over the distinct points:
each box side by the gap its extreme point leaves to the others, each band end by the most that
a point supporting it lies outside the band fitted without it. Near an edge of a sharp-edged
density a fresh point then lands beyond a widened face with probability about 1 / ((1 + m) n);
m = 0 is the paper's exact model. (Points of one trace are not independent: a fresh trace may
well land outside a model fitted to few traces, which is what the loop's next counterexamples
are for.)
"""

from __future__ import annotations

import contextlib
import functools
import itertools

import numpy as np

from cegis.runtime.surrogate.error_model import Box, Cluster, Linear

#: Weight of the coefficients' L1 norm (in box-scaled inputs) next to the mean width: it only
#: breaks ties between equally narrow bands (one point, collinear points) towards the flattest.
_FLATNESS = 1e-7


def fit_band(X: np.ndarray, e: np.ndarray, margin: float = 0.0) -> tuple[Cluster, float]:
    """The cluster of the points (X [n, k], finite e [n]) and the mean width of its tight band
    over them (before any margin). Every point lies inside the band (exactly, in the arithmetic
    `OutputModel.contains` uses) and low <= up at every vertex of the domain. With `margin` > 0
    box and band get leave-one-out margins (see the module docstring)."""
    rows, counts = np.unique(np.column_stack([X, e]), axis=0, return_counts=True)
    points, errors, weight = rows[:, :-1], rows[:, -1], counts.astype(float)
    domain = bounding_box(X)
    low, up = _tight_band(points, errors, weight, domain)
    width = float(np.average(up(points) - low(points), weights=weight))
    if margin > 0 and len(points) > 1:
        low_margin, up_margin = _band_margins(points, errors, weight, domain, low, up)
        low = Linear(low.coef, low.bias - margin * low_margin)
        up = Linear(up.coef, up.bias + margin * up_margin)
        domain = loo_box(points, margin)
        low, up = _uncrossed(low, up, domain)
    return Cluster(domain, low, up, int(len(X))), width


def bounding_box(X: np.ndarray) -> Box:
    """The smallest box holding the rows of X."""
    return Box(tuple(float(v) for v in X.min(axis=0)), tuple(float(v) for v in X.max(axis=0)))


def loo_box(X: np.ndarray, margin: float = 1.0) -> Box:
    """The bounding box of the rows of X with each side moved out by `margin` times the gap
    between the extreme distinct point and the extreme of the others (0 when several distinct
    points share the extreme)."""
    rows = np.unique(X, axis=0)
    low, high = rows.min(axis=0).copy(), rows.max(axis=0).copy()
    for i in range(rows.shape[1]):
        for side, extreme in ((low, np.min), (high, np.max)):
            at = rows[:, i] == side[i]
            if at.sum() == 1 and not at.all():
                side[i] += margin * (side[i] - extreme(rows[~at, i]))
    return Box(tuple(float(v) for v in low), tuple(float(v) for v in high))


def _tight_band(
    points: np.ndarray, errors: np.ndarray, weight: np.ndarray, domain: Box
) -> tuple[Linear, Linear]:
    """The LP band over distinct points, widened by the solver's residual violations so that
    every point is inside, and uncrossed on `domain`."""
    low_edge, high_edge = np.asarray(domain.low), np.asarray(domain.high)
    centre, half = (low_edge + high_edge) / 2, (high_edge - low_edge) / 2
    varying = np.flatnonzero(half > 1e-12 * np.maximum(1.0, np.abs(centre)))
    k = points.shape[1]
    coef_low, coef_up = np.zeros(k), np.zeros(k)
    if len(varying) == 0 or len(errors) == 1:
        bias_low, bias_up = float(errors.min()), float(errors.max())
    else:
        z = (points[:, varying] - centre[varying]) / half[varying]
        a_low, b_low, a_up, b_up = _band_lp(z, errors, weight)
        coef_low[varying] = a_low / half[varying]
        coef_up[varying] = a_up / half[varying]
        bias_low = float(b_low - np.dot(a_low, centre[varying] / half[varying]))
        bias_up = float(b_up - np.dot(a_up, centre[varying] / half[varying]))
    low = Linear(tuple(float(c) for c in coef_low), bias_low)
    up = Linear(tuple(float(c) for c in coef_up), bias_up)
    low = Linear(low.coef, low.bias - max(0.0, float(np.max(low(points) - errors))))
    up = Linear(up.coef, up.bias + max(0.0, float(np.max(errors - up(points)))))
    return _uncrossed(low, up, domain)


def _uncrossed(low: Linear, up: Linear, domain: Box) -> tuple[Linear, Linear]:
    """Both ends moved apart by the most they cross at a vertex of `domain` (none when the LP's
    constraint holds, as it does up to the solver's tolerance or after the box was widened),
    and by one more unit in the last place until they no longer cross: a crossing smaller than
    the biases' rounding step would otherwise survive the move."""
    corners = domain.vertices()
    while (crossing := float(np.max(low(corners) - up(corners)))) > 0:
        low = Linear(low.coef, float(np.nextafter(low.bias - crossing, -np.inf)))
        up = Linear(up.coef, float(np.nextafter(up.bias + crossing, np.inf)))
    return low, up


def _band_margins(
    points: np.ndarray,
    errors: np.ndarray,
    weight: np.ndarray,
    domain: Box,
    low: Linear,
    up: Linear,
) -> tuple[float, float]:
    """How far each end must move out so that every distinct point supporting it would lie
    inside the band fitted without that point. Only a vertex of the points' convex hull in
    (x, e) can lie outside a band fitted to the others."""
    slack = 1e-7 * (1 + np.abs(errors))
    support = (low(points) - errors >= -slack) | (errors - up(points) >= -slack)
    vertex = np.zeros(len(points), dtype=bool)
    vertex[_hull_vertices(np.column_stack([points, errors]))] = True
    low_margin = up_margin = 0.0
    for i in np.flatnonzero(support & vertex):
        rest = np.arange(len(points)) != i
        rest_low, rest_up = _tight_band(points[rest], errors[rest], weight[rest], domain)
        low_margin = max(low_margin, float(rest_low(points[i : i + 1])[0] - errors[i]))
        up_margin = max(up_margin, float(errors[i] - rest_up(points[i : i + 1])[0]))
    return low_margin, up_margin


def _band_lp(
    z: np.ndarray, e: np.ndarray, weight: np.ndarray
) -> tuple[np.ndarray, float, np.ndarray, float]:
    """The LP in box-scaled inputs z in [-1, 1]^m: minimise the weighted mean width
    sum_i w_i (up(z_i) - low(z_i)) / sum_i w_i s.t. low(z_i) <= e_i <= up(z_i) at the convex
    hull's vertices and low <= up at every vertex of [-1, 1]^m. Falls back to the constant band
    [min e, max e] (feasible, only wider) if the solver reports no optimum."""
    import cvxpy as cp

    m = z.shape[1]
    support = _hull_vertices(np.column_stack([z, e]))
    zs, es = z[support], e[support]
    a_low, a_up = cp.Variable(m), cp.Variable(m)
    b_low, b_up = cp.Variable(), cp.Variable()
    centre = weight @ z / weight.sum()
    vertices = np.array(list(itertools.product((-1.0, 1.0), repeat=m)))
    objective = cp.Minimize(
        centre @ (a_up - a_low) + b_up - b_low + _FLATNESS * (cp.norm1(a_low) + cp.norm1(a_up))
    )
    constraints = [
        zs @ a_low + b_low <= es,
        zs @ a_up + b_up >= es,
        vertices @ a_low + b_low <= vertices @ a_up + b_up,
    ]
    problem = cp.Problem(objective, constraints)
    with contextlib.suppress(cp.error.SolverError):
        problem.solve(solver=_solver())
    if problem.status not in ("optimal", "optimal_inaccurate") or a_low.value is None:
        return np.zeros(m), float(e.min()), np.zeros(m), float(e.max())
    return (
        np.asarray(a_low.value, dtype=float),
        float(b_low.value),
        np.asarray(a_up.value, dtype=float),
        float(b_up.value),
    )


@functools.cache
def _solver() -> str | None:
    """HiGHS (a simplex LP solver) when cvxpy has it, else cvxpy's default."""
    import cvxpy as cp

    return "HIGHS" if "HIGHS" in cp.installed_solvers() else None


def _hull_vertices(rows: np.ndarray) -> np.ndarray:
    """Indices of the vertices of the rows' convex hull, found in the rows' affine span (points
    on a line give its two ends); every index when the span's dimension is too high for qhull to
    pay or qhull fails."""
    from scipy.spatial import ConvexHull, QhullError

    centred = rows - rows.mean(axis=0)
    _, singular, basis = np.linalg.svd(centred, full_matrices=False)
    rank = int(np.sum(singular > 1e-9 * max(1.0, float(singular[0])))) if len(singular) else 0
    if rank == 0:
        return np.array([0])
    coords = centred @ basis[:rank].T
    if rank == 1:
        return np.unique([np.argmin(coords[:, 0]), np.argmax(coords[:, 0])])
    if rank > 6 or len(rows) <= rank + 1:
        return np.arange(len(rows))
    try:
        return ConvexHull(coords).vertices
    except (QhullError, ValueError):
        return np.arange(len(rows))
