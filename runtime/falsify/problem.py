"""The seam between a campaign and what it falsifies: a parameter space, the specs, and an
evaluation params -> (robustness per spec, trace or None), run in worker processes.

A problem must be picklable (it travels to workers) and deterministic (the same parameters give
the same robustness), which is what makes a seeded campaign reproducible on any executor.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Protocol

from cegis.diagnostics import describe_failure
from cegis.runtime.scenario import ParamSpace, Value
from cegis.runtime.trace import Trace


class Problem(Protocol):
    """What a campaign searches."""

    @property
    def space(self) -> ParamSpace: ...

    @property
    def specs(self) -> tuple[str, ...]: ...

    def evaluate(self, params: Mapping[str, Value]) -> tuple[dict[str, float], Trace | None]:
        """Robustness of every spec (negative: violated) and the trace, if there is one."""
        ...

    def describe(self) -> dict[str, Any]:
        """A JSON-ready identity of the problem; a resumed campaign must match it."""
        ...


@dataclass
class Outcome:
    """One attempt at one sample, as a worker reports it."""

    status: str  # "ok", "error" or "timeout"
    robustness: dict[str, float] = field(default_factory=dict)
    trace: Trace | None = None
    error: str | None = None
    duration: float = 0.0

    @property
    def violated(self) -> bool:
        return self.status == "ok" and any(r < 0 for r in self.robustness.values())


class EpisodeTimeout(Exception):
    """Raised inside a worker when an episode exceeds its time limit."""


@contextmanager
def _time_limit(seconds: float | None) -> Iterator[None]:
    """Interrupt the block after `seconds` (an alarm signal; only in a process's main thread,
    as in a process-pool worker; elsewhere the campaign's own deadline catches a hang)."""
    if not seconds or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum: int, frame: Any) -> None:
        raise EpisodeTimeout(f"episode exceeded its {seconds:g} s time limit")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def run_sample(problem: Problem, params: Mapping[str, Value], timeout: float | None) -> Outcome:
    """Evaluate one sample in a worker; any exception or a timeout becomes an Outcome.

    Only a violating sample's trace is sent back (the store keeps counterexample traces only).
    """
    start = time.perf_counter()
    try:
        with _time_limit(timeout):
            robustness, trace = problem.evaluate(params)
        outcome = Outcome("ok", {k: float(v) for k, v in robustness.items()}, trace)
        missing = set(problem.specs) - set(outcome.robustness)
        if missing:
            outcome = Outcome("error", error=f"no robustness for {', '.join(sorted(missing))}")
    except EpisodeTimeout as error:
        outcome = Outcome("timeout", error=str(error))
    except Exception as error:  # a broken episode must not stop the campaign
        outcome = Outcome("error", error=describe_failure(error))
    if not outcome.violated:
        outcome.trace = None
    outcome.duration = time.perf_counter() - start
    return outcome
