"""Text a new user writes that used to trip the front end: units after an initial value,
registered names with dashes, line ends of other systems, very long chains, near-miss names."""

from pathlib import Path

import pytest

from cegis.diagnostics import CegisError
from cegis.lang import analyze, load, parse_formula
from cegis.lang.lsp.positions import LineIndex
from cegis.runtime.expr import Name, Num
from cegis.runtime.mtl.formula import Predicate

ROOT = Path(__file__).resolve().parents[2]
LANE = (ROOT / "scenarios" / "lane.scn").read_text()
LANE = LANE.replace('"../specs/lane.mtl"', f'"{ROOT / "specs" / "lane.mtl"}"')
HEAD = "controller lane_feedback(p1 in [-6, 0] = -0.5, p2 in [-6, 0] = -0.8)"


def errors(text, file="/w/s.scn"):
    return [d for d in analyze(text, file).diagnostics if d.is_error]


@pytest.mark.parametrize(
    ("params", "initial"),
    [
        ("p1 in [-6, 0] = -0.5, p2 in [-6, 0] 1/m = -0.8 1/m", -0.8),
        ("p1 in [-6, 0] = -0.5, p2 in [-6000, 0] 1/km = -0.8 1/m", -0.8e-3 * 1000),
        ("p1 in [-6, 0] 1/s = -0.5 1/s, p2 in [-6, 0] = -0.8", -0.8),
        ("p1 in [-6, 0] = -0.5, p2 in [-6, 0] 1/m = -800 1/km", -0.8),
    ],
)
def test_an_initial_value_may_carry_its_unit_like_its_bounds(tmp_path, params, initial):
    text = LANE.replace(HEAD, f"controller lane_feedback({params})")
    path = tmp_path / "s.scn"
    path.write_text(text)
    if "1/s" in params:  # p1 * theta_hat is then in 1/s, not an angle: refused for its unit
        assert [d.code for d in errors(text)] == ["E302"]
        return
    scenario = load(path)
    assert scenario.controller.params[1].initial == pytest.approx(initial)


def test_an_initial_value_in_another_dimension_is_a_unit_error():
    text = LANE.replace(
        HEAD, "controller lane_feedback(p1 in [-6, 0] = -0.5, p2 in [-6, 0] 1/m = -0.8 m)"
    )
    (error,) = errors(text)
    assert error.code == "E302" and "initial value of p2" in error.message


def test_a_unit_that_starts_with_1_after_a_number_is_one_quantity_but_21_over_m_is_a_division():
    two_per_second = Predicate(Name("x"), "<=", Num(2.0))
    assert parse_formula("x <= 2 1/s", {"x": "1/s"}) == two_per_second
    assert parse_formula("x <= 120 1/min", {"x": "1/s"}) == two_per_second
    with pytest.raises(CegisError, match="unknown name 's'"):
        parse_formula("x <= 21/s", {"x": "1/s"})  # 21 / s: the number 21 over a name s


@pytest.mark.parametrize("name", ["cross-entropy", "bayesian", '"cross-entropy"'])
def test_registered_sampler_names_parse_as_written(name):
    text = LANE.replace("sampler bayesian", f"sampler {name}")
    assert errors(text) == []


@pytest.mark.parametrize("end", ["\r", "\r\n", "\n"])
def test_every_line_end_reads_the_same_and_positions_agree_with_an_editor(end):
    text = LANE.replace("\n", end)
    assert errors(text) == []
    broken = LANE.replace("step 50 ms", "step 50 mss").replace("\n", end)
    (error,) = errors(broken)
    assert (error.code, error.line) == ("E101", 6)
    index = LineIndex(broken)
    assert index.to_lsp(error.line, error.column).line == 5  # what the editor's line 6 is
    mtl = (ROOT / "specs" / "lane.mtl").read_text().replace("\n", end)
    assert errors(mtl, "/w/lane.mtl") == []


@pytest.mark.parametrize(
    ("where", "old", "new"),
    [
        ("law", "steer = clip(", "steer = " + " + ".join(["d_hat"] * 300) + " * 0 + clip("),
        ("condition", "steer = clip(", "steer = " + "if d_hat > 0 then 0 else " * 250 + "clip("),
        ("property", "with lanes 3,", "with lanes " + "+".join(["1"] * 400) + ","),
    ],
)
def test_a_too_deeply_nested_statement_is_reported_at_that_statement(where, old, new):
    text = LANE.replace(old, new)
    (error,) = errors(text)
    line = next(i for i, row in enumerate(text.splitlines(), 1) if new.split("(")[0][:30] in row)
    assert (error.code, error.line) == ("E106", line)
    assert "levels deep; at most 200" in error.message


@pytest.mark.parametrize(
    ("wrong", "hint"),
    [
        ("moon_road", "worlds: pybullet.cone_blockade, pybullet.straight_road"),
        ("pybullet.moon_road", "worlds: pybullet.cone_blockade, pybullet.straight_road"),
        ("straight_road", "did you mean 'pybullet.straight_road'?"),
        ("pybullet.straight_rod", "did you mean 'pybullet.straight_road'?"),
        ("pybullet.cone_blokade", "did you mean 'pybullet.cone_blockade'?"),
    ],
)
def test_a_did_you_mean_compares_the_names_not_their_common_prefix(wrong, hint):
    text = LANE.replace("world pybullet.straight_road", f"world {wrong}")
    world = [d for d in errors(text) if d.code == "E210"]
    assert len(world) == 1 and world[0].hint == hint
