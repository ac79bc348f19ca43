"""What a check of one document collects: diagnostics, declared symbols, resolved references."""

from __future__ import annotations

import difflib
from collections.abc import Iterable

from cegis.diagnostics import Diagnostic, Severity, Span
from cegis.lang.analysis import Reference, Symbol


class Context:
    """The findings of checking one file; `text` is its source (for hover details)."""

    def __init__(self, file: str, text: str) -> None:
        self.file = file
        self.text = text
        self.lines = text.split("\n")
        self.diagnostics: list[Diagnostic] = []
        self.symbols: list[Symbol] = []
        self.references: list[Reference] = []

    def error(self, span: Span, code: str, message: str, hint: str | None = None) -> None:
        self.diagnostics.append(Diagnostic.at(span, Severity.ERROR, code, message, hint))

    def unknown(
        self, span: Span, code: str, what: str, name: str, known: Iterable[str], plural: str
    ) -> None:
        """The error for a name that is none of `known`: `unknown <what> 'name'`, with a
        did-you-mean hint (or the list of the `plural` there are, when nothing is close)."""
        self.error(span, code, f"unknown {what} {name!r}", suggest(name, known, plural))

    def warning(self, span: Span, code: str, message: str, hint: str | None = None) -> None:
        self.diagnostics.append(Diagnostic.at(span, Severity.WARNING, code, message, hint))

    def note(self, span: Span, code: str, message: str, hint: str | None = None) -> None:
        self.diagnostics.append(Diagnostic.at(span, Severity.INFO, code, message, hint))

    @property
    def failed(self) -> bool:
        return any(d.is_error for d in self.diagnostics)

    def declare(self, name: str, kind: str, span: Span, detail: str) -> Symbol:
        symbol = Symbol(name, kind, span, detail)
        self.symbols.append(symbol)
        return symbol

    def refer(self, span: Span, symbol: Symbol) -> None:
        self.references.append(Reference(span, symbol))

    def source(self, span: Span, limit: int = 160) -> str:
        """The text of a span in this file (joined onto one line, shortened to `limit`)."""
        if span.file != self.file:
            return ""
        rows = self.lines[span.line - 1 : span.end_line]
        if not rows:
            return ""
        if len(rows) == 1:
            text = rows[0][span.column - 1 : span.end_column - 1]
        else:
            parts = [rows[0][span.column - 1 :], *rows[1:-1], rows[-1][: span.end_column - 1]]
            text = " ".join(p.strip() for p in parts)
        text = " ".join(text.split())
        return text if len(text) <= limit else text[: limit - 3] + "..."


def suggest(name: str, candidates: Iterable[str], what: str = "") -> str | None:
    """A did-you-mean hint, or the list of what is allowed when nothing is close. Dotted names
    are compared by their last part (`moon_road` is not close to `pybullet.cone_blockade` for
    the `pybullet.` they would share)."""
    options = sorted(set(candidates))
    last = lambda text: text.rsplit(".", 1)[-1]  # noqa: E731
    close = difflib.get_close_matches(last(name), [last(o) for o in options], n=1, cutoff=0.6)
    if close:
        full = [o for o in options if last(o) == close[0]]
        best = max(full, key=lambda o: difflib.SequenceMatcher(None, name, o).ratio())
        return f"did you mean {best!r}?"
    if options and len(options) <= 12:
        return f"{what or 'known names'}: {', '.join(options)}"
    return None
