"""The request answers, computed from hand-built Analysis objects (no checker, no client)."""

from lsprotocol import types

from cegis.diagnostics import Diagnostic, Severity, Span
from cegis.lang.analysis import Analysis, Reference, Symbol
from cegis.lang.lsp import features
from cegis.lang.lsp.positions import LineIndex
from cegis.runtime.registry import registry

SCN = "/w/lane.scn"
MTL = "/w/lane.mtl"
TEXT = """scenario demo
import "lane.mtl"
param d0 = Range(-0.4, 0.4) m   # 😀 before nothing
ego = new Car with lane_offset d0
require bounded
  d = ego.lane_offset + road.heading + ego.wings
"""


def span(text: str, file: str, needle: str, nth: int = 0) -> Span:
    """The span of the nth occurrence of `needle` in `text` (1-based, end exclusive)."""
    at = -1
    for _ in range(nth + 1):
        at = text.index(needle, at + 1)
    line = text.count("\n", 0, at) + 1
    column = at - (text.rfind("\n", 0, at) + 1) + 1
    return Span(file, line, column, line, column + len(needle))


D0 = Symbol("d0", "param", span(TEXT, SCN, "d0"), "param d0 = Range(-0.4, 0.4) m")
EGO = Symbol("ego", "agent", span(TEXT, SCN, "ego"), "ego = new Car with lane_offset d0")
BOUNDED = Symbol("bounded", "spec", Span(MTL, 4, 6, 4, 13), "spec bounded = always (abs(d) <= 1 m)")
SIGNAL_D = Symbol("d", "signal", Span(MTL, 1, 8, 1, 9), "signal d : m")
ANALYSIS = Analysis(
    file=SCN,
    diagnostics=[
        Diagnostic(SCN, 3, 30, 3, 31, Severity.WARNING, "W1", "odd", "do it right"),
        Diagnostic(MTL, 1, 1, 1, 2, Severity.ERROR, "E1", "in another file"),
    ],
    symbols=[EGO, D0],
    references=[
        Reference(span(TEXT, SCN, "d0", 1), D0),
        Reference(span(TEXT, SCN, "bounded"), BOUNDED),
    ],
    scope=[D0, EGO, BOUNDED, SIGNAL_D],
)
INDEX = LineIndex(TEXT)
NAMES = features.registry_names(registry())


def test_diagnostics_of_this_file_only_with_hint_and_utf16_range():
    [diagnostic] = features.to_diagnostics(ANALYSIS, INDEX)
    assert diagnostic.severity == types.DiagnosticSeverity.Warning
    assert diagnostic.code == "W1" and diagnostic.source == "cegis"
    assert diagnostic.message == "odd (hint: do it right)"
    assert diagnostic.range.start == types.Position(line=2, character=29)


def test_hover_on_a_use_shows_the_declaration():
    use = span(TEXT, SCN, "d0", 1)
    result = features.hover(ANALYSIS, INDEX, use.line, use.column + 1)
    assert "param d0 = Range(-0.4, 0.4) m" in result.contents.value
    assert result.range == INDEX.range(use)


def test_hover_on_a_spec_from_another_file_names_that_file():
    use = span(TEXT, SCN, "bounded")
    result = features.hover(ANALYSIS, INDEX, use.line, use.end_column)
    assert "always (abs(d) <= 1 m)" in result.contents.value
    assert "lane.mtl" in result.contents.value and "line 4" in result.contents.value


def test_hover_on_a_declaration_and_on_nothing():
    assert "Range" in features.hover(ANALYSIS, INDEX, 3, 7).contents.value
    assert features.hover(ANALYSIS, INDEX, 1, 3) is None


def test_definition_resolves_through_locate():
    use = span(TEXT, SCN, "bounded")
    seen = []

    def locate(where):
        seen.append(where)
        return types.Location(uri="file:///w/lane.mtl", range=LineIndex("").range(where))

    [location] = features.definition(ANALYSIS, use.line, use.column, locate)
    assert seen == [BOUNDED.span] and location.uri.endswith("lane.mtl")
    assert features.definition(ANALYSIS, 1, 1, locate) == []
    assert features.definition(ANALYSIS, use.line, use.column, lambda where: None) == []


def test_a_controllers_parameters_and_laws_are_inside_it_in_the_outline():
    text = "param a = Range(0, 1)\ncontroller c(k in [0, 1] = 0.5)\n  u = k * a\n"
    symbols = [
        Symbol("a", "param", span(text, SCN, "a"), "param a"),
        Symbol("c", "controller", span(text, SCN, "c("), "controller c"),
        Symbol("k", "controller_param", span(text, SCN, "k in"), "k in [0, 1]"),
        Symbol("u", "control", span(text, SCN, "u ="), "control u"),
    ]
    index = LineIndex(text)
    outline = features.document_symbols(Analysis(SCN, symbols=symbols), index)
    assert [s.name for s in outline] == ["a", "c"]
    controller = outline[1]
    assert [s.name for s in controller.children] == ["k", "u"]
    assert controller.range.start == controller.selection_range.start
    assert controller.range.end == index.range(symbols[3].span).end  # encloses its children
    assert outline[0].children is None


def test_document_symbols_in_source_order():
    result = features.document_symbols(ANALYSIS, INDEX)
    assert [s.name for s in result] == ["d0", "ego"]
    assert result[0].kind == types.SymbolKind.Constant
    assert result[0].selection_range == INDEX.range(D0.span)


def labels(items):
    return {item.label for item in items}


def test_completion_offers_scope_functions_and_keywords():
    items = features.completion(ANALYSIS, "  steer = ", ("param", "spec"), NAMES, ("abs", "sin"))
    assert {"d0", "ego", "bounded", "d", "abs", "sin", "param", "spec"} <= labels(items)
    kinds = {item.label: item.kind for item in items}
    assert kinds["param"] == types.CompletionItemKind.Keyword
    assert kinds["abs"] == types.CompletionItemKind.Function


def test_completion_after_require_offers_only_specs():
    assert labels(features.completion(ANALYSIS, "require bou", ("spec",), NAMES)) == {"bounded"}


def test_completion_of_registry_names():
    assert "pybullet.straight_road" in labels(features.completion(ANALYSIS, "world py", (), NAMES))
    assert "Car" in labels(features.completion(ANALYSIS, "ego = new C", (), NAMES))
    assert "lane_camera" in labels(features.completion(ANALYSIS, "perception ", (), NAMES))


def test_completion_of_an_agents_observables_and_world_objects():
    assert {"lane_offset", "heading", "speed"} <= labels(
        features.completion(ANALYSIS, "    d = ego.", (), NAMES)
    )
    assert "heading" in labels(features.completion(ANALYSIS, "theta = road.", (), NAMES))
    assert features.completion(ANALYSIS, "x = nothing.", (), NAMES) == []


def test_completion_on_a_settings_line_offers_its_keys_and_choices():
    keys = labels(features.completion(ANALYSIS, "learn ", ("param",), NAMES))
    assert {"method", "clusters", "max_clusters", "bound", "seed"} <= keys and "param" not in keys
    later = labels(features.completion(ANALYSIS, "learn method gmm, cl", (), NAMES))
    assert "clusters" in later and "method" not in later
    assert labels(features.completion(ANALYSIS, "learn method ", (), NAMES)) == {
        "kmeans",
        "gmm",
        "tree",
    }
    assert labels(features.completion(ANALYSIS, "learn bound ", (), NAMES)) == set()
    assert "budget" in labels(features.completion(ANALYSIS, "falsify ", (), NAMES))


def test_no_completion_in_a_comment():
    assert features.completion(ANALYSIS, "param x = 1  # d", ("param",), NAMES) == []


UNITS = {"m": "metre", "km": "kilometre", "s": "second"}


def test_units_lead_the_completion_after_a_number_or_a_bracket():
    for line in ("step 50 ", "step 50 m", "param v = Range(1, 2) k", "p in [0, 1] "):
        items = features.completion(ANALYSIS, line, ("param",), NAMES, (), UNITS)
        assert {"m", "km", "s", "param", "d0"} <= labels(items), line
        assert (
            min(items, key=lambda i: i.sort_text or i.label).kind == types.CompletionItemKind.Unit
        )


def test_no_units_after_a_name_ending_in_a_digit():
    items = features.completion(ANALYSIS, "  steer = p1 ", ("param",), NAMES, (), UNITS)
    assert not {"km", "s"} & labels(items)


def test_the_import_under_the_cursor():
    line = 'import "../specs/lane.mtl"   # the specs'
    assert features.import_at(line, line.index("specs") + 1) == "../specs/lane.mtl"
    assert features.import_at(line, line.index('"') + 1) == "../specs/lane.mtl"  # on a quote
    assert features.import_at(line, 2) is None  # on the keyword
    assert features.import_at(line, line.index("#") + 1) is None
    assert features.import_at("param x = 1", 3) is None


def test_hover_on_an_observable_reads_the_registry():
    line = TEXT.split("\n").index("  d = ego.lane_offset + road.heading + ego.wings") + 1
    text = TEXT.split("\n")[line - 1]
    on_member = features.member_hover(ANALYSIS, INDEX, line, text.index("offset") + 1, NAMES)
    assert "ego.lane_offset" in on_member.contents.value
    assert "[m] signed distance" in on_member.contents.value
    assert on_member.range == INDEX.range(span(TEXT, SCN, "ego.lane_offset"))
    road = features.member_hover(ANALYSIS, INDEX, line, text.index("road") + 1, NAMES)
    assert "[rad]" in road.contents.value
    assert features.member_hover(ANALYSIS, INDEX, line, text.index("wings") + 1, NAMES) is None
    assert features.member_hover(ANALYSIS, INDEX, line, 3, NAMES) is None  # on `d`
