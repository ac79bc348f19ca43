"""Units of measure: the table, parsing of unit text such as `m/s^2`, and dimensions.

A dimension is a tuple of exponents of (metre, second, kilogram). Radians and degrees are
dimensionless (an angle is a ratio of lengths), so `sin(theta)` takes them, but metres never
compare with them. Every value is converted to SI when compiled: a unit is its SI scale factor and
its dimension.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

Dim = tuple[int, int, int]

DIMENSIONLESS: Dim = (0, 0, 0)
LENGTH: Dim = (1, 0, 0)
TIME: Dim = (0, 1, 0)

# unit name -> (scale to SI, dimension, meaning)
UNITS: dict[str, tuple[float, Dim, str]] = {
    "m": (1.0, LENGTH, "metre"),
    "cm": (0.01, LENGTH, "centimetre"),
    "mm": (0.001, LENGTH, "millimetre"),
    "km": (1000.0, LENGTH, "kilometre"),
    "s": (1.0, TIME, "second"),
    "ms": (0.001, TIME, "millisecond"),
    "us": (1e-6, TIME, "microsecond"),
    "min": (60.0, TIME, "minute"),
    "h": (3600.0, TIME, "hour"),
    "Hz": (1.0, (0, -1, 0), "hertz (1/s)"),
    "rad": (1.0, DIMENSIONLESS, "radian (dimensionless)"),
    "deg": (math.pi / 180.0, DIMENSIONLESS, "degree (pi/180 rad)"),
    "mph": (0.44704, (1, -1, 0), "mile per hour"),
    "kg": (1.0, (0, 0, 1), "kilogram"),
    "g": (0.001, (0, 0, 1), "gram"),
    "N": (1.0, (1, -2, 1), "newton (kg m/s^2)"),
}

#: An unsigned number as the grammars write one (NUMBER in common.lark).
NUMBER = re.compile(r"(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")

_TOKEN = re.compile(
    r"\s*(?:(?P<num>\d+(?:\.\d*)?)|(?P<name>[A-Za-z_]\w*)|(?P<op>[*/^])|(?P<neg>-))"
)


@dataclass(frozen=True)
class Unit:
    """A parsed unit: its text as written, the factor to SI and its dimension."""

    text: str
    scale: float
    dim: Dim


class UnitError(ValueError):
    """Unit text that cannot be read; the message names the offending part."""


def parse_unit(text: str) -> Unit:
    """Read `m`, `km/h`, `m/s^2`, `1/s`, `kg*m/s^2`; raise UnitError on anything else."""
    compact = "".join(text.split())
    if not compact:
        raise UnitError("empty unit")
    pos, scale, dim, op = 0, 1.0, [0, 0, 0], "*"
    expect_factor = True
    while pos < len(compact):
        match = _TOKEN.match(compact, pos)
        if not match:
            raise UnitError(f"cannot read unit {text!r}")
        pos = match.end()
        if expect_factor:
            if match["num"] is not None:
                if float(match["num"]) != 1.0:
                    raise UnitError(f"a unit cannot contain the number {match['num']}")
                factor, fdim = 1.0, DIMENSIONLESS
            elif match["name"] is not None:
                if match["name"] not in UNITS:
                    raise UnitError(f"unknown unit {match['name']!r}")
                factor, fdim, _ = UNITS[match["name"]]
            else:
                raise UnitError(f"cannot read unit {text!r}")
            power = 1
            power_match = re.match(r"\^(-?\d+)", compact[pos:])
            if power_match:
                power = int(power_match[1])
                pos += power_match.end()
            sign = 1 if op == "*" else -1
            scale *= factor ** (sign * power)
            for i in range(3):
                dim[i] += sign * power * fdim[i]
            expect_factor = False
        else:
            if match["op"] not in ("*", "/"):
                raise UnitError(f"cannot read unit {text!r}")
            op = match["op"]
            expect_factor = True
    if expect_factor:
        raise UnitError(f"unit {text!r} ends with an operator")
    return Unit(text.strip(), scale, (dim[0], dim[1], dim[2]))


def dim_text(dim: Dim) -> str:
    """The SI unit of a dimension: (1, -2, 0) -> "m/s^2", (0, 0, 0) -> "1" (no unit)."""
    names = ("m", "s", "kg")
    up = [(n, p) for n, p in zip(names, dim, strict=True) if p > 0]
    down = [(n, -p) for n, p in zip(names, dim, strict=True) if p < 0]

    def part(items: list[tuple[str, int]]) -> str:
        return "*".join(n if p == 1 else f"{n}^{p}" for n, p in items)

    if not up and not down:
        return "1"
    top = part(up) if up else "1"
    return f"{top}/{part(down)}" if down else top


def per_second(text: str) -> str:
    """The unit of a rate of change of a quantity in `text`: "m" -> "m/s", "m/s" -> "m/s^2",
    "m/s^2" -> "m/s^3" (the unit as written, not reduced to SI)."""
    match = re.fullmatch(r"(.*)/s(?:\^(\d+))?", text)
    if match is None:
        return f"{text}/s"
    return f"{match[1]}/s^{int(match[2] or 1) + 1}"


def mul(a: Dim, b: Dim) -> Dim:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def div(a: Dim, b: Dim) -> Dim:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def power(a: Dim, n: float) -> Dim | None:
    """a^n, or None when n does not give whole exponents."""
    out = tuple(x * n for x in a)
    if any(not float(x).is_integer() for x in out):
        return None
    return (int(out[0]), int(out[1]), int(out[2]))
