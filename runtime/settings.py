"""What a settings value may be, declared once on the dataclass field that holds it.

A field of a settings dataclass (`falsify`, `synthesize`, ... in a .scn file) may carry
`metadata={"choices": (...)}` (the allowed strings, or a function returning them when they come
from a registry), `{"min": x}` and `{"max": y}` (an inclusive numeric range). `problem` says
why a value breaks its field's declaration; lang/scn_settings.py turns that into a positioned
lint error and `check_fields` into a CegisError for settings made in Python.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

from cegis.diagnostics import CegisError

# Every seed: numpy's SeedSequence refuses negative integers, torch.manual_seed anything
# from 2^64 on.
SEED: Mapping[str, Any] = {"min": 0, "max": 2**63 - 1}


def choices(meta: Mapping[str, Any]) -> tuple[str, ...] | None:
    """The allowed strings of a field, or None when any string goes."""
    allowed = meta.get("choices")
    if allowed is None:
        return None
    return tuple(allowed() if callable(allowed) else allowed)


def problem(value: Any, meta: Mapping[str, Any]) -> str | None:
    """Why `value` breaks the field declaration `meta` ("must be at least 0"), or None."""
    allowed = choices(meta)
    if allowed is not None and value not in allowed:
        return f"must be one of {', '.join(allowed)}"
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    if "min" in meta and not value >= meta["min"]:
        return f"must be at least {_number(meta['min'])}"
    if "max" in meta and not value <= meta["max"]:
        return f"must be at most {_number(meta['max'])}"
    return None


def _number(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def check_fields(settings: Any, label: Callable[[str], str] = lambda name: name) -> None:
    """A CegisError for the first field of the dataclass `settings` that breaks its
    declaration, e.g. `--seed must be at least 0, not -1` with `label` giving `--seed`."""
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        why = problem(value, f.metadata)
        if why is not None:
            raise CegisError(f"{label(f.name)} {why}, not {value!r}")
