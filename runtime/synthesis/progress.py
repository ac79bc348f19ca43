"""Synthesis progress on stderr: a rich bar on a terminal, a plain line per inner iteration
otherwise (what `cegis synth` and `cegis check` show while the search runs)."""

from __future__ import annotations

import sys


class SynthesisProgress:
    """A rich bar on a terminal (stderr), a plain line per inner iteration otherwise."""

    def __init__(self, total: int) -> None:
        self._bar = None
        if sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

            self._bar = Progress(
                TextColumn("synth"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[status]}"),
                console=Console(stderr=True),
            )
            self._task = self._bar.add_task("synth", total=total, status="")
            self._bar.start()

    def __call__(self, phase: str, done: int, total: int, best: float) -> None:
        status = f"{phase}: worst-case robustness {best:.4g}"
        if self._bar is not None:
            self._bar.update(self._task, completed=done, status=status)
        else:
            print(f"synth: inner iteration {done}/{total}, {status}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()
