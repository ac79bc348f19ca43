"""Random formulas over every MTL operator, random traces with plateaus, ties and +-inf, and
an RTAMT printer/evaluator used as the oracle."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck
from hypothesis import strategies as st

from cegis.runtime.expr import Binary, Call, Name, Num
from cegis.runtime.mtl.formula import (
    Always,
    And,
    Eventually,
    Historically,
    Implies,
    Interval,
    Next,
    Not,
    Once,
    Or,
    Predicate,
    Previous,
    Since,
    Until,
)

# The profile (tests/hypothesis_profiles.py) decides derandomization and the database.
SETTINGS = {"suppress_health_check": list(HealthCheck)}

FINITE = ("x", "y")  # finite signals: may be combined arithmetically
INFINITE = "z"  # may hold +-inf: only compared with constants
LEVELS = (-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0)
OPS = (">=", ">", "<=", "<", "==", "!=")

constants = st.sampled_from(LEVELS)


@st.composite
def predicates(draw):
    op = draw(st.sampled_from(OPS))
    kind = draw(st.integers(0, 5))
    name = Name(draw(st.sampled_from(FINITE)))
    other = Name(draw(st.sampled_from(FINITE)))
    if kind == 0:
        left, right = name, Num(draw(constants))
    elif kind == 1:
        left, right = Call("abs", (name,)), Num(draw(constants))
    elif kind == 2:
        left, right = Binary("+", name, other), Num(draw(constants))
    elif kind == 3:
        left, right = Binary("*", Num(draw(st.sampled_from((0.5, 2.0, 3.0)))), name), other
    elif kind == 4:
        left, right = Name(INFINITE), Num(draw(constants))
    else:
        left, right = Num(draw(constants)), Binary("-", name, other)
    return Predicate(left, op, right)


def intervals(dt: float):
    """Bounded intervals in seconds (multiples of dt) or unbounded (hi = inf)."""

    @st.composite
    def interval(draw):
        lo = draw(st.integers(0, 4))
        if draw(st.integers(0, 3)) == 0:
            return Interval(lo * dt, math.inf)
        hi = lo + draw(st.sampled_from((0, 1, 2, 3, 5, 8, 40)))
        return Interval(lo * dt, hi * dt)

    return interval()


def formulas(depth: int, dt: float):
    """Formulas of nesting depth at most `depth` (0: a predicate)."""
    if depth == 0:
        return predicates()
    sub = formulas(depth - 1, dt)
    iv = intervals(dt)
    return st.one_of(
        predicates(),
        st.builds(Not, sub),
        st.builds(And, sub, sub),
        st.builds(Or, sub, sub),
        st.builds(Implies, sub, sub),
        st.builds(Always, sub, iv),
        st.builds(Eventually, sub, iv),
        st.builds(Historically, sub, iv),
        st.builds(Once, sub, iv),
        st.builds(Until, sub, sub, iv),
        st.builds(Since, sub, sub, iv),
        st.builds(Next, sub),
        st.builds(Previous, sub),
    )


@st.composite
def plateau_signal(draw, n: int, infinite: bool):
    """n samples made of runs (plateaus) of levels shared across signals (ties), some random."""
    values: list[float] = []
    pool = LEVELS + ((math.inf, -math.inf) if infinite else ())
    while len(values) < n:
        if draw(st.integers(0, 3)) == 0:
            level = draw(st.floats(-3, 3, allow_nan=False, allow_infinity=False))
        else:
            level = draw(st.sampled_from(pool))
        values.extend([level] * draw(st.integers(1, 4)))
    return np.array(values[:n])


@st.composite
def traces(draw, min_len: int = 2, max_len: int = 24):
    n = draw(st.integers(min_len, max_len))
    signals = {name: draw(plateau_signal(n, False)) for name in FINITE}
    signals[INFINITE] = draw(plateau_signal(n, True))
    return signals


# -- RTAMT oracle --------------------------------------------------------------------------


def _expr(e) -> str:
    match e:
        case Num(value):
            return repr(float(value))
        case Name(id):
            return id
        case Binary(op, left, right):
            return f"({_expr(left)} {op} {_expr(right)})"
        case Call("abs", (arg,)):
            return f"abs({_expr(arg)})"
    raise TypeError(e)


def _bounds(iv: Interval, dt: float) -> str:
    if not iv.bounded:
        if iv.lo == 0:
            return ""
        raise ValueError("RTAMT has no [a, inf) bounds")
    return f"[{round(iv.lo / dt)}:{round(iv.hi / dt)}]"


def rtamt_text(f, dt: float) -> str:
    """The formula in RTAMT 0.4.10 syntax with bounds in samples, fully parenthesised."""
    match f:
        case Predicate(left, op, right):
            return f"({_expr(left)} {'!==' if op == '!=' else op} {_expr(right)})"
        case Not(arg):
            return f"(not {rtamt_text(arg, dt)})"
        case And(l, r):
            return f"({rtamt_text(l, dt)} and {rtamt_text(r, dt)})"
        case Or(l, r):
            return f"({rtamt_text(l, dt)} or {rtamt_text(r, dt)})"
        case Implies(l, r):
            return f"({rtamt_text(l, dt)} implies {rtamt_text(r, dt)})"
        case Next(arg):
            return f"(next {rtamt_text(arg, dt)})"
        case Previous(arg):
            return f"(prev {rtamt_text(arg, dt)})"
        case Always(arg, iv) | Eventually(arg, iv) | Historically(arg, iv) | Once(arg, iv):
            word = type(f).__name__.lower()
            return f"({word}{_bounds(iv, dt)} {rtamt_text(arg, dt)})"
        case Until(l, r, iv) | Since(l, r, iv):
            word = type(f).__name__.lower()
            return f"({rtamt_text(l, dt)} {word}{_bounds(iv, dt)} {rtamt_text(r, dt)})"
    raise TypeError(f)


def rtamt_expressible(f) -> bool:
    """RTAMT has no [a, inf) bounds with a > 0."""
    try:
        rtamt_text(f, 1.0)
    except ValueError:
        return False
    return True


def rtamt_robustness(text: str, signals: dict[str, np.ndarray]) -> np.ndarray:
    """RTAMT's offline discrete-time robustness at every sample (sampling period 1 s)."""
    import rtamt

    spec = rtamt.StlDiscreteTimeSpecification()
    for name in signals:
        spec.declare_var(name, "float")
    spec.spec = text
    spec.parse()
    n = len(next(iter(signals.values())))
    data = {"time": list(range(n))}
    data.update({k: [float(v) for v in vals] for k, vals in signals.items()})
    return np.array([rho for _, rho in spec.evaluate(data)], dtype=float)


# -- Direct definitions (quadratic; for bounds RTAMT cannot express, e.g. [a, inf)) --------


def reference_robustness(f, signals: dict[str, np.ndarray], dt: float) -> np.ndarray:
    """Robustness straight from the definitions, one sample and one window at a time."""
    from cegis.runtime.mtl.formula import Const
    from cegis.runtime.mtl.monitor import robustness

    n = len(next(iter(signals.values())))
    inf = math.inf

    def window(iv, t, forward):
        lo = round(iv.lo / dt)
        hi = n if not iv.bounded else round(iv.hi / dt)
        if forward:
            return range(t + lo, min(t + hi, n - 1) + 1)
        return range(t - lo, max(t - hi, 0) - 1, -1)

    def rho(g) -> list[float]:
        match g:
            case Predicate() | Const():
                return list(robustness(g, signals, dt))
            case Not(arg):
                return [-v for v in rho(arg)]
            case And(l, r):
                return [min(a, b) for a, b in zip(rho(l), rho(r), strict=True)]
            case Or(l, r):
                return [max(a, b) for a, b in zip(rho(l), rho(r), strict=True)]
            case Implies(l, r):
                return [max(-a, b) for a, b in zip(rho(l), rho(r), strict=True)]
            case Next(arg):
                return rho(arg)[1:] + [inf]
            case Previous(arg):
                return [inf] + rho(arg)[:-1]
            case Always(arg, iv) | Historically(arg, iv):
                x = rho(arg)
                fwd = isinstance(g, Always)
                return [min((x[s] for s in window(iv, t, fwd)), default=inf) for t in range(n)]
            case Eventually(arg, iv) | Once(arg, iv):
                x = rho(arg)
                fwd = isinstance(g, Eventually)
                return [max((x[s] for s in window(iv, t, fwd)), default=-inf) for t in range(n)]
            case Until(l, r, iv) | Since(l, r, iv):
                x, y = rho(l), rho(r)
                fwd = isinstance(g, Until)
                out = []
                for t in range(n):
                    best = -inf
                    for s in window(iv, t, fwd):
                        between = range(t, s) if fwd else range(s + 1, t + 1)
                        best = max(best, min([y[s]] + [x[k] for k in between]))
                    out.append(best)
                return out
        raise TypeError(g)

    return np.array(rho(f), dtype=float)
