"""What the editor sees of a document: diagnostics, declared symbols and resolved references.

`analyze(text, file, read=...)` (below) is the one entry point `cegis lint` and `cegis lsp` share.
`read(path)` returns the text of another file (an imported .mtl), so that an editor's unsaved
buffers are seen; by default files are read from disk.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from cegis.diagnostics import Diagnostic, Severity, Span


@dataclass(frozen=True)
class Symbol:
    """A declared name.

    kind: "scenario", "signal", "spec", "param", "agent", "perception", "controller",
    "controller_param", "control", "controller_state", "state", "observe".
    `span` is the span of the name in its declaration; `detail` is the hover text, e.g.
    "param d0 = Range(-0.4, 0.4) m" or "signal d : m".
    """

    name: str
    kind: str
    span: Span
    detail: str


@dataclass(frozen=True)
class Reference:
    """A use of a name at `span`, resolved to its declaration (possibly in another file)."""

    span: Span
    symbol: Symbol


@dataclass
class Analysis:
    """The result of analysing one document."""

    file: str
    diagnostics: list[Diagnostic] = field(default_factory=list)
    symbols: list[Symbol] = field(default_factory=list)  # declared in this document
    references: list[Reference] = field(default_factory=list)
    scope: list[Symbol] = field(default_factory=list)  # every name usable here, imports included


def analyze(text: str, file: str, read: Callable[[str], str | None] | None = None) -> Analysis:
    """Diagnostics, symbols, references and scope of one .scn or .mtl document.

    Never raises: malformed text of any kind comes back as diagnostics. `read(path)` gives the
    text of an imported file (an editor passes its open buffers); by default disk is read.
    """
    from cegis.lang.loader import check_text, read_disk

    try:
        checked = check_text(text, file, read or read_disk)
    except Exception as error:  # a bug must not take the editor down: report it in place
        internal = Diagnostic(
            file, 1, 1, 1, 2, Severity.ERROR, "E999", f"internal error: {error!r}"
        )
        return Analysis(file, [internal])
    ctx = checked.ctx
    scope = list(ctx.symbols)
    seen = {(s.name, s.kind) for s in scope}
    for symbol in checked.imported:
        if (symbol.name, symbol.kind) not in seen:
            scope.append(symbol)
            seen.add((symbol.name, symbol.kind))
    diagnostics = sorted(ctx.diagnostics, key=lambda d: (d.line, d.column))
    return Analysis(file, diagnostics, list(ctx.symbols), list(ctx.references), scope)
