"""The small, safe expression language of cegis: predicates, control laws, alpha, dynamics.

Scenario and spec files never execute Python; lang/ compiles their expressions to these nodes and
the runtime evaluates them elementwise on numpy arrays (simulation, monitoring), torch tensors
(gradient-based synthesis) or intervals with outward rounding (`cegis prove`, the values of
cegis.runtime.interval) through one `evaluate`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from cegis.runtime import interval as iv


@dataclass(frozen=True)
class Num:
    value: float


@dataclass(frozen=True)
class Name:
    """A variable: a signal, parameter, state, perception output, or a dotted observable."""

    id: str


@dataclass(frozen=True)
class Unary:
    op: str  # "-" or "not"
    arg: Expr


@dataclass(frozen=True)
class Binary:
    op: str  # "+", "-", "*", "/", "^"
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Compare:
    op: str  # "<", "<=", ">", ">=", "==", "!="
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Logic:
    op: str  # "and" or "or"
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Call:
    fn: str
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class IfElse:
    cond: Expr
    then: Expr
    otherwise: Expr


Expr = Num | Name | Unary | Binary | Compare | Logic | Call | IfElse

# name -> (fewest arguments, most arguments); None means any number from the fewest on.
FUNCTIONS: dict[str, tuple[int, int | None]] = {
    "abs": (1, 1),
    "min": (2, None),
    "max": (2, None),
    "clip": (3, 3),
    "sign": (1, 1),
    "sqrt": (1, 1),
    "exp": (1, 1),
    "log": (1, 1),
    "sin": (1, 1),
    "cos": (1, 1),
    "tan": (1, 1),
    "atan": (1, 1),
    "atan2": (2, 2),
    "hypot": (2, 2),
}

CONSTANTS: dict[str, float] = {"pi": math.pi, "inf": math.inf}


class Backend:
    """Array operations for one array library; `evaluate` is written once against this."""

    def __init__(self, ops: Mapping[str, Callable[..., Any]]) -> None:
        self.ops = dict(ops)

    def __getattr__(self, name: str) -> Callable[..., Any]:
        try:
            return self.ops[name]
        except KeyError:
            raise AttributeError(name) from None


def _reduce(pair: Callable[[Any, Any], Any]) -> Callable[..., Any]:
    def reduce(*args: Any) -> Any:
        result = args[0]
        for arg in args[1:]:
            result = pair(result, arg)
        return result

    return reduce


NUMPY = Backend(
    {
        "asarray": lambda x: np.asarray(x, dtype=float),
        "abs": np.abs,
        "min": _reduce(np.minimum),
        "max": _reduce(np.maximum),
        "clip": np.clip,
        "sign": np.sign,
        "sqrt": np.sqrt,
        "exp": np.exp,
        "log": np.log,
        "sin": np.sin,
        "cos": np.cos,
        "tan": np.tan,
        "atan": np.arctan,
        "atan2": np.arctan2,
        "hypot": np.hypot,
        "power": np.power,
        "compare": lambda op, a, b: _COMPARISONS[op](np.asarray(a, dtype=float), b),
        "where": np.where,
        "logical_and": np.logical_and,
        "logical_or": np.logical_or,
        "logical_not": np.logical_not,
        "stack": lambda xs: np.stack(np.broadcast_arrays(*xs), axis=-1),
        "isfinite": np.isfinite,
    }
)

#: Sound enclosures: every value an expression takes on points of its interval operands
#: (cegis.runtime.interval; the numpy backend's float64 results included).
INTERVAL = Backend(
    {
        "asarray": iv.Interval.of,
        "constant": iv.Interval.of,
        "abs": iv.absolute,
        "min": iv.reduce(iv.minimum),
        "max": iv.reduce(iv.maximum),
        "clip": iv.clip,
        "sign": iv.sign,
        "sqrt": iv.sqrt,
        "exp": iv.exp,
        "log": iv.log,
        "sin": iv.sin,
        "cos": iv.cos,
        "tan": iv.tan,
        "atan": iv.atan,
        "atan2": iv.atan2,
        "hypot": iv.hypot,
        "power": iv.power,
        "compare": iv.compare,
        "where": iv.where,
        "logical_and": iv.logical_and,
        "logical_or": iv.logical_or,
        "logical_not": iv.logical_not,
        "stack": iv.stack,
        "isfinite": iv.isfinite,
    }
)

#: Intervals with interval derivatives (cegis.runtime.interval.Dual): the Jacobian of a step map
#: over a box, for the mean-value form of `cegis prove`. Comparisons give boolean intervals.
INTERVAL_DUAL = Backend(
    {
        "asarray": iv.Dual.of,
        "constant": iv.Dual.of,
        "abs": iv.dual_abs,
        "min": iv.reduce_dual(iv.dual_minimum),
        "max": iv.reduce_dual(iv.dual_maximum),
        "clip": iv.dual_clip,
        "sign": iv.dual_sign,
        "sqrt": iv.dual_sqrt,
        "exp": iv.dual_exp,
        "log": iv.dual_log,
        "sin": iv.dual_sin,
        "cos": iv.dual_cos,
        "tan": iv.dual_tan,
        "atan": iv.dual_atan,
        "atan2": iv.dual_atan2,
        "hypot": iv.dual_hypot,
        "power": iv.dual_power,
        "compare": iv.dual_compare,
        "where": iv.dual_where,
        "logical_and": iv.dual_logical(iv.logical_and),
        "logical_or": iv.dual_logical(iv.logical_or),
        "logical_not": iv.dual_logical(iv.logical_not),
        "isfinite": iv.dual_isfinite,
    }
)


@cache
def torch_backend(temperature: float | None = None) -> Backend:
    """The torch backend (imported on first use: lang/ and plain simulation never need torch),
    one per temperature, so that what is compiled against it is compiled once.

    Exact when `temperature` is None. With a temperature T > 0 it is smooth, for gradient-based
    synthesis only: comparisons give a degree of truth in [0, 1] (a sigmoid), `and`/`or`/`not`
    combine degrees (product, probabilistic sum, complement), `if c then a else b` blends
    c * a + (1 - c) * b, `min`/`max` are soft (log-sum-exp), `clip` is a soft max of a soft min
    and `sign` is tanh. Each blends over the width w = T * max(1, |a|, |b|) of its operands (SI,
    w not differentiated), so a threshold such as braking's p1 gets a gradient from estimates
    near it. Where an operand is infinite (no detection) the exact value is used, and the soft
    formula only ever sees finite stand-ins, so no NaN reaches a gradient.
    """
    import torch

    ops = _exact_torch_ops(torch)
    if temperature is None:
        return Backend(ops)
    if not (math.isfinite(temperature) and temperature > 0):
        raise ValueError(f"temperature must be a positive number, got {temperature!r}")
    return Backend({**ops, **_smooth_torch_ops(torch, temperature)})


def _torch_tensor(torch: Any) -> Callable[[Any], Any]:
    """x as a tensor (float64 unless it is one already)."""
    return lambda x: x if isinstance(x, torch.Tensor) else torch.as_tensor(x, dtype=torch.float64)


def _exact_torch_ops(torch: Any) -> dict[str, Callable[..., Any]]:
    """The exact torch backend's operations: numpy's, on tensors."""
    tensor = _torch_tensor(torch)

    def pair(fn: Callable[[Any, Any], Any]) -> Callable[[Any, Any], Any]:
        return lambda a, b: fn(tensor(a), tensor(b))

    def clip(x: Any, lo: Any, hi: Any) -> Any:
        return torch.minimum(torch.maximum(tensor(x), tensor(lo)), tensor(hi))

    ops: dict[str, Callable[..., Any]] = {
        "asarray": tensor,
        "constant": lambda x: torch.tensor(x, dtype=torch.float64),
        "abs": lambda x: torch.abs(tensor(x)),
        "min": _reduce(pair(torch.minimum)),
        "max": _reduce(pair(torch.maximum)),
        "clip": clip,
        "sign": lambda x: torch.sign(tensor(x)),
        "sqrt": lambda x: torch.sqrt(tensor(x)),
        "exp": lambda x: torch.exp(tensor(x)),
        "log": lambda x: torch.log(tensor(x)),
        "sin": lambda x: torch.sin(tensor(x)),
        "cos": lambda x: torch.cos(tensor(x)),
        "tan": lambda x: torch.tan(tensor(x)),
        "atan": lambda x: torch.atan(tensor(x)),
        "atan2": pair(torch.atan2),
        "hypot": pair(torch.hypot),
        "power": pair(torch.pow),
        "compare": lambda op, a, b: _COMPARISONS[op](tensor(a), tensor(b)),
        "where": lambda c, a, b: torch.where(tensor(c).bool(), tensor(a), tensor(b)),
        "logical_and": pair(torch.logical_and),
        "logical_or": pair(torch.logical_or),
        "logical_not": lambda x: torch.logical_not(tensor(x)),
        "stack": lambda xs: torch.stack(torch.broadcast_tensors(*(tensor(x) for x in xs)), dim=-1),
        "isfinite": lambda x: torch.isfinite(tensor(x)),
    }
    return ops


def _smooth_torch_ops(torch: Any, temperature: float) -> dict[str, Callable[..., Any]]:
    """The operations the smooth backend replaces (see torch_backend), at `temperature`."""
    tensor = _torch_tensor(torch)

    def guarded(soft: Callable[..., Any], hard: Callable[..., Any]) -> Callable[..., Any]:
        """soft(...) where every operand is finite, hard(...) elsewhere; soft never sees inf."""

        def op(*args: Any) -> Any:
            args = tuple(tensor(a) for a in args)
            finite = torch.isfinite(args[0])
            for a in args[1:]:
                finite = finite & torch.isfinite(a)
            if bool(finite.all()):
                return soft(*args)
            safe = tuple(torch.where(finite, a, torch.zeros_like(a)) for a in args)
            return torch.where(finite, soft(*safe), hard(*args))

        return op

    def width(*args: Any) -> Any:
        scale = torch.abs(args[0].detach())
        for a in args[1:]:
            scale = torch.maximum(scale, torch.abs(a.detach()))
        return temperature * torch.clamp(scale, min=1.0)

    def soft_max(a: Any, b: Any) -> Any:
        w = width(a, b)
        return w * torch.logaddexp(a / w, b / w)

    def soft_min(a: Any, b: Any) -> Any:
        return -soft_max(-a, -b)

    def degree(op: str, a: Any, b: Any) -> Any:
        """Degree of truth of `a op b`: sigmoid of the signed margin over the width."""
        if op in ("==", "!="):
            return _COMPARISONS[op](a, b).to(torch.float64)
        margin = b - a if op in ("<", "<=") else a - b
        return torch.sigmoid(margin / width(a, b))

    def blend(c: Any, a: Any, b: Any) -> Any:
        return b + c * (a - b)

    max_ = guarded(soft_max, torch.maximum)
    min_ = guarded(soft_min, torch.minimum)
    return {
        "min": _reduce(min_),
        "max": _reduce(max_),
        "clip": lambda x, lo, hi: min_(max_(x, lo), hi),
        "sign": guarded(lambda x: torch.tanh(x / width(x)), torch.sign),
        "compare": lambda op, a, b: guarded(
            lambda x, y: degree(op, x, y),
            lambda x, y: _COMPARISONS[op](x, y).to(torch.float64),
        )(a, b),
        "where": lambda c, a, b: guarded(
            lambda x, y, z: blend(x, y, z),
            lambda x, y, z: torch.where(x >= 0.5, y, z),
        )(tensor(c).to(torch.float64), a, b),
        "logical_and": lambda a, b: tensor(a).to(torch.float64) * tensor(b),
        "logical_or": lambda a, b: _prob_or(tensor(a).to(torch.float64), tensor(b)),
        "logical_not": lambda a: 1.0 - tensor(a).to(torch.float64),
    }


def _prob_or(a: Any, b: Any) -> Any:
    return a + b - a * b


_ARITHMETIC = {
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    "/": lambda a, b: a / b,
}
_COMPARISONS = {
    "<": lambda a, b: a < b,
    "<=": lambda a, b: a <= b,
    ">": lambda a, b: a > b,
    ">=": lambda a, b: a >= b,
    "==": lambda a, b: a == b,
    "!=": lambda a, b: a != b,
}


#: An expression compiled against one backend: its value in an environment.
Compiled = Callable[[Mapping[str, Any]], Any]


def evaluate(expr: Expr, env: Mapping[str, Any], backend: Backend = NUMPY) -> Any:
    """Value of `expr` with names bound by `env` (scalars or arrays, broadcast elementwise).

    Constants (`pi`, `inf`) are found when `env` does not bind the name. An unbound name raises
    KeyError: lang/'s checker guarantees that compiled expressions only use names in scope.
    """
    return compile_expr(expr, backend)(env)


def compile_expr(expr: Expr, backend: Backend = NUMPY) -> Compiled:
    """`expr` as a function of its environment, with the same values as `evaluate`: the tree is
    walked once, so loops that evaluate the same expression at every step (rollouts, the RK4
    substeps) pay only for the operations."""
    match expr:
        case Num(value):
            number = backend.ops.get("constant", float)(value)
            return lambda env: number
        case Name(id) if id in CONSTANTS:
            constant = CONSTANTS[id]
            return lambda env: env.get(id, constant)
        case Name(id):
            return lambda env: env[id]
        case Unary("-", arg):
            asarray, inner = backend.asarray, compile_expr(arg, backend)
            return lambda env: -asarray(inner(env))
        case Unary("not", arg):
            return _apply(backend.logical_not, (arg,), backend)
        case Binary("^", left, right):
            return _apply(backend.power, (left, right), backend)
        case Binary(op, left, right):
            asarray, arithmetic = backend.asarray, _ARITHMETIC[op]
            a, b = compile_expr(left, backend), compile_expr(right, backend)
            return lambda env: arithmetic(asarray(a(env)), b(env))
        case Compare(op, left, right):
            compare = backend.compare
            a, b = compile_expr(left, backend), compile_expr(right, backend)
            return lambda env: compare(op, a(env), b(env))
        case Logic("and", left, right):
            return _apply(backend.logical_and, (left, right), backend)
        case Logic("or", left, right):
            return _apply(backend.logical_or, (left, right), backend)
        case Call(fn, args):
            return _apply(getattr(backend, fn), args, backend)
        case IfElse(cond, then, otherwise):
            return _apply(backend.where, (cond, then, otherwise), backend)
    raise TypeError(f"not an expression: {expr!r}")


def _apply(op: Callable[..., Any], args: tuple[Expr, ...], backend: Backend) -> Compiled:
    """`op` of the arguments' values, the arguments evaluated left to right."""
    parts = tuple(compile_expr(a, backend) for a in args)
    if len(parts) == 1:
        (a,) = parts
        return lambda env: op(a(env))
    if len(parts) == 2:
        a, b = parts
        return lambda env: op(a(env), b(env))
    if len(parts) == 3:
        a, b, c = parts
        return lambda env: op(a(env), b(env), c(env))
    return lambda env: op(*(part(env) for part in parts))


def free_names(expr: Expr) -> set[str]:
    """The names an expression reads (constants such as `pi` included when used)."""
    match expr:
        case Num():
            return set()
        case Name(id):
            return {id}
        case Unary(_, arg):
            return free_names(arg)
        case Binary(_, left, right) | Compare(_, left, right) | Logic(_, left, right):
            return free_names(left) | free_names(right)
        case Call(_, args):
            return set().union(*(free_names(a) for a in args))
        case IfElse(cond, then, otherwise):
            return free_names(cond) | free_names(then) | free_names(otherwise)
    raise TypeError(f"not an expression: {expr!r}")


_PRECEDENCE = {"or": 1, "and": 2, "not": 3, "cmp": 4, "+": 5, "-": 5, "*": 6, "/": 6, "neg": 7}


def to_text(expr: Expr) -> str:
    """The expression in the .scn/.mtl surface syntax (fully parenthesised where needed)."""

    def text(e: Expr, parent: int) -> str:
        match e:
            case Num(value):
                return repr(float(value)) if not float(value).is_integer() else str(int(value))
            case Name(id):
                return id
            case Unary("-", arg):
                out, prec = "-" + text(arg, _PRECEDENCE["neg"]), _PRECEDENCE["neg"]
            case Unary(_, arg):
                out, prec = "not " + text(arg, _PRECEDENCE["not"]), _PRECEDENCE["not"]
            case Binary("^", left, right):
                out, prec = f"{text(left, 9)}^{text(right, 9)}", 8
            case Binary(op, left, right):
                prec = _PRECEDENCE[op]
                out = f"{text(left, prec)} {op} {text(right, prec + 1)}"
            case Compare(op, left, right):
                prec = _PRECEDENCE["cmp"]
                out = f"{text(left, prec + 1)} {op} {text(right, prec + 1)}"
            case Logic(op, left, right):
                prec = _PRECEDENCE[op]
                out = f"{text(left, prec)} {op} {text(right, prec + 1)}"
            case Call(fn, args):
                return f"{fn}({', '.join(text(a, 0) for a in args)})"
            case IfElse(cond, then, otherwise):
                out, prec = f"if {text(cond, 0)} then {text(then, 0)} else {text(otherwise, 0)}", 0
            case _:
                raise TypeError(f"not an expression: {e!r}")
        return f"({out})" if prec < parent else out

    return text(expr, 0)
