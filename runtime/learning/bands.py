"""One cluster's local error model: its domain D_j and its band low_j(x) <= e <= up_j(x).

The domain is the smallest of its kind holding the cluster's states: the paper's axis-aligned box,
a box in the cluster's principal axes (`oblique`: a diagonal strip of states gets a thin diagonal
box instead of the square around it), or the points' convex hull (`hull`). Principal axes and
hulls are found in standardised inputs (metres and radians do not mix).

The band is the paper's linear program (solved with cvxpy): linear ends a . x + b, the least total
width over the cluster's points, every point inside, and low <= up at every vertex of D_j so that
the band never crosses inside its domain. Exact reductions keep the LP small whatever the number of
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
from typing import Any

import numpy as np

from cegis.runtime.surrogate.error_model import Box, Cluster, Domain, Linear, Polytope

#: Inputs beyond which a hull is not computed (its faces grow fast): an oblique box instead.
_HULL_MAX_INPUTS = 4

#: Weight of the coefficients' L1 norm (in box-scaled inputs) next to the mean width: it only
#: breaks ties between equally narrow bands (one point, collinear points) towards the flattest.
_FLATNESS = 1e-7


def fit_band(
    X: np.ndarray, e: np.ndarray, margin: float = 0.0, domain: Domain | None = None
) -> tuple[Cluster, float]:
    """The cluster of the points (X [n, k], finite e [n]) over `domain` (default their bounding
    box) and the mean width of its tight band over them (before any margin). Every point lies
    inside the band (exactly, in the arithmetic `OutputModel.contains` uses) and low <= up at
    every vertex of the domain. With `margin` > 0 (box domains only) box and band get
    leave-one-out margins (see the module docstring)."""
    rows, counts = np.unique(np.column_stack([X, e]), axis=0, return_counts=True)
    points, errors, weight = rows[:, :-1], rows[:, -1], counts.astype(float)
    domain = bounding_box(X) if domain is None else domain
    low, up = _tight_band(points, errors, weight, domain)
    width = float(np.average(up(points) - low(points), weights=weight))
    if margin > 0 and len(points) > 1:
        low_margin, up_margin = _band_margins(points, errors, weight, domain, low, up)
        low = Linear(low.coef, low.bias - margin * low_margin)
        up = Linear(up.coef, up.bias + margin * up_margin)
        domain = loo_box(points, margin)
        low, up = _uncrossed(low, up, domain)
    return Cluster(domain, low, up, int(len(X))), width


def widened(cluster: Cluster, by: float) -> Cluster:
    """The cluster with both ends of its band moved out by `by` (the output's SI unit): the
    conformal widening of `learn calibrate conformal`. Its domain is unchanged."""
    low = Linear(cluster.low.coef, cluster.low.bias - by)
    up = Linear(cluster.up.coef, cluster.up.bias + by)
    return Cluster(cluster.domain, low, up, cluster.points)


def flat_band(e: np.ndarray, domain: Domain) -> tuple[Cluster, float]:
    """The constant band [min e, max e] over `domain` and its width: the band of a tree leaf's
    whole cell (`domain cell`), where linear ends fitted to the points would be extrapolated
    far from them."""
    k = len(domain.low)
    low, up = Linear((0.0,) * k, float(e.min())), Linear((0.0,) * k, float(e.max()))
    return Cluster(domain, low, up, int(len(e))), float(up.bias - low.bias)


def fit_domain(X: np.ndarray, kind: str = "box", scale: np.ndarray | None = None) -> Domain:
    """The smallest domain of `kind` (see DOMAINS) holding the rows of X [n, k]; `scale`: the
    inputs' spreads, by which they are standardised to find principal axes and hulls. Every
    row lies in it exactly, in the arithmetic `holds` uses."""
    rows = np.unique(X, axis=0)
    k = X.shape[1]
    if kind == "box" or k == 1 or len(rows) < 2:
        return bounding_box(X)
    scale = np.ones(k) if scale is None else np.asarray(scale, dtype=float)
    z = rows / scale
    centre = z.mean(axis=0)
    if kind == "hull" and k <= _HULL_MAX_INPUTS and len(rows) > k + 1:
        from scipy.spatial import ConvexHull, QhullError

        try:
            hull = ConvexHull(z)
        except (QhullError, ValueError):
            hull = None  # the points are flat (a lower-dimensional set): an oblique box
        if hull is not None:
            normals = hull.equations[:, :-1] / scale
            return _polytope(normals, rows, rows[hull.vertices])
    _, _, axes = np.linalg.svd(z - centre, full_matrices=False)
    u = (z - centre) @ axes.T
    grid = np.array(list(itertools.product(*zip(u.min(axis=0), u.max(axis=0), strict=True))))
    corners = (centre + grid @ axes) * scale
    normals = axes / scale
    return _polytope(np.vstack([normals, -normals]), rows, corners)


def _polytope(normals: np.ndarray, rows: np.ndarray, corners: np.ndarray) -> Polytope:
    """{x : normals x <= b}, b the rows' largest value on each normal (computed as
    `Polytope.holds` computes it, so each row is inside), widened by a few units in the last
    place so that a backend that sums in another order finds it inside too."""
    b = (rows[:, None, :] * normals).sum(-1).max(axis=0)
    b = b + 8 * np.spacing(np.abs(b) + np.abs(normals).sum(-1) * np.abs(rows).max())
    return Polytope(
        tuple(tuple(float(v) for v in row) for row in normals),
        tuple(float(v) for v in b),
        tuple(tuple(float(v) for v in c) for c in corners),
    )


def within(domain: Domain, limit: Box | None) -> Domain:
    """`domain` cut to `limit` (the states of all the output's data, with their margins): a
    domain never reaches past the states seen. A polytope keeps its corners (their hull still
    holds it), so its band stays uncrossed."""
    if limit is None:
        return domain
    if isinstance(domain, Box):
        low = tuple(max(a, b) for a, b in zip(domain.low, limit.low, strict=True))
        high = tuple(min(a, b) for a, b in zip(domain.high, limit.high, strict=True))
        return Box(low, high)
    eye = np.eye(len(limit.low))
    faces = tuple(tuple(float(v) for v in row) for row in np.vstack([eye, -eye]))
    bounds = (*limit.high, *(-v for v in limit.low))
    return Polytope((*domain.A, *faces), (*domain.b, *bounds), domain.corners)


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
    points: np.ndarray, errors: np.ndarray, weight: np.ndarray, domain: Domain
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
        corners = None
        if isinstance(domain, Polytope):
            corners = (domain.vertices()[:, varying] - centre[varying]) / half[varying]
        a_low, b_low, a_up, b_up = _band_lp(z, errors, weight, corners)
        coef_low[varying] = a_low / half[varying]
        coef_up[varying] = a_up / half[varying]
        bias_low = float(b_low - np.dot(a_low, centre[varying] / half[varying]))
        bias_up = float(b_up - np.dot(a_up, centre[varying] / half[varying]))
    low = Linear(tuple(float(c) for c in coef_low), bias_low)
    up = Linear(tuple(float(c) for c in coef_up), bias_up)
    low = Linear(low.coef, low.bias - max(0.0, float(np.max(low(points) - errors))))
    up = Linear(up.coef, up.bias + max(0.0, float(np.max(errors - up(points)))))
    return _uncrossed(low, up, domain)


def _uncrossed(low: Linear, up: Linear, domain: Domain) -> tuple[Linear, Linear]:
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
    z: np.ndarray, e: np.ndarray, weight: np.ndarray, corners: np.ndarray | None = None
) -> tuple[np.ndarray, float, np.ndarray, float]:
    """The LP in box-scaled inputs z in [-1, 1]^m: minimise the weighted mean width
    sum_i w_i (up(z_i) - low(z_i)) / sum_i w_i s.t. low(z_i) <= e_i <= up(z_i) at the convex
    hull's vertices and low <= up at every vertex of [-1, 1]^m (or at `corners`, a polytope
    domain's, in the same scaled inputs). Falls back to the constant band [min e, max e]
    (feasible, only wider) if the solver reports no optimum."""
    import cvxpy as cp

    m = z.shape[1]
    support = _hull_vertices(np.column_stack([z, e]))
    zs, es = z[support], e[support]
    if corners is None:
        corners = np.array(list(itertools.product((-1.0, 1.0), repeat=m)))
    problem, (z_par, e_par, v_par, c_par), (a_low, b_low, a_up, b_up) = _lp(
        m, _bucket(len(zs)), _bucket(len(corners))
    )
    z_par.value, e_par.value = _padded(zs, z_par.shape[0]), _padded(es, z_par.shape[0])
    v_par.value, c_par.value = _padded(corners, v_par.shape[0]), weight @ z / weight.sum()
    with contextlib.suppress(cp.error.SolverError):
        problem.solve(solver=_solver(), warm_start=False)
    if problem.status not in ("optimal", "optimal_inaccurate") or a_low.value is None:
        return np.zeros(m), float(e.min()), np.zeros(m), float(e.max())
    return (
        np.asarray(a_low.value, dtype=float),
        float(b_low.value),
        np.asarray(a_up.value, dtype=float),
        float(b_up.value),
    )


@functools.cache
def _lp(m: int, n: int, v: int) -> tuple[Any, tuple[Any, ...], tuple[Any, ...]]:
    """The band LP for m inputs, n support points and v domain vertices, built once as a
    parametrised (DPP) cvxpy problem: a solve then skips cvxpy's compilation, which costs ten
    times the solve itself. Returns the problem, its parameters (points, errors, vertices,
    weighted centre) and its variables (a_low, b_low, a_up, b_up)."""
    import cvxpy as cp

    z, e = cp.Parameter((n, m)), cp.Parameter(n)
    vertices, centre = cp.Parameter((v, m)), cp.Parameter(m)
    a_low, a_up = cp.Variable(m), cp.Variable(m)
    b_low, b_up = cp.Variable(), cp.Variable()
    objective = cp.Minimize(
        centre @ (a_up - a_low) + b_up - b_low + _FLATNESS * (cp.norm1(a_low) + cp.norm1(a_up))
    )
    constraints = [
        z @ a_low + b_low <= e,
        z @ a_up + b_up >= e,
        vertices @ a_low + b_low <= vertices @ a_up + b_up,
    ]
    return cp.Problem(objective, constraints), (z, e, vertices, centre), (a_low, b_low, a_up, b_up)


def _bucket(n: int) -> int:
    """The number of rows an LP of n rows is built for: the next power of two (at least 4), so
    that a few cached problems serve every cluster."""
    return max(4, 1 << (n - 1).bit_length())


def _padded(rows: np.ndarray, n: int) -> np.ndarray:
    """`rows` repeated from the first up to n rows: a repeated constraint changes no LP."""
    return np.concatenate([rows, np.repeat(rows[:1], n - len(rows), axis=0)])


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
