"""Searching several specs at once: one active sampler per spec, taking turns batch by batch.

The paper runs its optimiser per safety property; here batch b is proposed by the sampler of
spec b mod K, and every sampler then observes the batch with its own spec's robustness (the
simulations are shared, the objectives are not). A non-adaptive sampler gains nothing from
turns, so one instance serves every spec. A sample that violates any spec is a
counterexample, whoever proposed it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from cegis.runtime.falsify.samplers import Assignment, make_sampler, sampler_class
from cegis.runtime.scenario import ParamSpace, Value


class PerSpecSearch:
    """Round-robin over `specs` of samplers named `sampler`, all seeded from `seed`."""

    def __init__(
        self,
        sampler: str,
        space: ParamSpace,
        specs: Sequence[str],
        seed: int,
        params: Mapping[str, Any] | None = None,
    ) -> None:
        if not specs:
            raise ValueError("a search needs at least one spec")
        self.specs = tuple(specs)
        count = len(self.specs) if sampler_class(sampler).adaptive else 1
        seeds = np.random.SeedSequence(seed).spawn(count)
        self.samplers = [
            make_sampler(sampler, space, np.random.default_rng(s), **dict(params or {}))
            for s in seeds
        ]
        self.batches_ = 0

    def propose(self, n: int) -> list[Assignment]:
        """The next batch, from the sampler whose turn it is."""
        turn = self.batches_ % len(self.samplers)
        self.batches_ += 1
        return self.samplers[turn].propose(n)

    def observe(
        self,
        assignments: Sequence[Mapping[str, Value]],
        robustness: Sequence[Mapping[str, float] | None],
    ) -> None:
        """Feed evaluated samples back (a campaign: the last batch; they need not be
        proposals): `robustness` per sample by spec, None for a failed one."""
        if len(self.samplers) == 1:
            self.samplers[0].observe(assignments, [_worst(r, self.specs) for r in robustness])
        else:
            for spec, sampler in zip(self.specs, self.samplers, strict=True):
                values = [math.nan if r is None else r.get(spec, math.nan) for r in robustness]
                sampler.observe(assignments, values)


def _worst(robustness: Mapping[str, float] | None, specs: Sequence[str]) -> float:
    if robustness is None:
        return math.nan
    return min((robustness.get(s, math.nan) for s in specs), default=math.nan)
