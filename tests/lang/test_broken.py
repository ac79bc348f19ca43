"""Broken files: each gets exactly one error, with its code and position, and no cascade."""

import pytest
from lang_helpers import CONTROLLER, HEAD, MTL, TAIL, files

from cegis.lang import analyze

SCN = HEAD + CONTROLLER + TAIL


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
    ("scn-e-feature-units", "scn", SCN.replace("E(d)", "E(d + v)"), "E302", 23, 19),
    ("scn-e-feature-no-state", "scn", SCN.replace("E(d)", "E(d, 2 m)"), "E402", 23, 22),
    ("scn-e-feature-list", "scn", SCN.replace("E(d)", "E([d, v])"), "E304", 23, 19),
    ("scn-unknown-spec", "scn", SCN[: -len("ok\n")] + "okay\n", "E220", 25, 9),
    ("scn-unknown-setting", "scn", SCN + "falsify budgett 10\n", "E222", 26, 9),
    ("scn-setting-type", "scn", SCN + "synthesize restarts 2.5\n", "E405", 26, 21),
    ("scn-unknown-learn-setting", "scn", SCN + "learn clusterz 3\n", "E222", 26, 7),
    ("scn-learn-choice", "scn", SCN + "learn method kmean\n", "E407", 26, 14),
    ("scn-learn-range", "scn", SCN + "learn seed 1, max_clusters 0\n", "E406", 26, 28),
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
    ("scn-import-has-errors", "scn", SCN, "E208", 2, 8, MTL.replace("1 m)", "1 m")),
    (
        "scn-spec-reads-undefined",
        "scn",
        SCN[: -len("ok\n")] + "ok2\n",
        "E221",
        25,
        9,
        MTL + "signal q : m\nspec ok2 = q > 0\n",
    ),
    (
        "scn-no-ego",
        "scn",
        SCN.replace("ego = new Car", "car = new Car").replace("ego.", "car."),
        "E503",
        1,
        1,
    ),
    ("scn-no-require", "scn", SCN[: -len("require ok\n")], "E509", 1, 1),
    (
        "scn-no-law",
        "scn",
        SCN.replace("  steer = k * d_hat / 1 m\n", "").replace("sin(steer)", "sin(0)"),
        "E505",
        9,
        12,
    ),
    (
        "scn-no-dynamics-block",
        "scn",
        SCN.replace("  dynamics\n    d' = v * sin(steer)\n    v' = 0\n", ""),
        "E508",
        11,
        1,
    ),
    ("scn-list-in-law", "scn", SCN.replace("k * d_hat / 1 m", "[1, 2]"), "E304", 10, 11),
    (
        "scn-condition-needed",
        "scn",
        SCN.replace("k * d_hat / 1 m", "if d_hat then 1 else 0"),
        "E303",
        10,
        14,
    ),
]


# (id, language, text, code, line, column): a clean file but for this one warning or note.
WARNED = [
    ("unused-signal", "mtl", MTL + "signal w : s\n", "W601", 3, 8),
    ("unused-param", "scn", SCN.replace("ego =", "param w = Range(0, 1)\nego ="), "W602", 7, 7),
    ("unused-controller-param", "scn", SCN.replace("= -1)", "= -1, q in [0, 1])"), "W602", 9, 33),
    (
        "unread-output",
        "scn",
        SCN.replace("controller", "perception compass -> t_hat\ncontroller").replace(
            "  require ok", "    t_hat = 0\n  require ok"
        ),
        "I603",
        9,
        23,
    ),
    ("depth-past-horizon", "scn", SCN, "W604", 25, 9, MTL.replace("always", "always[0, 3 s]")),
    ("unrequired-spec", "scn", SCN, "W605", 2, 8, MTL + "spec other = d > 0\n"),
    (
        "unread-observe",
        "scn",
        SCN.replace("surrogate", "observe\n  x = ego.speed\nsurrogate"),
        "W606",
        12,
        3,
    ),
    ("horizon-not-whole", "scn", SCN.replace("after 2 s", "after 2.01 s"), "W607", 5, 17),
    ("plain-number-km-h", "mtl", "signal v : km/h\nspec a = v <= 50\n", "W608", 2, 15),
]


@pytest.mark.parametrize("text,language", [(MTL, "mtl"), (SCN, "scn")], ids=["mtl", "scn"])
def test_the_base_files_are_clean(text, language):
    analysis = analyze(text, f"/w/t.{language}", files())
    assert [d.format() for d in analysis.diagnostics] == []


def test_there_are_at_least_25_broken_files():
    assert len(BROKEN) >= 25
    assert len({case[0] for case in BROKEN}) == len(BROKEN)


@pytest.mark.parametrize("case", BROKEN, ids=[c[0] for c in BROKEN])
def test_broken_file(case):
    _, language, text, code, line, column, *mtl = case
    analysis = analyze(text, f"/w/t.{language}", files(*mtl))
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


@pytest.mark.parametrize("case", WARNED, ids=[c[0] for c in WARNED])
def test_warning(case):
    _, language, text, code, line, column, *mtl = case
    analysis = analyze(text, f"/w/t.{language}", files(*mtl))
    assert [(d.code, d.line, d.column) for d in analysis.diagnostics] == [(code, line, column)]


def test_absurdly_deep_nesting_is_a_diagnostic_at_its_statement_not_a_crash():
    text = "signal x : m\nspec a = x" + " + x" * 3000 + " > 0\nspec b = x > 0 m\n"
    (d,) = analyze(text, "/w/t.mtl").diagnostics
    assert (d.code, d.line, d.column) == ("E106", 2, 10)
    assert "3003 levels" in d.message and "nested too deeply" not in d.message


def test_hints_for_other_tools_operators_and_statement_forms():
    (d,) = analyze("signal x : m\nspec a = (x > 0) iff (x < 1)\n", "/w/t.mtl").diagnostics
    assert d.hint == "there is no iff: write (a implies b) and (b implies a)"
    text = SCN[: -len("require ok\n")] + "require always (d > 0)\n"
    (d,) = analyze(text, "/w/t.scn", files()).diagnostics
    assert (d.line, d.column) == (25, 16)
    assert d.hint.startswith("require SPEC, ...")
