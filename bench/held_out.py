"""Held-out coverage: how much of a fresh campaign's perception a model of a few traces holds.

    python bench/held_out.py TRAIN_RUN TEST_RUN [--traces 14] [--folds 5]

TRAIN_RUN and TEST_RUN are `cegis falsify` run folders of one scenario and controller (e.g.
lane's first controller, `--controller p1=-0.5,p2=-0.8`, on two seeds). For each way of
choosing the number of clusters (`learn choose width`, the bound; `score`, the least
cross-validated interval score) and each model class (method and domain kind), the model of
TRAIN_RUN's first --traces counterexample traces (the scenario's other `learn` settings) is
checked against every counterexample trace of TEST_RUN in the learner's region: the share of
those perception samples inside the model (the paper's Eq. 3), with the clusters, the worst
cluster mean width, how many of the misses lie outside the box of the training states (where
Eq. 3 keeps E = {0}; the others fall inside it, outside their cluster's band) and the fit's
time. The issue's goal for lane: at least 90% with 14 traces.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("train", help="run folder whose first traces are learned")
    parser.add_argument("test", help="run folder of the same controller, checked")
    parser.add_argument("--traces", type=int, default=14)
    parser.add_argument("--folds", type=int, default=5, help="folds of choose score")
    args = parser.parse_args()

    from cegis.lang import load
    from cegis.runtime.learning.data import point_sets
    from cegis.runtime.learning.learn import ErrorLearner
    from cegis.runtime.learning.runs import read_run, run_scenario, run_traces

    train_run, test_run = read_run(Path(args.train)), read_run(Path(args.test))
    scenario = load(run_scenario([train_run, test_run]))
    train, _ = run_traces(scenario, [train_run])
    train = train[: args.traces]
    test, _ = run_traces(scenario, [test_run])
    print(
        f"{scenario.name}: model of the first {len(train)} counterexample traces of "
        f"{args.train}, checked on the {len(test)} of {args.test}"
    )
    print(
        "| choose | method | domain | clusters | worst mean width | held-out coverage | "
        "misses outside the training box | fit |"
    )
    print("|---|---|---|---|---|---|---|---|")
    seen = point_sets(scenario, train, scenario.learn.region)
    checked = point_sets(scenario, test, scenario.learn.region)
    boxed = {name: _within(points.X, seen[name].X) for name, points in checked.items()}
    classes = (("gmm", "box"), ("gmm", "hull"), ("tree", "box"), ("tree", "cell"))
    for choose in ("width", "score"):
        for method, domain in classes:
            settings = dataclasses.replace(
                scenario.learn,
                choose=choose,
                method=method,
                domain=domain,
                margin=0.0,
                folds=args.folds,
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
                print(
                    f"| {choose} | {method} | {domain} | {fit.clusters} | "
                    f"{fit.worst_mean_width:.3g} | "
                    f"{inside.sum()} of {total} ({share:.0%}) | "
                    f"{(~inside & ~boxed[name]).sum()} of {(~inside).sum()} | {spent:.1f} s |"
                )
    return 0


def _within(states: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """Whether each state lies in the box of the `seen` states (where Eq. 3 may allow an error)."""
    low, high = seen.min(0), seen.max(0)
    return np.all((states >= low) & (states <= high), -1)


if __name__ == "__main__":
    sys.exit(main())
