"""Python models for the API tests, importable by spawned workers (the tests put this folder on
sys.path)."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping

NAMES = [f"u{i}" for i in range(14)]


def mean_input(p: Mapping[str, float]) -> float:
    """A 14-input black box: violated when the inputs' mean exceeds 0.8 (for uniform inputs
    in [0, 1] a 4-sigma event, so random sampling almost never finds it)."""
    return 0.8 - sum(p[n] for n in NAMES) / len(NAMES)


def moody(p: Mapping[str, float]) -> float:
    """Raises, returns NaN or inf, or hangs, depending on x."""
    x = p["x"]
    if x < 0.2:
        raise ValueError("x is too small")
    if x < 0.4:
        return math.nan
    if x < 0.6:
        return math.inf
    if x < 0.8:
        time.sleep(30)
    return x - 0.9
