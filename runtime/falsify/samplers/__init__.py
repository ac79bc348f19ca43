"""Samplers for falsification: one interface (`Sampler`), one registry (`SAMPLERS`).

A new sampler is a `Sampler` subclass registered with `register_sampler(name, cls)`; the
campaign and the CLI find it by name and need no change.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.falsify.samplers.annealing import AnnealingSampler
from cegis.runtime.falsify.samplers.base import Assignment, Sampler
from cegis.runtime.falsify.samplers.bayesian import BayesianSampler
from cegis.runtime.falsify.samplers.cross_entropy import CrossEntropySampler
from cegis.runtime.falsify.samplers.sequences import (
    CornersSampler,
    HaltonSampler,
    RandomSampler,
    SobolSampler,
)
from cegis.runtime.scenario import ParamSpace

SAMPLERS: dict[str, type[Sampler]] = {
    "random": RandomSampler,
    "halton": HaltonSampler,
    "sobol": SobolSampler,
    "corners": CornersSampler,
    "cross-entropy": CrossEntropySampler,
    "annealing": AnnealingSampler,
    "bayesian": BayesianSampler,
}


# What a .scn file parses as one name: words joined by dashes or dots (`cross-entropy`).
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(?:[-.][A-Za-z_][A-Za-z0-9_]*)*")


def register_sampler(name: str, cls: type[Sampler]) -> None:
    """Make `cls` available to campaigns, `cegis falsify --sampler NAME` and a scenario's
    `falsify sampler NAME`."""
    if not (isinstance(cls, type) and issubclass(cls, Sampler)):
        raise TypeError(f"{cls!r} is not a Sampler subclass")
    if not _NAME.fullmatch(name):
        raise ValueError(
            f"sampler name {name!r}: write letters, digits and _, words joined by - or ., "
            "so that a scenario file can name it"
        )
    SAMPLERS[name] = cls


def sampler_class(name: str) -> type[Sampler]:
    """The registered sampler class called `name`, or a CegisError listing the choices."""
    try:
        return SAMPLERS[name]
    except KeyError:
        raise CegisError(
            f"unknown sampler {name!r}; choose one of {', '.join(sorted(SAMPLERS))}"
        ) from None


def make_sampler(
    name: str, space: ParamSpace, seed: int | np.random.Generator = 0, **params: Any
) -> Sampler:
    """A new sampler of the registered kind `name` over `space`."""
    return sampler_class(name)(space, seed, **params)


__all__ = [
    "SAMPLERS",
    "AnnealingSampler",
    "Assignment",
    "BayesianSampler",
    "CornersSampler",
    "CrossEntropySampler",
    "HaltonSampler",
    "RandomSampler",
    "Sampler",
    "SobolSampler",
    "make_sampler",
    "register_sampler",
    "sampler_class",
]
