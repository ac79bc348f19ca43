"""Held-out coverage: how much of a fresh campaign's perception a model of a few traces holds.

    python bench/held_out.py TRAIN_RUN TEST_RUN [--traces 14] [--folds 5] [--scenario SCN]
        [--choose width,score] [--calibrate none,conformal] [--classes gmm:box,tree:cell]

TRAIN_RUN and TEST_RUN are `cegis falsify` run folders of one scenario and controller (e.g.
lane's first controller, `--controller p1=-0.5,p2=-0.8`, on two seeds). For each `learn
calibrate` setting (`none`, the fitted model; `conformal`, its bands widened by the held-out
quantile, the column "widening"), each way of choosing the number of clusters (`learn choose
width`, the bound; `score`, the least cross-validated interval score) and each model class
(method and domain kind), the model of TRAIN_RUN's first --traces counterexample traces (the
scenario's other `learn` settings) is checked against every counterexample trace of TEST_RUN in
the learner's region: the share of those perception samples inside the model (the paper's
Eq. 3), with the clusters, the worst cluster mean width, how many of the misses lie outside the
box of the training states (where Eq. 3 keeps E = {0}; the others fall inside it, outside their
cluster's band), how many misses lie within 0.1 (the output's SI unit) of E(x) and the fit's
time. The issue's goal for lane: at least 90% with 14 traces.

A second table bounds what any model that is local in the E inputs can do with those traces:
each test sample is given the range of the training errors within a box around its inputs
(half-sides a share of the training box's), the coverage and mean width of those ranges.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("train", help="run folder whose first traces are learned")
    parser.add_argument("test", help="run folder of the same controller, checked")
    parser.add_argument("--traces", type=int, default=14)
    parser.add_argument("--scenario", help="the .scn file (default: the runs' own, if one)")
    parser.add_argument("--folds", type=int, default=5, help="folds of choose score, calibrate")
    parser.add_argument("--choose", default="width,score", help="comma-separated choose settings")
    parser.add_argument(
        "--calibrate", default="none,conformal", help="comma-separated calibrate settings"
    )
    parser.add_argument(
        "--classes",
        default="gmm:box,gmm:hull,tree:box,tree:cell",
        help="comma-separated METHOD:DOMAIN model classes",
    )
    args = parser.parse_args()

    from cegis.lang import load
    from cegis.runtime.learning.data import point_sets
    from cegis.runtime.learning.runs import read_run, run_scenario, run_traces

    train_run, test_run = read_run(Path(args.train)), read_run(Path(args.test))
    scenario = load(run_scenario([train_run, test_run], args.scenario))
    train, _ = run_traces(scenario, [train_run])
    train = train[: args.traces]
    test, _ = run_traces(scenario, [test_run])
    print(
        f"{scenario.name}: model of the first {len(train)} counterexample traces of "
        f"{args.train}, checked on the {len(test)} of {args.test}"
    )
    print(
        "| calibrate | choose | method | domain | clusters | worst mean width | widening | "
        "held-out coverage | misses outside the training box | misses within 0.1 (SI) of E(x) "
        "| fit |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    seen = point_sets(scenario, train, scenario.learn.region)
    checked = point_sets(scenario, test, scenario.learn.region)
    boxed = {name: _within(points.X, seen[name].X) for name, points in checked.items()}
    classes = [tuple(c.split(":")) for c in args.classes.split(",")]
    for calibrate in args.calibrate.split(","):
        for choose in args.choose.split(","):
            for method, domain in classes:
                _row(scenario, train, checked, boxed, args.folds, calibrate, choose, method, domain)
    print()
    _neighbourhoods(seen, checked)
    return 0


def _row(
    scenario: Any,
    train: list,
    checked: dict,
    boxed: dict,
    folds: int,
    calibrate: str,
    choose: str,
    method: str,
    domain: str,
) -> None:
    """Print one table row per output: the model of `train` under these settings on `checked`."""
    from cegis.runtime.learning.learn import ErrorLearner

    settings = dataclasses.replace(
        scenario.learn,
        choose=choose,
        method=method,
        domain=domain,
        margin=0.0,
        folds=folds,
        calibrate=calibrate,
    )
    learner = ErrorLearner(**dataclasses.asdict(settings))
    start = time.perf_counter()
    model = learner.fit(scenario, train)
    spent = time.perf_counter() - start
    for name, points in checked.items():
        fit = learner.fits_[name]
        inside = model.outputs[name].contains(points.X, points.e)
        total = len(points)
        share = inside.sum() / total if total else float("nan")
        widening = model.provenance.get("held_out", {}).get(name, {}).get("widening")
        print(
            f"| {calibrate} | {choose} | {method} | {domain} | {fit.clusters} | "
            f"{fit.worst_mean_width:.3g} | {_number(widening)} | "
            f"{inside.sum()} of {total} ({share:.0%}) | "
            f"{(~inside & ~boxed[name]).sum()} of {(~inside).sum()} | "
            f"{_near_misses(model.outputs[name], points, inside)} | {spent:.1f} s |"
        )


def _number(value: float | None) -> str:
    return "-" if value is None else f"{value:.3g}"


#: Half-sides of the neighbourhoods, as shares of each side of the training box.
SHARES = (0.01, 0.025, 0.05, 0.1, 0.2)


def _neighbourhoods(seen: dict, checked: dict) -> None:
    """Print, per output, the coverage and mean width of the training errors' range within a
    box around each test sample's inputs, at each of SHARES."""
    print(
        "| output | neighbourhood (share of the training box) | held-out coverage | "
        "no training sample near | mean width |"
    )
    print("|---|---|---|---|---|")
    for name, points in checked.items():
        train = seen[name]
        keep, test = np.isfinite(train.e), np.isfinite(points.e)
        X, e = train.X[keep], train.e[keep]
        Xt, et = points.X[test], points.e[test]
        if not len(e) or not len(et):
            continue
        sides = np.ptp(X, 0)
        for share in SHARES:
            near = np.all(np.abs(Xt[:, None] - X[None]) <= share * sides, -1)
            low = np.where(near, e, np.inf).min(1)
            high = np.where(near, e, -np.inf).max(1)
            found = near.any(1)
            covered = found & (et >= low) & (et <= high)
            width = (high - low)[found].mean() if found.any() else float("nan")
            print(
                f"| {name} | {share:g} | {covered.sum()} of {len(et)} ({covered.mean():.0%}) | "
                f"{(~found).sum()} | {width:.2f} |"
            )


def _near_misses(model: Any, points: Any, inside: np.ndarray, reach: float = 0.1) -> int:
    """How many finite samples outside E(x) lie within `reach` of it: what a wider band would
    hold, as against a reading at another step of the staircase."""
    from cegis.runtime.learning.coverage import distance

    missed = ~inside & np.isfinite(points.e)
    return int((distance(model, points.X[missed], points.e[missed]) <= reach).sum())


def _within(states: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """Whether each state lies in the box of the `seen` states (where Eq. 3 may allow an error)."""
    low, high = seen.min(0), seen.max(0)
    return np.all((states >= low) & (states <= high), -1)


if __name__ == "__main__":
    sys.exit(main())
