"""Random parameter assignments drawn from a scenario's declared distributions (seeded)."""

from __future__ import annotations

import numpy as np

from cegis.runtime.scenario import Normal, Options, ParamSpace, Range, Value


def sample_params(space: ParamSpace, rng: np.random.Generator) -> dict[str, Value]:
    """One assignment (SI): uniform over a Range, a truncated Normal, a uniform Option."""
    values: dict[str, Value] = {}
    for param in space.params:
        d = param.distribution
        if isinstance(d, Range):
            values[param.name] = float(rng.uniform(d.low, d.high))
        elif isinstance(d, Normal):
            value = rng.normal(d.mean, d.std)
            while not d.low <= value <= d.high:
                value = rng.normal(d.mean, d.std)
            values[param.name] = float(value)
        elif isinstance(d, Options):
            values[param.name] = d.values[int(rng.integers(len(d.values)))]
    return space.complete(values)
