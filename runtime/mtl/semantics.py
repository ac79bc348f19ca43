"""Robustness semantics of MTL written once over an `Algebra` (numpy exact, torch exact or smooth).

Discrete time, offline, as RTAMT 0.4.10 evaluates it: windows are counted in samples and cut at
the ends of the trace, an empty window gives the identity of its operator (always: +inf,
eventually: -inf), `next` at the last sample and `prev` at the first give +inf.

Cost: every bounded window is one linear-time sliding min/max; until and since follow the
Donze-Ferrere-Maler decomposition
    phi U[a,b] psi (t) = min(G[0,a-1] phi (t), (F[0,b-a] psi and phi U psi)(t + a))
with the unbounded until u(t) = max(psi(t), min(phi(t), u(t+1))) computed by a pairwise
(work-efficient, O(n), log-depth) parallel scan: the maps v -> max(p, min(q, v)) are closed under
composition, so the backward recursion is a suffix scan of an associative operation.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any

from cegis.diagnostics import CegisError
from cegis.runtime.expr import Backend, evaluate
from cegis.runtime.expr import to_text as expr_text
from cegis.runtime.mtl.formula import (
    Always,
    And,
    Const,
    Eventually,
    Formula,
    Historically,
    Implies,
    Next,
    Not,
    Once,
    Or,
    Predicate,
    Previous,
    Since,
    Until,
    to_text,
)
from cegis.runtime.mtl.samples import interval_samples

Array = Any


class Algebra(ABC):
    """The array operations the semantics needs, along the last axis (time) of `[..., n]` arrays.

    `inf` is the value standing for +infinity (a large finite number in smooth mode).
    """

    backend: Backend
    inf: float

    @abstractmethod
    def max2(self, a: Array, b: Array) -> Array:
        """Elementwise max (soft max in smooth mode)."""

    @abstractmethod
    def min2(self, a: Array, b: Array) -> Array:
        """Elementwise min (soft min in smooth mode)."""

    @abstractmethod
    def window_max(self, x: Array, width: int) -> Array:
        """out[j] = max(x[j .. j+width-1]), the window cut at the end of the trace."""

    @abstractmethod
    def window_min(self, x: Array, width: int) -> Array:
        """out[j] = min(x[j .. j+width-1]), the window cut at the end of the trace."""

    @abstractmethod
    def suffix_max(self, x: Array) -> Array:
        """out[j] = max(x[j .. n-1])."""

    @abstractmethod
    def suffix_min(self, x: Array) -> Array:
        """out[j] = min(x[j .. n-1])."""

    @abstractmethod
    def full(self, shape: tuple[int, ...], value: float) -> Array:
        """An array of `shape` filled with `value`."""

    @abstractmethod
    def cat(self, a: Array, b: Array) -> Array:
        """a then b along the last axis."""

    @abstractmethod
    def flip(self, x: Array) -> Array:
        """x reversed in time."""

    @abstractmethod
    def interleave(self, even: Array, odd: Array) -> Array:
        """[e0, o0, e1, o1, ...] along the last axis (both the same length)."""

    @abstractmethod
    def predicate(self, value: Array, shape: tuple[int, ...], source: Predicate) -> Array:
        """The robustness `value` of predicate `source` broadcast to `shape`; NaN is a
        CegisError naming the predicate (see `undefined`)."""


def robustness_signals(
    formula: Formula,
    env: Mapping[str, Array],
    dt: float,
    algebra: Algebra,
    shape: tuple[int, ...],
) -> dict[Formula, Array]:
    """The robustness signal of every subformula of `formula` (identical subformulas shared)."""
    return _Evaluator(env, dt, algebra, shape).run(formula)


class _Evaluator:
    def __init__(
        self, env: Mapping[str, Array], dt: float, algebra: Algebra, shape: tuple[int, ...]
    ) -> None:
        self.env = env
        self.dt = dt
        self.alg = algebra
        self.shape = shape
        self.n = shape[-1]
        self.memo: dict[Formula, Array] = {}

    def run(self, formula: Formula) -> dict[Formula, Array]:
        self.value(formula)
        return self.memo

    def value(self, f: Formula) -> Array:
        if f not in self.memo:
            self.memo[f] = self.compute(f)
        return self.memo[f]

    def compute(self, f: Formula) -> Array:
        alg, inf = self.alg, self.alg.inf
        match f:
            case Const(value):
                return alg.full(self.shape, inf if value else -inf)
            case Predicate():
                return alg.predicate(predicate_value(f, self.env, alg.backend), self.shape, f)
            case Not(arg):
                return -self.value(arg)
            case And(left, right):
                return alg.min2(self.value(left), self.value(right))
            case Or(left, right):
                return alg.max2(self.value(left), self.value(right))
            case Implies(left, right):
                return alg.max2(-self.value(left), self.value(right))
            case Always(arg, iv):
                return self.future(self.value(arg), *interval_samples(iv, self.dt), lowest=True)
            case Eventually(arg, iv):
                return self.future(self.value(arg), *interval_samples(iv, self.dt), lowest=False)
            case Historically(arg, iv):
                x = alg.flip(self.value(arg))
                return alg.flip(self.future(x, *interval_samples(iv, self.dt), lowest=True))
            case Once(arg, iv):
                x = alg.flip(self.value(arg))
                return alg.flip(self.future(x, *interval_samples(iv, self.dt), lowest=False))
            case Until(left, right, iv):
                lo, hi = interval_samples(iv, self.dt)
                return self.until(self.value(left), self.value(right), lo, hi)
            case Since(left, right, iv):
                lo, hi = interval_samples(iv, self.dt)
                x, y = alg.flip(self.value(left)), alg.flip(self.value(right))
                return alg.flip(self.until(x, y, lo, hi))
            case Next(arg):
                return self.shift(self.value(arg), 1, inf)
            case Previous(arg):
                return alg.flip(self.shift(alg.flip(self.value(arg)), 1, inf))
        raise TypeError(f"not a formula: {f!r}")

    def shift(self, x: Array, k: int, fill: float) -> Array:
        """out[i] = x[i + k], or `fill` past the end of the trace."""
        if k == 0:
            return x
        if k >= self.n:
            return self.alg.full(self.shape, fill)
        return self.alg.cat(x[..., k:], self.alg.full(self.shape[:-1] + (k,), fill))

    def future(self, x: Array, lo: int, hi: int | None, lowest: bool) -> Array:
        """min (lowest) or max of x over the samples t+lo .. t+hi (hi None: to the end)."""
        alg = self.alg
        if hi is None or hi - lo + 1 >= self.n:
            m = alg.suffix_min(x) if lowest else alg.suffix_max(x)
        elif hi == lo:
            m = x
        else:
            m = alg.window_min(x, hi - lo + 1) if lowest else alg.window_max(x, hi - lo + 1)
        return self.shift(m, lo, alg.inf if lowest else -alg.inf)

    def until(self, x: Array, y: Array, lo: int, hi: int | None) -> Array:
        """x U[lo, hi] y by the decomposition in the module docstring."""
        alg = self.alg
        inner = until_scan(alg, x, y)
        if hi is not None:
            inner = alg.min2(self.future(y, 0, hi - lo, lowest=False), inner)
        out = self.shift(inner, lo, -alg.inf)
        if lo > 0:
            out = alg.min2(self.future(x, 0, lo - 1, lowest=True), out)
        return out


def predicate_value(p: Predicate, env: Mapping[str, Array], backend: Backend) -> Array:
    """RTAMT's predicate robustness: `l >= r`, `l > r` -> l - r; `<=`, `<` -> r - l;
    `==` -> -|l - r|; `!=` -> |l - r|."""
    left = backend.asarray(evaluate(p.left, env, backend))
    right = backend.asarray(evaluate(p.right, env, backend))
    match p.op:
        case ">=" | ">":
            return left - right
        case "<=" | "<":
            return right - left
        case "==":
            return -backend.abs(left - right)
        case "!=":
            return backend.abs(left - right)
    raise CegisError(f"unknown comparison {p.op!r} in {expr_text(p.left)} {p.op} ...")


def undefined(source: Predicate, index: object) -> CegisError:
    """The error for a predicate whose value is NaN (e.g. inf - inf) at `index`."""
    return CegisError(f"predicate {to_text(source)} is undefined (NaN) at sample {index}")


def until_scan(alg: Algebra, x: Array, y: Array) -> Array:
    """u[i] = max(y[i], min(x[i], u[i+1])) with u[n] = -inf, without a loop over samples.

    f_i(v) = max(y_i, min(x_i, v)) is the pair (p, q) = (y_i, x_i); composition f1(f2(v)) is
    (max(p1, min(q1, p2)), min(q1, q2)) and u[i] = p of f_i o ... o f_{n-1}. The suffix
    compositions are found by composing neighbours pairwise, recursing on the half-length
    sequence, and filling in the odd positions: O(n) work in O(log n) vectorised passes.
    """
    p, _ = _suffix_compose(alg, y, x)
    return p


def _suffix_compose(alg: Algebra, p: Array, q: Array) -> tuple[Array, Array]:
    n = p.shape[-1]
    if n == 1:
        return p, q
    if n % 2:
        pad = p.shape[:-1] + (1,)
        p = alg.cat(p, alg.full(pad, -alg.inf))  # the identity map v -> v
        q = alg.cat(q, alg.full(pad, alg.inf))
    pe, po, qe, qo = p[..., 0::2], p[..., 1::2], q[..., 0::2], q[..., 1::2]
    gp, gq = _suffix_compose(alg, alg.max2(pe, alg.min2(qe, po)), alg.min2(qe, qo))
    pad = gp.shape[:-1] + (1,)
    gp_next = alg.cat(gp[..., 1:], alg.full(pad, -alg.inf))
    gq_next = alg.cat(gq[..., 1:], alg.full(pad, alg.inf))
    op = alg.max2(po, alg.min2(qo, gp_next))
    oq = alg.min2(qo, gq_next)
    return alg.interleave(gp, op)[..., :n], alg.interleave(gq, oq)[..., :n]
