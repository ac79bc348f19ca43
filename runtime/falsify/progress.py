"""Campaign progress on stderr: a rich bar on a terminal, plain periodic lines otherwise."""

from __future__ import annotations

import math
import sys
import time
from typing import IO, Any

from cegis.runtime.falsify.store import Sample
from cegis.runtime.progress import TerminalBar


class _Tally:
    def __init__(self, total: int) -> None:
        self.total = total
        self.done = 0
        self.counterexamples = 0
        self.errors = 0
        self.best = math.inf
        self.fresh = 0
        self.started = time.monotonic()

    def add(self, sample: Sample, fresh: bool) -> None:
        self.done += 1
        self.fresh += fresh
        self.counterexamples += sample.violated
        self.errors += sample.status != "ok"
        values = [r for r in sample.robustness.values() if not math.isnan(r)]
        self.best = min([self.best, *values])

    def rate(self) -> float:
        elapsed = time.monotonic() - self.started
        return self.fresh / elapsed if elapsed > 0 else 0.0

    def line(self) -> str:
        return (
            f"{self.done}/{self.total} samples, {self.counterexamples} counterexamples, "
            f"{self.errors} errors, best robustness {self.best:.4g}, {self.rate():.2f} sims/s"
        )


class PlainProgress:
    """One line every `every` seconds (and a last one at the end)."""

    def __init__(self, total: int, stream: IO[str] | None = None, every: float = 10.0) -> None:
        self.tally = _Tally(total)
        self.stream = stream or sys.stderr
        self.every = every
        self._last = time.monotonic()

    def __call__(self, sample: Sample, fresh: bool = True) -> None:
        self.tally.add(sample, fresh)
        if time.monotonic() - self._last >= self.every:
            self._last = time.monotonic()
            print(f"falsify: {self.tally.line()}", file=self.stream, flush=True)

    def close(self) -> None:
        print(f"falsify: {self.tally.line()}", file=self.stream, flush=True)


class RichProgress:
    """A live bar: samples done, counterexamples, best robustness, simulations per second."""

    def __init__(self, total: int) -> None:
        self.tally = _Tally(total)
        self._bar = TerminalBar("falsify", total)

    def __call__(self, sample: Sample, fresh: bool = True) -> None:
        self.tally.add(sample, fresh)
        t = self.tally
        status = f"{t.counterexamples} cex  best {t.best:.4g}  {t.rate():.2f} sims/s" + (
            f"  {t.errors} errors" if t.errors else ""
        )
        self._bar.update(t.done, status)

    def close(self) -> None:
        self._bar.close()


def progress_for(total: int, stream: Any = None) -> PlainProgress | RichProgress:
    """A rich bar when stderr is a terminal, plain lines otherwise."""
    stream = stream or sys.stderr
    if stream.isatty():
        return RichProgress(total)
    return PlainProgress(total, stream)
