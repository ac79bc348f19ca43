"""The front end's entry points: text -> checked document; files -> compiled runtime objects.

`check_text` is shared by `load`, `load_specs`, `cegis lint` and the language server's
`analyze`: parse (with recovery), build the syntax tree, check, and compile. When a file has
syntax errors only those are reported (the checker still runs to find symbols for the editor),
so one typo never cascades into a page of unknown names.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

from cegis.diagnostics import CegisError, Diagnostic, Severity, Span
from cegis.files import FileError, NotText, read_text
from cegis.lang.analysis import Symbol
from cegis.lang.build import build
from cegis.lang.context import Context
from cegis.lang.exprs import ANY, Binding, Scope, type_of_unit
from cegis.lang.mtl import FormulaCompiler, MtlModule, check_mtl
from cegis.lang.scn import ScnChecker
from cegis.lang.syntax import one_line_end, parse
from cegis.runtime.mtl.formula import Formula, SpecFile
from cegis.runtime.scenario import Scenario

# path -> its text; None (or a FileError saying why) when it cannot be read
Reader = Callable[[str], str | None]


@dataclass
class Checked:
    """One checked document: findings, what it declares and sees, and what it compiles to."""

    ctx: Context
    module: MtlModule | None = None
    scenario: Scenario | None = None
    imported: list[Symbol] = field(default_factory=list)


def language_of(file: str) -> str:
    return "mtl" if str(file).endswith(".mtl") else "scn"


def read_disk(path: str) -> str:
    """A file's text through the one reader (regular files only, size-limited, UTF-8);
    a FileError says why it cannot be read."""
    return read_text(path)


def check_text(
    text: str, file: str, read: Reader = read_disk, language: str | None = None
) -> Checked:
    """Parse, check and compile the text of a .mtl or .scn document (lines may end in
    "\\n", "\\r\\n" or "\\r", as LSP allows)."""
    language = language or language_of(file)
    text = one_line_end(text)
    try:
        return _check_text(text, file, read, language)
    except RecursionError:
        ctx = Context(file, text)
        ctx.diagnostics.append(too_deep(file))
        return Checked(ctx)


def too_deep(file: str) -> Diagnostic:
    return Diagnostic(
        file, 1, 1, 1, 2, Severity.ERROR, "E106",
        "expressions are nested too deeply (several hundred levels)",
        "split the expression, e.g. into named specs",
    )  # fmt: skip


def _check_text(text: str, file: str, read: Reader, language: str) -> Checked:
    ctx = Context(file, text)
    parsed = parse(text, language, file)
    result = Checked(ctx)
    if parsed.tree is None:
        ctx.diagnostics.extend(parsed.diagnostics)
        return result
    tree = build(parsed.tree, text, file, language)
    work = Context(file, text) if parsed.diagnostics else ctx
    if language == "mtl":
        result.module = check_mtl(tree, work)
    else:
        imports = _Imports(ctx, file, read)
        checker = ScnChecker(work, imports.load)
        checker.check(tree)
        if checker.scenario is not None:
            result.scenario = replace(checker.scenario, imports=tuple(imports.paths))
        result.imported = imports.symbols
    if parsed.diagnostics:
        ctx.diagnostics.extend(parsed.diagnostics)
        ctx.symbols, ctx.references = work.symbols, work.references
        result.scenario = None
    return result


class _Imports:
    """Reads and checks the .mtl files a scenario imports (relative to the scenario)."""

    def __init__(self, ctx: Context, file: str, read: Reader) -> None:
        self.ctx = ctx
        self.base = os.path.dirname(file)
        self.read = read
        self.symbols: list[Symbol] = []
        self.paths: list[Path] = []  # every file read, in order

    def load(self, path: str, span: Span) -> MtlModule | None:
        full = os.path.normpath(os.path.join(self.base, path))
        if not path.endswith(".mtl"):
            self.ctx.error(span, "E207", f"can only import .mtl files, not {path!r}")
            return None
        try:
            text = self.read(full)
        except FileError as error:
            self.ctx.error(span, "E207", f"cannot import {full}: {error.reason}", _IMPORT_HINT)
            return None
        if text is None:
            self.ctx.error(span, "E207", f"cannot read {full}", _IMPORT_HINT)
            return None
        self.paths.append(Path(full))
        checked = check_text(text, full, self.read, "mtl")
        errors = [d for d in checked.ctx.diagnostics if d.is_error]
        if errors:
            first = errors[0]  # its position and code only: never the other file's text
            self.ctx.error(
                span,
                "E208",
                f"{path} has {len(errors)} error(s)",
                f"the first is {first.code} at {first.line}:{first.column}; "
                f"run `cegis lint {full}`",
            )
        self.symbols += checked.ctx.symbols
        return None if errors else checked.module  # None: its specs are not reported unknown


def _errors(checked: Checked, what: str) -> CegisError:
    errors = sorted(
        (d for d in checked.ctx.diagnostics if d.is_error), key=lambda d: (d.line, d.column)
    )
    return CegisError(f"{checked.ctx.file}: {len(errors)} error(s) in {what}", errors)


_IMPORT_HINT = "paths are relative to this file"


def _read_file(path: str | os.PathLike[str]) -> str:
    try:
        return read_text(path)
    except NotText as error:
        diagnostic = not_utf8(str(path))
        raise CegisError(diagnostic.format(), [diagnostic]) from error


def not_utf8(file: str) -> Diagnostic:
    return Diagnostic(file, 1, 1, 1, 2, Severity.ERROR, "E105", "the file is not UTF-8 text")


def load(path: str | os.PathLike[str]) -> Scenario:
    """The compiled, checked scenario of a .scn file (its imports read relative to it).

    Raises CegisError with every error found.
    """
    file = str(path)
    checked = check_text(_read_file(file), file, read_disk, "scn")
    if checked.scenario is None or checked.ctx.failed:
        raise _errors(checked, "the scenario")
    return checked.scenario


def load_specs(path: str | os.PathLike[str]) -> SpecFile:
    """The compiled specs of a .mtl file; raises CegisError with every error found."""
    file = str(path)
    checked = check_text(_read_file(file), file, read_disk, "mtl")
    if checked.module is None or checked.ctx.failed:
        raise _errors(checked, "the specs")
    return checked.module.spec_file()


def parse_formula(
    text: str, signals: Mapping[str, str] | None = None, *, file: str = "<formula>"
) -> Formula:
    """One formula in .mtl syntax (RTAMT's STL syntax included) -> a runtime formula.

    Free names are signals: with `signals` (name -> unit, "" for none) every name must be one
    of them and units are checked; without it any name is a signal of unchecked unit.
    Raises CegisError with positioned diagnostics.
    """
    try:
        return _parse_formula(text, signals, file)
    except RecursionError:
        diagnostic = too_deep(file)
        raise CegisError(diagnostic.format(), [diagnostic]) from None


def _parse_formula(text: str, signals: Mapping[str, str] | None, file: str) -> Formula:
    ctx = Context(file, text)
    parsed = parse(text, "mtl", file, start="formula_only")
    if parsed.tree is None or parsed.diagnostics:
        raise CegisError(parsed.diagnostics[0].format(), parsed.diagnostics)
    node = build(parsed.tree, text, file, "mtl")
    if signals is None:
        scope = Scope({}, "signals", fallback=lambda name: Binding(ANY, name))
    else:
        scope = Scope({n: Binding(type_of_unit(u), n) for n, u in signals.items()}, "signals")
    formula = FormulaCompiler(ctx, scope).compile(node)
    errors = [d for d in ctx.diagnostics if d.is_error]
    if errors:
        raise CegisError(errors[0].format(), errors)
    return formula
