"""A falsification campaign: propose a batch, run it on the engine, store each sample as it
finishes, feed the batch back to the search, repeat until the budget is spent.

Reproducible by construction: batches have a fixed size (not the number of workers), results are
fed back in sample-index order whatever order they finish in, and a resumed campaign replays the
stored history into the search (regenerating every proposal and checking it against the store)
before it runs the samples that are missing. A failed attempt (exception, timeout, dead worker)
is retried `retries` times and then stored as an error; it never stops the campaign.
"""

from __future__ import annotations

import json
import math
import time
from collections import Counter, deque
from collections.abc import Callable, Mapping
from concurrent.futures import FIRST_COMPLETED, CancelledError, Future, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass, field
from typing import Any

from cegis.diagnostics import CegisError
from cegis.runtime.falsify.executors import Engine
from cegis.runtime.falsify.problem import Outcome, Problem, run_sample
from cegis.runtime.falsify.samplers import sampler_class
from cegis.runtime.falsify.search import PerSpecSearch
from cegis.runtime.falsify.store import Sample, Store
from cegis.runtime.scenario import FalsifySettings, Value
from cegis.runtime.settings import check_fields

_POLL = 0.2  # s between checks for finished or overdue samples
MAX_TIMEOUT = 7 * 24 * 3600.0  # s: the alarm timer of a worker takes no more
_FLAGS = {"budget": "--budget", "seed": "--seed", "batch": "the batch size"}


@dataclass(frozen=True)
class CampaignConfig(FalsifySettings):
    """What defines a campaign's results: a scenario's `falsify` line (sampler, budget, seed,
    declared once in FalsifySettings with their defaults) and how the campaign runs (stored; a
    resume must match all of it but `timeout` and `retries`, which only decide how failures
    are handled)."""

    batch: int = field(default=8, metadata={"min": 1})
    timeout: float | None = 300.0  # s per episode attempt; None for no limit
    retries: int = field(default=1, metadata={"min": 0})
    sampler_params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        sampler_class(self.sampler)
        check_fields(self, lambda name: _FLAGS.get(name, name))
        if self.timeout is not None and not (0 < self.timeout <= MAX_TIMEOUT):
            raise CegisError(
                f"--timeout must be a positive number of seconds, at most {MAX_TIMEOUT:g} "
                f"(a week), not {self.timeout}"
            )

    @classmethod
    def of(cls, settings: FalsifySettings, **given: Any) -> CampaignConfig:
        """The campaign of a scenario's `falsify` line; each of `given` that is not None
        replaces the line's value or the default (a command's --sampler, --budget, --seed)."""
        fields = {**asdict(settings), **{k: v for k, v in given.items() if v is not None}}
        return cls(**fields)

    def identity(self, problem: Problem) -> dict[str, Any]:
        record = asdict(self)
        del record["timeout"], record["retries"]
        record["sampler_params"] = dict(self.sampler_params)
        record["problem"] = problem.describe()
        return json.loads(json.dumps(record))


@dataclass
class CampaignResult:
    """Every sample of the campaign (by index) and what it found."""

    samples: list[Sample]
    elapsed: float

    @property
    def counterexamples(self) -> list[Sample]:
        return [s for s in self.samples if s.violated]

    @property
    def errors(self) -> list[Sample]:
        return [s for s in self.samples if s.status != "ok"]

    @property
    def min_robustness(self) -> float:
        values = [r for s in self.samples for r in s.robustness.values() if not math.isnan(r)]
        return min(values, default=math.nan)

    @property
    def verdict(self) -> str:
        """ "falsified" (some sample violates a spec), "not falsified" (no sample that ran to
        the end does) or "no verdict" (none ran to the end: every simulation failed)."""
        if self.counterexamples:
            return "falsified"
        return "not falsified" if any(s.status == "ok" for s in self.samples) else "no verdict"

    @property
    def first_counterexample(self) -> int | None:
        """Simulations up to and including the first counterexample (None if there is none)."""
        return next((s.index + 1 for s in self.samples if s.violated), None)


#: Called with each finished sample; the flag is False for samples replayed from the store.
Listener = Callable[[Sample, bool], None]


class Campaign:
    """Falsify `problem` with `config`, recording into `store`."""

    def __init__(
        self,
        problem: Problem,
        config: CampaignConfig,
        store: Store,
        on_sample: Listener | None = None,
    ) -> None:
        self.problem = problem
        self.config = config
        self.store = store
        self.on_sample = on_sample
        self._stored: dict[int, Sample] | None = None

    def prepare(self, resume: bool = False) -> int:
        """Check the store against this campaign (refusing an existing store without `resume`
        and a different config with it) and return how many samples it already holds."""
        if self._stored is None:
            self._stored = self._prepare(resume)
        return len(self._stored)

    def run(
        self, engine: Engine, resume: bool = False, stop_when_found: bool = False
    ) -> CampaignResult:
        """Run (or, with `resume`, continue) the campaign on `engine`; with `stop_when_found`
        it ends after the batch that holds the first counterexample."""
        self.engine = engine
        started = time.perf_counter()
        self.prepare(resume)
        stored = self._stored or {}
        if self.on_sample:
            for sample in stored.values():
                self.on_sample(sample, False)
        search = PerSpecSearch(
            self.config.sampler,
            self.problem.space,
            self.problem.specs,
            self.config.seed,
            self.config.sampler_params,
        )
        samples: list[Sample] = []
        index = 0
        while index < self.config.budget:
            size = min(self.config.batch, self.config.budget - index)
            proposals = search.propose(size)
            todo = []
            for offset, params in enumerate(proposals):
                i = index + offset
                if i in stored:
                    _check_replay(i, stored[i].params, params)
                else:
                    todo.append((i, params))
            fresh = self._evaluate(todo)
            batch = [stored[i] if i in stored else fresh[i] for i in range(index, index + size)]
            samples += batch
            search.observe(proposals, [s.robustness if s.status == "ok" else None for s in batch])
            index += size
            if stop_when_found and any(s.violated for s in batch):
                break
        return CampaignResult(samples, time.perf_counter() - started)

    def _prepare(self, resume: bool) -> dict[int, Sample]:
        identity = self.config.identity(self.problem)
        existing = self.store.config()
        stored = {s.index: s for s in self.store.samples()}
        if existing is None and not stored:
            self.store.set_config(identity)
            return {}
        if not resume:
            raise CegisError(
                f"{self.store.path} already holds a campaign; pass --resume to continue it "
                "or choose another --out"
            )
        if existing != identity:
            keys = sorted(
                k
                for k in set(identity) | set(existing or {})
                if (existing or {}).get(k) != identity.get(k)
            )
            raise CegisError(
                f"{self.store.path}: cannot resume, the stored campaign differs in "
                f"{', '.join(keys)} (stored: "
                + ", ".join(f"{k}={json.dumps((existing or {}).get(k))}" for k in keys)
                + ")"
            )
        return stored

    def _evaluate(self, todo: list[tuple[int, dict[str, Value]]]) -> dict[int, Sample]:
        """Run `todo` on the engine, retrying failures; each final sample is stored at once."""
        queue = deque(todo)
        attempts: Counter[int] = Counter()
        running: dict[Future, tuple[int, dict[str, Value], float]] = {}
        suspects: set[int] = set()  # in flight when a worker died: rerun one at a time
        results: dict[int, Sample] = {}
        timeout = self.config.timeout
        grace = None if timeout is None else timeout + max(5.0, timeout / 2)

        def settle(i: int, params: dict[str, Value], outcome: Outcome) -> None:
            attempts[i] += 1
            suspects.discard(i)
            if outcome.status != "ok" and attempts[i] <= self.config.retries:
                queue.append((i, params))
                return
            sample = Sample(
                i,
                params,
                outcome.robustness,
                outcome.status,
                outcome.error,
                attempts[i],
                outcome.duration,
            )
            self.store.record(sample, outcome.trace if sample.violated else None)
            results[i] = sample
            if self.on_sample:
                self.on_sample(sample, True)

        while queue or running:
            limit = 1 if suspects else self.engine.capacity
            while queue and len(running) < limit:
                i, params = queue.popleft()
                future = self._submit(params)
                running[future] = (i, params, time.monotonic())
            done, _ = wait(list(running), timeout=_POLL, return_when=FIRST_COMPLETED)
            lost: list[tuple[int, dict[str, Value]]] = []
            for future in done:
                i, params, _ = running.pop(future)
                try:
                    outcome = future.result()
                except (BrokenProcessPool, CancelledError):
                    lost.append((i, params))
                    continue
                except Exception as error:  # e.g. a Dask worker killed while running it
                    outcome = Outcome("error", error=f"worker failed: {type(error).__name__}")
                settle(i, params, outcome)
            if lost:  # a worker process died and took the whole local pool with it
                lost += [(i, params) for i, params, _ in running.values()]
                running.clear()
                self.engine.recover()
                if len(lost) == 1:
                    settle(*lost[0], Outcome("error", error="the worker process died"))
                else:
                    suspects.update(i for i, _ in lost)
                    queue.extendleft(reversed(lost))
            if grace is not None:
                now = time.monotonic()
                late = [f for f, (_, _, t) in running.items() if now - t > grace]
                for future in late:
                    i, params, _ = running.pop(future)
                    future.cancel()
                    settle(i, params, Outcome("timeout", error=f"no answer in {grace:g} s"))
                if late and self.engine.kind == "local":  # free the stuck worker
                    queue.extendleft(reversed([(i, p) for i, p, _ in running.values()]))
                    running.clear()
                    self.engine.recover()
        return results

    def _submit(self, params: dict[str, Value]) -> Future:
        try:
            return self.engine.executor.submit(
                run_sample, self.problem, params, self.config.timeout
            )
        except (BrokenProcessPool, RuntimeError):
            self.engine.recover()
            return self.engine.executor.submit(
                run_sample, self.problem, params, self.config.timeout
            )


def _check_replay(index: int, stored: Mapping[str, Value], proposed: Mapping[str, Value]) -> None:
    if json.loads(json.dumps(dict(proposed))) != dict(stored):
        raise CegisError(
            f"cannot resume: sample {index} in the store differs from the one the seeded "
            "search proposes now (was the store written by another version of cegis?)"
        )
