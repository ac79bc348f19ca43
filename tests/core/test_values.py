"""Values on the command line: a plain number is in the declared unit; a number with a unit of
the same kind is converted (`--param v0=5 m/s`, `--controller p1=-2`), any other is refused."""

from pathlib import Path

import pytest

from cegis.commands.values import parse_controller, parse_params
from cegis.diagnostics import CegisError
from cegis.lang import load

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def lane():
    return load(ROOT / "scenarios" / "lane.scn")


def test_a_plain_number_is_in_the_declared_unit_and_a_unit_converts(lane):
    plain = parse_params(lane, ["v0=18,d0=0.2"])
    written = parse_params(lane, ["v0=5 m/s", "d0=20cm"])
    assert plain["v0"] == pytest.approx(18 / 3.6) and written["v0"] == pytest.approx(5.0)
    assert plain["d0"] == pytest.approx(0.2) == written["d0"]
    assert parse_controller(lane, ["p1=-2.5,p2=-0.3"]) == {"p1": -2.5, "p2": -0.3}


@pytest.mark.parametrize(
    ("flag", "item", "says"),
    [
        ("--param", "d0=3 s", "d0='3 s' is in s, but it is declared in m"),
        ("--param", "d0=3 furlong", "unknown unit 'furlong'"),
        ("--param", "d0=1e999", "d0='1e999' is not a number"),
        ("--controller", "p1=-2 m", "p1='-2 m' is in m, but it is a plain number"),
        ("--controller", "p1=2e", "p1='2e' is not a number"),
    ],
)
def test_a_value_of_another_kind_is_refused_with_its_name(lane, flag, item, says):
    parse = parse_params if flag == "--param" else parse_controller
    with pytest.raises(CegisError) as error:
        parse(lane, [item])
    assert str(error.value).startswith(f"{flag}: ") and says in str(error.value)
