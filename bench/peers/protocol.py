"""The JSON-lines protocol between bench/falsify.py and a peer runner (standard library only).

The bench writes one job per line on the runner's stdin:
    {"sampler": NAME, "bounds": [[low, high], ...], "budget": N, "seed": S}
The runner answers with one request per sample, {"x": [...]}, and reads {"rho": value} back;
a job ends with {"done": true}. The runner stops a job at the first negative robustness or at
the budget. Anything the peer library prints goes to stderr, never into the protocol.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
from collections.abc import Callable, Iterator


class Found(Exception):
    """The first counterexample: the job is over."""


class Channel:
    """The runner's side: jobs in, samples out, robustness back."""

    def __init__(self) -> None:
        self._out = os.fdopen(os.dup(1), "w", buffering=1)
        os.dup2(2, 1)  # the peer's own prints go to stderr
        sys.stdout = sys.stderr

    def jobs(self) -> Iterator[dict]:
        for line in sys.stdin:
            if line.strip():
                yield json.loads(line)

    def evaluator(self, budget: int) -> Callable[[list[float]], float]:
        """A cost function that asks the bench for each sample's robustness and stops the job
        (raises Found) at the first negative one or when the budget is spent."""
        used = 0

        def evaluate(x: list[float]) -> float:
            nonlocal used
            if used >= budget:
                raise Found
            used += 1
            self._out.write(json.dumps({"x": [float(v) for v in x]}) + "\n")
            rho = float(json.loads(sys.stdin.readline())["rho"])
            if rho < 0:
                raise Found
            return rho

        return evaluate

    def done(self) -> None:
        self._out.write(json.dumps({"done": True}) + "\n")


def serve(run: Callable[[dict, Channel], None]) -> None:
    """The runner's main loop: `run` each job until it has found a counterexample (Found) or
    spent its budget, then say it is done."""
    channel = Channel()
    for job in channel.jobs():
        with contextlib.suppress(Found):
            run(job, channel)
        channel.done()
