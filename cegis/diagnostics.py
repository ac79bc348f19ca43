"""The one Diagnostic type: lint output, load errors and the language server all speak it.

Positions are 1-based lines and columns counted in characters (code points); the end is exclusive.
The language server converts them to LSP's 0-based UTF-16 positions.
"""

from __future__ import annotations

import traceback
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from enum import StrEnum


class Severity(StrEnum):
    ERROR = "error"
    WARNING = "warning"
    INFO = "info"


@dataclass(frozen=True)
class Span:
    """A region of a source file."""

    file: str
    line: int
    column: int
    end_line: int
    end_column: int


@dataclass(frozen=True)
class Diagnostic:
    """A finding about a source file: where, how bad, a stable code, what and how to fix."""

    file: str
    line: int
    column: int
    end_line: int
    end_column: int
    severity: Severity
    code: str
    message: str
    hint: str | None = None

    @classmethod
    def at(
        cls,
        span: Span,
        severity: Severity,
        code: str,
        message: str,
        hint: str | None = None,
    ) -> Diagnostic:
        return cls(
            span.file,
            span.line,
            span.column,
            span.end_line,
            span.end_column,
            severity,
            code,
            message,
            hint,
        )

    @property
    def span(self) -> Span:
        return Span(self.file, self.line, self.column, self.end_line, self.end_column)

    @property
    def is_error(self) -> bool:
        return self.severity is Severity.ERROR

    def format(self) -> str:
        """`file:line:col: severity[CODE]: message` (and the hint on the same line)."""
        text = f"{self.file}:{self.line}:{self.column}: {self.severity.value}[{self.code}]: "
        text += self.message
        if self.hint:
            text += f" (hint: {self.hint})"
        return text

    def to_json(self) -> dict:
        record = asdict(self)
        record["severity"] = self.severity.value
        return record


class CegisError(Exception):
    """A user-facing error: the CLI prints it as one line per diagnostic and exits with 2.

    Raise it with a message (for errors that have no source position, e.g. a bad flag) or with
    diagnostics (for errors in a file: loading a scenario, reading a CSV).
    """

    def __init__(self, message: str, diagnostics: Iterable[Diagnostic] = ()) -> None:
        super().__init__(message)
        self.diagnostics: tuple[Diagnostic, ...] = tuple(diagnostics)

    def lines(self) -> list[str]:
        if self.diagnostics:
            return [d.format() for d in self.diagnostics]
        return [str(self)]


def describe_failure(error: BaseException) -> str:
    """One line for an exception that ended a piece of work (an episode, a worker): a
    CegisError's message, or any other exception's type and message and where it was raised."""
    if isinstance(error, CegisError):
        return str(error)
    last = traceback.extract_tb(error.__traceback__)[-1:]
    where = f" at {last[0].filename}:{last[0].lineno}" if last else ""
    return f"{type(error).__name__}: {error}{where}"
