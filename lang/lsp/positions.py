"""Positions: our 1-based (line, column) in code points <-> LSP's 0-based (line, character).

LSP counts `character` in the code units of the negotiated position encoding: UTF-16 by default
(an emoji is two units), UTF-8 or UTF-32 if the client asks for them. Lines end at "\\n",
"\\r\\n" or "\\r" (cegis.lang.syntax.one_line_end), as LSP and the parser count them. Positions
outside the text are clamped to it, never an error.
"""

from __future__ import annotations

from lsprotocol import types

from cegis.diagnostics import Span
from cegis.lang.syntax import one_line_end

UTF8 = "utf-8"
UTF16 = "utf-16"
UTF32 = "utf-32"


def units(text: str, encoding: str = UTF16) -> int:
    """The length of `text` in the code units of `encoding`."""
    if encoding == UTF32:
        return len(text)
    if encoding == UTF8:
        return len(text.encode("utf-8", "surrogatepass"))
    return len(text) + sum(1 for char in text if ord(char) > 0xFFFF)


def _width(char: str, encoding: str) -> int:
    if encoding == UTF32:
        return 1
    code = ord(char)
    if encoding == UTF8:
        return 1 if code < 0x80 else 2 if code < 0x800 else 3 if code < 0x10000 else 4
    return 2 if code > 0xFFFF else 1


class LineIndex:
    """The lines of one text, for converting positions in both directions."""

    def __init__(self, text: str, encoding: str = UTF16) -> None:
        self.lines = one_line_end(text).split("\n")
        self.encoding = encoding if encoding in (UTF8, UTF16, UTF32) else UTF16

    def to_lsp(self, line: int, column: int) -> types.Position:
        """The LSP position of 1-based `line`, `column` (code points)."""
        if line < 1:
            return types.Position(line=0, character=0)
        if line > len(self.lines):
            last = self.lines[-1]
            return types.Position(line=len(self.lines) - 1, character=units(last, self.encoding))
        text = self.lines[line - 1]
        prefix = text[: min(max(column - 1, 0), len(text))]
        return types.Position(line=line - 1, character=units(prefix, self.encoding))

    def from_lsp(self, position: types.Position) -> tuple[int, int]:
        """The 1-based (line, column) in code points of an LSP position.

        A `character` inside a surrogate pair (or a UTF-8 sequence) moves to the next code point.
        """
        if position.line < 0:
            return 1, 1
        if position.line >= len(self.lines):
            return len(self.lines), len(self.lines[-1]) + 1
        text = self.lines[position.line]
        count = 0
        for index, char in enumerate(text):
            if count >= position.character:
                return position.line + 1, index + 1
            count += _width(char, self.encoding)
        return position.line + 1, len(text) + 1

    def range(self, span: Span) -> types.Range:
        """The LSP range of a span of this text (end exclusive in both)."""
        start = self.to_lsp(span.line, span.column)
        end = self.to_lsp(span.end_line, span.end_column)
        if (end.line, end.character) < (start.line, start.character):
            end = start
        return types.Range(start=start, end=end)


def contains(span: Span, line: int, column: int) -> bool:
    """Whether 1-based `line`, `column` lies in `span`, its end included (a cursor right after a
    name is still on it)."""
    return (span.line, span.column) <= (line, column) <= (span.end_line, span.end_column)
