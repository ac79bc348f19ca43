"""The README's tour of the two languages is accepted by the parser as written."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BLOCKS = re.findall(r"```(scn|mtl)\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_the_readme_has_a_tour_of_both_languages():
    assert {kind for kind, _ in BLOCKS} == {"scn", "mtl"}


@pytest.mark.parametrize("kind,text", BLOCKS, ids=[kind for kind, _ in BLOCKS])
def test_tour_block_has_no_errors(kind, text):
    from cegis.lang.analysis import analyze

    # The scn block imports specs/lane.mtl relative to the repository root, as a user would.
    analysis = analyze(text, str(ROOT / f"README.{kind}"))
    errors = [d.format() for d in analysis.diagnostics if d.is_error]
    assert errors == []
