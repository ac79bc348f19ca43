"""MTL formula objects: what lang/ compiles a .mtl spec to and what the monitors evaluate.

Time bounds are in seconds; a monitor turns them into samples for its sampling period.
Predicates compare two expressions of the expression language (cegis.runtime.expr).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cegis.runtime.expr import Expr, free_names
from cegis.runtime.expr import to_text as expr_text


@dataclass(frozen=True)
class Interval:
    """A closed time window [lo, hi] in seconds; hi may be math.inf (unbounded)."""

    lo: float = 0.0
    hi: float = math.inf

    @property
    def bounded(self) -> bool:
        return math.isfinite(self.hi)


UNBOUNDED = Interval()


@dataclass(frozen=True)
class Const:
    value: bool


@dataclass(frozen=True)
class Predicate:
    """`left op right` with op in <, <=, >, >=, ==, !=; robustness e.g. right - left for <=."""

    left: Expr
    op: str
    right: Expr


@dataclass(frozen=True)
class Not:
    arg: Formula


@dataclass(frozen=True)
class And:
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Or:
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Implies:
    left: Formula
    right: Formula


@dataclass(frozen=True)
class Always:
    arg: Formula
    interval: Interval = UNBOUNDED


@dataclass(frozen=True)
class Eventually:
    arg: Formula
    interval: Interval = UNBOUNDED


@dataclass(frozen=True)
class Until:
    left: Formula
    right: Formula
    interval: Interval = UNBOUNDED


@dataclass(frozen=True)
class Next:
    arg: Formula


@dataclass(frozen=True)
class Historically:
    arg: Formula
    interval: Interval = UNBOUNDED


@dataclass(frozen=True)
class Once:
    arg: Formula
    interval: Interval = UNBOUNDED


@dataclass(frozen=True)
class Since:
    left: Formula
    right: Formula
    interval: Interval = UNBOUNDED


@dataclass(frozen=True)
class Previous:
    arg: Formula


Formula = (
    Const
    | Predicate
    | Not
    | And
    | Or
    | Implies
    | Always
    | Eventually
    | Until
    | Next
    | Historically
    | Once
    | Since
    | Previous
)


@dataclass(frozen=True)
class Spec:
    """A named specification from a .mtl file."""

    name: str
    formula: Formula


def children(formula: Formula) -> tuple[Formula, ...]:
    match formula:
        case Const() | Predicate():
            return ()
        case Not(arg) | Always(arg) | Eventually(arg) | Next(arg):
            return (arg,)
        case Historically(arg) | Once(arg) | Previous(arg):
            return (arg,)
        case And(l, r) | Or(l, r) | Implies(l, r) | Until(l, r) | Since(l, r):
            return (l, r)
    raise TypeError(f"not a formula: {formula!r}")


def signals(formula: Formula) -> set[str]:
    """The signal names a formula reads."""
    if isinstance(formula, Predicate):
        return free_names(formula.left) | free_names(formula.right)
    return set().union(*(signals(c) for c in children(formula)))


def future_depth(formula: Formula, dt: float = 0.0) -> float:
    """How far into the future (seconds) the value at t depends on; inf for unbounded operators.

    `next` counts one sampling period `dt`.
    """
    match formula:
        case Always(arg, iv) | Eventually(arg, iv):
            return iv.hi + future_depth(arg, dt)
        case Until(left, right, iv):
            return iv.hi + max(future_depth(left, dt), future_depth(right, dt))
        case Next(arg):
            return dt + future_depth(arg, dt)
    return max((future_depth(c, dt) for c in children(formula)), default=0.0)


def _bounds(iv: Interval, sep: str = ":") -> str:
    if iv == UNBOUNDED:
        return ""

    def num(x: float) -> str:
        return str(int(x)) if float(x).is_integer() else repr(float(x))

    hi = "inf" if not iv.bounded else num(iv.hi)
    return f"[{num(iv.lo)}{sep}{hi}]"


def to_text(formula: Formula) -> str:
    """The formula in RTAMT-compatible surface syntax, fully parenthesised."""
    match formula:
        case Const(value):
            return "true" if value else "false"
        case Predicate(left, op, right):
            return f"({expr_text(left)} {op} {expr_text(right)})"
        case Not(arg):
            return f"(not {to_text(arg)})"
        case And(l, r):
            return f"({to_text(l)} and {to_text(r)})"
        case Or(l, r):
            return f"({to_text(l)} or {to_text(r)})"
        case Implies(l, r):
            return f"({to_text(l)} implies {to_text(r)})"
        case Always(arg, iv):
            return f"(always{_bounds(iv)} {to_text(arg)})"
        case Eventually(arg, iv):
            return f"(eventually{_bounds(iv)} {to_text(arg)})"
        case Until(l, r, iv):
            return f"({to_text(l)} until{_bounds(iv)} {to_text(r)})"
        case Next(arg):
            return f"(next {to_text(arg)})"
        case Historically(arg, iv):
            return f"(historically{_bounds(iv)} {to_text(arg)})"
        case Once(arg, iv):
            return f"(once{_bounds(iv)} {to_text(arg)})"
        case Since(l, r, iv):
            return f"({to_text(l)} since{_bounds(iv)} {to_text(r)})"
        case Previous(arg):
            return f"(prev {to_text(arg)})"
    raise TypeError(f"not a formula: {formula!r}")


@dataclass(frozen=True)
class SpecFile:
    """A compiled .mtl file: its signals (name -> declared unit, "" if none) and named specs."""

    path: str
    signals: dict[str, str]
    specs: tuple[Spec, ...]

    def spec(self, name: str) -> Spec:
        for spec in self.specs:
            if spec.name == name:
                return spec
        raise KeyError(name)
