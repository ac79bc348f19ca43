"""Position conversion: our 1-based code points <-> LSP's 0-based UTF-16 (or UTF-8/UTF-32)."""

import pytest
from lsprotocol import types

from cegis.diagnostics import Span
from cegis.lang.lsp.positions import UTF8, UTF16, UTF32, LineIndex, contains, units

TEXT = 'param x = Range(0, 1) m  # "😀" is one code point, two UTF-16 units\nsignal é : m\n'


def test_units_count_astral_characters_twice_in_utf16():
    assert units("a😀b", UTF16) == 4
    assert units("a😀b", UTF32) == 3
    assert units("a😀b", UTF8) == 6
    assert units("é", UTF16) == 1 and units("é", UTF8) == 2


def test_a_column_after_an_emoji_shifts_by_one_in_utf16():
    text = 'spec s = "😀" x'
    index = LineIndex(text)
    column = text.index("x") + 1  # 1-based code points
    assert index.to_lsp(1, column) == types.Position(line=0, character=column)  # one extra unit
    assert index.from_lsp(types.Position(line=0, character=column)) == (1, column)


@pytest.mark.parametrize("encoding", [UTF8, UTF16, UTF32])
def test_every_code_point_boundary_round_trips(encoding):
    index = LineIndex(TEXT, encoding)
    for number, line in enumerate(TEXT.split("\n"), start=1):
        for column in range(1, len(line) + 2):
            assert index.from_lsp(index.to_lsp(number, column)) == (number, column)


def test_a_character_inside_a_surrogate_pair_moves_past_it():
    index = LineIndex("😀x")
    assert index.from_lsp(types.Position(line=0, character=1)) == (1, 2)


def test_positions_outside_the_text_are_clamped():
    index = LineIndex("ab\ncd")
    assert index.to_lsp(0, 5) == types.Position(line=0, character=0)
    assert index.to_lsp(9, 1) == types.Position(line=1, character=2)
    assert index.to_lsp(1, 99) == types.Position(line=0, character=2)
    assert index.from_lsp(types.Position(line=7, character=0)) == (2, 3)
    assert index.from_lsp(types.Position(line=0, character=50)) == (1, 3)


def test_span_to_range_is_end_exclusive_and_never_inverted():
    index = LineIndex("signal 😀d : m")
    assert index.range(Span("f", 1, 8, 1, 10)) == types.Range(
        start=types.Position(line=0, character=7), end=types.Position(line=0, character=10)
    )
    inverted = index.range(Span("f", 1, 5, 1, 2))
    assert inverted.end == inverted.start


def test_unknown_encoding_falls_back_to_utf16():
    assert LineIndex("😀x", "utf-7").to_lsp(1, 2).character == 2


def test_contains_includes_the_end_of_a_name():
    span = Span("f", 3, 5, 3, 8)
    assert contains(span, 3, 5) and contains(span, 3, 8)
    assert not contains(span, 3, 4) and not contains(span, 3, 9) and not contains(span, 2, 6)
