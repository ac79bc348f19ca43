"""docs/language.md is tested against the grammars and tables so that it cannot drift."""

import dataclasses
import re
from pathlib import Path

import pytest

from cegis.lang import KEYWORDS, analyze
from cegis.lang.codes import CODES
from cegis.lang.scn import DISTRIBUTIONS
from cegis.lang.syntax import parse
from cegis.lang.units import UNITS
from cegis.runtime.expr import FUNCTIONS
from cegis.runtime.registry import registry
from cegis.runtime.scenario import (
    CertifySettings,
    FalsifySettings,
    LearnSettings,
    SynthesizeSettings,
)

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "language.md").read_text()
CODE_SPANS = set(re.findall(r"`([^`\n]+)`", DOC))
WORDS = set(re.findall(r"[A-Za-z_][\w.]*", " ".join(CODE_SPANS)))
BLOCKS = re.findall(r"```(scn|mtl)\n(.*?)```", DOC, re.S)


@pytest.mark.parametrize("language", ["scn", "mtl"])
def test_every_reserved_word_is_documented(language):
    assert set(KEYWORDS[language]) - WORDS == set()


def test_every_function_unit_distribution_and_setting_is_documented():
    assert {f"{name}(" for name in FUNCTIONS} - {w + "(" for w in WORDS} == set()
    assert set(UNITS) - WORDS == set()
    assert set(DISTRIBUTIONS) - WORDS == set()
    for cls in (FalsifySettings, SynthesizeSettings, LearnSettings, CertifySettings):
        assert {f.name for f in dataclasses.fields(cls)} - WORDS == set()


def test_every_registered_world_kind_and_module_is_documented():
    entries = registry()
    names = {*entries.worlds, *entries.agent_kinds, *entries.perception}
    assert names - WORDS == set()


def test_every_shipped_property_is_documented_with_its_default_and_what_a_run_accepts():
    from cegis.runtime.builtins import BUILTINS

    row = re.compile(r"^\|([^|]+)\| `(\w+)`[^|]*\|([^|]*)\|([^|]*)\|([^|]*)\|$", re.M)
    documented = {}
    for owners, name, unit, default, accepted in row.findall(DOC):
        for owner in re.findall(r"`([\w.]+)`", owners):
            documented[(owner, name)] = (unit.strip(), default.strip(), accepted.strip())
    owners = [*BUILTINS.worlds, *BUILTINS.agent_kinds]
    declared = [(o.name, q) for o in owners for q in o.properties]
    declared += [(m.name, q) for m in BUILTINS.perception for q in m.options]
    for owner, q in declared:
        unit, default, accepted = documented[(owner, q.name)]
        assert (unit, accepted) == (q.unit, q.accepted()), (owner, q.name)
        if q.default is not None:
            assert default == f"{q.default:g}", (owner, q.name)


def test_the_code_table_is_the_code_list():
    table = dict(re.findall(r"^\| ([EWI]\d{3}) \| (.+) \|$", DOC, re.M))
    assert set(table) == set(CODES)


def test_there_are_examples_of_both_languages():
    assert {language for language, _ in BLOCKS} == {"scn", "mtl"}
    assert len(BLOCKS) >= 15


@pytest.mark.parametrize(
    "language,text", BLOCKS, ids=[f"{k}-{i}" for i, (k, _) in enumerate(BLOCKS)]
)
def test_every_example_parses(language, text):
    assert parse(text, language, f"doc.{language}").diagnostics == []
    if language == "mtl":  # complete files: they also check clean
        errors = [d.format() for d in analyze(text, "doc.mtl").diagnostics]
        assert errors == []


STATEFUL = [text for language, text in BLOCKS if language == "scn" and "\n  next " in text]


def test_there_are_examples_of_a_controller_with_state():
    assert len(STATEFUL) >= 2  # the PID and the low-pass filter


@pytest.mark.parametrize("text", STATEFUL, ids=[f"state-{i}" for i in range(len(STATEFUL))])
def test_every_controller_state_example_lints_clean_in_the_lane_scenario(text):
    """Each example, as the controller of scenarios/lane.scn, gives no finding but the notes on
    the perception outputs it does not read."""
    lane = (ROOT / "scenarios" / "lane.scn").read_text()
    start, end = lane.index("controller lane_feedback"), lane.index("\nsurrogate")
    analysis = analyze(lane[:start] + text + lane[end:], str(ROOT / "scenarios" / "doc.scn"))
    assert [d.format() for d in analysis.diagnostics if d.code != "I603"] == []
