"""Interval arithmetic with outward rounding: the values of the interval backend of
cegis.runtime.expr (`INTERVAL`), on which `cegis prove` runs the one surrogate rollout and the one
MTL semantics.

An `Interval` is a pair of float64 arrays lo <= hi of one shape (a batch of boxes). Every
operation returns an interval holding every value the operation takes on points of its operands,
both in real arithmetic and in the float64 arithmetic the numpy backend computes: each bound that
is rounded is moved at least one unit in the last place outward (`down`, `up`), two for the library
functions (sin, tan, exp, ...), whose results are within one unit of the true value. Operations
that are exact in floating point (negation, min, max, abs, clip, comparisons) are not widened.
A result that may be undefined on some point (NaN: inf - inf, 0 * inf, a division by an interval
holding 0, the square root of a negative number) is the whole line [-inf, inf]: whatever reads it
can prove nothing.

Booleans (comparisons, `and`, `or`, `not`) are intervals over {0, 1}: lo = 1 where the condition
certainly holds, hi = 0 where it certainly does not; `if c then a else b` is a, b or, where c is
undecided, the hull of both.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

Bound = np.ndarray


def _step(x: np.ndarray, ulps: int, tiny: bool) -> np.ndarray:
    """At least `ulps` units in the last place of x: for a normal x, |x| * 2^-52 is one to two
    units; `tiny` adds the smallest subnormal (for a product or a quotient, which may underflow;
    a sum or difference is exact in the subnormal range, so 0 stays 0). Infinite x gives a finite
    step, so an infinite bound stays infinite (inf - 1e300 == inf)."""
    step = np.minimum(np.abs(x) * (ulps * 2.0**-52), 1e300)
    return step + ulps * 5e-324 if tiny else step


def down(x: Any, ulps: int = 1, tiny: bool = True) -> Bound:
    """A float at least `ulps` units in the last place below x (as far as numpy.nextafter
    `ulps` times, or farther; see `_step` for `tiny`); infinities stay, NaN stays NaN (an
    Interval makes it the line). Cheaper than nextafter, which dominated the cost of a proof."""
    x = np.asarray(x, dtype=float)
    return x - _step(x, ulps, tiny)


def up(x: Any, ulps: int = 1, tiny: bool = True) -> Bound:
    """A float at least `ulps` units in the last place above x (see `down`)."""
    x = np.asarray(x, dtype=float)
    return x + _step(x, ulps, tiny)


class Interval:
    """[lo, hi] elementwise over arrays of one shape; arithmetic operators round outward."""

    __slots__ = ("lo", "hi")
    __array_ufunc__ = None  # numpy arrays and scalars defer to Interval's reflected operators

    def __init__(self, lo: Any, hi: Any = None) -> None:
        lo = np.asarray(lo, dtype=float)
        hi = lo if hi is None else np.asarray(hi, dtype=float)
        if lo.shape != hi.shape:
            lo, hi = np.broadcast_arrays(lo, hi)
        if np.isnan(lo).any() or np.isnan(hi).any():
            undefined = np.isnan(lo) | np.isnan(hi)
            lo, hi = np.where(undefined, -np.inf, lo), np.where(undefined, np.inf, hi)
        self.lo, self.hi = lo, hi

    @staticmethod
    def of(x: Any) -> Interval:
        """`x` as an interval (a number or array is the point interval)."""
        return x if isinstance(x, Interval) else Interval(x)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.lo.shape

    @property
    def ndim(self) -> int:
        return self.lo.ndim

    @property
    def width(self) -> Bound:
        return self.hi - self.lo

    def __getitem__(self, index: Any) -> Interval:
        return Interval(self.lo[index], self.hi[index])

    def __repr__(self) -> str:
        return f"Interval({self.lo!r}, {self.hi!r})"

    def contains(self, x: Any) -> Bound:
        """Whether each value of `x` lies in the interval: a bool array."""
        x = np.asarray(x, dtype=float)
        return (self.lo <= x) & (x <= self.hi)

    def broadcast_to(self, shape: tuple[int, ...]) -> Interval:
        return Interval(np.broadcast_to(self.lo, shape), np.broadcast_to(self.hi, shape))

    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __add__(self, other: Any) -> Interval:
        o = Interval.of(other)
        return Interval(down(self.lo + o.lo, tiny=False), up(self.hi + o.hi, tiny=False))

    __radd__ = __add__

    def __sub__(self, other: Any) -> Interval:
        o = Interval.of(other)
        return Interval(down(self.lo - o.hi, tiny=False), up(self.hi - o.lo, tiny=False))

    def __rsub__(self, other: Any) -> Interval:
        return Interval.of(other) - self

    def __mul__(self, other: Any) -> Interval:
        o = Interval.of(other)
        with np.errstate(invalid="ignore", over="ignore"):
            products = (self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi)
        out = _hull_of(products, 1)
        zero = ((self.lo == 0) & (self.hi == 0)) | ((o.lo == 0) & (o.hi == 0))
        if zero.any():  # a product with an exact 0 is exactly 0 (and 0 * inf is 0 here too)
            out = Interval(np.where(zero, 0.0, out.lo), np.where(zero, 0.0, out.hi))
        return out

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Interval:
        o = Interval.of(other)
        with np.errstate(all="ignore"):
            quotients = (self.lo / o.lo, self.lo / o.hi, self.hi / o.lo, self.hi / o.hi)
            out = _hull_of(quotients, 1)
        zero = (o.lo <= 0) & (o.hi >= 0)
        return _top_where(out, zero)

    def __rtruediv__(self, other: Any) -> Interval:
        return Interval.of(other) / self


def _hull_of(values: Sequence[Bound], ulps: int) -> Interval:
    """The smallest interval holding every array of `values`, rounded outward; NaN anywhere
    gives the whole line there (np.minimum and np.maximum propagate it)."""
    lo, hi = values[0], values[0]
    for v in values[1:]:
        lo, hi = np.minimum(lo, v), np.maximum(hi, v)
    return Interval(down(lo, ulps), up(hi, ulps))


def _top_where(x: Interval, mask: Any) -> Interval:
    """`x`, but the whole line [-inf, inf] where `mask` holds."""
    return Interval(np.where(mask, -np.inf, x.lo), np.where(mask, np.inf, x.hi))


def hull(a: Any, b: Any) -> Interval:
    """The smallest interval holding both."""
    a, b = Interval.of(a), Interval.of(b)
    return Interval(np.minimum(a.lo, b.lo), np.maximum(a.hi, b.hi))


def minimum(a: Any, b: Any) -> Interval:
    a, b = Interval.of(a), Interval.of(b)
    return Interval(np.minimum(a.lo, b.lo), np.minimum(a.hi, b.hi))


def maximum(a: Any, b: Any) -> Interval:
    a, b = Interval.of(a), Interval.of(b)
    return Interval(np.maximum(a.lo, b.lo), np.maximum(a.hi, b.hi))


def clip(x: Any, low: Any, high: Any) -> Interval:
    """numpy's clip, min(max(x, low), high): non-decreasing in every argument."""
    return minimum(maximum(x, low), high)


def absolute(x: Any) -> Interval:
    x = Interval.of(x)
    straddles = (x.lo < 0) & (x.hi > 0)
    lo = np.where(straddles, 0.0, np.minimum(np.abs(x.lo), np.abs(x.hi)))
    return Interval(lo, np.maximum(np.abs(x.lo), np.abs(x.hi)))


def sign(x: Any) -> Interval:
    x = Interval.of(x)
    return Interval(np.sign(x.lo), np.sign(x.hi))


def _monotone(fn: Any, x: Interval, ulps: int = 2) -> Interval:
    """fn over an interval on which it does not decrease."""
    with np.errstate(all="ignore"):
        return Interval(down(fn(x.lo), ulps), up(fn(x.hi), ulps))


def sqrt(x: Any) -> Interval:
    x = Interval.of(x)
    out = _monotone(np.sqrt, x)
    return _top_where(Interval(np.maximum(out.lo, 0.0), out.hi), x.lo < 0)


def exp(x: Any) -> Interval:
    out = _monotone(np.exp, Interval.of(x))
    return Interval(np.maximum(out.lo, 0.0), out.hi)


def log(x: Any) -> Interval:
    x = Interval.of(x)
    return _top_where(_monotone(np.log, x), x.lo < 0)


def atan(x: Any) -> Interval:
    out = _monotone(np.arctan, Interval.of(x))
    edge = up(math.pi / 2)
    return Interval(np.maximum(out.lo, -edge), np.minimum(out.hi, edge))


#: Slack of the tests for a turning point or a pole of sin, cos and tan inside an interval: the
#: bounds divided by pi carry rounding errors, and counting a near one in only widens the result.
_TURN_SLACK = 1e-9


def _holds_point(x: Interval, offset: float, period: float) -> Bound:
    """Whether x holds a point offset + k * period for some integer k (counting near misses)."""
    with np.errstate(invalid="ignore"):
        first = np.ceil((x.lo - offset) / period - _TURN_SLACK)
        last = np.floor((x.hi - offset) / period + _TURN_SLACK)
    return ~np.isfinite(x.lo) | ~np.isfinite(x.hi) | (first <= last)


def _periodic(fn: Any, x: Interval, peak: float, trough: float) -> Interval:
    """sin or cos over x: the ends' values, 1 where x holds a peak, -1 where it holds a trough."""
    ends = _hull_of(_ends(fn, x), 2)
    lo = np.where(_holds_point(x, trough, 2 * math.pi), -1.0, np.maximum(ends.lo, -1.0))
    hi = np.where(_holds_point(x, peak, 2 * math.pi), 1.0, np.minimum(ends.hi, 1.0))
    return Interval(lo, hi)


def _ends(fn: Any, x: Interval) -> tuple[Bound, Bound]:
    with np.errstate(invalid="ignore"):
        lo = fn(np.where(np.isfinite(x.lo), x.lo, 0.0))
        hi = fn(np.where(np.isfinite(x.hi), x.hi, 0.0))
    return lo, hi


def sin(x: Any) -> Interval:
    return _periodic(np.sin, Interval.of(x), math.pi / 2, -math.pi / 2)


def cos(x: Any) -> Interval:
    return _periodic(np.cos, Interval.of(x), 0.0, math.pi)


def tan(x: Any) -> Interval:
    """tan increases between its poles pi/2 + k pi; an interval holding a pole gives the line."""
    x = Interval.of(x)
    lo, hi = _ends(np.tan, x)
    out = Interval(down(lo, 2), up(hi, 2))
    return _top_where(out, _holds_point(x, math.pi / 2, math.pi))


def atan2(y: Any, x: Any) -> Interval:
    """atan(y / x) where x > 0 throughout; elsewhere the whole range [-pi, pi]."""
    y, x = Interval.of(y), Interval.of(x)
    inner = atan(y / x)
    edge = up(math.pi)
    right = x.lo > 0
    return Interval(np.where(right, inner.lo, -edge), np.where(right, inner.hi, edge))


def hypot(a: Any, b: Any) -> Interval:
    """hypot increases with |a| and |b|."""
    a, b = absolute(a), absolute(b)
    with np.errstate(over="ignore"):
        return Interval(down(np.hypot(a.lo, b.lo), 2), up(np.hypot(a.hi, b.hi), 2))


def power(base: Any, exponent: Any) -> Interval:
    """base ^ exponent for a point exponent: an integer one over any base, another one over a
    base >= 0 (monotone there); anything else gives the line."""
    base, exponent = Interval.of(base), Interval.of(exponent)
    n = np.asarray(exponent.lo)
    point = np.asarray(exponent.lo == exponent.hi)
    if n.ndim or not point:
        return _top_where(base, True)
    n = float(n)
    if n == 0:
        return Interval(np.ones_like(base.lo))
    if n < 0:
        return 1.0 / power(base, -n)
    with np.errstate(all="ignore"):
        if n.is_integer() and int(n) % 2 == 0:
            a = absolute(base)
            return Interval(down(a.lo**n, 2), up(a.hi**n, 2))
        if n.is_integer():
            return Interval(down(base.lo**n, 2), up(base.hi**n, 2))
        out = Interval(np.maximum(down(base.lo**n, 2), 0.0), up(base.hi**n, 2))
    return _top_where(out, base.lo < 0)


# Booleans: lo = 1 where certainly true, hi = 1 where possibly true.


def truth(c: Any) -> tuple[Bound, Bound]:
    """(certainly true, possibly true) of a boolean interval or a plain bool array."""
    if isinstance(c, Interval):
        return c.lo > 0, c.hi > 0
    c = np.asarray(c, dtype=bool)
    return c, c


def boolean(certain: Any, possible: Any) -> Interval:
    return Interval(np.asarray(certain, dtype=float), np.asarray(possible, dtype=float))


def compare(op: str, a: Any, b: Any) -> Interval:
    """The truth of `a op b` over every pair of points."""
    a, b = Interval.of(a), Interval.of(b)
    match op:
        case "<":
            return boolean(a.hi < b.lo, a.lo < b.hi)
        case "<=":
            return boolean(a.hi <= b.lo, a.lo <= b.hi)
        case ">":
            return compare("<", b, a)
        case ">=":
            return compare("<=", b, a)
        case "==":
            point = (a.lo == a.hi) & (b.lo == b.hi) & (a.lo == b.lo)
            return boolean(point, (a.lo <= b.hi) & (b.lo <= a.hi))
        case "!=":
            return logical_not(compare("==", a, b))
    raise ValueError(f"unknown comparison {op!r}")


def logical_and(a: Any, b: Any) -> Interval:
    (ca, pa), (cb, pb) = truth(a), truth(b)
    return boolean(ca & cb, pa & pb)


def logical_or(a: Any, b: Any) -> Interval:
    (ca, pa), (cb, pb) = truth(a), truth(b)
    return boolean(ca | cb, pa | pb)


def logical_not(a: Any) -> Interval:
    certain, possible = truth(a)
    return boolean(~possible, ~certain)


def where(c: Any, a: Any, b: Any) -> Interval:
    """`if c then a else b`: a where c certainly holds, b where it certainly does not, the hull
    of both where it is undecided."""
    certain, possible = truth(c)
    a, b = Interval.of(a), Interval.of(b)
    lo = np.where(certain, a.lo, np.where(possible, np.minimum(a.lo, b.lo), b.lo))
    hi = np.where(certain, a.hi, np.where(possible, np.maximum(a.hi, b.hi), b.hi))
    return Interval(lo, hi)


def isfinite(x: Any) -> Bound:
    """Where every value of x is finite (a plain bool array)."""
    x = Interval.of(x)
    return np.isfinite(x.lo) & np.isfinite(x.hi)


def stack(xs: Sequence[Any], axis: int = -1) -> Interval:
    parts = [Interval.of(x) for x in xs]
    shape = np.broadcast_shapes(*(p.shape for p in parts))
    return Interval(
        np.stack([np.broadcast_to(p.lo, shape) for p in parts], axis=axis),
        np.stack([np.broadcast_to(p.hi, shape) for p in parts], axis=axis),
    )


def concatenate(xs: Sequence[Any], axis: int = -1) -> Interval:
    parts = [Interval.of(x) for x in xs]
    return Interval(
        np.concatenate([p.lo for p in parts], axis=axis),
        np.concatenate([p.hi for p in parts], axis=axis),
    )


def reduce(pair: Any) -> Any:
    def fold(*args: Any) -> Interval:
        out = Interval.of(args[0])
        for arg in args[1:]:
            out = pair(out, arg)
        return out

    return fold


class Dual:
    """An interval value and interval partial derivatives [..., m] with respect to m variables
    over the same boxes: forward-mode differentiation in interval arithmetic. What `cegis
    prove` needs for the mean-value form f(X) in f(c) + J(X) (X - c), which keeps the step map
    of a contracting closed loop from inflating its boxes the way plain interval evaluation
    does (x + h * (-k x) evaluated on [x] is wider than [x]).

    At a kink of a continuous function (abs, min, max, clip) the derivative is the hull of both
    sides, which keeps the mean-value form sound; where a function may jump (sign across 0, an
    undecided `if`) the derivative is the whole line, and the form proves nothing there.
    """

    __slots__ = ("value", "grad")
    __array_ufunc__ = None

    def __init__(self, value: Interval, grad: Interval) -> None:
        self.value, self.grad = value, grad

    @staticmethod
    def of(x: Any, m: int = 0) -> Dual:
        """`x` as a Dual; a constant has derivative 0 (m columns, broadcast on use)."""
        if isinstance(x, Dual):
            return x
        value = Interval.of(x)
        return Dual(value, Interval(np.zeros((*value.shape, max(m, 1)))))

    def _scaled(self, factor: Interval) -> Interval:
        """grad * factor, the factor broadcast over the derivative's columns."""
        return self.grad * Interval(factor.lo[..., None], factor.hi[..., None])

    def __neg__(self) -> Dual:
        return Dual(-self.value, -self.grad)

    def __add__(self, other: Any) -> Dual:
        o = Dual.of(other)
        return Dual(self.value + o.value, self.grad + o.grad)

    __radd__ = __add__

    def __sub__(self, other: Any) -> Dual:
        o = Dual.of(other)
        return Dual(self.value - o.value, self.grad - o.grad)

    def __rsub__(self, other: Any) -> Dual:
        return Dual.of(other) - self

    def __mul__(self, other: Any) -> Dual:
        o = Dual.of(other)
        return Dual(self.value * o.value, self._scaled(o.value) + o._scaled(self.value))

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Dual:
        o = Dual.of(other)
        value = self.value / o.value
        return Dual(value, (self.grad - o._scaled(value)) * _column(1.0 / o.value))

    def __rtruediv__(self, other: Any) -> Dual:
        return Dual.of(other) / self


def _column(x: Interval) -> Interval:
    return Interval(x.lo[..., None], x.hi[..., None])


def _chain(x: Dual, value: Interval, derivative: Interval) -> Dual:
    """f(x) with f'(x) over the boxes `derivative`."""
    return Dual(value, x._scaled(derivative))


def _top_grad(d: Dual, mask: Any) -> Dual:
    mask = np.asarray(mask)[..., None]
    return Dual(d.value, _top_where(d.grad, mask))


def _kink(a: Dual, b: Dual, a_only: Any, b_only: Any, value: Interval) -> Dual:
    """A continuous choice between a and b (min, max): a's derivative where only a can be the
    value, b's where only b can, the hull of both elsewhere."""
    ga, gb = a.grad, b.grad
    if ga.shape != gb.shape:
        shape = np.broadcast_shapes(ga.shape, gb.shape)
        ga, gb = ga.broadcast_to(shape), gb.broadcast_to(shape)
    both = hull(ga, gb)
    a_only, b_only = np.asarray(a_only)[..., None], np.asarray(b_only)[..., None]
    lo = np.where(a_only, ga.lo, np.where(b_only, gb.lo, both.lo))
    hi = np.where(a_only, ga.hi, np.where(b_only, gb.hi, both.hi))
    return Dual(value, Interval(lo, hi))


def dual_minimum(a: Any, b: Any) -> Dual:
    a, b = Dual.of(a), Dual.of(b)
    return _kink(a, b, a.value.hi < b.value.lo, b.value.hi < a.value.lo, minimum(a.value, b.value))


def dual_maximum(a: Any, b: Any) -> Dual:
    a, b = Dual.of(a), Dual.of(b)
    return _kink(a, b, a.value.lo > b.value.hi, b.value.lo > a.value.hi, maximum(a.value, b.value))


def dual_clip(x: Any, low: Any, high: Any) -> Dual:
    return dual_minimum(dual_maximum(x, low), high)


def dual_abs(x: Any) -> Dual:
    x = Dual.of(x)
    slope = Interval(
        np.where(x.value.hi < 0, -1.0, np.where(x.value.lo > 0, 1.0, -1.0)),
        np.where(x.value.hi < 0, -1.0, 1.0),
    )
    return _chain(x, absolute(x.value), slope)


def dual_sign(x: Any) -> Dual:
    x = Dual.of(x)
    out = Dual(sign(x.value), x.grad * 0.0)
    return _top_grad(out, (x.value.lo <= 0) & (x.value.hi >= 0))


def _unary(fn: Any, derivative: Any) -> Any:
    def op(x: Any) -> Dual:
        x = Dual.of(x)
        return _chain(x, fn(x.value), derivative(x.value))

    return op


dual_sqrt = _unary(sqrt, lambda v: 0.5 / sqrt(v))
dual_exp = _unary(exp, exp)
dual_log = _unary(log, lambda v: 1.0 / v)
dual_sin = _unary(sin, cos)
dual_cos = _unary(cos, lambda v: -sin(v))
dual_tan = _unary(tan, lambda v: 1.0 + power(tan(v), 2.0))
dual_atan = _unary(atan, lambda v: 1.0 / (1.0 + power(v, 2.0)))


def dual_atan2(y: Any, x: Any) -> Dual:
    y, x = Dual.of(y), Dual.of(x)
    r2 = power(x.value, 2.0) + power(y.value, 2.0)
    return Dual(atan2(y.value, x.value), y._scaled(x.value / r2) - x._scaled(y.value / r2))


def dual_hypot(a: Any, b: Any) -> Dual:
    a, b = Dual.of(a), Dual.of(b)
    value = hypot(a.value, b.value)
    return Dual(value, a._scaled(a.value / value) + b._scaled(b.value / value))


def dual_power(base: Any, exponent: Any) -> Dual:
    """base ^ n for a constant exponent n: derivative n base^(n-1) (for an integer n; else
    n base^n / base, as n - 1 may not be a float)."""
    base = Dual.of(base)
    n = Interval.of(exponent.value if isinstance(exponent, Dual) else exponent)
    value = power(base.value, n)
    if n.lo.ndim == 0 and n.lo == n.hi and float(n.lo).is_integer():
        slope = n * power(base.value, float(n.lo) - 1.0)
    else:
        slope = n * value / base.value
    return _chain(base, value, slope)


def _values(*args: Any) -> tuple[Any, ...]:
    return tuple(a.value if isinstance(a, Dual) else a for a in args)


class Condition(Interval):
    """A boolean interval of the derivative backend that knows which variables it reads
    (`reads` [..., m]: the columns where a compared operand's derivative is not 0), so that an
    undecided `if` takes the derivative away only along them."""

    __slots__ = ("reads",)

    def __init__(self, truth: Interval, reads: Bound) -> None:
        super().__init__(truth.lo, truth.hi)
        self.reads = reads


def _reads(*args: Any) -> Bound | None:
    """The columns the arguments' values depend on (None: none is a Dual or a Condition)."""
    out = None
    for a in args:
        if isinstance(a, Condition):
            part = a.reads
        elif isinstance(a, Dual):
            part = (a.grad.lo != 0) | (a.grad.hi != 0)
        else:
            continue
        out = part if out is None else out | part
    return out


def _condition(truth: Interval, reads: Bound | None) -> Interval:
    return truth if reads is None else Condition(truth, reads)


def dual_compare(op: str, a: Any, b: Any) -> Interval:
    return _condition(compare(op, *_values(a, b)), _reads(a, b))


def dual_logical(fn: Any) -> Any:
    """`and`, `or`, `not` of conditions: the columns read are those of every operand."""
    return lambda *args: _condition(fn(*args), _reads(*args))


def dual_where(c: Any, a: Any, b: Any) -> Dual:
    """a or b where c is decided; where it is not, the hull and no derivative (a jump) along
    the variables the condition reads (every variable if it is not known)."""
    certain, possible = truth(c)
    a, b = Dual.of(a), Dual.of(b)
    out = _kink(a, b, certain, ~possible, where(c, a.value, b.value))
    undecided = np.asarray(possible & ~certain)[..., None]
    if isinstance(c, Condition):
        undecided = undecided & c.reads
    return Dual(out.value, _top_where(out.grad, undecided))


def dual_isfinite(x: Any) -> Bound:
    return isfinite(x.value if isinstance(x, Dual) else x)


def reduce_dual(pair: Any) -> Any:
    def fold(*args: Any) -> Dual:
        out = Dual.of(args[0])
        for arg in args[1:]:
            out = pair(out, arg)
        return out

    return fold
