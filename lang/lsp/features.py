"""The answers to LSP requests, computed from one document's Analysis (pure functions).

The server looks up the Analysis and the text; everything here is a plain function of them, so it
is tested without a client. Spans in other files (an imported .mtl) are turned into locations by
`locate`, which the server supplies because only it knows the other files' texts and URIs.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from lsprotocol import types

from cegis.diagnostics import Diagnostic, Severity, Span
from cegis.lang.analysis import Analysis, Symbol
from cegis.lang.lsp.positions import LineIndex, contains

if TYPE_CHECKING:
    from cegis.runtime.plugin import Quantity
    from cegis.runtime.registry import Registry

Locate = Callable[[Span], types.Location | None]

SEVERITIES = {
    Severity.ERROR: types.DiagnosticSeverity.Error,
    Severity.WARNING: types.DiagnosticSeverity.Warning,
    Severity.INFO: types.DiagnosticSeverity.Information,
}

# Symbol.kind -> (completion item kind, document symbol kind)
KINDS: dict[str, tuple[types.CompletionItemKind, types.SymbolKind]] = {
    "scenario": (types.CompletionItemKind.Module, types.SymbolKind.Module),
    "signal": (types.CompletionItemKind.Variable, types.SymbolKind.Variable),
    "spec": (types.CompletionItemKind.Interface, types.SymbolKind.Interface),
    "param": (types.CompletionItemKind.Constant, types.SymbolKind.Constant),
    "agent": (types.CompletionItemKind.Class, types.SymbolKind.Object),
    "perception": (types.CompletionItemKind.Property, types.SymbolKind.Property),
    "controller": (types.CompletionItemKind.Class, types.SymbolKind.Class),
    "controller_param": (types.CompletionItemKind.TypeParameter, types.SymbolKind.TypeParameter),
    "control": (types.CompletionItemKind.Field, types.SymbolKind.Field),
    "controller_state": (types.CompletionItemKind.Variable, types.SymbolKind.Variable),
    "state": (types.CompletionItemKind.Variable, types.SymbolKind.Variable),
    "observe": (types.CompletionItemKind.Variable, types.SymbolKind.Variable),
}
_DEFAULT_KIND = (types.CompletionItemKind.Text, types.SymbolKind.Variable)


def to_diagnostics(analysis: Analysis, index: LineIndex) -> list[types.Diagnostic]:
    """The diagnostics of the analysed document itself, in LSP form."""
    return [_diagnostic(d, index) for d in analysis.diagnostics if d.file == analysis.file]


def _diagnostic(diagnostic: Diagnostic, index: LineIndex) -> types.Diagnostic:
    message = diagnostic.message
    if diagnostic.hint:
        message += f" (hint: {diagnostic.hint})"
    return types.Diagnostic(
        range=index.range(diagnostic.span),
        severity=SEVERITIES.get(diagnostic.severity, types.DiagnosticSeverity.Error),
        code=diagnostic.code,
        source="cegis",
        message=message,
    )


def _innermost(spans: Iterable[tuple[Span, Symbol]], line: int, column: int):
    """The (span, symbol) whose span holds the position and is the shortest."""
    found = [(span, symbol) for span, symbol in spans if contains(span, line, column)]
    if not found:
        return None
    return min(found, key=lambda item: (item[0].end_line - item[0].line, _width(item[0])))


def _width(span: Span) -> int:
    return span.end_column - span.column if span.line == span.end_line else 1 << 30


def symbol_at(analysis: Analysis, line: int, column: int) -> tuple[Span, Symbol] | None:
    """The name under the cursor: a resolved use first, else a declaration of this document."""
    own = [(s.span, s) for s in analysis.symbols if s.span.file == analysis.file]
    used = [(r.span, r.symbol) for r in analysis.references if r.span.file == analysis.file]
    return _innermost(used, line, column) or _innermost(own, line, column)


def hover(analysis: Analysis, index: LineIndex, line: int, column: int) -> types.Hover | None:
    """The declaration of the name under the cursor, e.g. `param d0 = Range(-0.4, 0.4) m`."""
    found = symbol_at(analysis, line, column)
    if found is None:
        return None
    span, symbol = found
    text = f"```{language_of(symbol.span.file)}\n{symbol.detail}\n```"
    if symbol.span.file != analysis.file:
        text += f"\n\n{symbol.kind} of `{_basename(symbol.span.file)}`, line {symbol.span.line}"
    else:
        text += f"\n\n{symbol.kind.replace('_', ' ')}"
    return types.Hover(
        contents=types.MarkupContent(kind=types.MarkupKind.Markdown, value=text),
        range=index.range(span),
    )


_MEMBER = re.compile(r"\b([A-Za-z_]\w*)\.([A-Za-z_]\w*)")


def member_hover(
    analysis: Analysis, index: LineIndex, line: int, column: int, names: Names
) -> types.Hover | None:
    """What `ego.lane_offset` or `road.heading` under the cursor reads: the observable's unit and
    meaning, from the registry (the owner's kind from its `new Kind` declaration)."""
    text = index.lines[line - 1] if 1 <= line <= len(index.lines) else ""
    for match in _MEMBER.finditer(text):
        if not match.start() < column <= match.end() + 1:
            continue
        owner, member = match.groups()
        doc = _observables(owner, _unique(analysis.scope), names).get(member)
        if doc is None:
            return None
        where = Span(analysis.file, line, match.start() + 1, line, match.end() + 1)
        value = f"```{language_of(analysis.file)}\n{owner}.{member}\n```\n\n{doc}"
        return types.Hover(
            contents=types.MarkupContent(kind=types.MarkupKind.Markdown, value=value),
            range=index.range(where),
        )
    return None


def language_of(file: str) -> str:
    """The language of a file name or URI: "mtl" or "scn"."""
    return "mtl" if file.lower().endswith(".mtl") else "scn"


def _basename(path: str) -> str:
    return re.split(r"[\\/]", path)[-1]


def definition(analysis: Analysis, line: int, column: int, locate: Locate) -> list[types.Location]:
    """Where the name under the cursor is declared (possibly in an imported file)."""
    found = symbol_at(analysis, line, column)
    if found is None:
        return []
    location = locate(found[1].span)
    return [location] if location is not None else []


_IMPORT = re.compile(r'^\s*import\s+"([^"\n]*)"')


def import_at(line_text: str, column: int) -> str | None:
    """The path of an `import "..."` whose quoted text holds the 1-based `column`, as written."""
    match = _IMPORT.match(line_text)
    if match and match.start(1) <= column <= match.end(1) + 1:
        return match.group(1)
    return None


# Symbol kinds shown inside the nearest preceding declaration of another kind in the outline.
PARENTS = {
    "controller_param": "controller",
    "control": "controller",
    "controller_state": "controller",
}


def document_symbols(analysis: Analysis, index: LineIndex) -> list[types.DocumentSymbol]:
    """The names this document declares, in the order they appear; a controller's parameters
    control laws and state inside it."""
    own = sorted(
        (s for s in analysis.symbols if s.span.file == analysis.file),
        key=lambda s: (s.span.line, s.span.column),
    )
    result: list[types.DocumentSymbol] = []
    last: dict[str, types.DocumentSymbol] = {}  # the latest symbol of each kind
    for symbol in own:
        where = index.range(symbol.span)
        item = types.DocumentSymbol(
            name=symbol.name or "?",
            kind=KINDS.get(symbol.kind, _DEFAULT_KIND)[1],
            range=where,
            selection_range=where,
            detail=symbol.detail,
        )
        parent = last.get(PARENTS.get(symbol.kind, ""))
        if parent is None:
            result.append(item)
        else:
            parent.children = [*(parent.children or ()), item]
            parent.range = types.Range(start=parent.range.start, end=where.end)
        last[symbol.kind] = item
    return result


@dataclass(frozen=True)
class Names:
    """The registry's names a scenario can use, for completion after `world`, `new`, `perception`
    and `<agent>.`: name -> one-line documentation."""

    worlds: Mapping[str, str]
    agent_kinds: Mapping[str, str]
    perception: Mapping[str, str]
    observables: Mapping[str, Mapping[str, str]]  # agent kind or "road"/"cones"... -> name -> doc


NO_NAMES = Names({}, {}, {}, {})


def registry_names(registry: Registry) -> Names:
    """The completion names of a runtime registry (its worlds, agent kinds, perception modules
    and the observables of each agent kind and world object such as `road`)."""
    observables: dict[str, dict[str, str]] = {
        kind.name: {q.name: _quantity_doc(q) for q in kind.observables}
        for kind in registry.agent_kinds.values()
    }
    for world in registry.worlds.values():
        for quantity in world.observables:
            owner, _, name = quantity.name.partition(".")
            if name:
                observables.setdefault(owner, {})[name] = _quantity_doc(quantity)
    return Names(
        worlds={name: info.doc for name, info in registry.worlds.items()},
        agent_kinds={name: info.doc for name, info in registry.agent_kinds.items()},
        perception={
            name: f"estimates {info.estimates} ({info.unit or 'no unit'}): {info.doc}"
            for name, info in registry.perception.items()
        },
        observables=observables,
    )


def _quantity_doc(quantity: Quantity) -> str:
    unit = f"[{quantity.unit}]" if quantity.unit else "[no unit]"
    return f"{unit} {quantity.doc}".strip()


_WORLD = re.compile(r"^\s*world\s+[\w.]*$")
_NEW = re.compile(r"\bnew\s+\w*$")
_PERCEPTION = re.compile(r"^\s*perception\s+\w*$")
_REQUIRE = re.compile(r"^\s*require\b[\w\s,]*$")
_ATTRIBUTE = re.compile(r"\b(\w+)\.\w*$")
_AGENT_KIND = re.compile(r"\bnew\s+(\w+)")
_SETTING_LINE = re.compile(r"^\s*(falsify|synthesize|learn|certify)\s(.*)$")
_AFTER_QUANTITY = re.compile(r"((?<![\w.])\d+\.?\d*(?:[eE][-+]?\d+)?|[)\]])[ \t]*[A-Za-z_]*$")


def completion(
    analysis: Analysis,
    line_text: str,
    keywords: Iterable[str],
    names: Names,
    functions: Iterable[str] = (),
    units: Mapping[str, str] | None = None,
) -> list[types.CompletionItem]:
    """What can be typed at the end of `line_text` (the line up to the cursor).

    After `world`, `new` and `perception`: the registry's names; after `require`: the specs in
    scope; on a settings line (`falsify`, `synthesize`, `learn`, `certify`): its keys (and a
    key's choices after it); after `<name>.`: that agent's (or world object's) observables; in a
    comment: nothing; elsewhere the keywords, the names in scope and the expression functions,
    led by the `units` (name -> meaning) right after a number or a closing bracket.
    """
    if "#" in line_text:
        return []
    if _WORLD.search(line_text):
        return _items(names.worlds, types.CompletionItemKind.Module)
    if _NEW.search(line_text):
        return _items(names.agent_kinds, types.CompletionItemKind.Class)
    if _PERCEPTION.search(line_text):
        return _items(names.perception, types.CompletionItemKind.Module)
    setting_line = _SETTING_LINE.match(line_text)
    if setting_line:
        return _setting_items(setting_line.group(1), setting_line.group(2))
    scope = _unique(analysis.scope)
    if _REQUIRE.search(line_text):
        return [_symbol_item(s) for s in scope if s.kind == "spec"]
    attribute = _ATTRIBUTE.search(line_text)
    if attribute:
        return _items(
            _observables(attribute.group(1), scope, names), types.CompletionItemKind.Field
        )
    items = []
    if units and _AFTER_QUANTITY.search(line_text):
        items = _items(units, types.CompletionItemKind.Unit)
        for item in items:
            item.sort_text = f"0{item.label}"
    items += [_symbol_item(s) for s in scope]
    taken = {s.name for s in scope}
    for name in functions:
        if name not in taken:
            taken.add(name)
            items.append(types.CompletionItem(label=name, kind=types.CompletionItemKind.Function))
    for word in keywords:
        if word not in taken:
            taken.add(word)
            items.append(types.CompletionItem(label=word, kind=types.CompletionItemKind.Keyword))
    return items


def _setting_items(kind: str, rest: str) -> list[types.CompletionItem]:
    """The keys of a settings statement not yet given, or the choices of the key just typed."""
    from dataclasses import fields

    from cegis.lang.scn_settings import SETTINGS

    keys = {f.name: f for f in fields(SETTINGS[kind])}
    *done, current = rest.split(",")
    words = current.split()
    typing_key = not words or (len(words) == 1 and not current.endswith((" ", "\t")))
    if typing_key:
        given = {part.split()[0] for part in done if part.split()}
        return [
            types.CompletionItem(
                label=name,
                kind=types.CompletionItemKind.Property,
                detail=f"{kind} setting (default {f.default})",
            )
            for name, f in keys.items()
            if name not in given
        ]
    if words[0] in keys and len(words) <= 2 - current.endswith((" ", "\t")):
        from cegis.runtime.settings import choices as allowed

        choices = allowed(keys[words[0]].metadata) or ()
        return [
            types.CompletionItem(label=c, kind=types.CompletionItemKind.EnumMember) for c in choices
        ]
    return []


def _unique(symbols: Iterable[Symbol]) -> list[Symbol]:
    seen: dict[str, Symbol] = {}
    for symbol in symbols:
        seen.setdefault(symbol.name, symbol)
    return list(seen.values())


def _observables(target: str, scope: list[Symbol], names: Names) -> Mapping[str, str]:
    for symbol in scope:
        if symbol.name == target and symbol.kind == "agent":
            kind = _AGENT_KIND.search(symbol.detail)
            return names.observables.get(kind.group(1), {}) if kind else {}
    return names.observables.get(target, {})


def _items(table: Mapping[str, str], kind: types.CompletionItemKind) -> list[types.CompletionItem]:
    return [
        types.CompletionItem(label=name, kind=kind, documentation=doc or None)
        for name, doc in table.items()
    ]


def _symbol_item(symbol: Symbol) -> types.CompletionItem:
    return types.CompletionItem(
        label=symbol.name,
        kind=KINDS.get(symbol.kind, _DEFAULT_KIND)[0],
        detail=symbol.detail,
    )
