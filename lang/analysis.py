"""What the editor sees of a document: diagnostics, declared symbols and resolved references.

`analyze(text, file, read=...)` (below) is the one entry point `cegis lint` and `cegis lsp` share.
`read(path)` returns the text of another file (an imported .mtl), so that an editor's unsaved
buffers are seen; by default files are read from disk.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from cegis.diagnostics import Diagnostic, Span


@dataclass(frozen=True)
class Symbol:
    """A declared name.

    kind: "scenario", "signal", "spec", "param", "agent", "perception", "controller",
    "controller_param", "control", "state", "observe".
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
