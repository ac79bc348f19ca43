"""cegis: counterexample-guided synthesis of perception models and control.

Importing cegis only defines things; the heavy parts (scipy, pybullet, torch) load on first use
of a name that needs them (see docs/python.md).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from collections.abc import Mapping

    import numpy as np

    from cegis.api.falsification import FalsifyResult, Sample, falsify
    from cegis.api.loop import (
        Certificate,
        CheckResult,
        Simulation,
        SynthesisRecord,
        certify,
        check,
        learn,
        simulate,
        synthesize,
    )
    from cegis.api.sampling import AskTell, sampler
    from cegis.api.space import Normal, Options, Range
    from cegis.diagnostics import CegisError
    from cegis.runtime.mtl.formula import Formula

__all__ = [
    "AskTell",
    "CegisError",
    "Certificate",
    "CheckResult",
    "FalsifyResult",
    "Normal",
    "Options",
    "Range",
    "Sample",
    "Simulation",
    "SynthesisRecord",
    "certify",
    "check",
    "falsify",
    "learn",
    "load",
    "robustness",
    "sampler",
    "simulate",
    "synthesize",
]

# Public name -> the module that defines it, imported on first use.
_LAZY = {
    "AskTell": "cegis.api.sampling",
    "CegisError": "cegis.diagnostics",
    "Certificate": "cegis.api.loop",
    "CheckResult": "cegis.api.loop",
    "Simulation": "cegis.api.loop",
    "SynthesisRecord": "cegis.api.loop",
    "certify": "cegis.api.loop",
    "check": "cegis.api.loop",
    "learn": "cegis.api.loop",
    "simulate": "cegis.api.loop",
    "synthesize": "cegis.api.loop",
    "FalsifyResult": "cegis.api.falsification",
    "Normal": "cegis.api.space",
    "Options": "cegis.api.space",
    "Range": "cegis.api.space",
    "Sample": "cegis.api.falsification",
    "falsify": "cegis.api.falsification",
    "sampler": "cegis.api.sampling",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'cegis' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


def load(path: Any) -> Any:
    """The compiled, checked scenario of a .scn file (see cegis.lang.load)."""
    from cegis.lang import load as load_scenario

    return load_scenario(path)


def robustness(
    formula: str | Formula, signals: Mapping[str, np.ndarray], dt: float = 1.0
) -> np.ndarray:
    """The robustness signal of `formula` over `signals` sampled every `dt` seconds; a string
    is parsed in the .mtl expression syntax. See cegis.runtime.mtl.monitor.robustness.
    """
    from cegis.runtime.mtl.monitor import robustness as monitor

    if isinstance(formula, str):
        from cegis.lang import parse_formula

        formula = parse_formula(formula)
    return monitor(formula, signals, dt)
