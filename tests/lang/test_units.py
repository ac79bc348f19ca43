"""Units: SI conversion factors and dimensions."""

import math
import re
from pathlib import Path

import pytest

from cegis.lang.units import UNITS, UnitError, dim_text, parse_unit


@pytest.mark.parametrize(
    "text,scale,dim",
    [
        ("m", 1.0, (1, 0, 0)),
        ("km/h", 1 / 3.6, (1, -1, 0)),
        ("m/s^2", 1.0, (1, -2, 0)),
        ("ms", 1e-3, (0, 1, 0)),
        ("deg", math.pi / 180, (0, 0, 0)),
        ("1/s", 1.0, (0, -1, 0)),
        ("Hz", 1.0, (0, -1, 0)),
        ("mph", 0.44704, (1, -1, 0)),
        ("kg*m/s^2", 1.0, (1, -2, 1)),
        ("min", 60.0, (0, 1, 0)),
    ],
)
def test_parse_unit(text, scale, dim):
    unit = parse_unit(text)
    assert unit.scale == pytest.approx(scale) and unit.dim == dim


@pytest.mark.parametrize("text", ["", "furlong", "m/", "2 m", "m^x", "/s"])
def test_bad_units(text):
    with pytest.raises(UnitError):
        parse_unit(text)


def test_dim_text():
    assert dim_text((1, -2, 0)) == "m/s^2"
    assert dim_text((0, -1, 0)) == "1/s"
    assert dim_text((0, 0, 0)) == "1"


def test_the_grammar_knows_every_unit_after_a_number():
    common = (Path(__file__).resolve().parents[2] / "lang/common.lark").read_text()
    line = next(row for row in common.splitlines() if row.startswith("QUANTITY"))
    atoms = re.search(r"\(\?:\(\?:([^)]*)\)", line).group(1).split("|")
    assert set(atoms) == set(UNITS)
