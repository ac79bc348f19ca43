"""Check the units of an expression and compile it to cegis.runtime.expr nodes in SI.

Each expression gets a type: a dimension (`m`, `m/s`, `1` for rad and pure numbers), `bare` (a
number written without a unit: it takes the unit its context needs, e.g. `abs(d) <= 1.0`), `any`
(a name declared without a unit: not checked) or `bool` (a comparison).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from cegis.diagnostics import Span
from cegis.lang import ast
from cegis.lang.analysis import Symbol
from cegis.lang.context import Context, suggest
from cegis.lang.units import DIMENSIONLESS, Dim, UnitError, dim_text, div, mul, parse_unit, power
from cegis.runtime import expr as rx


@dataclass(frozen=True)
class Type:
    kind: str  # "dim", "bare", "any", "bool"
    dim: Dim = DIMENSIONLESS
    label: str = field(default="", compare=False)  # the unit as the user wrote it

    def show(self) -> str:
        if self.kind == "dim":
            return self.label or dim_text(self.dim)
        return {"bare": "a plain number", "any": "a value", "bool": "a comparison"}[self.kind]


ANY = Type("any")
BARE = Type("bare")
BOOL = Type("bool")


def of_dim(dim: Dim, label: str = "") -> Type:
    return Type("dim", dim, label or dim_text(dim))


def type_of_unit(text: str) -> Type:
    """The type of a value declared in unit `text` ("" or unreadable: unchecked)."""
    if not text or text == "name":
        return ANY
    try:
        unit = parse_unit(text)
    except UnitError:
        return ANY
    return of_dim(unit.dim, text)


@dataclass(frozen=True)
class Binding:
    """What a name in scope stands for: its type, the runtime name, its declaration."""

    type: Type
    name: str
    symbol: Symbol | None = None


class Scope:
    """The names an expression may use. `fallback` resolves names not in `bindings`
    (e.g. any free name in a formula given without signal declarations)."""

    def __init__(
        self,
        bindings: Mapping[str, Binding],
        what: str = "names",
        fallback: Callable[[str], Binding | None] | None = None,
    ) -> None:
        self.bindings = dict(bindings)
        self.what = what
        self.fallback = fallback

    def lookup(self, name: str) -> Binding | None:
        if name in self.bindings:
            return self.bindings[name]
        return self.fallback(name) if self.fallback else None


class ExprCompiler:
    """Compiles ast expressions in one scope, reporting into a Context."""

    def __init__(self, ctx: Context, scope: Scope) -> None:
        self.ctx = ctx
        self.scope = scope
        self.used: set[str] = set()

    def number(self, node: ast.Expr) -> tuple[rx.Expr, Type]:
        """A numeric expression (a comparison here is an error)."""
        out, t = self.compile(node)
        if t.kind == "bool":
            self.ctx.error(node.span, "E303", "expected a number, found a comparison")
            return out, ANY
        return out, t

    def condition(self, node: ast.Expr) -> rx.Expr:
        out, t = self.compile(node)
        if t.kind not in ("bool", "any"):
            self.ctx.error(
                node.span,
                "E303",
                f"expected a condition (a comparison), found {t.show()}",
                "compare it, e.g. x > 0",
            )
        return out

    def compile(self, node: ast.Expr) -> tuple[rx.Expr, Type]:
        match node:
            case ast.Number(_, value):
                return rx.Num(value), BARE
            case ast.Quantity(_, value, unit):
                try:
                    u = parse_unit(unit.text)
                except UnitError as error:
                    self.ctx.error(unit.span, "E301", str(error), _UNITS_HINT)
                    return rx.Num(value), ANY
                return rx.Num(value * u.scale), of_dim(u.dim, unit.text)
            case ast.NameRef(span, name, parts):
                # `ego.speed` refers to the agent ego: the reference spans its first part.
                return self._name(span, name, parts[0].span if len(parts) > 1 else span)
            case ast.UnaryOp(_, "+", arg):
                return self.number(arg)
            case ast.UnaryOp(_, "-", arg):
                out, t = self.number(arg)
                if isinstance(out, rx.Num):
                    return rx.Num(-out.value), t
                return rx.Unary("-", out), t
            case ast.UnaryOp(_, "not", arg):
                return rx.Unary("not", self.condition(arg)), BOOL
            case ast.BinOp(span, op, left, right):
                return self._binary(span, op, left, right)
            case ast.Comparison(span, op, left, right):
                lo, lt = self.number(left)
                ro, rt = self.number(right)
                self.unify(lt, rt, span, "compare", left, right)
                return rx.Compare(op, lo, ro), BOOL
            case ast.BoolOp(_, op, left, right):
                return rx.Logic(op, self.condition(left), self.condition(right)), BOOL
            case ast.IfExpr(span, cond, then, otherwise):
                c = self.condition(cond)
                to, tt = self.number(then)
                oo, ot = self.number(otherwise)
                return rx.IfElse(c, to, oo), self.unify(
                    tt, ot, span, "choose between", then, otherwise
                )
            case ast.CallExpr(span, fn, args):
                return self._call(span, fn, args)
            case ast.ListExpr(span, _):
                self.ctx.error(span, "E304", "a list [a, b] is not allowed here")
                return rx.Num(math.nan), ANY
            case ast.StringLit(span, _):
                self.ctx.error(span, "E304", "a string is not allowed here")
                return rx.Num(math.nan), ANY
        raise TypeError(f"not an expression: {node!r}")

    def _name(self, span: Span, name: str, refer_at: Span) -> tuple[rx.Expr, Type]:
        binding = self.scope.bindings.get(name)
        if binding is None and name in rx.CONSTANTS:
            return rx.Name(name), BARE
        if binding is None:
            binding = self.scope.lookup(name)
        if binding is None:
            hint = suggest(name, self.scope.bindings, self.scope.what)
            self.ctx.error(span, "E201", f"unknown name {name!r}", hint)
            return rx.Name(name), ANY
        if binding.symbol is not None:
            self.ctx.refer(refer_at, binding.symbol)
        self.used.add(name)
        return rx.Name(binding.name), binding.type

    def _binary(self, span: Span, op: str, left: ast.Expr, right: ast.Expr) -> tuple[rx.Expr, Type]:
        lo, lt = self.number(left)
        ro, rt = self.number(right)
        out = rx.Binary(op, lo, ro)
        if op in "+-":
            return out, self.unify(lt, rt, span, "add" if op == "+" else "subtract", left, right)
        if op == "^":
            return out, self._power(lt, rt, right)
        if "any" in (lt.kind, rt.kind):
            return out, ANY
        if lt.kind == "bare" and rt.kind == "bare":
            return out, BARE
        ld = lt.dim if lt.kind == "dim" else DIMENSIONLESS
        rd = rt.dim if rt.kind == "dim" else DIMENSIONLESS
        if op == "*":
            if lt.kind == "bare":
                return out, rt
            if rt.kind == "bare":
                return out, lt
            return out, of_dim(mul(ld, rd))
        if rt.kind == "bare":
            return out, lt
        return out, of_dim(div(ld, rd))

    def _power(self, base: Type, exponent: Type, node: ast.Expr) -> Type:
        if exponent.kind == "dim" and exponent.dim != DIMENSIONLESS:
            self.ctx.error(
                node.span, "E302", f"an exponent must be a plain number, not {exponent.show()}"
            )
            return ANY
        if base.kind != "dim" or base.dim == DIMENSIONLESS:
            return base
        value = _literal(node)
        if value is None:
            self.ctx.error(
                node.span,
                "E302",
                f"a value in {base.show()} can only be raised to a constant power",
            )
            return ANY
        dim = power(base.dim, value)
        if dim is None:
            self.ctx.error(node.span, "E302", f"{base.show()} ^ {value:g} is not a unit")
            return ANY
        return of_dim(dim)

    def _call(self, span: Span, fn: ast.Ident, args: tuple[ast.Expr, ...]) -> tuple[rx.Expr, Type]:
        if fn.name == "E":
            self.ctx.error(
                span,
                "E219",
                "E(...) is only allowed as the error term of a perception relation",
                "write `y = nominal + E(x1, x2)` in the surrogate's perceive block",
            )
            return rx.Num(math.nan), ANY
        if fn.name not in rx.FUNCTIONS:
            hint = suggest(fn.name, rx.FUNCTIONS, "functions")
            self.ctx.error(fn.span, "E205", f"unknown function {fn.name!r}", hint)
            for arg in args:
                self.compile(arg)
            return rx.Num(math.nan), ANY
        fewest, most = rx.FUNCTIONS[fn.name]
        if len(args) < fewest or (most is not None and len(args) > most):
            wanted = f"{fewest}" if fewest == most else f"at least {fewest}"
            self.ctx.error(span, "E206", f"{fn.name}() takes {wanted} argument(s), got {len(args)}")
            for arg in args:
                self.compile(arg)
            return rx.Num(math.nan), ANY
        compiled = [self.number(a) for a in args]
        out = rx.Call(fn.name, tuple(c for c, _ in compiled))
        types = [t for _, t in compiled]
        name = fn.name
        if name in ("abs",):
            return out, types[0]
        if name in ("min", "max", "clip", "hypot"):
            result = types[0]
            for node, t in zip(args[1:], types[1:], strict=True):
                result = self.unify(result, t, span, f"take {name}() of", args[0], node)
            return out, result
        if name == "sign":
            return out, BARE if types[0].kind == "bare" else of_dim(DIMENSIONLESS, "1")
        if name == "sqrt":
            t = types[0]
            if t.kind != "dim":
                return out, t
            dim = power(t.dim, 0.5)
            if dim is None:
                self.ctx.error(args[0].span, "E302", f"the square root of {t.show()} is not a unit")
                return out, ANY
            return out, of_dim(dim)
        if name == "atan2":
            self.unify(types[0], types[1], span, "take atan2() of", args[0], args[1])
            return out, of_dim(DIMENSIONLESS, "rad")
        # exp, log, sin, cos, tan, atan: a plain number or an angle in, a plain number out.
        t = types[0]
        if t.kind == "dim" and t.dim != DIMENSIONLESS:
            self.ctx.error(
                args[0].span,
                "E302",
                f"{name}() takes an angle or a plain number, not {t.show()}",
            )
        return out, BARE if t.kind == "bare" else of_dim(DIMENSIONLESS, "1")

    def unify(
        self, a: Type, b: Type, span: Span, verb: str, left: ast.Expr, right: ast.Expr
    ) -> Type:
        """The common type of two operands that must agree (sum, comparison, branches)."""
        if a.kind == "any" or b.kind == "any":  # unchecked: keep whichever side is known
            known = [t for t in (a, b) if t.kind == "dim"]
            return known[0] if known else ANY
        if a.kind == "bare":
            return b
        if b.kind == "bare" or a.dim == b.dim:
            return a
        joiner = "with" if verb == "compare" else "and"
        hint = f"{_brief(self.ctx, left)} is in {a.show()}, "
        hint += f"{_brief(self.ctx, right)} is in {b.show()}"
        self.ctx.error(span, "E302", f"cannot {verb} {a.show()} {joiner} {b.show()}", hint)
        return ANY


_UNITS_HINT = "units: m, cm, mm, km, s, ms, min, h, Hz, rad, deg, m/s, km/h, mph, m/s^2, 1/s"


def _brief(ctx: Context, node: ast.Expr) -> str:
    text = ctx.source(node.span, 40)
    return repr(text) if text else "one side"


def _literal(node: ast.Expr) -> float | None:
    match node:
        case ast.Number(_, value):
            return value
        case ast.UnaryOp(_, "-", arg):
            inner = _literal(arg)
            return None if inner is None else -inner
    return None


def constant(
    ctx: Context,
    node: ast.Expr,
    what: str,
    unit: Type | None = None,
    scale: float = 1.0,
) -> float | None:
    """The SI value of a constant expression (no names but pi and inf).

    A plain number is read in the context's unit (`scale` converts it to SI); a number with its
    own unit must have the dimension of `unit` when one is given.
    """
    compiler = ExprCompiler(ctx, Scope({}, "constants"))
    before = len(ctx.diagnostics)
    out, t = compiler.number(node)
    if len(ctx.diagnostics) > before:
        return None
    if rx.free_names(out) - set(rx.CONSTANTS):
        ctx.error(node.span, "E402", f"{what} must be a constant")
        return None
    if unit is not None and unit.kind == "dim" and t.kind == "dim" and t.dim != unit.dim:
        ctx.error(node.span, "E302", f"{what} must be in {unit.show()}, not {t.show()}")
        return None
    with np.errstate(all="ignore"):
        value = float(rx.evaluate(out, {}))
    if math.isnan(value):
        ctx.error(node.span, "E402", f"{what} is not a number")
        return None
    return value * scale if t.kind == "bare" else value
