"""Values and options given on the command line: seeds, `NAME=VALUE` parameter and controller
values (a plain number in the declared unit, or a number with a unit of the same kind: `25 km/h`,
`0.3m`), where episodes run and at what camera size."""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Iterable

from cegis.diagnostics import CegisError
from cegis.lang.units import DIMENSIONLESS, NUMBER, UnitError, dim_text, parse_unit
from cegis.runtime.scenario import Scenario, Value
from cegis.runtime.settings import SEED, problem


def seed(text: str) -> int:
    """An argparse type: a seed, a whole number in the range every seed takes."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    why = problem(value, SEED)
    if why is not None:
        raise argparse.ArgumentTypeError(f"a seed {why}, not {value}")
    return value


def add_execution_arguments(parser: argparse.ArgumentParser) -> None:
    """`--workers`, `--executor` and `--scheduler`: where a command's episodes run
    (cegis.runtime.falsify.run.Execution)."""
    parser.add_argument("--workers", type=int, help="parallel episodes (default: one per core)")
    parser.add_argument(
        "--executor",
        choices=("local", "dask"),
        default="local",
        help="local process pool (default) or a Dask cluster",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="Dask scheduler, e.g. tls://host:8786 (default: a local cluster on 127.0.0.1)",
    )


def camera_size(text: str | None) -> tuple[int, int] | None:
    """`WxH`, in the range every camera module accepts (cegis.runtime.builtins)."""
    from cegis.runtime.builtins import CAMERA_OPTIONS

    if text is None:
        return None
    width, sep, height = text.lower().partition("x")
    if not (sep and width.isdigit() and height.isdigit()):
        raise CegisError(f"--camera: {text!r} is not WIDTHxHEIGHT (e.g. 64x48)")
    size = {"width": int(width), "height": int(height)}
    for quantity in CAMERA_OPTIONS:
        quantity.value(size, "--camera")
    return size["width"], size["height"]


def parse_params(scenario: Scenario, items: Iterable[str]) -> dict[str, Value]:
    """`NAME=VALUE,NAME=VALUE` groups (`--param`, repeatable) -> SI values (a number in the
    declared unit, or an option)."""
    values: dict[str, Value] = {}
    for name, raw in _items(items, "--param"):
        param = scenario.params[name]
        if param.categorical and (raw in param.distribution.values or _NUMBER.match(raw) is None):
            values[name] = raw
        else:
            values[name] = _si(raw, param.unit, param.scale, f"--param: {name}")
    return values


def parse_controller(scenario: Scenario, items: Iterable[str]) -> dict[str, float]:
    """`p1=V,p2=V` groups (declared units) -> checked SI values of every controller parameter;
    the ones not given keep their initial values."""
    template = scenario.controller
    known = {p.name: p for p in template.params}
    values = template.initial()
    for name, raw in _items(items, "--controller"):
        if name not in known:
            names = ", ".join(known) or "none"
            raise CegisError(
                f"--controller: controller {template.name} has no parameter {name!r} ({names})"
            )
        param = known[name]
        values[name] = param.check(_si(raw, param.unit, param.scale, f"--controller: {name}"))
    return values


#: A signed number as the grammars write one, then anything (a unit, read by lang.units).
_NUMBER = re.compile(rf"\s*([-+]?(?:{NUMBER.pattern}))(?![\d.eE])")


def _si(raw: str, declared: str, scale: float, where: str) -> float:
    """`raw` in SI: a plain number is in the `declared` unit (`scale` to SI); a number with a
    unit must be of the declared unit's kind."""
    match = _NUMBER.match(raw)
    if match is None or not math.isfinite(float(match[1])):
        raise CegisError(f"{where}={raw!r} is not a number")
    number, written = float(match[1]), raw[match.end() :].strip()
    if not written:
        return number * scale
    try:
        unit = parse_unit(written)
    except UnitError as error:
        raise CegisError(f"{where}={raw!r}: {error}") from None
    if unit.dim != (parse_unit(declared).dim if declared else DIMENSIONLESS):
        kind = f"declared in {declared}" if declared else "a plain number"
        raise CegisError(f"{where}={raw!r} is in {dim_text(unit.dim)}, but it is {kind}")
    return number * unit.scale


def _items(groups: Iterable[str], flag: str) -> list[tuple[str, str]]:
    """`a=1,b=2` groups (each flag may be repeated) -> [("a", "1"), ("b", "2")]; a name given
    twice is an error (which value was meant?)."""
    items = [_split(part.strip(), flag) for g in groups for part in g.split(",") if part.strip()]
    names = [name for name, _ in items]
    twice = next((name for name in names if names.count(name) > 1), None)
    if twice is not None:
        raise CegisError(f"{flag}: {twice} is given twice")
    return items


def _split(item: str, flag: str) -> tuple[str, str]:
    name, sep, raw = item.partition("=")
    if not sep or not name.strip() or not raw.strip():
        raise CegisError(f"{flag}: {item!r} is not NAME=VALUE")
    return name.strip(), raw.strip()
