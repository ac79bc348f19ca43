"""Every command's --out goes through one check before any work (cegis.files.output_folder /
output_file): an existing file, a path under a file, an empty path, a folder without write
permission are each one line and exit 2, and nothing is left behind (issue 23). Also the
values given twice on the command line."""

import os
import sys
from pathlib import Path

import pytest

from cegis.cli import main
from cegis.diagnostics import CegisError
from cegis.files import write_json

sys.path.insert(0, str(Path(__file__).parents[1] / "loop"))
from test_check import small_lane  # noqa: E402


@pytest.fixture
def scenario(tmp_path) -> Path:
    return small_lane(tmp_path)


def commands(scenario: Path, out: str) -> list[list[str]]:
    """Every command that writes a folder, with `out` as its --out."""
    return [
        ["check", str(scenario), "--out", out],
        ["synth", str(scenario), "--out", out],
        ["falsify", str(scenario), "--budget", "1", "--out", out],
    ]


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_an_out_that_is_a_file_or_under_one_or_empty_is_one_line(scenario, tmp_path, capsys):
    file = tmp_path / "file"
    file.write_text("keep me\n")
    before = sorted(tmp_path.iterdir())
    for out, words in [
        (str(file), f"--out: {file} is a file, not a folder"),
        (str(file / "run"), f"--out: {file} is a file, not a folder"),
        (str(file / "a" / "b"), f"--out: {file} is a file, not a folder"),
        ("", "--out: an empty path; name a file or folder"),
        (" ", "--out: an empty path; name a file or folder"),
    ]:
        for argv in commands(scenario, out):
            assert main(argv) == 2, argv
            assert one_line(capsys) == words, argv
    assert sorted(tmp_path.iterdir()) == before and file.read_text() == "keep me\n"


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write in any folder")
def test_an_out_in_a_folder_without_write_permission_is_one_line(scenario, tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    try:
        for argv in commands(scenario, str(locked / "run")):
            assert main(argv) == 2, argv
            assert one_line(capsys) == f"--out: cannot write in {locked}"
    finally:
        locked.chmod(0o700)


def test_a_json_file_that_cannot_be_written_leaves_no_temporary_file(tmp_path):
    (tmp_path / "taken").mkdir()  # a folder where the file should go
    with pytest.raises(CegisError, match="taken: cannot write: Is a directory"):
        write_json(tmp_path / "taken", {"a": 1})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]


@pytest.mark.parametrize(
    "argv, words",
    [
        (["synth", "{s}", "--controller", "p1=-1,p1=-2", "--out", "{t}/o"], "p1 is given twice"),
        (["falsify", "{s}", "--controller", "p2=-1, p2=-1", "--out", "{t}/o"], "p2 is given twice"),
        (["simulate", "{s}", "--param", "d0=0.1,theta0=0,d0=0.2"], "d0 is given twice"),
    ],
)  # fmt: skip
def test_a_value_given_twice_is_one_line(scenario, tmp_path, capsys, argv, words):
    argv = [a.format(s=scenario, t=tmp_path) for a in argv]
    assert main(argv) == 2
    line = one_line(capsys)
    assert line.startswith("--") and line.endswith(words)
    assert not (tmp_path / "o").exists()
