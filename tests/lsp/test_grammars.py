"""The VS Code extension: valid manifests, and TextMate grammars that colour the case studies.

The tokenizer below follows TextMate's rule for `match` and `begin`/`end` patterns (at each point
the earliest match wins, ties go to the first pattern), with Python's `re` for Oniguruma, which
agree on the constructs these grammars use.
"""

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
VSCODE = ROOT / "editors" / "vscode"


def load(name: str) -> dict:
    return json.loads((VSCODE / name).read_text(encoding="utf-8"))


GRAMMARS = {
    g["scopeName"]: g
    for g in (load("syntaxes/scn.tmLanguage.json"), load("syntaxes/mtl.tmLanguage.json"))
}


def flatten(patterns: list, grammar: dict) -> list[dict]:
    """The patterns with every `include` replaced by what it names."""
    result = []
    for pattern in patterns:
        include = pattern.get("include")
        if include is None:
            if "patterns" in pattern and "match" not in pattern and "begin" not in pattern:
                result += flatten(pattern["patterns"], grammar)
            else:
                result.append(pattern)
            continue
        scope, _, rule = include.partition("#")
        target = GRAMMARS[scope] if scope else grammar
        result += flatten([target["repository"][rule]] if rule else target["patterns"], target)
    return result


def tokens(scope: str, text: str) -> dict[str, str]:
    """Text of each captured or named token -> its scope name (the last one seen wins)."""
    grammar = GRAMMARS[scope]
    rules = flatten(grammar["patterns"], grammar)
    found: dict[str, str] = {}
    for line in text.splitlines():
        at = 0
        while at < len(line):
            best = None
            for rule in rules:
                match = re.compile(rule.get("match") or rule["begin"]).search(line, at)
                if not match or match.end() == match.start():
                    continue
                if best is None or match.start() < best[0].start():
                    best = (match, rule)
            if best is None:
                break
            match, rule = best
            end = match.end()
            if "begin" in rule:
                close = re.compile(rule["end"]).search(line, end)
                end = close.end() if close else len(line)
                found[line[match.start() : end]] = rule["name"]
            elif "name" in rule:
                found[match.group(0)] = rule["name"]
            for group, capture in rule.get("captures", {}).items():
                if match.group(int(group)):
                    found[match.group(int(group))] = capture["name"]
            at = end
    return found


def test_manifest_names_existing_grammars_and_configuration():
    manifest = load("package.json")
    assert manifest["main"] == "./extension.js" and (VSCODE / "extension.js").is_file()
    assert "vscode-languageclient" in manifest["dependencies"]
    languages = {lang["id"]: lang for lang in manifest["contributes"]["languages"]}
    assert languages["scn"]["extensions"] == [".scn"]
    assert languages["mtl"]["extensions"] == [".mtl"]
    for grammar in manifest["contributes"]["grammars"]:
        assert load(grammar["path"])["scopeName"] == grammar["scopeName"]
    for lang in languages.values():
        config = load(lang["configuration"])
        assert config["comments"]["lineComment"] == "#"
        assert ["(", ")"] in config["brackets"] and ["[", "]"] in config["brackets"]
    assert not (VSCODE / "node_modules").exists() and not (VSCODE / "package-lock.json").exists()


# What users write: the shipped scenarios and specs and the language reference's examples.
WRITTEN = {
    "source.cegis.scn": [*ROOT.glob("scenarios/**/*.scn"), *ROOT.glob("examples/**/*.scn")],
    "source.cegis.mtl": list(ROOT.glob("specs/*.mtl")),
}


@pytest.mark.parametrize("scope", sorted(GRAMMARS))
def test_every_rule_compiles_and_colours_something_users_write(scope):
    lines = (ROOT / "docs" / "language.md").read_text(encoding="utf-8").splitlines()
    for path in WRITTEN[scope]:
        lines += path.read_text(encoding="utf-8").splitlines()
    for rule in flatten(GRAMMARS[scope]["patterns"], GRAMMARS[scope]):
        for key in ("match", "begin", "end"):
            if key in rule:
                re.compile(rule[key])
        start = re.compile(rule.get("match") or rule["begin"])
        assert any(start.search(line) for line in lines), f"{rule.get('name')} matches nothing"


def test_mtl_case_study_is_coloured():
    seen = tokens("source.cegis.mtl", (ROOT / "specs" / "lane.mtl").read_text(encoding="utf-8"))
    assert seen["signal"].startswith("keyword.other")
    assert seen["theta"] == "variable.other.signal.cegis"
    assert seen["bounded"] == "entity.name.function.spec.cegis"
    assert seen["always"] == seen["eventually"] == "keyword.control.temporal.cegis"
    assert seen["abs"] == "support.function.builtin.cegis"
    assert seen["4"] == "constant.numeric.cegis" and seen["rad"] == "keyword.other.unit.cegis"
    assert seen["and"] == "keyword.operator.logical.cegis"
    assert seen["# deviation of the car from the lane center"].startswith("comment.line")


def test_scn_case_study_is_coloured():
    seen = tokens("source.cegis.scn", (ROOT / "scenarios" / "lane.scn").read_text(encoding="utf-8"))
    assert seen["lane_keeping"] == "entity.name.namespace.cegis"
    assert seen['"../specs/lane.mtl"'] == "string.quoted.double.cegis"
    assert seen["pybullet.straight_road"] == "entity.name.type.world.cegis"
    assert seen["d0"] == "variable.other.constant.cegis"
    assert seen["Range"] == "support.function.distribution.cegis"
    assert seen["km/h"] == "keyword.other.unit.cegis"
    assert seen["50"] == "constant.numeric.cegis" and seen["ms"] == "keyword.other.unit.cegis"
    assert seen["lane_camera"] == "entity.name.type.perception.cegis"
    assert seen["surrogate"] == seen["dynamics"] == "keyword.control.section.cegis"
    assert seen["'"] == "keyword.operator.derivative.cegis"
    assert seen["E"] == "support.function.error-model.cegis"
    assert seen["lane_offset"] == "variable.other.member.cegis"
    assert seen["Car"] == "entity.name.type.agent.cegis"


@pytest.mark.parametrize(
    ("language", "scope"), [("scn", "source.cegis.scn"), ("mtl", "source.cegis.mtl")]
)
def test_every_reserved_word_is_coloured(language, scope):
    from cegis.lang import KEYWORDS

    for word in KEYWORDS[language]:
        seen = tokens(scope, f"  {word}  ")
        assert seen.get(word, "").startswith(("keyword.", "constant.language.")), word
