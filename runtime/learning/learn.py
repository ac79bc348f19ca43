"""Learning the perception error model E from counterexample traces (the paper's Section IV-B).

For each output with an `E(...)` term the points (x, e) of `data.point_sets` are split in two:

- finite errors are clustered (a Gaussian mixture with full covariances, or KMeans) in the
  standardised X_M x Y_i space (metres and radians do not mix); per cluster j the domain D_j is
  the smallest box holding its x and the band low_j(x) <= e <= up_j(x) has linear ends fitted by
  one linear program (`bands.fit_band`). The number of clusters is fixed, or the smallest one up
  to a maximum whose every cluster's (tight) band has a mean width within a declared bound;
- points where nothing was detected (e = +inf) cannot enter an LP: they form miss regions, the
  boxes of single-linkage groups in the standardised X_M (neighbours within `miss_gap`).

Boxes and bands are then widened by `margin` times their leave-one-out margins (0 keeps the
paper's exact model), never past the box of all the output's states (with the same margin).
With `calibrate conformal` (the default) every band of an output is then moved out on both
sides by the conformal quantile of its held-out distances (`coverage.held_out_widening`): 0
when the model holds its own held-out traces, a step of the detector's error when a few traces
do not. Every training point lies in the learned h_M (the paper's Eq. 3), exactly in the
arithmetic `OutputModel.contains` uses.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.inputs import input_digests, scenario_sha256
from cegis.runtime.learning.bands import (
    bounding_box,
    fit_band,
    fit_domain,
    flat_band,
    loo_box,
    widened,
    within,
)
from cegis.runtime.learning.coverage import held_out, held_out_score, held_out_widening
from cegis.runtime.learning.data import PointSet, modelled, point_sets
from cegis.runtime.scenario import LearnSettings, Scenario
from cegis.runtime.settings import check_fields
from cegis.runtime.surrogate.error_model import Box, Cluster, ErrorModel, MissRegion, OutputModel
from cegis.runtime.trace import Trace


@dataclass(frozen=True)
class OutputFit:
    """What the learner found for one output: the number of finite clusters chosen, whether the
    bound was met, each tried number's worst mean band width, every point's label (cluster
    j < J, miss region J + m; order as in the OutputModel) and, with `choose score`, each
    number's (cross-validated interval score, held-out points inside, held-out points)."""

    clusters: int
    bound_met: bool
    tried: Mapping[int, float]
    labels: np.ndarray
    scores: Mapping[int, tuple[float, int, int]] = dataclasses.field(default_factory=dict)

    @property
    def worst_mean_width(self) -> float:
        return self.tried.get(self.clusters, 0.0)

    @property
    def best_scored(self) -> int:
        """The number of clusters with the least score (0: none scored)."""
        return _least_score(self.scores)


class ErrorLearner:
    """Learns an ErrorModel from traces, scikit-learn style: parameters in `__init__` (the
    fields of `LearnSettings`, the `learn` line, declared there once), `fit` sets `model_`,
    `fits_` (output -> OutputFit) and `points_` (output -> PointSet) and returns the model."""

    def __init__(self, **params: Any) -> None:
        unknown = sorted(set(params) - {f.name for f in dataclasses.fields(LearnSettings)})
        if unknown:
            raise CegisError(f"unknown learn setting {unknown[0]!r}")
        self.settings = LearnSettings(**params)

    def get_params(self) -> dict[str, Any]:
        return asdict(self.settings)

    def fit(
        self,
        scenario: Scenario,
        traces: Sequence[Trace],
        runs: Sequence[str | Path] = (),
        labels: Sequence[str] | None = None,
    ) -> ErrorModel:
        """Learn E for every output with an `E(...)` term from `traces` (`runs`: the folders
        they came from, for the provenance; `labels` name the traces in error messages)."""
        check_fields(self.settings, lambda name: f"learn {name}")
        conflict = self.settings.conflict()
        if conflict:
            raise CegisError(conflict)
        self.points_ = point_sets(scenario, traces, self.settings.region, labels)
        scores = self._scores(scenario, traces) if self.settings.choose == "score" else {}
        outputs: dict[str, OutputModel] = {}
        self.fits_: dict[str, OutputFit] = {}
        for output, data in self.points_.items():
            outputs[output], self.fits_[output] = self._fit_output(data, scores.get(output))
        provenance = self._provenance(scenario, traces, runs)
        held = self._held_out(scenario, traces)
        if held:
            provenance["held_out"] = held
        for name, record in held.items():
            if record.get("widening"):
                model = outputs[name]
                clusters = tuple(widened(c, record["widening"]) for c in model.clusters)
                outputs[name] = dataclasses.replace(model, clusters=clusters)
        self.model_ = ErrorModel(outputs, provenance)
        return self.model_

    def _held_out(self, scenario: Scenario, traces: Sequence[Trace]) -> dict[str, dict[str, Any]]:
        """output -> its held-out record with `folds` > 1: the points inside the model learned
        without their trace and how many (with `choose score`, those of the number chosen) and,
        with `calibrate conformal`, the level and the widening of its bands (None: too few
        traces for the level). The folds' models are fitted by the same rules, each output's
        number of clusters fixed when `choose score` chose it."""
        settings = self.settings
        if settings.folds < 2:
            return {}
        records: dict[str, dict[str, Any]] = {}
        if settings.choose == "score":
            for name, fit in self.fits_.items():
                _, inside, total = fit.scores.get(fit.best_scored, (math.nan, 0, 0))
                records[name] = {"inside": inside, "total": total, "folds": settings.folds}
            if settings.calibrate == "none":
                return records
        groups: dict[int, list[str]] = {}
        for name, fit in self.fits_.items():
            fixed = fit.best_scored if settings.choose == "score" else 0
            groups.setdefault(fixed or settings.clusters, []).append(name)
        split = (settings.folds, settings.region, settings.seed)
        for clusters, names in groups.items():
            learner = functools.partial(self._fold_learner(clusters).fit, scenario)
            if settings.calibrate == "conformal":
                found = held_out_widening(learner, scenario, traces, settings.coverage, *split)
            else:
                rows = held_out(learner, scenario, traces, *split)
                found = {name: (*row, None) for name, row in rows.items()}
            for name in names:
                inside, total, widening = found[name]
                record = records.setdefault(
                    name, {"inside": inside, "total": total, "folds": settings.folds}
                )
                if settings.calibrate == "conformal":
                    record.update(coverage=settings.coverage, widening=widening)
        return records

    def _fold_learner(self, clusters: int) -> ErrorLearner:
        """The learner of one cross-validation fold: these settings with `clusters` fixed (0:
        chosen by `bound`), measuring no held-out coverage and widening nothing."""
        params = {**self.get_params(), "choose": "width", "folds": 0, "calibrate": "none"}
        return ErrorLearner(**{**params, "clusters": clusters})

    def _scores(
        self, scenario: Scenario, traces: Sequence[Trace]
    ) -> dict[str, dict[int, tuple[float, int, int]]]:
        """output -> number of clusters -> (cross-validated interval score, held-out points
        inside, held-out finite points), for every number up to `max_clusters` (`choose
        score`). Each number's folds are fitted with that many clusters."""
        tables: dict[str, dict[int, tuple[float, int, int]]] = {o: {} for o in self.points_}
        for k in range(1, self.settings.max_clusters + 1):
            found = held_out_score(
                functools.partial(self._fold_learner(k).fit, scenario),
                scenario,
                traces,
                self.settings.coverage,
                self.settings.folds,
                self.settings.region,
                self.settings.seed,
            )
            for output, row in found.items():
                tables[output][k] = row
        return tables

    def _fit_output(
        self, data: PointSet, scores: Mapping[int, tuple[float, int, int]] | None = None
    ) -> tuple[OutputModel, OutputFit]:
        """The output's model and fit; `scores` (`choose score`): the number of clusters with
        the least score, the fewest among equals (no finite held-out point: as `width`)."""
        finite = np.isfinite(data.e)
        X, e = data.X[finite], data.e[finite]
        mean, scale = _standardiser(data.X)
        features = np.column_stack([(X - mean) / scale, _standardised(data.y[finite])])
        limit = loo_box(data.X, self.settings.margin) if len(data.X) else None
        frame = (scale, limit)
        fixed = _least_score(scores or {}) or self.settings.clusters
        assignment, tried, chosen, cells = self._choose(features, X, e, frame, fixed)
        found, _ = self._local(assignment, X, e, frame, self.settings.margin, cells)
        clusters, rank = _ordered(found)
        misses, miss_group = self._miss_regions(data.X[~finite], mean, scale)
        misses = [dataclasses.replace(m, domain=within(m.domain, limit)) for m in misses]
        miss_regions, miss_rank = _ordered(misses)
        labels = np.empty(len(data.e), dtype=int)
        labels[finite] = rank[assignment]
        labels[~finite] = len(clusters) + miss_rank[miss_group]
        met = self.settings.clusters > 0 or chosen == 0 or tried[chosen] <= self.settings.bound
        model = OutputModel(data.output, data.inputs, tuple(clusters), tuple(miss_regions))
        return model, OutputFit(chosen, met, tried, labels, dict(scores or {}))

    def _local(
        self,
        assignment: np.ndarray,
        X: np.ndarray,
        e: np.ndarray,
        frame: tuple[np.ndarray, Box | None],
        margin: float = 0.0,
        cells: Sequence[Box] | None = None,
    ) -> tuple[list[Cluster], list[float]]:
        """Each cluster's local model (its domain of the `domain` kind, within the data's box,
        or its tree leaf's cell in `cells`, and its band) and its tight band's mean width."""
        scale, limit = frame
        fits = []
        for j in range(assignment.max() + 1 if len(assignment) else 0):
            inside = assignment == j
            if cells is not None:
                fits.append(flat_band(e[inside], cells[j]))
                continue
            domain = fit_domain(X[inside], self.settings.domain, scale)
            fits.append(fit_band(X[inside], e[inside], margin, domain))
        clusters = [dataclasses.replace(c, domain=within(c.domain, limit)) for c, _ in fits]
        return clusters, [w for _, w in fits]

    def _choose(
        self,
        features: np.ndarray,
        X: np.ndarray,
        e: np.ndarray,
        frame: tuple[Any, Any],
        fixed: int,
    ) -> tuple[np.ndarray, dict[int, float], int, list[Box] | None]:
        """The clustering of the finite points: with `fixed` > 0, that many; else the smallest
        number up to `max_clusters` whose every tight band has a mean width within `bound`, and
        if no number does, the one with the least worst width with its clusters that miss the
        bound split in two (`_refine`). Returns the labels, each tried number's worst mean
        width, the number chosen (0 when there are no points) and, for `domain cell`, each
        cluster's cell (`_grow`; else None)."""
        if self.settings.method == "tree":
            return self._grow(X, e, frame, fixed)
        distinct = len(np.unique(features, axis=0)) if len(e) else 0
        wanted = [fixed] if fixed else range(1, self.settings.max_clusters + 1)
        tried: dict[int, float] = {}
        best: tuple[float, int, np.ndarray] = (math.inf, 0, np.zeros(0, dtype=int))
        for k in sorted({min(k, distinct) for k in wanted} - {0}):
            assignment = self._cluster(features, k)
            worst = max(self._local(assignment, X, e, frame)[1])
            tried[k] = worst
            if worst < best[0]:
                best = (worst, k, assignment)
            if not fixed and worst <= self.settings.bound:
                break
        worst, chosen, assignment = best
        if not fixed and chosen and worst > self.settings.bound:
            assignment, widths = self._refine(features, X, e, assignment, frame)
            chosen = len(widths)
            tried[chosen] = max(widths)
        return assignment, tried, chosen, None

    def _grow(
        self, X: np.ndarray, e: np.ndarray, frame: tuple[Any, Any], fixed: int
    ) -> tuple[np.ndarray, dict[int, float], int, list[Box] | None]:
        """`method tree`: the leaves of a tree over the E inputs, grown from one leaf by the
        split that narrows the bands most (their total width over the points, the LP's
        objective), among the leaves whose band misses `bound`, up to `max_clusters` leaves
        (`fixed` > 0: exactly that many, bound aside). Leaves are disjoint boxes, so the
        domains fitted inside them never overlap: a state where the detector is exact is never
        covered by a cluster of states where it is not, and Eq. 3's union never widens E.
        With `domain cell` each leaf's domain is its whole cell within the box of the data
        (`frame`), so the leaves tile that box; else its points' box or hull. Returns what
        `_choose` does."""
        if not len(e):
            return np.zeros(0, dtype=int), {}, 0, None
        limit, bound = (fixed, 0.0) if fixed else (self.settings.max_clusters, self.settings.bound)
        assignment = np.zeros(len(e), dtype=int)
        widths = [self._width(X, e, frame[0])]
        tried = {1: widths[0]}
        space = frame[1] if frame[1] is not None else bounding_box(X)
        cells = [(np.array(space.low), np.array(space.high))]
        splits: dict[int, tuple[float, int, float, np.ndarray, tuple[float, float]] | None] = {}
        while len(widths) < limit:
            for j in range(len(widths)):
                if j not in splits and widths[j] > bound:
                    splits[j] = self._split(X, e, np.flatnonzero(assignment == j), frame)
            gains = {j: split[0] for j, split in splits.items() if split and split[0] > 0}
            if not gains:
                break
            j = max(gains, key=lambda i: (gains[i], -i))
            _, column, cut, upper, (width_low, width_up) = splits.pop(j)
            assignment[upper] = len(widths)
            widths = [*widths, width_up]
            widths[j] = width_low
            tried[len(widths)] = max(widths)
            low, high = cells[j]
            cells[j] = (low, np.where(np.arange(len(high)) == column, cut, high))
            cells.append((np.where(np.arange(len(low)) == column, cut, low), high))
        if self.settings.domain != "cell":
            return assignment, tried, len(widths), None
        return assignment, tried, len(widths), [Box(tuple(lo), tuple(hi)) for lo, hi in cells]

    def _split(
        self, X: np.ndarray, e: np.ndarray, members: np.ndarray, frame: tuple[Any, Any]
    ) -> tuple[float, int, float, np.ndarray, tuple[float, float]] | None:
        """The best cut of one leaf (rows `members`) at one input's threshold: for each input,
        the least-squares cut of a regression stump of e, scored by how much it narrows the
        total band width. Returns (that gain, the input, the threshold, the rows above it, the
        two mean widths), or None when no input separates two distinct values."""
        from sklearn.tree import DecisionTreeRegressor

        scale = frame[0]
        total = self._width(X[members], e[members], scale) * len(members)
        best = None
        for column in range(X.shape[1]):
            values = X[members, column]
            if self.settings.domain == "cell":
                found = _flat_cut(values, e[members])
                if found is not None and (best is None or total - found[0] > best[0]):
                    cut, above = found[1], values > found[1]
                    parts = (float(np.ptp(e[members[~above]])), float(np.ptp(e[members[above]])))
                    best = (float(total - found[0]), column, cut, members[above], parts)
                continue
            stump = DecisionTreeRegressor(max_depth=1, random_state=self.settings.seed)
            tree = stump.fit(values[:, None], e[members]).tree_
            if tree.node_count < 3:
                continue
            above = values > tree.threshold[0]
            parts = [self._width(X[members[m]], e[members[m]], scale) for m in (~above, above)]
            gain = total - parts[0] * (~above).sum() - parts[1] * above.sum()
            if best is None or gain > best[0]:
                cut = float(tree.threshold[0])
                best = (float(gain), column, cut, members[above], (parts[0], parts[1]))
        return best

    def _width(self, X: np.ndarray, e: np.ndarray, scale: np.ndarray) -> float:
        """The mean width of the tight band of the points over their domain."""
        if self.settings.domain == "cell":
            return float(np.ptp(e))
        return fit_band(X, e, 0.0, fit_domain(X, self.settings.domain, scale))[1]

    def _refine(
        self,
        features: np.ndarray,
        X: np.ndarray,
        e: np.ndarray,
        assignment: np.ndarray,
        frame: tuple[Any, Any],
    ) -> tuple[np.ndarray, list[float]]:
        """Split the clusters whose band misses the bound, the widest first, each in two by the
        same method on its own points, while the total stays within `max_clusters`; a split is
        kept only if it narrows the bands over those points (their mean width, the LP's
        objective). Returns the labels and each cluster's mean band width. A global number of
        clusters cannot isolate a few points where the error jumps (a lane detector switching
        lines), a local split can."""
        assignment = assignment.copy()
        widths = self._local(assignment, X, e, frame)[1]
        settled: set[int] = set()
        while len(widths) < self.settings.max_clusters:
            open_ = [
                j for j, w in enumerate(widths) if w > self.settings.bound and j not in settled
            ]
            if not open_:
                break
            j = max(open_, key=lambda i: widths[i])
            members = np.flatnonzero(assignment == j)
            halves = self._cluster(features[members], 2) if len(members) > 1 else None
            if halves is None or halves.max() == 0:
                settled.add(j)
                continue
            parts = [fit_band(X[members[halves == h]], e[members[halves == h]])[1] for h in (0, 1)]
            sizes = [int((halves == h).sum()) for h in (0, 1)]
            if np.average(parts, weights=sizes) >= widths[j]:
                settled.add(j)
                continue
            assignment[members[halves == 1]] = len(widths)
            widths = [*widths, parts[1]]
            widths[j] = parts[0]
        return assignment, widths

    def _cluster(self, features: np.ndarray, k: int) -> np.ndarray:
        """Labels 0..k'-1 (k' <= k, no empty label) of the rows of `features`. Repeated rows
        (a car at rest) are clustered once with their count as weight."""
        from sklearn.cluster import KMeans
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.mixture import GaussianMixture
        from threadpoolctl import threadpool_limits

        if k == 1:
            return np.zeros(len(features), dtype=int)
        rows, inverse, counts = np.unique(features, axis=0, return_inverse=True, return_counts=True)
        with warnings.catch_warnings(), threadpool_limits(1):
            warnings.simplefilter("ignore", ConvergenceWarning)
            if self.settings.method == "kmeans":
                kmeans = KMeans(k, n_init=4, random_state=self.settings.seed)
                found = kmeans.fit_predict(rows, sample_weight=counts)[inverse.reshape(-1)]
            else:
                mixture = GaussianMixture(
                    k, n_init=2, reg_covar=1e-6, random_state=self.settings.seed
                )
                found = mixture.fit(features).predict(features)
        _, compact = np.unique(found, return_inverse=True)
        return compact.reshape(-1)

    def _miss_regions(
        self, X: np.ndarray, mean: np.ndarray, scale: np.ndarray
    ) -> tuple[list[MissRegion], np.ndarray]:
        """The no-detection points' single-linkage groups in standardised X_M (a chain of
        neighbours within `miss_gap`), each with its box, and each point's group."""
        if len(X) == 0:
            return [], np.zeros(0, dtype=int)
        distinct, inverse = np.unique(X, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        if self.settings.miss_gap > 0:
            from sklearn.cluster import DBSCAN

            scan = DBSCAN(eps=self.settings.miss_gap, min_samples=1)
            group = scan.fit_predict((distinct - mean) / scale)[inverse]
        else:
            group = inverse
        regions = []
        for g in range(group.max() + 1):
            members = group == g
            box = loo_box(X[members], self.settings.margin)
            regions.append(MissRegion(box, int(members.sum())))
        return regions, group

    def _provenance(
        self, scenario: Scenario, traces: Sequence[Trace], runs: Sequence[str | Path]
    ) -> dict[str, Any]:
        source = Path(scenario.source).resolve()
        units = dict(scenario.surrogate.units)
        for relation in modelled(scenario):
            units.update(zip(relation.error_inputs or (), relation.feature_units, strict=False))
            truth = relation.truth
            units[relation.output] = scenario.surrogate.units.get(truth, "") if truth else ""
        return {
            "scenario": {
                "name": scenario.name,
                "path": str(source),
                "sha256": scenario_sha256(scenario),
                "inputs": input_digests(scenario),
            },
            "runs": [str(r) for r in runs],
            "seed": self.settings.seed,
            "learner": self.get_params(),
            "units": units,
            "data": {
                "traces": len(traces),
                "points": {o: len(p) for o, p in self.points_.items()},
                "no_detection": {o: int(np.isinf(p.e).sum()) for o, p in self.points_.items()},
            },
            "fit": {o: _fit_json(f) for o, f in self.fits_.items()},
        }


def fit_model(
    scenario: Scenario,
    traces: Sequence[Trace],
    settings: LearnSettings | None = None,
    runs: Sequence[str | Path] = (),
    labels: Sequence[str] | None = None,
) -> ErrorModel:
    """The ErrorModel the scenario's `learn` settings (or `settings`) give for `traces`."""
    settings = scenario.learn if settings is None else settings
    return ErrorLearner(**asdict(settings)).fit(scenario, traces, runs, labels)


def _fit_json(fit: OutputFit) -> dict[str, Any]:
    """The model file's record of how an output's clusters were chosen."""
    record: dict[str, Any] = {
        "clusters": fit.clusters,
        "bound_met": fit.bound_met,
        "worst_mean_width": fit.worst_mean_width,
        "tried": {str(k): w for k, w in fit.tried.items()},
    }
    if fit.scores:
        record["scores"] = {
            str(k): {"score": score, "inside": inside, "total": total}
            for k, (score, inside, total) in fit.scores.items()
        }
    return record


def _flat_cut(values: np.ndarray, e: np.ndarray) -> tuple[float, float] | None:
    """The threshold of `values` that splits the points into the two sets of least total
    flat-band width (count times the range of e, summed) and that total; None when all values
    are equal. Exact: every cut between two distinct sorted values is scored."""
    order = np.argsort(values, kind="stable")
    v, err = values[order], e[order]
    n = len(v)
    ranges_below = np.maximum.accumulate(err) - np.minimum.accumulate(err)
    ranges_above = (np.maximum.accumulate(err[::-1]) - np.minimum.accumulate(err[::-1]))[::-1]
    sizes = np.arange(1, n)
    totals = sizes * ranges_below[:-1] + (n - sizes) * ranges_above[1:]
    totals = np.where(v[1:] > v[:-1], totals, np.inf)
    if not np.isfinite(totals).any():
        return None
    i = int(np.argmin(totals))
    return float(totals[i]), float((v[i] + v[i + 1]) / 2)


def _least_score(scores: Mapping[int, tuple[float, int, int]]) -> int:
    """The number of clusters with the least score, the fewest among equals; 0 when no number
    has one (no finite held-out point)."""
    scored = {k: row[0] for k, row in scores.items() if not math.isnan(row[0])}
    return min(scored, key=lambda k: (scored[k], k)) if scored else 0


def _standardiser(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Column means and standard deviations (1 where a column is constant or empty)."""
    if len(X) == 0:
        return np.zeros(X.shape[1]), np.ones(X.shape[1])
    scale = X.std(axis=0)
    return X.mean(axis=0), np.where(scale > 0, scale, 1.0)


def _standardised(values: np.ndarray) -> np.ndarray:
    mean, scale = _standardiser(values[:, None])
    return (values - mean[0]) / scale[0]


def _ordered(regions: list[Any]) -> tuple[list[Any], np.ndarray]:
    """Clusters or miss regions sorted by their boxes (low corner first), and each old index's
    new position."""
    order = sorted(
        range(len(regions)), key=lambda j: (*regions[j].domain.low, *regions[j].domain.high)
    )
    rank = np.empty(len(order), dtype=int)
    rank[order] = np.arange(len(order))
    return [regions[j] for j in order], rank
