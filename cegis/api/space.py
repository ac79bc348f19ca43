"""Parameter spaces declared in Python: `cegis.Range`, `cegis.Options`, `cegis.Normal`.

They are the Python form of a scenario's `param NAME = DISTRIBUTION UNIT` lines: bounds are
written in the unit given (`Range(15, 25, "km/h")`), held in SI in the compiled ParamSpace, and
every value the API shows or takes back (an objective's arguments, `ask`, `tell`, the results)
is in that unit again. A .scn file gives its own parameters.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError
from cegis.runtime import scenario as sc


@dataclass(frozen=True)
class Range:
    """Uniform on [low, high] (in `unit`)."""

    low: float
    high: float
    unit: str = ""


@dataclass(frozen=True)
class Options:
    """One of `values` (numbers in `unit`, or names)."""

    values: Sequence[float | str]
    unit: str = ""


@dataclass(frozen=True)
class Normal:
    """Normal with `mean` and `std`, truncated to [low, high] (all in `unit`)."""

    mean: float
    std: float
    low: float
    high: float
    unit: str = ""


Declaration = Range | Options | Normal
#: What `cegis.falsify` and `cegis.sampler` take as a space.
Space = Mapping[str, Declaration] | str | Path | sc.ParamSpace


def param_space(space: Space) -> sc.ParamSpace:
    """The compiled ParamSpace of `space`: a mapping of names to declarations, a .scn file
    (its parameters), or a ParamSpace as it is."""
    if isinstance(space, sc.ParamSpace):
        return space
    if isinstance(space, str | Path):
        if not Path(space).is_file():
            raise CegisError(f"{space}: no such scenario file")
        from cegis.lang import load

        return load(space).params
    if not isinstance(space, Mapping) or not space:
        raise CegisError(
            "a space is a non-empty mapping of names to cegis.Range, cegis.Options or "
            f"cegis.Normal, or a .scn file; got {type(space).__name__}"
        )
    return sc.ParamSpace(tuple(_param(name, d) for name, d in space.items()))


def _param(name: Any, declared: Any) -> sc.Param:
    if not isinstance(name, str) or not name:
        raise CegisError(f"parameter names are non-empty strings, not {name!r}")
    if not isinstance(declared, Range | Options | Normal):
        raise CegisError(
            f"parameter {name}: {declared!r} is not a cegis.Range, cegis.Options or cegis.Normal"
        )
    scale = _scale(name, declared.unit)
    if isinstance(declared, Options):
        values = tuple(declared.values)
        if not values:
            raise CegisError(f"parameter {name}: Options needs at least one value")
        compiled = tuple(v if isinstance(v, str) else _finite(name, v) * scale for v in values)
        return sc.Param(name, sc.Options(compiled), declared.unit, scale)
    low, high = _finite(name, declared.low), _finite(name, declared.high)
    if low > high:
        raise CegisError(f"parameter {name}: the range is empty (low {low:g} > high {high:g})")
    if isinstance(declared, Range):
        return sc.Param(name, sc.Range(low * scale, high * scale), declared.unit, scale)
    mean, std = _finite(name, declared.mean), _finite(name, declared.std)
    if std <= 0:
        raise CegisError(f"parameter {name}: the standard deviation must be positive, not {std:g}")
    distribution = sc.Normal(mean * scale, std * scale, low * scale, high * scale)
    return sc.Param(name, distribution, declared.unit, scale)


def _scale(name: str, unit: str) -> float:
    if not unit:
        return 1.0
    from cegis.lang.units import UnitError, parse_unit

    try:
        return parse_unit(unit).scale
    except UnitError as error:
        raise CegisError(f"parameter {name}: {error}") from None


def _finite(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise CegisError(f"parameter {name}: {value!r} is not a finite number")
    return float(value)


def shown(space: sc.ParamSpace, assignment: Mapping[str, sc.Value]) -> dict[str, sc.Value]:
    """An SI assignment in the space's declared units (what a user reads and writes)."""
    return {p.name: p.in_unit(assignment[p.name]) for p in space.params}


def read(space: sc.ParamSpace, values: Mapping[str, Any] | Sequence[Any]) -> dict[str, sc.Value]:
    """A checked SI assignment from values in the declared units: a mapping by name, or a row
    in the space's parameter order."""
    if isinstance(values, Mapping):
        missing = [n for n in space.names if n not in values]
        unknown = [n for n in values if n not in space.names]
        if missing or unknown:
            what = f"missing {', '.join(missing)}" if missing else f"unknown {', '.join(unknown)}"
            raise CegisError(f"an assignment of {', '.join(space.names)}: {what}")
        row = [values[n] for n in space.names]
    else:
        row = list(values)
        if len(row) != len(space):
            raise CegisError(f"a point of this space has {len(space)} values, not {len(row)}")
    return {p.name: p.check(_si(p, v)) for p, v in zip(space.params, row, strict=True)}


def _si(param: sc.Param, value: Any) -> sc.Value:
    if isinstance(value, str):
        return value
    try:
        return param.from_unit(float(value))
    except (TypeError, ValueError):
        raise CegisError(f"parameter {param.name}: {value!r} is not a number") from None
