"""analyze(): what lint and the editor see: symbols, references across files, scope."""

from pathlib import Path

import pytest

from cegis.lang import KEYWORDS, analyze

ROOT = Path(__file__).resolve().parents[2]
LANE = ROOT / "scenarios" / "lane.scn"


def at(analysis, line, column):
    """The symbol referred to (or declared) at line:column."""
    for ref in analysis.references:
        s = ref.span
        if s.line == line and s.column <= column < s.end_column:
            return ref.symbol
    for symbol in analysis.symbols:
        s = symbol.span
        if s.line == line and s.column <= column < s.end_column:
            return symbol
    return None


@pytest.fixture(scope="module")
def lane():
    return analyze(LANE.read_text(), str(LANE))


def test_declared_symbols_have_kinds_spans_and_hover_details(lane):
    symbols = {(s.name, s.kind): s for s in lane.symbols}
    d0 = symbols["d0", "param"]
    assert (d0.span.line, d0.span.column, d0.span.end_column) == (9, 7, 9)
    assert d0.detail == "param d0 = Range(-0.4, 0.4) m"
    assert symbols["d_hat", "perception"].detail.startswith("perception lane_camera -> d_hat (m)")
    assert ("p1", "controller_param") in symbols and ("steer", "control") in symbols
    assert {("d", "state"), ("theta", "state"), ("v", "state")} <= set(symbols)
    assert ("lane_keeping", "scenario") in symbols and ("ego", "agent") in symbols


def test_references_resolve_to_declarations(lane):
    text = LANE.read_text().split("\n")
    line = next(i for i, row in enumerate(text, 1) if row.startswith("  steer ="))
    column = text[line - 1].index("d_hat") + 1
    symbol = at(lane, line, column)
    assert (symbol.name, symbol.kind, symbol.span.line) == ("d_hat", "perception", 15)
    ego_line = next(i for i, row in enumerate(text, 1) if "= ego.lane_offset" in row)
    ego = at(lane, ego_line, text[ego_line - 1].index("ego") + 1)
    assert (ego.name, ego.kind) == ("ego", "agent")


def test_references_to_specs_name_the_imported_file(lane):
    specs = [r.symbol for r in lane.references if r.symbol.kind == "spec"]
    assert {s.name for s in specs} == {"bounded", "settles"}
    for symbol in specs:
        assert Path(symbol.span.file) == ROOT / "specs" / "lane.mtl"
        assert symbol.detail.startswith(f"spec {symbol.name} = ")


def test_scope_holds_imported_signals_and_specs(lane):
    scope = {(s.name, s.kind) for s in lane.scope}
    assert {("d", "signal"), ("theta", "signal"), ("bounded", "spec")} <= scope
    assert {(s.name, s.kind) for s in lane.symbols} <= scope


def test_read_callback_sees_unsaved_buffers():
    seen = []

    def read(path):
        seen.append(path)
        return "signal d : m\nspec ok = always (d >= 0)\n"

    text = LANE.read_text().replace("bounded, settles", "ok")
    analysis = analyze(text, str(LANE), read)
    assert seen == [str(ROOT / "specs" / "lane.mtl")]
    assert [d.code for d in analysis.diagnostics if d.is_error] == []


def test_mtl_signals_are_referenced_by_specs():
    text = "signal d : m\nsignal unused : s\nspec a = always (d >= 0)\n"
    analysis = analyze(text, "/w/a.mtl")
    assert [(r.symbol.name, r.span.line, r.span.column) for r in analysis.references] == [
        ("d", 3, 18)
    ]
    assert [(d.code, d.line) for d in analysis.diagnostics] == [("W601", 2)]


def test_a_syntax_error_keeps_the_other_symbols():
    text = LANE.read_text().replace("step 50 ms", "step 50 ms ms")
    analysis = analyze(text, str(LANE))
    assert [d.code for d in analysis.diagnostics] == ["E101"]
    assert {"d0", "steer", "d_hat"} <= {s.name for s in analysis.symbols}


@pytest.mark.parametrize(
    "junk", ["", "\x00\x01\x02", "((((((((", "surrogate\n  alpha\n    x =", "é" * 50, "\t\n\t x"]
)
def test_analyze_never_raises(junk):
    for file in ("/w/a.scn", "/w/a.mtl"):
        analysis = analyze(junk, file)
        assert all(d.code != "E999" for d in analysis.diagnostics)


def test_keywords_come_from_the_grammars():
    assert {"scenario", "param", "controller", "surrogate", "dynamics", "with"} <= set(
        KEYWORDS["scn"]
    )
    assert {"always", "eventually", "until", "since", "prev", "signal", "spec"} <= set(
        KEYWORDS["mtl"]
    )
    assert "Range" not in KEYWORDS["scn"]  # a distribution name, checked, not reserved


@pytest.mark.parametrize("old,new", [("\n", "\r\n"), ("    ", "\t")], ids=["crlf", "tabs"])
def test_line_ends_and_tab_indentation(old, new):
    text = LANE.read_text().replace(old, new)
    analysis = analyze(text, str(LANE))
    assert [d.code for d in analysis.diagnostics if d.is_error] == []
