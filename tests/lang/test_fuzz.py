"""Mutated shipped examples: no exception escapes analyze or lint, every error is positioned."""

import re
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples

from cegis.lang import analyze, lint_paths
from cegis.lang.syntax import one_line_end

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = {
    str(ROOT / "scenarios" / "lane.scn"): (ROOT / "scenarios" / "lane.scn").read_text(),
    str(ROOT / "scenarios" / "braking.scn"): (ROOT / "scenarios" / "braking.scn").read_text(),
    str(ROOT / "specs" / "lane.mtl"): (ROOT / "specs" / "lane.mtl").read_text(),
    str(ROOT / "specs" / "braking.mtl"): (ROOT / "specs" / "braking.mtl").read_text(),
}
FUZZ = settings(max_examples=examples(120))
# Pieces of the languages are more likely than random characters to reach deep states.
PIECES = st.sampled_from(
    ["(", ")", "[", "]", ",", "=", "'", "\n", "\n  ", "\n    ", " if ", " then ", " else ",
     " and ", "always", "[0, 4 s]", "E(", "ego.", " m", " km/h", "->", "#", '"', "+ [-1, 1]",
     "param x = Range(0, 1)\n", "spec", "surrogate\n", "\t", "\x00", "é", "1e", "...", "\r"]
)  # fmt: skip


def check(text: str, file: str) -> None:
    analysis = analyze(text, file)
    lines = one_line_end(text).split("\n")  # "\r\n" and a lone "\r" end lines too
    for d in analysis.diagnostics:
        assert d.code != "E999", d.message
        assert d.file == file
        assert 1 <= d.line <= len(lines), d
        assert 1 <= d.column <= len(lines[d.line - 1]) + 1, d
        assert (d.end_line, d.end_column) >= (d.line, d.column), d
        assert d.end_line <= len(lines), d
        if d.code == "E101":  # in words, never lark's terminal names (RPAR, _NL, __ANON_0)
            words = re.sub(r"'[^']*'|number \S+", "", d.message)  # what the user typed
            assert not re.search(r"\b_*[A-Z][A-Z_0-9]{2,}\b", words), d.message
    for symbol in analysis.symbols:
        assert symbol.span.file == file
    for ref in analysis.references:
        assert ref.span.file == file and 1 <= ref.span.line <= len(lines), ref


@st.composite
def mutated(draw):
    file = draw(st.sampled_from(sorted(EXAMPLES)))
    text = EXAMPLES[file]
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["insert", "delete", "truncate", "replace"]))
        at = draw(st.integers(0, len(text)))
        if kind == "insert":
            piece = draw(st.one_of(PIECES, st.text(max_size=8)))
            text = text[:at] + piece + text[at:]
        elif kind == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 40)) :]
        elif kind == "truncate":
            text = text[:at]
        else:
            text = text[:at] + draw(st.sampled_from(["x", "0", " ", "", "\n"])) + text[at + 1 :]
    return file, text


@FUZZ
@given(mutated())
def test_mutated_examples(case):
    file, text = case
    check(text, file)


@FUZZ
@given(st.sampled_from(sorted(EXAMPLES)), st.binary(max_size=300))
def test_random_bytes(file, data):
    check(data.decode("latin-1"), file)


@settings(max_examples=examples(40))
@given(st.sampled_from(sorted(EXAMPLES)), st.binary(min_size=1, max_size=200), st.integers(0, 400))
def test_lint_of_bytes_on_disk(tmp_path_factory, file, data, at):
    original = EXAMPLES[file].encode()
    path = tmp_path_factory.mktemp("fuzz") / Path(file).name
    path.write_bytes(original[:at] + data + original[at:])
    for d in lint_paths([path]):
        assert d.code != "E999", d.message
        assert d.line >= 1 and d.column >= 1
