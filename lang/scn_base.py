"""State and helpers shared by the parts of the .scn checker (see lang.scn).

The checker is one pass split by topic: lang.scn_world (parameters, world, agents, perception,
observe), lang.scn_control (the controller template), lang.scn_surrogate (the surrogate model)
and lang.scn_settings; this module holds what they share: declared names, scopes that keep a
broken declaration from cascading into unknown-name errors, the imported specs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from cegis.diagnostics import Span
from cegis.lang import ast
from cegis.lang.analysis import Symbol
from cegis.lang.context import Context, suggest
from cegis.lang.exprs import (
    ANY,
    Binding,
    ExprCompiler,
    Scope,
    Type,
    constant,
    of_dim,
)
from cegis.lang.mtl import MtlModule, bounded_depth
from cegis.lang.units import TIME, UnitError, parse_unit
from cegis.runtime import expr as rx
from cegis.runtime import scenario as sc
from cegis.runtime.mtl.formula import Spec, signals
from cegis.runtime.plugin import WorldInfo
from cegis.runtime.registry import Registry, registry

# (imported path as written, span of the path) -> checked module, or None when unreadable
ImportLoader = Callable[[str, Span], MtlModule | None]


class CheckerBase:
    """What every part of the .scn checker reads and writes."""

    def __init__(self, ctx: Context, load_import: ImportLoader) -> None:
        self.ctx = ctx
        self.load_import = load_import
        self.registry: Registry = registry()
        self.names: dict[str, Symbol] = {}  # every declared name but signals (clashes)
        self.params: dict[str, tuple[sc.Param, Type, Symbol]] = {}
        self.used_params: set[str] = set()
        self.signals: dict[str, tuple[str, Type, Symbol]] = {}
        self.specs: dict[str, tuple[Spec, Symbol, ast.ImportDecl]] = {}
        self.required: set[str] = set()
        self.read_signals: set[str] = set()  # by the required specs
        self.agents: dict[str, tuple[sc.AgentSpec, Symbol]] = {}
        self.outputs: dict[str, tuple[sc.PerceptionBinding, Type, Symbol]] = {}
        self.controls: dict[str, tuple[Type, Symbol]] = {}
        self.controller_states: dict[str, tuple[Type, Symbol]] = {}
        self.unread_states: dict[str, Symbol] = {}  # read by neither the law nor an update
        self.observe: dict[str, tuple[rx.Expr, Type, Symbol]] = {}
        self.world_info: WorldInfo | None = None
        self.world = sc.WorldSpec("", {})
        self.states: dict[str, Type] = {}
        self.actuators: dict[str, Type] = {}  # ego's, for the surrogate dynamics
        self.poisoned: set[str] = set()  # declared, but broken: uses are not errors
        self.refused: set[str] = set()  # "<owner>.<property>" values with an error
        self.imports_failed = False
        self.scenario: sc.Scenario | None = None

    # ------------------------------------------------------------ helpers

    def _declare(self, ident: ast.Ident, kind: str, detail: str) -> Symbol | None:
        if ident.name in self.names:
            first = self.names[ident.name]
            self.ctx.error(
                ident.span,
                "E202",
                f"{ident.name!r} is already declared (as a {first.kind})",
                f"first declared at line {first.span.line}",
            )
            return None
        symbol = self.ctx.declare(ident.name, kind, ident.span, detail)
        self.names[ident.name] = symbol
        return symbol

    def _scope(self, bindings: dict[str, Binding], what: str) -> Scope:
        """A scope in which names whose declaration was broken resolve silently (no cascade)."""

        def broken(name: str) -> Binding | None:
            if name in self.poisoned or name.split(".")[0] in self.poisoned:
                return Binding(ANY, name)
            return None

        return Scope(bindings, what, broken)

    def _param_scope(self) -> Scope:
        return self._scope(
            {n: Binding(t, n, s) for n, (_, t, s) in self.params.items()}, "parameters"
        )

    def _compile(
        self, scope: Scope, node: ast.Expr, want: Type | None = None, what: str = "the value"
    ) -> tuple[rx.Expr, Type]:
        compiler = ExprCompiler(self.ctx, scope)
        out, t = compiler.number(node)
        if scope.what == "parameters":
            self.used_params |= compiler.used
        if want is not None and want.kind == "dim" and t.kind == "dim" and t.dim != want.dim:
            self.ctx.error(node.span, "E302", f"{what} must be in {want.show()}, not {t.show()}")
        return out, t

    def _time(self, node: ast.StepDecl | ast.TerminateDecl | None, what: str) -> float | None:
        if node is None:
            return None
        value = constant(self.ctx, node.value, what, of_dim(TIME, "s"))
        if value is not None and not (0 < value < math.inf):
            self.ctx.error(node.value.span, "E401", f"{what} must be a positive time")
            return None
        return value

    def _unit(self, node: ast.UnitText | None) -> tuple[str, float, Type]:
        if node is None:
            return "", 1.0, ANY
        try:
            unit = parse_unit(node.text)
        except UnitError as error:
            self.ctx.error(node.span, "E301", str(error))
            return "", 1.0, ANY
        return unit.text, unit.scale, of_dim(unit.dim, unit.text)

    # ------------------------------------------------------------ imports and specs

    def _import(self, node: ast.ImportDecl) -> None:
        module = self.load_import(node.path, node.path_span)
        if module is None:
            self.imports_failed = True
            return
        for name, entry in module.signals.items():
            if name in self.signals and self.signals[name][0] != entry[0]:
                self.ctx.error(
                    node.path_span,
                    "E202",
                    f"signal {name!r} is declared with another unit in an earlier import",
                )
            self.signals.setdefault(name, entry)
        for name, (spec, symbol) in module.specs.items():
            if name in self.specs:
                self.ctx.error(
                    node.path_span, "E202", f"spec {name!r} is also declared by an earlier import"
                )
                continue
            self.specs[name] = (spec, symbol, node)

    def _spec(self, ident: ast.Ident) -> Spec | None:
        if ident.name not in self.specs:
            if self.imports_failed:
                return None
            self.ctx.error(
                ident.span,
                "E220",
                f"unknown spec {ident.name!r}",
                suggest(ident.name, self.specs, "imported specs")
                or "import the .mtl file that declares it",
            )
            return None
        spec, symbol, _ = self.specs[ident.name]
        self.ctx.refer(ident.span, symbol)
        self.required.add(ident.name)
        return spec

    def _require_all(
        self,
        nodes: list[ast.RequireDecl],
        step: float | None,
        horizon: float | None,
        modelled: bool = True,
    ) -> tuple[Spec, ...]:
        """phi_S; without a surrogate (already an error) the signals its states would define are
        not reported again."""
        provided = {
            **{n: t for n, (_, t, _) in self.observe.items()},
            **{n: t for n, (_, t, _) in self.outputs.items()},
            **{n: t for n, (t, _) in self.controls.items()},
            **{n: t for n, (t, _) in self.controller_states.items()},
            **self.states,
        }
        specs = []
        for node in nodes:
            for ident in node.names:
                spec = self._spec(ident)
                if spec is None:
                    continue
                if modelled:
                    self._spec_signals(
                        ident,
                        spec,
                        provided,
                        "the scenario",
                        "define it in an `observe` block, as a surrogate state or as a state of "
                        "the controller",
                    )
                self._depth(ident, spec, step, horizon)
                specs.append(spec)
        return tuple(specs)

    def _spec_signals(
        self, ident: ast.Ident, spec: Spec, provided: dict[str, Type], who: str, hint: str
    ) -> None:
        self.read_signals |= signals(spec.formula)
        for name in sorted(signals(spec.formula) - set(rx.CONSTANTS)):
            if name not in provided:
                self.ctx.error(
                    ident.span,
                    "E221",
                    f"spec {spec.name!r} reads signal {name!r}, which {who} does not define",
                    hint,
                )
                continue
            declared = self.signals.get(name)
            have = provided[name]
            if (
                declared
                and declared[1].kind == "dim"
                and have.kind == "dim"
                and declared[1].dim != have.dim
            ):
                self.ctx.error(
                    ident.span,
                    "E302",
                    f"signal {name!r} is declared in {declared[1].show()} but "
                    f"{who}'s {name} is in {have.show()}",
                )

    def _depth(
        self, ident: ast.Ident, spec: Spec, step: float | None, horizon: float | None
    ) -> None:
        if step is None or horizon is None:
            return
        depth = bounded_depth(spec.formula, step)
        if depth > horizon + 1e-9:
            self.ctx.warning(
                ident.span,
                "W604",
                f"spec {spec.name!r} looks {depth:g} s ahead but episodes last {horizon:g} s",
                "its time bounds cannot all be met within the horizon",
            )

    def _unused(self) -> None:
        for name, (_, _, node) in self.specs.items():
            if name not in self.required:
                self.ctx.warning(
                    node.path_span, "W605", f"spec {name!r} of {node.path} is never required"
                )
        for name, (_, _, symbol) in self.params.items():
            if name not in self.used_params:
                self.ctx.warning(symbol.span, "W602", f"parameter {name!r} is never used")
        for name, symbol in self.unread_states.items():
            if name not in self.read_signals:
                self.ctx.warning(
                    symbol.span,
                    "W611",
                    f"controller state {name!r} is read by neither the law, another state's "
                    "update nor a required spec",
                )
        for name, (_, _, symbol) in self.observe.items():
            if name not in self.read_signals:
                self.ctx.warning(
                    symbol.span, "W606", f"observed signal {name!r} is read by no required spec"
                )


def keyword(node: Any) -> str:
    return {
        ast.ScenarioDecl: "scenario",
        ast.WorldDecl: "world",
        ast.StepDecl: "step",
        ast.TerminateDecl: "terminate",
        ast.ControllerDecl: "controller",
        ast.SurrogateDecl: "surrogate",
        ast.StateDecl: "state",
        ast.DynamicsBlock: "dynamics",
        ast.RequireDecl: "require",
    }.get(type(node), getattr(node, "kind", "statement"))


def top(ctx: Context) -> Span:
    return Span(ctx.file, 1, 1, 1, 2)
