"""Controller state in .scn: `state z : UNIT = INITIAL` and `next z = ...` parse, compile to
ControllerState, and each bad declaration is one diagnostic with its code and position."""

import math

import pytest
from lang_helpers import HEAD, TAIL, files
from lang_helpers import MTL as BASE_MTL

from cegis.lang import analyze
from cegis.lang.loader import check_text
from cegis.lang.lsp import features
from cegis.lang.lsp.positions import LineIndex
from cegis.runtime.expr import Binary, Name, Num, evaluate
from cegis.runtime.scenario import ControllerState

MTL = (
    BASE_MTL
    + """\
signal integral : m*s
spec small = always (abs(integral) <= 10 m * 1 s)
"""
)

PID = """\
controller pid(kp in [-5, 0] 1/m = -0.5, ki in [-1, 0] 1/m/s = -0.1)
  state integral : m*s = 0
  state d_prev : m = inf
  state x = 0 m
  steer = kp * d_hat + ki * integral + 0 * x / 1 m + 0 * min(d_prev, 0 m) / 1 m
  next integral = integral + d_hat * 50 ms
  next d_prev = d_hat
  next x = x + (d_hat - x) * 0.3
"""


def check(controller: str, tail: str = TAIL, mtl: str = MTL):
    text = HEAD + controller + tail
    return analyze(text, "t.scn", files(mtl)), text


def compiled(controller: str):
    text = HEAD + controller + TAIL
    checked = check_text(text, "t.scn", files(MTL))
    assert not checked.ctx.failed, [d.format() for d in checked.ctx.diagnostics]
    return checked.scenario.controller


def findings(analysis):
    """Every diagnostic but the notes on unread outputs and unrequired specs."""
    ignored = {"I603", "W605"}
    return [(d.code, d.line, d.column) for d in analysis.diagnostics if d.code not in ignored]


def test_a_pid_with_a_filter_and_an_inf_start_compiles():
    template = compiled(PID)
    assert template.state_names == ("integral", "d_prev", "x")
    integral, d_prev, x = template.state
    assert integral == ControllerState(
        "integral",
        Num(0.0),
        Binary("+", Name("integral"), Binary("*", Name("d_hat"), Num(0.05))),
        "m*s",
    )
    assert d_prev.initial == Name("inf") and d_prev.update == Name("d_hat") and d_prev.unit == "m"
    assert x.unit == "" and x.initial == Num(0.0)
    assert [name for name, _ in template.law] == ["steer"]


def test_a_plain_initial_value_is_read_in_the_declared_unit():
    template = compiled(
        "controller c(k in [-1, 0] = -1)\n"
        "  state z : cm = 5\n"
        "  steer = k * (d_hat + z) / 1 m\n"
        "  next z = d_hat\n"
    )
    (z,) = template.state
    assert math.isclose(float(evaluate(z.initial, {})), 0.05)


def test_a_memoryless_law_has_no_state():
    template = compiled("controller c(k in [-1, 0] = -1)\n  steer = k * d_hat / 1 m\n")
    assert template.state == ()


def test_the_initial_value_may_read_the_controllers_parameters():
    template = compiled(
        "controller c(k in [-1, 0] 1/m = -1)\n"
        "  state u : rad = k * 0.1 m\n"
        "  steer = u\n"
        "  next u = k * d_hat\n"
    )
    assert template.state[0].initial == Binary("*", Name("k"), Num(0.1))


def test_the_pid_lints_clean_and_a_spec_may_name_its_state():
    analysis, _ = check(PID, TAIL.replace("require ok\n", "require ok, small\n"))
    assert findings(analysis) == []


# (id, body, code, line, column): the body's first finding, and its only one. The controller
# starts on line 9 of the file.
BAD = [
    (
        "next-of-an-undeclared-state",
        "  steer = k * d_hat / 1 m\n  next z = d_hat\n",
        "E223",
        11,
        8,
    ),
    (
        "next-before-the-declaration",
        "  next z = d_hat\n  state z : m = 0\n  steer = k * (d_hat + z) / 1 m\n  next z = 0\n",
        "E223",
        10,
        8,
    ),
    (
        "update-reads-an-undefined-name",
        "  state z : m = 0\n  steer = k * (d_hat + z) / 1 m\n  next z = z + d_hut\n",
        "E201",
        12,
        16,
    ),
    (
        "update-in-the-wrong-unit",
        "  state z : m = 0\n  steer = k * (d_hat + z) / 1 m\n  next z = d_hat * 1 s\n",
        "E302",
        12,
        12,
    ),
    (
        "initial-value-in-the-wrong-unit",
        "  state z : m = 2 s\n  steer = k * (d_hat + z) / 1 m\n  next z = d_hat\n",
        "E302",
        10,
        17,
    ),
    (
        "initial-value-reads-a-perception-output",
        "  state z : m = d_hat\n  steer = k * (d_hat + z) / 1 m\n  next z = d_hat\n",
        "E201",
        10,
        17,
    ),
    (
        "a-state-declared-twice",
        "  state z : m = 0\n  state z : m = 1\n  steer = k * (d_hat + z) / 1 m\n  next z = d_hat\n",
        "E202",
        11,
        9,
    ),
    (
        "a-state-named-like-a-parameter",
        "  state k : m = 0\n  steer = k * d_hat / 1 m\n",
        "E202",
        10,
        9,
    ),
    (
        "a-state-named-like-a-perception-output",
        "  state d_hat : m = 0\n  steer = k * d_hat / 1 m\n",
        "E202",
        10,
        9,
    ),
    (
        "the-law-assigns-a-state",
        "  state z : m = 0\n  z = d_hat\n  steer = k * (d_hat + z) / 1 m\n  next z = d_hat\n",
        "E202",
        11,
        3,
    ),
    (
        "two-updates-of-one-state",
        "  state z : m = 0\n  steer = k * (d_hat + z) / 1 m\n  next z = d_hat\n  next z = 0\n",
        "E502",
        13,
        3,
    ),
    (
        "a-state-never-updated",
        "  state z : m = 0\n  steer = k * (d_hat + z) / 1 m\n",
        "W610",
        10,
        9,
    ),
    (
        "a-state-never-read",
        "  state z : m = 0\n  steer = k * d_hat / 1 m\n  next z = z + d_hat\n",
        "W611",
        10,
        9,
    ),
    (
        "a-state-unit-that-is-unknown",
        "  state z : furlong = 0\n  steer = k * (d_hat + z) / 1 m\n  next z = d_hat\n",
        "E301",
        10,
        13,
    ),
]


@pytest.mark.parametrize("body,code,line,column", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_each_bad_state_declaration_is_one_finding_at_its_position(body, code, line, column):
    analysis, _ = check("controller c(k in [-1, 0] = -1)\n" + body)
    assert findings(analysis) == [(code, line, column)], [d.format() for d in analysis.diagnostics]
    assert analysis.diagnostics[0].file == "t.scn"


def test_a_controller_state_clashing_with_a_surrogate_state_is_e202():
    analysis, _ = check(
        "controller c(k in [-1, 0] = -1)\n"
        "  state v : m = 0\n"
        "  steer = k * (d_hat + v) / 1 m\n"
        "  next v = d_hat\n"
    )
    assert findings(analysis)[0] == ("E202", 14, 12)  # `state d, v` of the surrogate


def test_a_state_read_only_by_a_required_spec_is_not_w611():
    controller = (
        "controller c(k in [-1, 0] = -1)\n"
        "  state integral : m*s = 0\n"
        "  steer = k * d_hat / 1 m\n"
        "  next integral = integral + d_hat * 50 ms\n"
    )
    analysis, _ = check(controller, TAIL.replace("require ok\n", "require ok, small\n"))
    assert findings(analysis) == []


def test_a_spec_reading_a_state_in_another_unit_is_e302():
    analysis, _ = check(PID.replace("state integral : m*s", "state integral : m"))
    codes = [c for c, _, _ in findings(analysis)]
    assert "E302" in codes


def test_a_syntax_error_in_a_state_line_names_its_form():
    analysis, _ = check("controller c(k in [-1, 0] = -1)\n  steer = k * d_hat / 1 m\n  next = 1\n")
    (error,) = [d for d in analysis.diagnostics if d.code == "E101"]
    assert (error.line, error.column) == (11, 8)
    assert "next STATE = EXPRESSION" in (error.hint or "")


def test_hover_on_a_state_shows_its_declaration():
    analysis, text = check(PID)
    index = LineIndex(text)
    lines = text.split("\n")
    row = next(i for i, line in enumerate(lines) if line.startswith("  next integral"))
    column = lines[row].index("integral + d_hat") + 1  # the read on the right-hand side
    hover = features.hover(analysis, index, row + 1, column)
    assert hover is not None
    assert "controller state integral : m*s = 0" in hover.contents.value
    target = lines[row].index("integral") + 1  # the state `next` updates
    assert (
        "controller state integral"
        in features.hover(analysis, index, row + 1, target).contents.value
    )


def test_a_state_is_inside_its_controller_in_the_outline():
    analysis, text = check(PID)
    outline = features.document_symbols(analysis, LineIndex(text))
    controller = next(s for s in outline if s.name == "pid")
    assert [s.name for s in controller.children] == [
        "kp",
        "ki",
        "integral",
        "d_prev",
        "x",
        "steer",
    ]
