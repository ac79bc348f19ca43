"""Check a .mtl file (or one formula) and compile it to cegis.runtime.mtl.formula objects.

Signals are declared with units; every name in a spec must be a declared signal (or, standing
alone, the name of a spec declared above it, which is inlined); both sides of a comparison
must agree in unit; time bounds are constants in a time unit (a plain number is seconds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from cegis.lang import ast
from cegis.lang.analysis import Symbol
from cegis.lang.context import Context, suggest
from cegis.lang.exprs import ANY, Binding, ExprCompiler, Scope, Type, constant, of_dim
from cegis.lang.units import TIME, UnitError, dim_text, parse_unit
from cegis.runtime.mtl import formula as f


@dataclass
class MtlModule:
    """A checked .mtl file: its signals and specs with their declarations."""

    path: str
    signals: dict[str, tuple[str, Type, Symbol]] = field(default_factory=dict)
    specs: dict[str, tuple[f.Spec, Symbol]] = field(default_factory=dict)

    def spec_file(self) -> f.SpecFile:
        return f.SpecFile(
            self.path,
            {name: unit for name, (unit, _, _) in self.signals.items()},
            tuple(spec for spec, _ in self.specs.values()),
        )


def check_mtl(tree: ast.MtlFile, ctx: Context) -> MtlModule:
    """Check every statement of a parsed .mtl file; findings go to `ctx`."""
    module = MtlModule(ctx.file)
    used: set[str] = set()
    for statement in tree.statements:
        if isinstance(statement, ast.SignalDecl):
            _signal(statement, ctx, module)
    scope = Scope(
        {n: Binding(t, n, s) for n, (_, t, s) in module.signals.items()},
        "declared signals",
    )
    earlier: dict[str, tuple[f.Formula, Symbol]] = {}  # the specs a later spec may name
    for statement in tree.statements:
        if isinstance(statement, ast.SpecDecl):
            name = statement.name.name
            if name in module.specs or name in module.signals:
                first = (
                    module.specs[name][1] if name in module.specs else module.signals[name][2]
                ).span
                ctx.error(
                    statement.name.span,
                    "E202",
                    f"{name!r} is declared twice",
                    f"first declared at line {first.line}",
                )
                continue
            compiler = FormulaCompiler(ctx, scope, earlier)
            formula = compiler.compile(statement.formula)
            used |= compiler.used
            detail = f"spec {name} = {ctx.source(statement.formula.span)}"
            symbol = ctx.declare(name, "spec", statement.name.span, detail)
            module.specs[name] = (f.Spec(name, formula), symbol)
            earlier[name] = (formula, symbol)
    for name, (_, _, symbol) in module.signals.items():
        if name not in used:
            ctx.warning(symbol.span, "W601", f"signal {name!r} is declared but no spec uses it")
    return module


def _signal(node: ast.SignalDecl, ctx: Context, module: MtlModule) -> None:
    name = node.name.name
    if name in module.signals:
        first = module.signals[name][2].span
        ctx.error(
            node.name.span,
            "E202",
            f"signal {name!r} is declared twice",
            f"first declared at line {first.line}",
        )
        return
    unit, t = "", ANY
    if node.unit is not None:
        try:
            parsed = parse_unit(node.unit.text)
            unit, t = parsed.text, of_dim(parsed.dim, parsed.text)
        except UnitError as error:
            ctx.error(node.unit.span, "E301", str(error))
    detail = f"signal {name} : {unit}" if unit else f"signal {name} (no unit: not checked)"
    symbol = ctx.declare(name, "signal", node.name.span, detail)
    module.signals[name] = (unit, t, symbol)


class FormulaCompiler:
    """Compiles formula nodes; `specs` are the specs a bare name may refer to."""

    def __init__(
        self,
        ctx: Context,
        scope: Scope,
        specs: dict[str, tuple[f.Formula, Symbol]] | None = None,
    ) -> None:
        self.ctx = ctx
        self.exprs = ExprCompiler(ctx, scope)
        self.specs = specs or {}

    @property
    def used(self) -> set[str]:
        return self.exprs.used

    def compile(self, node: ast.FormulaNode) -> f.Formula:
        match node:
            case ast.FConst(_, value):
                return f.Const(value)
            case ast.FCompare(span, op, left, right):
                lo, lt = self.exprs.number(left)
                ro, rt = self.exprs.number(right)
                self.exprs.unify(lt, rt, span, "compare", left, right)
                self._plain_vs_unit(left, lt, right, rt)
                self._plain_vs_unit(right, rt, left, lt)
                return f.Predicate(lo, op, ro)
            case ast.FName(span, expr):
                return self._name(span, expr)
            case ast.FNot(_, arg):
                return f.Not(self.compile(arg))
            case ast.FBool(_, op, left, right):
                kinds = {"and": f.And, "or": f.Or, "implies": f.Implies}
                return kinds[op](self.compile(left), self.compile(right))
            case ast.FUnaryTemporal(_, op, bounds, arg):
                inner = self.compile(arg)
                if op == "next":
                    return f.Next(inner)
                if op == "prev":
                    return f.Previous(inner)
                kinds = {
                    "always": f.Always,
                    "eventually": f.Eventually,
                    "historically": f.Historically,
                    "once": f.Once,
                }
                return kinds[op](inner, self.interval(bounds))
            case ast.FBinaryTemporal(_, op, bounds, left, right):
                kind = f.Until if op == "until" else f.Since
                return kind(self.compile(left), self.compile(right), self.interval(bounds))
        raise TypeError(f"not a formula: {node!r}")

    def _plain_vs_unit(self, plain: ast.Expr, pt: Type, other: ast.Expr, ot: Type) -> None:
        """Warn when `v <= 50` compares a signal declared in km/h with a plain number: the
        number is read in SI (m/s), which is rarely what was meant."""
        if pt.kind != "bare" or ot.kind != "dim" or not isinstance(other, ast.NameRef):
            return
        try:
            scale = parse_unit(ot.label).scale
        except UnitError:
            return
        if not math.isclose(scale, 1.0):
            si = dim_text(ot.dim)
            self.ctx.warning(
                plain.span,
                "W608",
                f"{other.name} is declared in {ot.label}, but this plain number is read in {si}",
                f"write the unit: {self.ctx.source(plain.span)} {ot.label}",
            )

    def _name(self, span, expr: ast.Expr) -> f.Formula:
        if isinstance(expr, ast.NameRef) and expr.name in self.specs:
            formula, symbol = self.specs[expr.name]
            self.ctx.refer(expr.span, symbol)
            return formula
        if isinstance(expr, ast.NameRef) and self.exprs.scope.lookup(expr.name) is not None:
            self.exprs.compile(expr)
            self.ctx.error(
                span,
                "E203",
                f"signal {expr.name!r} is not a formula",
                f"compare it, e.g. {expr.name} > 0",
            )
            return f.Const(True)
        if isinstance(expr, ast.NameRef):
            names = [*self.specs, *self.exprs.scope.bindings]
            self.ctx.error(
                span,
                "E201",
                f"unknown spec or signal {expr.name!r}",
                suggest(expr.name, names, "specs and signals"),
            )
            return f.Const(True)
        self.exprs.compile(expr)
        self.ctx.error(
            span, "E203", "an expression is not a formula", "compare it, e.g. abs(x) <= 1"
        )
        return f.Const(True)

    def interval(self, bounds: ast.Bounds | None) -> f.Interval:
        if bounds is None:
            return f.UNBOUNDED
        seconds = of_dim(TIME, "s")
        low = constant(self.ctx, bounds.low, "a time bound", seconds)
        high = constant(self.ctx, bounds.high, "a time bound", seconds)
        if low is None or high is None:
            return f.UNBOUNDED
        if low < 0 or high < 0:
            self.ctx.error(bounds.span, "E401", "time bounds cannot be negative")
            return f.UNBOUNDED
        if low > high:
            self.ctx.error(
                bounds.span,
                "E401",
                f"the time window [{low:g}, {high:g}] s is empty",
                "write the smaller bound first",
            )
            return f.UNBOUNDED
        if math.isinf(low):
            self.ctx.error(bounds.span, "E401", "the lower time bound must be finite")
            return f.UNBOUNDED
        return f.Interval(low, high)


def bounded_depth(formula: f.Formula, dt: float) -> float:
    """Seconds of trace the value at t = 0 needs beyond t, counting finite bounds only
    (an unbounded operator counts its lower bound: it accepts a trace of any length)."""
    match formula:
        case f.Always(arg, iv) | f.Eventually(arg, iv):
            return (iv.hi if iv.bounded else iv.lo) + bounded_depth(arg, dt)
        case f.Until(left, right, iv):
            reach = iv.hi if iv.bounded else iv.lo
            return reach + max(bounded_depth(left, dt), bounded_depth(right, dt))
        case f.Next(arg):
            return dt + bounded_depth(arg, dt)
    return max((bounded_depth(c, dt) for c in f.children(formula)), default=0.0)
