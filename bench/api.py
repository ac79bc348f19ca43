"""Overhead of the Python API (issue 21's figures).

1. `cegis.falsify` with the random sampler on an objective that returns at once: the time the
   API and the campaign spend per sample of their own (the whole call, less the objective's
   time), which must stay under 0.5 ms.
2. The bayesian sampler's suggestion time on a 14-input function: through the API (ask/tell,
   and cegis.falsify) against the existing campaign path (Campaign on a problem object, as
   bench/falsify.py runs it); the API must stay within 10% of it. All three propose the same
   points (same seed, same batches), so they do the same GP work.

    python bench/api.py                 # about a minute on one core
    python bench/api.py --budget 200 --repeats 5
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import cegis
from cegis.runtime.falsify.campaign import Campaign, CampaignConfig
from cegis.runtime.falsify.executors import InlineEngine
from cegis.runtime.falsify.store import Store
from cegis.runtime.scenario import Param, ParamSpace, Range
from cegis.runtime.trace import Trace

NAMES = [f"u{i}" for i in range(14)]
SPACE = {n: cegis.Range(0, 1) for n in NAMES}


def instant(p: Mapping[str, float]) -> float:
    return 1.0


def mean_input(p: Mapping[str, float]) -> float:
    """Violated when the 14 inputs' mean exceeds 0.8."""
    return 0.8 - sum(p[n] for n in NAMES) / len(NAMES)


@dataclass(frozen=True)
class MeanInputProblem:
    """mean_input as a campaign problem object (the path bench/falsify.py takes)."""

    @property
    def space(self) -> ParamSpace:
        return ParamSpace(tuple(Param(n, Range(0.0, 1.0)) for n in NAMES))

    @property
    def specs(self) -> tuple[str, ...]:
        return ("objective",)

    def evaluate(self, params: Mapping[str, Any]) -> tuple[dict[str, float], Trace | None]:
        return {"objective": mean_input(params)}, None

    def describe(self) -> dict[str, Any]:
        return {"kind": "mean_input"}


def overhead(budget: int) -> float:
    """ms per sample of cegis.falsify's own (random sampler, instant objective)."""
    start = time.perf_counter()
    result = cegis.falsify(instant, SPACE, sampler="random", budget=budget, seed=0)
    elapsed = time.perf_counter() - start
    own = elapsed - sum(s.duration for s in result.samples)
    return 1000 * own / budget


def through_campaign(budget: int, batch: int) -> float:
    config = CampaignConfig(sampler="bayesian", budget=budget, seed=0, batch=batch, timeout=None)
    start = time.perf_counter()
    with Store(":memory:") as store, InlineEngine() as engine:
        Campaign(MeanInputProblem(), config, store).run(engine)
    return 1000 * (time.perf_counter() - start) / budget


def through_falsify(budget: int, batch: int) -> float:
    start = time.perf_counter()
    cegis.falsify(mean_input, SPACE, sampler="bayesian", budget=budget, seed=0, batch=batch)
    return 1000 * (time.perf_counter() - start) / budget


def through_ask_tell(budget: int, batch: int) -> float:
    start = time.perf_counter()
    search = cegis.sampler("bayesian", SPACE, seed=0)
    for _ in range(0, budget, batch):
        points = search.ask_dicts(batch)
        search.tell(points, [mean_input(p) for p in points])
    return 1000 * (time.perf_counter() - start) / budget


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=120, help="bayesian samples per run")
    parser.add_argument("--random-budget", type=int, default=5000, help="random samples per run")
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    overhead(100)  # imports and first-call costs are not per sample
    figures = [overhead(args.random_budget) for _ in range(args.repeats)]
    own = statistics.median(figures)
    print(
        f"cegis.falsify, random sampler, instant objective: {own:.3f} ms per sample of its own "
        f"(median of {args.repeats} runs of {args.random_budget}; limit 0.5 ms)"
    )
    paths = {"campaign": through_campaign, "falsify": through_falsify, "ask/tell": through_ask_tell}
    times: dict[str, list[float]] = {name: [] for name in paths}
    for _ in range(args.repeats):  # interleaved, so a busy moment hits every path alike
        for name, run in paths.items():
            times[name].append(run(args.budget, args.batch))
    base = statistics.median(times["campaign"])
    print(f"bayesian sampler, 14 inputs, {args.budget} samples in batches of {args.batch}:")
    for name, values in times.items():
        ms = statistics.median(values)
        print(f"  {name:9s} {ms:7.2f} ms per sample  ({ms / base - 1:+.1%} vs the campaign path)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
