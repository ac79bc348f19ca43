"""The README's tour of the two languages is accepted as written, from where it says it lives,
and its install and exit-status sections say what a new user needs."""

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

    # The scn block lives in scenarios/ as its first line says, and imports ../specs/lane.mtl.
    analysis = analyze(text, str(ROOT / "scenarios" / f"README.{kind}"))
    errors = [d.format() for d in analysis.diagnostics if d.is_error]
    assert errors == []


def test_the_scn_tour_names_the_file_its_import_is_relative_to():
    scn = next(text for kind, text in BLOCKS if kind == "scn")
    first = scn.splitlines()[0]
    assert first.startswith("# scenarios/") and 'import "../specs/lane.mtl"' in scn


def test_the_install_is_the_whole_sequence_and_exit_status_3_is_documented():
    readme = (ROOT / "README.md").read_text()
    install = readme.split("## Install", 1)[1].split("\n## ", 1)[0]
    steps = ["git clone", "cd cegis", "python3 -m venv", "activate", "torch==2.13.0", '-e ".[dev]"']
    positions = [install.index(step) for step in steps]
    assert positions == sorted(positions)
    assert "**3** no verdict" in readme
