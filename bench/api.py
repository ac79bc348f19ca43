"""Overhead of the Python API (issue 21's figures).

1. `cegis.falsify` with the random sampler on an objective that returns at once: the time the
   API and the campaign spend per sample of their own (the whole call, less the objective's
   time), which must stay under 0.5 ms.
2. The bayesian sampler's suggestion time on a 14-input function: the CPU time spent in the
   search's `propose` (what suggests the points) through the API (ask/tell, and
   cegis.falsify) against the existing campaign path (Campaign on a problem object, as
   bench/falsify.py runs it), which must stay within 10%; and each path's whole CPU time per
   sample. All three propose the same points (same seed, same batches), so they do the same
   GP work. CPU time, not wall time: other processes on a shared machine then matter less.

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
from cegis.runtime.falsify.search import PerSpecSearch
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


class SuggestionClock:
    """CPU time spent in PerSpecSearch.propose while active (every path proposes through it)."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self._propose = PerSpecSearch.propose

    def __enter__(self) -> SuggestionClock:
        clock, propose = self, self._propose

        def timed(search: PerSpecSearch, n: int) -> Any:
            start = time.process_time()
            try:
                return propose(search, n)
            finally:
                clock.seconds += time.process_time() - start

        PerSpecSearch.propose = timed  # type: ignore[method-assign]
        return self

    def __exit__(self, *exc: object) -> None:
        PerSpecSearch.propose = self._propose  # type: ignore[method-assign]


def through_campaign(budget: int, batch: int) -> None:
    config = CampaignConfig(sampler="bayesian", budget=budget, seed=0, batch=batch, timeout=None)
    with Store(":memory:") as store, InlineEngine() as engine:
        Campaign(MeanInputProblem(), config, store).run(engine)


def through_falsify(budget: int, batch: int) -> None:
    cegis.falsify(mean_input, SPACE, sampler="bayesian", budget=budget, seed=0, batch=batch)


def through_ask_tell(budget: int, batch: int) -> None:
    search = cegis.sampler("bayesian", SPACE, seed=0)
    for _ in range(0, budget, batch):
        points = search.ask_dicts(batch)
        search.tell(points, [mean_input(p) for p in points])


def measure(run: Any, budget: int, batch: int) -> tuple[float, float]:
    """(suggestion, whole) CPU ms per sample of one run."""
    start = time.process_time()
    with SuggestionClock() as clock:
        run(budget, batch)
    whole = time.process_time() - start
    return 1000 * clock.seconds / budget, 1000 * whole / budget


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
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in paths}
    for _ in range(args.repeats):  # interleaved, so a busy moment hits every path alike
        for name, run in paths.items():
            times[name].append(measure(run, args.budget, args.batch))
    suggest = {n: statistics.median(s for s, _ in v) for n, v in times.items()}
    whole = {n: statistics.median(w for _, w in v) for n, v in times.items()}
    print(f"bayesian sampler, 14 inputs, {args.budget} samples in batches of {args.batch}, CPU ms:")
    for name in paths:
        print(
            f"  {name:9s} suggestion {suggest[name]:6.2f} ms per sample "
            f"({suggest[name] / suggest['campaign'] - 1:+.1%} vs the campaign path), "
            f"whole {whole[name]:6.2f} ms ({whole[name] / whole['campaign'] - 1:+.1%})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
