"""The CLI's contract: `main(argv) -> int`, one-line usage errors with exit 2."""

import os
import subprocess
import sys

import pytest

from cegis.cli import BROKEN_PIPE, COMMANDS, main


def test_help_lists_every_subcommand(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    for name in COMMANDS:
        assert name in out


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_each_subcommand_has_help(name, capsys):
    with pytest.raises(SystemExit) as stop:
        main([name, "--help"])
    assert stop.value.code == 0
    assert "usage: cegis " + name in capsys.readouterr().out


def test_unknown_subcommand_is_a_one_line_usage_error(capsys):
    assert main(["frobnicate"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "frobnicate" in err[0]


def test_no_subcommand_exits_2(capsys):
    assert main([]) == 2


def test_a_reader_that_goes_away_stops_the_output_quietly(tmp_path):
    # `cegis lint FILE | head`: the pipe closes before cegis has written everything.
    bad = tmp_path / "bad.scn"
    bad.write_text("scenario x\nparam a = Range(1\n")
    read, write = os.pipe()
    os.close(read)
    code = f"import sys; from cegis.cli import main; sys.exit(main(['lint', {str(bad)!r}]))"
    done = subprocess.run(
        [sys.executable, "-c", code], stdout=write, stderr=subprocess.PIPE, text=True
    )
    os.close(write)
    assert done.returncode == BROKEN_PIPE
    assert done.stderr == ""
