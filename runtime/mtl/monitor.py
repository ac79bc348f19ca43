"""Exact offline robustness on numpy arrays: what the falsifier, the loop and `cegis monitor` use.

Semantics (RTAMT 0.4.10 offline, discrete time) are in cegis.runtime.mtl.semantics.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.expr import CONSTANTS
from cegis.runtime.mtl.formula import Formula, Spec
from cegis.runtime.mtl.formula import signals as formula_signals
from cegis.runtime.mtl.numpy_algebra import NumpyAlgebra
from cegis.runtime.mtl.samples import check_dt
from cegis.runtime.mtl.semantics import robustness_signals
from cegis.runtime.trace import Trace

_ALGEBRA = NumpyAlgebra()


def needed_signals(formula: Formula, available: Iterable[str]) -> list[str]:
    """The signal names `formula` reads, sorted; named constants (pi, inf) count only if bound."""
    available = set(available)
    return sorted(n for n in formula_signals(formula) if n in available or n not in CONSTANTS)


def prepare_signals(formula: Formula, signals: Mapping[str, object]) -> dict[str, np.ndarray]:
    """The float64 1-D arrays `formula` reads, checked: present, same length, non-empty, no NaN."""
    env: dict[str, np.ndarray] = {}
    length: int | None = None
    for name in needed_signals(formula, signals):
        if name not in signals:
            have = ", ".join(sorted(signals)) or "none"
            raise CegisError(f"signal {name!r} is missing (the trace has: {have})")
        try:
            values = np.asarray(signals[name], dtype=float)
        except (TypeError, ValueError):
            raise CegisError(f"signal {name!r} is not numeric") from None
        if values.ndim != 1:
            raise CegisError(f"signal {name!r} must be one-dimensional, got shape {values.shape}")
        if length is not None and len(values) != length:
            raise CegisError(f"signal {name!r} has {len(values)} samples, others have {length}")
        length = len(values)
        nan = np.flatnonzero(np.isnan(values))
        if len(nan):
            raise CegisError(f"signal {name!r} is NaN at index {int(nan[0])}")
        env[name] = values
    if length == 0:
        raise CegisError("the trace has no samples")
    return env


def trace_length(env: Mapping[str, np.ndarray], signals: Mapping[str, object]) -> int:
    """Number of samples: from the signals read, else from any signal given."""
    for values in env.values():
        return len(values)
    for values in signals.values():
        n = len(np.asarray(values, dtype=float).reshape(-1))
        if n:
            return n
    raise CegisError("the trace has no samples (a formula that reads no signal needs one)")


def robustness_table(
    formula: Formula, signals: Mapping[str, object], dt: float = 1.0
) -> dict[Formula, np.ndarray]:
    """The robustness signal of every subformula (for explanations); see `robustness`."""
    dt = check_dt(dt)
    env = prepare_signals(formula, signals)
    n = trace_length(env, signals)
    with np.errstate(all="ignore"):  # inf - inf and the like are reported as NaN errors
        return robustness_signals(formula, env, dt, _ALGEBRA, (n,))


def robustness(formula: Formula, signals: Mapping[str, np.ndarray], dt: float = 1.0) -> np.ndarray:
    """The robustness of `formula` at every sample of `signals` (index 0 is t = 0).

    `signals` maps names to 1-D arrays of equal length sampled every `dt` seconds; time bounds
    (seconds) become samples [ceil(a/dt), floor(b/dt)]. Positive means satisfied, negative
    violated. Missing signals, NaN values and ragged lengths raise CegisError. (Formula text is
    parsed at the public edge: `cegis.robustness`, the commands.)
    """
    return np.array(robustness_table(formula, signals, dt)[formula])


def evaluate_specs(specs: Iterable[Spec], trace: Trace) -> dict[str, float]:
    """Robustness at t = 0 of each spec on `trace` (its signals, perception outputs, controls)."""
    table = trace.table()
    return {spec.name: float(robustness(spec.formula, table, trace.dt)[0]) for spec in specs}
