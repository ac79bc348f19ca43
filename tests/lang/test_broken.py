"""Broken files: each gets exactly one error, with its code and position, and no cascade."""

import pytest
from cegis.lang import analyze

MTL = """\
signal d : m
spec ok = always (abs(d) <= 1 m)
"""

SCN = """\
scenario mini
import "m.mtl"
world pybullet.straight_road
step 50 ms
terminate after 2 s
param d0 = Range(-0.4, 0.4) m
ego = new Car with lane_offset d0
perception lane_camera -> d_hat
controller c(k in [-2, 0] = -1)
  steer = k * d_hat / 1 m
surrogate
  state d, v
  alpha
    d = ego.lane_offset
    v = ego.speed
  init
    d = d0
    v = 5 m/s
  dynamics
    d' = v * sin(steer)
    v' = 0
  perceive
    d_hat = d + E(d)
  require ok
require ok
"""


def files(mtl: str = MTL):
    """A `read` for analyze: the scenario's import from memory."""
    return lambda path: mtl if path.endswith("m.mtl") else None


# (id, language, text, code, line, column): the first error of `text` must be `code` at
# line:column, and it must be the only error (no cascade).
BROKEN = [
    # .mtl syntax
    ("mtl-unclosed-paren", "mtl", "signal d : m\nspec a = always (d >= 0\n", "E103", 2, 17),
    ("mtl-missing-operand", "mtl", "signal d : m\nspec a = d >\n", "E101", 2, 13),
    ("mtl-bad-char", "mtl", "signal d : m\nspec a = d > 0 $\n", "E102", 2, 16),
    ("mtl-missing-equals", "mtl", "signal d : m\nspec a always d > 0\n", "E101", 2, 8),
    ("mtl-bad-bounds", "mtl", "signal d : m\nspec a = always[0 4] d > 0\n", "E101", 2, 19),
    ("mtl-indented", "mtl", "signal d : m\n  spec a = d > 0\n", "E101", 2, 3),
    ("mtl-unknown-unit-word", "mtl", "signal d : m\nspec a = d > 3 furlong\n", "E101", 2, 16),
    # .mtl names, units, values
    ("mtl-unknown-signal", "mtl", "signal d : m\nspec a = always (e >= 0)\n", "E201", 2, 18),
    ("mtl-duplicate-signal", "mtl", "signal d : m\nsignal d : m\nspec a = d > 0\n", "E202", 2, 8),
    ("mtl-duplicate-spec", "mtl", "signal d : m\nspec a = d > 0\nspec a = d > 1\n", "E202", 3, 6),
    ("mtl-signal-as-formula", "mtl", "signal d : m\nspec a = always d\n", "E203", 2, 17),
    ("mtl-unknown-function", "mtl", "signal d : m\nspec a = absolute(d) > 0\n", "E205", 2, 10),
    ("mtl-arity", "mtl", "signal d : m\nspec a = abs(d, d) > 0\n", "E206", 2, 10),
    ("mtl-unknown-unit", "mtl", "signal d : furlong\nspec a = d > 0\n", "E301", 1, 12),
    (
        "mtl-metres-vs-radians",
        "mtl",
        "signal d : m\nsignal t : rad\nspec a = d <= t\n",
        "E302",
        3,
        10,
    ),
    ("mtl-sin-of-metres", "mtl", "signal d : m\nspec a = sin(d) > 0\n", "E302", 2, 14),
    ("mtl-time-bound-unit", "mtl", "signal d : m\nspec a = always[0, 2 m] d > 0\n", "E302", 2, 20),
    ("mtl-empty-window", "mtl", "signal d : m\nspec a = always[3, 1] d > 0\n", "E401", 2, 16),
    ("mtl-bound-not-constant", "mtl", "signal d : m\nspec a = always[0, d] d > 0\n", "E201", 2, 20),
    # .scn syntax
    ("scn-unclosed-range", "scn", SCN.replace("0.4) m", "0.4 m"), "E103", 6, 17),
    ("scn-behind-of", "scn", SCN.replace("with lane_offset d0", "ahead ego by 3 m"), "E101", 7, 21),
    (
        "scn-bad-indent",
        "scn",
        SCN.replace("    v = ego.speed", "      v = ego.speed"),
        "E101",
        15,
        7,
    ),
    (
        "scn-dedent-mismatch",
        "scn",
        SCN.replace("    v = ego.speed", "   v = ego.speed"),
        "E104",
        15,
        4,
    ),
    (
        "scn-missing-then",
        "scn",
        SCN.replace("k * d_hat / 1 m", "if d_hat > 0 k else 0"),
        "E101",
        10,
        24,
    ),
    ("scn-unterminated-string", "scn", SCN.replace('"m.mtl"', '"m.mtl'), "E102", 2, 8),
    # .scn checks
    ("scn-unknown-world", "scn", SCN.replace("straight_road", "straight_rood"), "E210", 3, 7),
    ("scn-unknown-kind", "scn", SCN.replace("new Car", "new Cart"), "E213", 7, 11),
    ("scn-unknown-property", "scn", SCN.replace("lane_offset d0", "lane_ofset d0"), "E211", 7, 20),
    ("scn-unknown-module", "scn", SCN.replace("lane_camera", "lane_cam"), "E217", 8, 12),
    ("scn-unknown-distribution", "scn", SCN.replace("Range(", "Uniform("), "E212", 6, 12),
    ("scn-empty-range", "scn", SCN.replace("Range(-0.4, 0.4)", "Range(0.4, -0.4)"), "E401", 6, 1),
    (
        "scn-normal-untruncated",
        "scn",
        SCN.replace("Range(-0.4, 0.4)", "Normal(0, 0.1)"),
        "E403",
        6,
        12,
    ),
    (
        "scn-range-unit",
        "scn",
        SCN.replace("Range(-0.4, 0.4) m", "Range(-0.4, 0.4 s) m"),
        "E302",
        6,
        24,
    ),
    ("scn-initial-outside", "scn", SCN.replace("= -1)", "= 3)"), "E404", 9, 29),
    ("scn-unknown-name-in-law", "scn", SCN.replace("k * d_hat", "k * e_hat"), "E201", 10, 15),
    ("scn-no-actuator", "scn", SCN.replace("  steer =", "  stear ="), "E504", 9, 12),
    ("scn-actuator-unit", "scn", SCN.replace("k * d_hat / 1 m", "1 m"), "E302", 10, 11),
    ("scn-state-without-alpha", "scn", SCN.replace("    v = ego.speed\n", ""), "E506", 13, 3),
    (
        "scn-derivative-unit",
        "scn",
        SCN.replace("d' = v * sin(steer)", "d' = sin(steer) * 1 m"),
        "E302",
        20,
        10,
    ),
    ("scn-unknown-observable", "scn", SCN.replace("ego.lane_offset", "ego.offset"), "E201", 14, 9),
    ("scn-e-misplaced", "scn", SCN.replace("d + E(d)", "E(d) * 2 + d"), "E219", 23, 13),
    ("scn-e-input", "scn", SCN.replace("E(d)", "E(d0)"), "E201", 23, 19),
    ("scn-unknown-spec", "scn", SCN[: -len("ok\n")] + "okay\n", "E220", 25, 9),
    ("scn-unknown-setting", "scn", SCN + "falsify budgett 10\n", "E222", 26, 9),
    ("scn-setting-type", "scn", SCN + "synthesize restarts 2.5\n", "E405", 26, 21),
    ("scn-missing-import", "scn", SCN.replace("m.mtl", "gone.mtl"), "E207", 2, 8),
    (
        "scn-duplicate-param",
        "scn",
        SCN.replace("ego =", "param d0 = Range(0, 1) m\nego ="),
        "E202",
        7,
        7,
    ),
    (
        "scn-second-world",
        "scn",
        SCN.replace("step 50 ms", "world pybullet.straight_road\nstep 50 ms"),
        "E502",
        4,
        1,
    ),
    ("scn-missing-step", "scn", SCN.replace("step 50 ms\n", ""), "E501", 1, 1),
    ("scn-step-unit", "scn", SCN.replace("step 50 ms", "step 50 m"), "E302", 4, 6),
    ("scn-bad-perceive-target", "scn", SCN.replace("d_hat = d +", "e_hat = d +"), "E201", 23, 5),
]


@pytest.mark.parametrize("text,language", [(MTL, "mtl"), (SCN, "scn")], ids=["mtl", "scn"])
def test_the_base_files_are_clean(text, language):
    analysis = analyze(text, f"/w/t.{language}", files())
    assert [d.format() for d in analysis.diagnostics] == []


def test_there_are_at_least_25_broken_files():
    assert len(BROKEN) >= 25
    assert len({case[0] for case in BROKEN}) == len(BROKEN)


@pytest.mark.parametrize(
    "language,text,code,line,column", [c[1:] for c in BROKEN], ids=[c[0] for c in BROKEN]
)
def test_broken_file(language, text, code, line, column):
    analysis = analyze(text, f"/w/t.{language}", files())
    errors = [(d.code, d.line, d.column) for d in analysis.diagnostics if d.is_error]
    assert errors == [(code, line, column)]


def test_independent_syntax_errors_are_all_reported():
    text = "signal d : m\nspec a = d >\nspec b = (d > 0\nspec c = d > 0 $\nspec e = d > 1\n"
    analysis = analyze(text, "/w/t.mtl")
    assert [(d.code, d.line) for d in analysis.diagnostics] == [
        ("E101", 2),
        ("E103", 3),
        ("E102", 4),
    ]


def test_independent_check_errors_are_all_reported():
    text = SCN.replace("straight_road", "straight_rood").replace("lane_camera", "lane_cam")
    text = text.replace("= -1)", "= 3)") + "falsify budgett 10\n"
    analysis = analyze(text, "/w/t.scn", files())
    assert [d.code for d in analysis.diagnostics if d.is_error] == ["E210", "E217", "E404", "E222"]


def test_syntax_messages_are_in_words_not_terminal_names():
    for text in ("signal d : m\nspec a = (d + 1 then\n", "signal d : m\nspec a = d >\n"):
        (d,) = analyze(text, "/w/t.mtl").diagnostics
        assert d.message.startswith("unexpected ")
        for terminal in ("RPAR", "NAME", "_NL", "__ANON", "$END", "LPAR", "QUANTITY"):
            assert terminal not in d.message
    (d,) = analyze("signal d : m\nspec a = (d + 1 2\n", "/w/t.mtl").diagnostics
    assert "expected ')' or an operator" in d.message
