"""Differentiable robustness on torch tensors shaped [batch, time], for gradient-based synthesis.

Two modes share the semantics of cegis.runtime.mtl.semantics (and so RTAMT's conventions):
- exact (temperature None): min/max, equal to the numpy monitor; its gradient is a subgradient
  that reaches only the samples setting the value;
- smooth (temperature T > 0): every min/max, inside windows and the until/since scan too, is
  replaced by the soft version T*log(sum(exp(x/T))) (soft-min: its mirror); the gradient reaches
  every sample and the value tends to the exact one as T -> 0 (each soft max of k values is within
  T*log(k) above the max). It is not a sound bound: re-check candidates with the exact mode.

Sliding windows use van Herk/Gil-Werman blocks (a running max, or logcumsumexp, inside blocks of
the window's width): time and memory linear in the trace length whatever the window. Short
smooth windows (up to 128 samples) are instead log-sum-exps of disjoint dyadic segments, at most
7 elementwise passes, which is faster on CPU than torch's logcumsumexp.
In smooth mode infinities are carried as a large finite sentinel (so gradients never see inf - inf)
and mapped back to +-inf in the result.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import torch

from cegis.diagnostics import CegisError
from cegis.runtime.expr import torch_backend
from cegis.runtime.mtl.formula import Formula, Predicate
from cegis.runtime.mtl.monitor import needed_signals
from cegis.runtime.mtl.samples import check_dt
from cegis.runtime.mtl.semantics import Algebra, robustness_signals, undefined

Tensor = torch.Tensor


def van_herk(
    x: Tensor,
    width: int,
    cum: Callable[[Tensor], Tensor],
    combine: Callable[[Tensor, Tensor], Tensor],
    pad: float,
) -> Tensor:
    """Forward window of `width` (cut at the end) by van Herk/Gil-Werman, linear in length.

    In blocks of `width`, the window starting at j is the suffix of j's block (from j) plus the
    prefix of the next block up to j + width - 1: two disjoint parts (just the first when j
    starts a block), each a running `cum` inside a block. `pad` is the identity of `combine`.
    """
    n = x.shape[-1]
    length = -(-(n + width - 1) // width) * width
    filler = torch.full(x.shape[:-1] + (length - n,), pad, dtype=x.dtype, device=x.device)
    blocks = torch.cat((x, filler), dim=-1).reshape(*x.shape[:-1], length // width, width)
    prefix = cum(blocks).reshape(*x.shape[:-1], length)
    suffix = torch.flip(cum(torch.flip(blocks, dims=(-1,))), dims=(-1,))
    head = suffix.reshape(*x.shape[:-1], length)[..., :n]
    tail = prefix[..., width - 1 : width - 1 + n]
    starts = torch.arange(n, device=x.device) % width == 0
    return torch.where(starts, head, combine(head, tail))


class TorchAlgebra(Algebra):
    """Exact min/max on tensors; windows by blocks of cumulative max."""

    def __init__(self, dtype: torch.dtype, device: torch.device) -> None:
        self.backend = torch_backend()
        self.dtype = dtype
        self.device = device
        self.inf = math.inf

    def max2(self, a: Tensor, b: Tensor) -> Tensor:
        return torch.maximum(a, b)

    def min2(self, a: Tensor, b: Tensor) -> Tensor:
        return torch.minimum(a, b)

    def cummax(self, x: Tensor) -> Tensor:
        """Running max along the last axis."""
        return torch.cummax(x, dim=-1).values

    def window_max(self, x: Tensor, width: int) -> Tensor:
        return van_herk(x, width, self.cummax, torch.maximum, -math.inf)

    def window_min(self, x: Tensor, width: int) -> Tensor:
        return -self.window_max(-x, width)

    def suffix_max(self, x: Tensor) -> Tensor:
        return self.flip(self.cummax(self.flip(x)))

    def suffix_min(self, x: Tensor) -> Tensor:
        return -self.suffix_max(-x)

    def full(self, shape: tuple[int, ...], value: float) -> Tensor:
        return torch.full(shape, value, dtype=self.dtype, device=self.device)

    def cat(self, a: Tensor, b: Tensor) -> Tensor:
        return torch.cat((a, b), dim=-1)

    def flip(self, x: Tensor) -> Tensor:
        return torch.flip(x, dims=(-1,))

    def interleave(self, even: Tensor, odd: Tensor) -> Tensor:
        return torch.stack((even, odd), dim=-1).reshape(*even.shape[:-1], -1)

    def predicate(self, value: Any, shape: tuple[int, ...], source: Predicate) -> Tensor:
        value = torch.as_tensor(value, dtype=self.dtype, device=self.device).expand(shape)
        bad = torch.isnan(value)
        if bool(bad.any()):
            index = tuple(int(i) for i in torch.nonzero(bad)[0])
            raise undefined(source, index)
        return value


# Smooth windows up to this width (and suffixes of traces up to this length) use <= 7 passes
# of logaddexp, faster than torch's logcumsumexp kernel at these sizes.
_DOUBLING_UP_TO = 128


def _logcumsumexp(z: Tensor) -> Tensor:
    return torch.logcumsumexp(z, dim=-1)


class SmoothAlgebra(TorchAlgebra):
    """Soft min/max with temperature T: T*logsumexp(x/T); infinities as a finite sentinel."""

    def __init__(self, dtype: torch.dtype, device: torch.device, temperature: float) -> None:
        super().__init__(dtype, device)
        big = math.sqrt(torch.finfo(dtype).max)
        # x / T must stay finite for |x| <= big: T above 1e3 / big (1e-151 in float64).
        if not (math.isfinite(temperature) and temperature > 1e3 / big):
            raise CegisError(f"temperature must be a positive number, got {temperature!r}")
        self.temperature = float(temperature)
        self.inf = big

    def max2(self, a: Tensor, b: Tensor) -> Tensor:
        t = self.temperature
        return t * torch.logaddexp(a / t, b / t)

    def min2(self, a: Tensor, b: Tensor) -> Tensor:
        return -self.max2(-a, -b)

    def window_max(self, x: Tensor, width: int) -> Tensor:
        """Soft max over [j, j+width-1]: log-sum-exp of the disjoint dyadic segments given by
        the bits of width (log2(width) cheap passes) for short windows; van Herk blocks of
        logcumsumexp (linear, but a slower kernel) for long ones."""
        z = x / self.temperature
        if width > _DOUBLING_UP_TO:
            pad = -self.inf / self.temperature
            return self.temperature * van_herk(z, width, _logcumsumexp, torch.logaddexp, pad)
        levels = [z]  # levels[k][j]: log-sum-exp over [j, j + 2^k - 1], cut at the end
        while 2 ** len(levels) <= width:
            m = levels[-1]
            levels.append(torch.logaddexp(m, self._shift(m, 2 ** (len(levels) - 1))))
        out, offset = None, 0
        for k in reversed(range(len(levels))):
            if width >> k & 1:
                part = self._shift(levels[k], offset)
                out = part if out is None else torch.logaddexp(out, part)
                offset += 1 << k
        return self.temperature * out

    def suffix_max(self, x: Tensor) -> Tensor:
        """Soft max over [j, n-1]: doubling (a Hillis-Steele scan of log-sum-exp) for short
        traces, a reversed logcumsumexp for long ones."""
        z, span = x / self.temperature, 1
        if x.shape[-1] > _DOUBLING_UP_TO:
            return self.temperature * self.flip(_logcumsumexp(self.flip(z)))
        while span < x.shape[-1]:
            z = torch.logaddexp(z, self._shift(z, span))
            span *= 2
        return self.temperature * z

    def _shift(self, z: Tensor, k: int) -> Tensor:
        """z[j + k] on the temperature-scaled values, the empty-window sentinel past the end."""
        n, empty = z.shape[-1], -self.inf / self.temperature
        if k >= n:
            return self.full(z.shape, empty)
        return self.cat(z[..., k:], self.full(z.shape[:-1] + (k,), empty))

    def predicate(self, value: Any, shape: tuple[int, ...], source: Predicate) -> Tensor:
        return super().predicate(value, shape, source).clamp(-self.inf, self.inf)

    def restore_infinities(self, x: Tensor) -> Tensor:
        """The sentinel (or beyond) back to +-inf."""
        half = self.inf / 2
        inf = torch.full_like(x, math.inf)
        return torch.where(x >= half, inf, torch.where(x <= -half, -inf, x))


def robustness(
    formula: Formula,
    signals: Mapping[str, Any],
    dt: float = 1.0,
    temperature: float | None = None,
) -> Tensor:
    """Robustness of `formula` at every sample of every trace: a tensor shaped like the signals.

    `signals` maps names to tensors [batch, time] (any leading shape; numpy arrays are converted
    to float64). Exact when `temperature` is None (equal to cegis.runtime.mtl.monitor), smooth
    otherwise. Differentiable with respect to the signals.
    """
    dt = check_dt(dt)
    env = _prepare(formula, signals)
    shaped = env or {k: torch.as_tensor(v) for k, v in signals.items()}
    if not shaped:
        raise CegisError("no signal given: nothing gives the traces' shape")
    try:
        shape = torch.broadcast_shapes(*(v.shape for v in shaped.values()))
    except RuntimeError:
        sizes = ", ".join(f"{k} {tuple(v.shape)}" for k, v in shaped.items())
        raise CegisError(f"signals of different shapes: {sizes}") from None
    if len(shape) == 0 or shape[-1] == 0:
        raise CegisError("the traces have no samples")
    first = next(iter(shaped.values()))
    dtype = torch.promote_types(first.dtype, torch.float32)
    for values in shaped.values():
        dtype = torch.promote_types(dtype, values.dtype)
    if temperature is None:
        algebra: TorchAlgebra = TorchAlgebra(dtype, first.device)
        return robustness_signals(formula, env, dt, algebra, tuple(shape))[formula]
    smooth = SmoothAlgebra(dtype, first.device, temperature)
    value = robustness_signals(formula, env, dt, smooth, tuple(shape))[formula]
    return smooth.restore_infinities(value)


def _prepare(formula: Formula, signals: Mapping[str, Any]) -> dict[str, Tensor]:
    env: dict[str, Tensor] = {}
    for name in needed_signals(formula, signals):
        if name not in signals:
            have = ", ".join(sorted(signals)) or "none"
            raise CegisError(f"signal {name!r} is missing (the traces have: {have})")
        values = signals[name]
        if not isinstance(values, torch.Tensor):
            values = torch.as_tensor(values, dtype=torch.float64)
        if not values.is_floating_point():
            values = values.to(torch.float64)
        if values.ndim == 0:
            raise CegisError(f"signal {name!r} must be shaped [batch, time], got a scalar")
        bad = torch.isnan(values.detach())
        if bool(bad.any()):
            index = tuple(int(i) for i in torch.nonzero(bad)[0])
            raise CegisError(f"signal {name!r} is NaN at index {index}")
        env[name] = values
    return env
