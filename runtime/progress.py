"""The one terminal progress bar (rich, on stderr) that campaigns and synthesis show; each
prints plain lines instead when stderr is not a terminal."""

from __future__ import annotations


class TerminalBar:
    """`label`, a bar, done/total and a status text, redrawn in place on stderr."""

    def __init__(self, label: str, total: int) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

        self._progress = Progress(
            TextColumn(label),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[status]}"),
            console=Console(stderr=True),
        )
        self._task = self._progress.add_task(label, total=total, status="")
        self._progress.start()

    def update(self, done: int, status: str) -> None:
        self._progress.update(self._task, completed=done, status=status)

    def close(self) -> None:
        self._progress.stop()
