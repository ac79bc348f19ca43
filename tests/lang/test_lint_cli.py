"""`cegis lint`: output formats and exit codes."""

import json
from pathlib import Path

import pytest

from cegis.cli import main

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted(str(p) for p in [*ROOT.glob("scenarios/**/*.scn"), *ROOT.glob("specs/*.mtl")])


def test_shipped_files_are_clean(capsys):
    assert len(SHIPPED) >= 4 and any("/variants/" in p for p in SHIPPED)
    assert main(["lint", *SHIPPED]) == 0
    assert "error" not in capsys.readouterr().out


@pytest.fixture
def broken(tmp_path):
    path = tmp_path / "bad.mtl"
    path.write_text("signal d : m\nsignal t : rad\nspec a = d <= t\nspec b = (d > 0\n")
    return path


def test_text_format(broken, capsys):
    assert main(["lint", str(broken)]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith(f"{broken}:4:10: error[E103]: ")
    assert len(lines) == 1  # the syntax error hides the checker's findings: no cascade


def test_check_errors_and_warnings(tmp_path, capsys):
    path = tmp_path / "a.mtl"
    path.write_text("signal d : m\nsignal t : rad\nsignal w : s\nspec a = d <= t\n")
    assert main(["lint", str(path)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out == [
        f"{path}:3:8: warning[W601]: signal 'w' is declared but no spec uses it",
        f"{path}:4:10: error[E302]: cannot compare m with rad (hint: 'd' is in m, 't' is in rad)",
    ]


def test_warnings_alone_exit_0(tmp_path, capsys):
    path = tmp_path / "a.mtl"
    path.write_text("signal d : m\nsignal w : s\nspec a = d >= 0\n")
    assert main(["lint", str(path)]) == 0
    assert "warning[W601]" in capsys.readouterr().out


def test_json_format(broken, capsys):
    assert main(["lint", "--format", "json", str(broken)]) == 1
    (record,) = json.loads(capsys.readouterr().out)
    assert record == {
        "file": str(broken),
        "line": 4,
        "column": 10,
        "end_line": 4,
        "end_column": 11,
        "severity": "error",
        "code": "E103",
        "message": "this '(' is never closed",
        "hint": "add ')'",
    }


def test_sarif_format(broken, capsys):
    assert main(["lint", "--format", "sarif", str(broken)]) == 1
    log = json.loads(capsys.readouterr().out)
    assert log["version"] == "2.1.0" and "sarif" in log["$schema"]
    (run,) = log["runs"]
    assert run["tool"]["driver"]["rules"][0]["id"] == "E103"
    (result,) = run["results"]
    assert result["ruleId"] == "E103" and result["level"] == "error"
    region = result["locations"][0]["physicalLocation"]["region"]
    assert (region["startLine"], region["startColumn"]) == (4, 10)


def test_non_utf8_file_is_an_error_at_1_1(tmp_path, capsys):
    path = tmp_path / "bin.scn"
    path.write_bytes(b"scenario x\n\xff\xfe\x00")
    assert main(["lint", str(path), *SHIPPED]) == 1
    assert capsys.readouterr().out.splitlines()[0] == (
        f"{path}:1:1: error[E105]: the file is not UTF-8 text"
    )


def test_missing_file_is_a_usage_error(tmp_path, capsys):
    assert main(["lint", str(tmp_path / "none.scn")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_no_file_is_a_usage_error(capsys):
    assert main(["lint"]) == 2
