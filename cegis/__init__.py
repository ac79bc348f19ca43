"""cegis: counterexample-guided synthesis of perception models and control.

Importing cegis only defines things; the heavy parts (pybullet, torch) load on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from collections.abc import Mapping

    import numpy as np

    from cegis.runtime.mtl.formula import Formula

__all__ = ["load", "robustness"]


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
