"""Reading an error table: violation rate with a Clopper-Pearson interval (and the exact
statistics of a certificate: a one-sided Clopper-Pearson bound, McNemar's exact test), a shallow
decision tree over the parameters printed as rules in the declared units, and CSV export."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np
from scipy.stats import beta
from sklearn.tree import DecisionTreeClassifier

from cegis.runtime.falsify.store import Sample
from cegis.runtime.scenario import Options, Param, ParamSpace, Value


@dataclass(frozen=True)
class Rate:
    """`violations` of `trials` evaluated samples, with a two-sided exact interval."""

    violations: int
    trials: int
    low: float
    high: float
    confidence: float

    @property
    def rate(self) -> float:
        return self.violations / self.trials if self.trials else math.nan

    def __str__(self) -> str:
        return (
            f"violation rate {self.rate:.3f} ({self.violations}/{self.trials}), "
            f"{self.confidence:.0%} Clopper-Pearson interval [{self.low:.3f}, {self.high:.3f}]"
        )


def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The exact binomial interval for k successes in n trials."""
    if n == 0:
        return 0.0, 1.0
    alpha = 1 - confidence
    low = 0.0 if k == 0 else float(beta.ppf(alpha / 2, k, n - k + 1))
    high = 1.0 if k == n else float(beta.ppf(1 - alpha / 2, k + 1, n - k))
    return low, high


def clopper_pearson_upper(k: int, n: int, confidence: float = 0.95) -> float:
    """The exact one-sided upper bound U on a binomial probability p from k successes in n
    trials: P(p <= U) >= `confidence` whatever p is (k = 0 gives 1 - (1 - confidence)^(1/n))."""
    if n == 0 or k >= n:
        return 1.0
    return float(beta.ppf(confidence, k + 1, n - k))


def mcnemar_exact(b: int, c: int) -> float:
    """The exact two-sided McNemar p-value of paired binary outcomes with `b` and `c` discordant
    pairs: the binomial test of b successes in b + c trials at 1/2, in exact integer arithmetic
    (1 when there is no discordant pair)."""
    trials = b + c
    tail = sum(math.comb(trials, i) for i in range(min(b, c) + 1))
    return min(1.0, float(Fraction(2 * tail, 2**trials)))


def violation_rate(samples: Sequence[Sample], confidence: float = 0.95) -> Rate:
    """Over the samples whose episode ran (errors excluded)."""
    ran = [s for s in samples if s.status == "ok"]
    k = sum(s.violated for s in ran)
    return Rate(k, len(ran), *clopper_pearson(k, len(ran), confidence), confidence)


def _feature(param: Param, value: Value) -> float:
    d = param.distribution
    if isinstance(d, Options):
        return float(d.values.index(param.check(value)))
    return param.to_unit(float(value))


def explain(
    samples: Sequence[Sample], space: ParamSpace, max_depth: int = 3, seed: int = 0
) -> list[str]:
    """Rules (one per tree leaf where counterexamples are the majority) separating
    counterexamples from safe runs, e.g. `car_hue in [0.02, 0.09] and d0 > 30 m`."""
    ran = [s for s in samples if s.status == "ok"]
    labels = np.array([s.violated for s in ran])
    if len(ran) < 2 or labels.all() or not labels.any():
        return []
    x = np.array([[_feature(p, s.params[p.name]) for p in space.params] for s in ran])
    tree = DecisionTreeClassifier(  # scikit-learn takes seeds below 2^32 only
        max_depth=max_depth, min_samples_leaf=max(1, len(ran) // 50), random_state=seed % 2**32
    ).fit(x, labels)
    inner = tree.tree_
    leaves = tree.apply(x)
    rules: list[tuple[int, str]] = []

    def walk(node: int, bounds: dict[int, tuple[float, float]]) -> None:
        if inner.children_left[node] == -1:
            members = leaves == node
            hits = int(labels[members].sum())
            if hits * 2 > members.sum():
                text = " and ".join(
                    _condition(space.params[j], lo, hi) for j, (lo, hi) in sorted(bounds.items())
                )
                rules.append((hits, f"{text or 'always'}  ({hits} of {members.sum()} violate)"))
            return
        j, threshold = int(inner.feature[node]), float(inner.threshold[node])
        lo, hi = bounds.get(j, (-math.inf, math.inf))
        walk(inner.children_left[node], {**bounds, j: (lo, min(hi, threshold))})
        walk(inner.children_right[node], {**bounds, j: (max(lo, threshold), hi)})

    walk(0, {})
    return [text for _, text in sorted(rules, key=lambda r: -r[0])]


def _condition(param: Param, low: float, high: float) -> str:
    d = param.distribution
    unit = f" {param.unit}" if param.unit else ""
    if isinstance(d, Options):
        chosen = [param.in_unit(v) for i, v in enumerate(d.values) if low < i <= high]
        names = ", ".join(v if isinstance(v, str) else f"{v:g}" for v in chosen)
        numeric = not any(isinstance(v, str) for v in chosen)
        return f"{param.name} in {{{names}}}" + (unit if numeric else "")
    if math.isinf(low):
        return f"{param.name} <= {high:.4g}{unit}"
    if math.isinf(high):
        return f"{param.name} > {low:.4g}{unit}"
    return f"{param.name} in [{low:.4g}, {high:.4g}]{unit}"


def write_csv(
    samples: Sequence[Sample], space: ParamSpace, specs: Sequence[str], path: str | Path
) -> None:
    """The error table, one row per sample; parameter columns in their declared units."""
    header = ["index"]
    header += [f"{p.name} [{p.unit}]" if p.unit else p.name for p in space.params]
    header += [f"rho_{s}" for s in specs] + [
        "violated",
        "status",
        "attempts",
        "duration_s",
        "error",
    ]
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for s in samples:
            row: list[object] = [s.index]
            row += [p.in_unit(s.params[p.name]) for p in space.params]
            row += [s.robustness.get(spec, "") for spec in specs]
            row += [int(s.violated), s.status, s.attempts, f"{s.duration:.4f}", s.error or ""]
            writer.writerow(row)
