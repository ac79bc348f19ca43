"""Synthesis progress on stderr: a rich bar on a terminal, a plain line per inner iteration
otherwise (what `cegis synth` and `cegis check` show while the search runs)."""

from __future__ import annotations

import sys

from cegis.runtime.progress import TerminalBar


class SynthesisProgress:
    """A rich bar on a terminal (stderr), a plain line per inner iteration otherwise."""

    def __init__(self, total: int) -> None:
        self._bar = TerminalBar("synth", total) if sys.stderr.isatty() else None

    def __call__(self, phase: str, done: int, total: int, best: float) -> None:
        status = f"{phase}: worst-case robustness {best:.4g}"
        if self._bar is not None:
            self._bar.update(done, status)
        else:
            print(f"synth: inner iteration {done}/{total}, {status}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
