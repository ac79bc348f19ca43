"""Text -> lark parse tree, with layout, readable syntax errors and per-statement recovery.

The grammars are lang/*.lark (common.lark is read together with mtl.lark or scn.lark).
Layout: a newline ends a statement unless it is inside brackets or the next line starts with a
word or operator that cannot start a statement (`then`, `else`, `and`, `+`, ...); deeper
indentation opens a block. A syntax error is reported in words, the statement it lies in is
blanked out, and the file is parsed again, so each broken statement gets one error and the
statements around it are still read.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken
from lark.lexer import TerminalDef

from cegis.diagnostics import Diagnostic, Severity, Span
from cegis.lang.units import UNITS

GRAMMARS = Path(__file__).parent
MAX_ERRORS = 25
MAX_DEPTH = 200  # levels of a statement's syntax tree (a sum of n terms has n - 1)
_LOCK = threading.Lock()  # the postlexer keeps per-parse state

# A line starting with one of these continues the previous line.
CONTINUATION = {
    "then",
    "else",
    "and",
    "or",
    "implies",
    "->",
    "until",
    "since",
    "+",
    "-",
    "*",
    "/",
    "^",
    "<",
    "<=",
    ">",
    ">=",
    "==",
    "!=",
}
_OPEN, _CLOSE = ("(", "["), (")", "]")

# How terminals read in a message.
_WORDS = {
    "NAME": "a name",
    "NUMBER": "a number",
    "QUANTITY": "a number",
    "STRING": 'a quoted path ("...")',
    "_NL": "the end of the line",
    "$END": "the end of the file",
    "_INDENT": "an indented block",
    "_DEDENT": "the end of the block",
    "CMP": "a comparison",
}
_OPERATORS = {"PLUS", "MINUS", "STAR", "SLASH", "CIRCUMFLEX", "CMP"}
_CONNECTIVES = {"AND", "OR", "IMPLIES", "UNTIL", "SINCE", "ARROW"}


def one_line_end(text: str) -> str:
    """`text` with every line end ("\\r\\n", or a lone "\\r" as old Macs write) as "\\n": line
    numbers then agree with an editor's, which counts all three (LSP)."""
    return text.replace("\r\n", "\n").replace("\r", "\n")


def grammar_text(language: str) -> str:
    """The full grammar of "mtl" or "scn": common.lark followed by the language's own file."""
    common = (GRAMMARS / "common.lark").read_text(encoding="utf-8")
    return common + "\n" + (GRAMMARS / f"{language}.lark").read_text(encoding="utf-8")


@cache
def parser(language: str) -> Lark:
    """The LALR parser of "mtl" or "scn" (built once per process)."""
    starts = ["start", "formula_only"] if language == "mtl" else ["start"]
    return Lark(
        grammar_text(language),
        parser="lalr",
        lexer="basic",
        start=starts,
        propagate_positions=True,
        maybe_placeholders=True,
        postlex=Layout(),
    )


@cache
def keywords(language: str) -> tuple[str, ...]:
    """The reserved words of a language, from its grammar."""
    words = {
        t.pattern.value
        for t in parser(language).terminals
        if t.pattern.type == "str" and t.pattern.value.isidentifier()
    }
    return tuple(sorted(words))


class LayoutError(Exception):
    """An indentation that matches no enclosing block."""

    def __init__(self, token: Token) -> None:
        super().__init__("indentation does not match any enclosing block")
        self.token = token


class Layout:
    """lark postlexer: statement ends, continuation lines, INDENT/DEDENT, bracket tracking."""

    always_accept = ("_NL",)

    def __init__(self) -> None:
        self.brackets: list[Token] = []
        self.history: list[Token] = []

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        self.brackets = []
        self.history = []
        indents = [0]
        pending: Token | None = None
        last: Token | None = None
        first = True
        for token in stream:
            if token.type == "_NL":
                if not self.brackets:
                    pending = token
                continue
            if first and token.column and token.column > 1:
                pending = Token.new_borrow_pos("_NL", "\n" + " " * (token.column - 1), token)
            first = False
            if pending is not None:
                if token.type != "NAME" and token.value in CONTINUATION:
                    pending = None
                else:
                    if last is not None:
                        yield self._keep(pending)
                    yield from self._indentation(pending, token, indents)
                    pending = None
            if token.value in _OPEN and token.type != "STRING":
                self.brackets.append(token)
            elif token.value in _CLOSE and token.type != "STRING" and self.brackets:
                self.brackets.pop()
            last = token
            yield self._keep(token)
        if last is not None:
            yield self._keep(_after("_NL", last))
        for _ in indents[1:]:
            yield _after("_DEDENT", last) if last else Token("_DEDENT", "", 0, 1, 1, 1, 1, 0)

    def _keep(self, token: Token) -> Token:
        self.history = [*self.history[-3:], token]
        return token

    def _indentation(self, newline: Token, nxt: Token, indents: list[int]) -> Iterator[Token]:
        text = str(newline.value)
        # A tab advances to the next multiple of 8 columns, as in Python.
        width = len(text[text.rfind("\n") + 1 :].expandtabs(8)) if "\n" in text else indents[-1]
        if width > indents[-1]:
            indents.append(width)
            yield self._keep(Token.new_borrow_pos("_INDENT", "", nxt))
            return
        while width < indents[-1]:
            indents.pop()
            yield self._keep(Token.new_borrow_pos("_DEDENT", "", nxt))
        if width != indents[-1]:
            raise LayoutError(nxt)


def _after(kind: str, token: Token) -> Token:
    """A zero-width token just after `token` (the end of the last line)."""
    line, column = token.end_line or token.line, token.end_column or token.column
    end = token.end_pos if token.end_pos is not None else 0
    return Token(kind, "", end, line, column, line, column, end)


@dataclass
class ParseResult:
    """A parse tree of the text with the broken statements blanked out (None if nothing is
    left to read), and one diagnostic per broken statement."""

    tree: Tree | None
    diagnostics: list[Diagnostic]


def parse(text: str, language: str, file: str, start: str = "start") -> ParseResult:
    """Parse `text` of "mtl" or "scn"; never raises on malformed input."""
    lark = parser(language)
    diagnostics: list[Diagnostic] = []
    lines = text.split("\n")
    with _LOCK:
        return _parse(lark, lines, file, start, diagnostics)


def _parse(
    lark: Lark, lines: list[str], file: str, start: str, diagnostics: list[Diagnostic]
) -> ParseResult:
    while True:
        try:
            tree = lark.parse("\n".join(lines), start=start)
            deep = _too_deep(tree, file, lines)
            if deep is None:
                return ParseResult(tree, diagnostics)
            diagnostic, first, last = deep
        except (UnexpectedInput, LayoutError) as error:
            diagnostic, first, last = _explain(error, lark, lines, file)
        diagnostics.append(diagnostic)
        if start != "start" or len(diagnostics) >= MAX_ERRORS:
            return ParseResult(None, diagnostics)
        if not _blank(lines, first, last):
            return ParseResult(None, diagnostics)


def _too_deep(tree: Tree, file: str, lines: list[str]) -> tuple[Diagnostic, int, int] | None:
    """E106 at the first statement whose syntax tree is deeper than MAX_DEPTH (the checker and
    the runtime walk trees recursively), pointing into it at the part that is too deep, with
    the lines of the statement; None when none is."""
    statements = [c for c in tree.children if isinstance(c, Tree)] if tree.data == "start" else []
    for statement in statements or [tree]:
        depths = _depths(statement)
        if depths[id(statement)] <= MAX_DEPTH:
            continue
        inner = [c for c in statement.children if isinstance(c, Tree)]
        deepest = max(inner, key=lambda c: depths[id(c)]) if inner else statement
        meta = deepest.meta if not deepest.meta.empty else statement.meta
        span = Span(file, meta.line, meta.column, meta.line, meta.column + 1)
        diagnostic = Diagnostic.at(
            span,
            Severity.ERROR,
            "E106",
            f"this is nested {depths[id(statement)]} levels deep; at most {MAX_DEPTH} can be "
            "checked (each operator of a chain such as a + b + c counts one level)",
            "split it, e.g. into named specs or several lines of the law",
        )
        return diagnostic, *_statement(lines, statement.meta.line, statement.meta.line)
    return None


def _depths(root: Tree) -> dict[int, int]:
    """The depth of every subtree of `root` (a leaf tree is 1), by id, without recursion."""
    depths: dict[int, int] = {}
    stack: list[tuple[Tree, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        children = [c for c in node.children if isinstance(c, Tree)]
        if done:
            depths[id(node)] = 1 + max((depths[id(c)] for c in children), default=0)
        else:
            stack.append((node, True))
            stack += [(c, False) for c in children]
    return depths


def _explain(
    error: Exception, lark: Lark, lines: list[str], file: str
) -> tuple[Diagnostic, int, int]:
    """The diagnostic of a parse error and the lines (1-based, inclusive) of its statement."""
    layout: Layout = lark.options.postlex
    terminals = {t.name: t for t in lark.terminals}
    if isinstance(error, LayoutError):
        line, column = _position(error.token, lines)
        span = Span(file, line, column, line, column + 1)
        diagnostic = Diagnostic.at(
            span,
            Severity.ERROR,
            "E104",
            "this indentation matches no enclosing block",
            "indent every line of a block by the same amount",
        )
        return diagnostic, *_statement(lines, line, line)
    if isinstance(error, UnexpectedCharacters):
        line, column = error.line, error.column
        char = lines[line - 1][column - 1] if column - 1 < len(lines[line - 1]) else "?"
        span = Span(file, line, column, line, column + 1)
        hint = 'a path is written in double quotes on one line: "file.mtl"' if char == '"' else None
        diagnostic = Diagnostic.at(
            span, Severity.ERROR, "E102", f"unexpected character {char!r}", hint
        )
        return diagnostic, *_statement(lines, line, line)
    assert isinstance(error, UnexpectedToken)
    token = error.token
    line, column = _position(token, lines)
    open_brackets = [b for b in layout.brackets if b.line is not None and b.line < line]
    if open_brackets or (token.type in ("$END", "_NL", "_DEDENT") and layout.brackets):
        bracket = (open_brackets or layout.brackets)[0]
        b_line, b_col = bracket.line, bracket.column
        span = Span(file, b_line, b_col, b_line, b_col + 1)
        closer = ")" if bracket.value == "(" else "]"
        diagnostic = Diagnostic.at(
            span,
            Severity.ERROR,
            "E103",
            f"this {bracket.value!r} is never closed",
            f"add {closer!r}",
        )
        first_on_line = not lines[line - 1][: column - 1].strip()
        last = line - 1 if first_on_line and line > b_line else line
        return diagnostic, *_statement(lines, b_line, max(last, b_line))
    previous = _previous(layout, token)
    if (
        token.type == "NAME"
        and previous is not None
        and previous.type == "NUMBER"
        and previous.line == token.line
    ):
        span = Span(file, line, column, line, column + len(token.value))
        message = (
            f"unexpected {_found(token)} after a number: expected {_expected(error, terminals)}"
        )
        units = ", ".join(UNITS)
        hint = _FOREIGN.get(str(token)) or (
            f"if {token.value!r} is meant as a unit, it is unknown; units are {units}; "
            "to multiply, write *"
        )
        diagnostic = Diagnostic.at(span, Severity.ERROR, "E101", message, hint)
        return diagnostic, *_statement(lines, line, line)
    width = max(1, len(str(token.value))) if token.type not in ("_NL", "$END") else 1
    span = Span(file, line, column, line, column + width)
    message = f"unexpected {_found(token)}: expected {_expected(error, terminals)}"
    first, last = _statement(lines, line, line)
    hint = _hint(token, lines[first - 1])
    diagnostic = Diagnostic.at(span, Severity.ERROR, "E101", message, hint)
    return diagnostic, first, last


# Operators of other tools (RTAMT, Scenic) that users try, and the statement forms.
_FOREIGN = {
    "iff": "there is no iff: write (a implies b) and (b implies a)",
    "xor": "there is no xor: write (a or b) and not (a and b)",
    "rise": "rise/fall are not supported",
    "fall": "rise/fall are not supported",
    "G": "write always",
    "F": "write eventually",
    "H": "write historically",
    "O": "write once",
    "U": "write until",
}
_FORMS = {
    "signal": "signal NAME : UNIT",
    "spec": "spec NAME = FORMULA",
    "param": "param NAME = Range(low, high) UNIT (or Options([...]), Normal(mean, std, low, high))",
    "controller": "controller NAME(p in [low, high] UNIT = initial, ...), the law indented below",
    "next": "next STATE = EXPRESSION, in a controller that declares `state STATE : UNIT = INITIAL`",
    "require": "require SPEC, ...: names of specs from an imported .mtl file",
    "falsify": "falsify KEY VALUE, KEY VALUE, ...",
    "synthesize": "synthesize KEY VALUE, KEY VALUE, ...",
    "learn": "learn KEY VALUE, KEY VALUE, ...",
    "certify": "certify n WORLDS, confidence C",
    "world": "world NAME with PROPERTY VALUE, with ...",
    "perception": "perception MODULE -> OUTPUT",
    "terminate": "terminate after TIME",
    "import": 'import "FILE.mtl"',
}


def _hint(token: Token, statement: str) -> str | None:
    """A hint for a syntax error: an operator of another tool, or the statement's form."""
    if token.type == "NAME" and str(token) in _FOREIGN:
        return _FOREIGN[str(token)]
    words = statement.split()
    return _FORMS.get(words[0]) if words else None


def _position(token: Token, lines: list[str]) -> tuple[int, int]:
    if token.line is None or token.column is None:
        return len(lines), len(lines[-1]) + 1
    return token.line, token.column


def _previous(layout: Layout, token: Token) -> Token | None:
    for i, seen in enumerate(layout.history):
        if seen is token and i > 0:
            return layout.history[i - 1]
    return None


_FOUND = {
    "_NL": "end of line",
    "$END": "end of file",
    "_INDENT": "indentation",
    "_DEDENT": "end of the indented block",
}
# Words that start a top-level statement: such a line ends any bracket left open above it.
_STATEMENT_WORDS = re.compile(
    r"(signal|spec|scenario|import|world|step|terminate|param|perception|controller|observe"
    r"|surrogate|require|falsify|synthesize|learn|certify)\b"
)


def _found(token: Token) -> str:
    if token.type in _FOUND:
        return _FOUND[token.type]
    if token.type == "NAME":
        return f"name {token.value!r}"
    if token.type in ("NUMBER", "QUANTITY"):
        return f"number {token.value}"
    return repr(str(token.value))


_RANK = {"')'": 0, "']'": 0, "an operator": 1, "a name": 2, "a number": 3, "'('": 4}


def _expected(error: UnexpectedToken, terminals: dict[str, TerminalDef]) -> str:
    """What the parser would have accepted, in words, most useful first."""
    names = set(error.accepts or error.expected)
    words = set()
    if names & {"STAR", "SLASH", "CIRCUMFLEX", "CMP"}:
        # Mid-expression: an operator is what is missing; the connectives that could also
        # follow only lengthen the message.
        words.add("an operator")
        names -= _OPERATORS | _CONNECTIVES
    for name in names:
        if name in _WORDS:
            words.add(_WORDS[name])
        elif name in terminals and terminals[name].pattern.type == "str":
            words.add(repr(terminals[name].pattern.value))
        else:
            words.add(name.lower())
    ordered = sorted(words, key=lambda w: (_RANK.get(w, 6 if w.startswith("the end") else 5), w))
    if len(ordered) > 6:
        ordered = [*ordered[:5], "..."]
    if len(ordered) == 1:
        return ordered[0]
    if ordered[-1] == "...":
        return ", ".join(ordered[:-1]) + ", ..."
    return ", ".join(ordered[:-1]) + " or " + ordered[-1]


_CONT_LINE = re.compile(r"\s*(then\b|else\b|and\b|or\b|implies\b|until\b|since\b|->|[-+*/^<>=!])")


def _statement(lines: list[str], first: int, last: int) -> tuple[int, int]:
    """The lines of the statement holding lines first..last: back over continuation lines,
    forward over the lines indented deeper than its first line."""
    depths = _bracket_depths(lines)
    start = max(1, min(first, len(lines)))
    while start > 1 and (depths[start - 1] > 0 or _CONT_LINE.match(lines[start - 1])):
        start -= 1
        while start > 1 and not _code(lines[start - 1]):
            start -= 1
    base = _indent(lines[start - 1])
    end = max(start, min(last, len(lines)))
    while end < len(lines):
        nxt = lines[end]
        if _code(nxt) and _indent(nxt) <= base and depths[end] == 0:
            break
        end += 1
    return start, end


def _code(line: str) -> bool:
    stripped = line.strip()
    return bool(stripped) and not stripped.startswith("#")


def _indent(line: str) -> int:
    expanded = line.expandtabs(8)
    return len(expanded) - len(expanded.lstrip())


def _bracket_depths(lines: list[str]) -> list[int]:
    """Bracket depth at the start of each line (strings and comments skipped)."""
    depths, depth = [], 0
    for line in lines:
        if _STATEMENT_WORDS.match(line):
            depth = 0
        depths.append(depth)
        in_string = False
        for char in line:
            if char == '"':
                in_string = not in_string
            elif in_string:
                continue
            elif char == "#":
                break
            elif char in _OPEN:
                depth += 1
            elif char in _CLOSE:
                depth = max(0, depth - 1)
    return depths


def _blank(lines: list[str], first: int, last: int) -> bool:
    """Blank out lines first..last (keeping positions); False if they were blank already."""
    changed = False
    for i in range(first - 1, min(last, len(lines))):
        blank = " " * len(lines[i])
        if lines[i] != blank:
            lines[i] = blank
            changed = True
    return changed
