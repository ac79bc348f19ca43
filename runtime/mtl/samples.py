"""Time bounds in seconds -> sample offsets, for a sampling period dt.

A window [a, b] seconds holds the samples ceil(a/dt) .. floor(b/dt). Quotients within a relative
1e-9 of an integer count as that integer, so that 0.3 s at dt = 0.1 s is 3 samples, not 2.
"""

from __future__ import annotations

import math

from cegis.diagnostics import CegisError
from cegis.runtime.mtl.formula import Interval

_TOLERANCE = 1e-9
# Sample counts are capped here: a bound this many samples away (`always[0, 1e308 s]`) lies
# beyond the end of any trace, so it means what the trace's end means.
BEYOND = 2**62


def _near_integer(x: float) -> int | None:
    k = round(x)
    return k if abs(x - k) <= _TOLERANCE * max(1.0, abs(x)) else None


def samples_ceil(seconds: float, dt: float) -> int:
    """The smallest sample count k with k * dt >= seconds (up to rounding error)."""
    q = seconds / dt
    if not q < BEYOND:
        return BEYOND
    k = _near_integer(q)
    return k if k is not None else math.ceil(q)


def samples_floor(seconds: float, dt: float) -> int:
    """The largest sample count k with k * dt <= seconds (up to rounding error)."""
    q = seconds / dt
    if not q < BEYOND:
        return BEYOND
    k = _near_integer(q)
    return k if k is not None else math.floor(q)


def check_dt(dt: float) -> float:
    """dt as a float, or a CegisError if it is not a positive finite number."""
    try:
        dt = float(dt)
    except (TypeError, ValueError):
        raise CegisError(f"sampling period must be a number, got {dt!r}") from None
    if not (math.isfinite(dt) and dt > 0):
        raise CegisError(f"sampling period must be positive and finite, got {dt!r}")
    return dt


def interval_samples(interval: Interval, dt: float) -> tuple[int, int | None]:
    """(first, last) sample offsets of `interval`; last is None for an unbounded interval.

    An interval that is reversed, negative or holds no sample at this dt is a CegisError.
    """
    lo, hi = float(interval.lo), float(interval.hi)
    if math.isnan(lo) or math.isnan(hi) or lo < 0 or hi < lo or math.isinf(lo):
        raise CegisError(f"bad time interval [{lo:g}, {hi:g}]: need 0 <= lo <= hi")
    first = samples_ceil(lo, dt)
    if not interval.bounded:
        return first, None
    last = samples_floor(hi, dt)
    if last < first:
        raise CegisError(
            f"time interval [{lo:g}, {hi:g}] s holds no sample at a sampling period of {dt:g} s"
        )
    return first, last
