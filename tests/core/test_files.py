"""Every file a user names goes through one reader: regular files only, a size limit, a clear
one-line error, never a hang, never unbounded memory, never another file's contents echoed;
and every output path is checked before work starts."""

import os
import threading
from pathlib import Path

import pytest

from cegis.cli import main
from cegis.diagnostics import CegisError
from cegis.files import FileError, NotText, output_file, output_folder, read_bytes, read_text
from cegis.lang import analyze

ROOT = Path(__file__).resolve().parents[2]


def within(seconds, call, *args):
    """call(*args) in a thread; fails the test if it has not returned within `seconds`."""
    result = {}

    def work():
        try:
            result["value"] = call(*args)
        except BaseException as error:  # the caller inspects it
            result["error"] = error

    thread = threading.Thread(target=work, daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), f"{call.__name__} hung"
    return result


@pytest.fixture
def odd(tmp_path):
    """A FIFO, a link to /dev/zero, a folder, an oversized file, a binary file."""
    os.mkfifo(tmp_path / "fifo.mtl")
    (tmp_path / "zero.mtl").symlink_to("/dev/zero")
    (tmp_path / "folder.mtl").mkdir()
    (tmp_path / "big.mtl").write_bytes(b"#" * 1_000_001)
    (tmp_path / "latin1.mtl").write_bytes("signal café : m\n".encode("latin-1"))
    return tmp_path


@pytest.mark.parametrize(
    ("name", "reason"),
    [
        ("fifo.mtl", "not a regular file"),
        ("zero.mtl", "not a regular file"),
        ("folder.mtl", "not a regular file"),
        ("big.mtl", "larger than 1,000,000 bytes"),
        ("missing.mtl", "cannot read: No such file"),
    ],
)
def test_the_reader_refuses_what_is_not_a_small_regular_file_at_once(odd, name, reason):
    outcome = within(5, read_text, odd / name)
    assert isinstance(outcome.get("error"), FileError)
    assert reason in outcome["error"].reason and str(odd / name) in str(outcome["error"])


def test_the_reader_reads_text_up_to_its_limit_and_says_when_it_is_not_utf8(odd):
    (odd / "ok.mtl").write_bytes(b"\xef\xbb\xbfsignal d : m\n")  # a byte-order mark is dropped
    assert read_text(odd / "ok.mtl") == "signal d : m\n"
    assert read_bytes(odd / "big.mtl", 2_000_000) == b"#" * 1_000_001
    with pytest.raises(NotText, match="not UTF-8"):
        read_text(odd / "latin1.mtl")
    with pytest.raises(FileError, match="NUL"):
        read_text("a\x00b.mtl")


@pytest.mark.parametrize("name", ["fifo.mtl", "zero.mtl", "folder.mtl", "big.mtl", "gone.mtl"])
def test_an_import_that_cannot_be_read_is_an_error_at_the_import_and_never_hangs(odd, name):
    text = f'scenario s\nimport "{name}"\n'
    analysis = within(5, analyze, text, str(odd / "s.scn"))["value"]
    (d,) = [d for d in analysis.diagnostics if d.code == "E207"]
    assert (d.line, d.column) == (2, 8)


def test_linting_or_monitoring_a_pipe_or_a_device_is_a_usage_error(odd, capsys):
    assert within(10, main, ["lint", str(odd / "fifo.mtl")])["value"] == 2
    assert "not a regular file" in capsys.readouterr().err
    specs = str(ROOT / "specs" / "lane.mtl")
    assert within(10, main, ["monitor", specs, str(odd / "zero.mtl")])["value"] == 2
    assert "not a regular file" in capsys.readouterr().err


def test_an_imported_file_with_errors_is_reported_without_its_contents(tmp_path):
    (tmp_path / "secret.mtl").write_text("admin:x:0:0:swordfish:/home/admin:/bin/zsh\n")
    analysis = analyze('scenario s\nimport "secret.mtl"\n', str(tmp_path / "s.scn"))
    (d,) = [d for d in analysis.diagnostics if d.code == "E208"]
    assert d.hint.startswith("the first is E10") and "cegis lint" in d.hint
    for word in ("admin", "swordfish", "zsh"):
        assert word not in d.message + d.hint


def test_the_language_server_reads_imports_through_the_same_reader(odd):
    from cegis.lang.loader import read_disk

    assert within(5, read_disk, str(odd / "fifo.mtl"))["error"].reason.startswith("not a regular")


def test_output_files_and_folders_are_checked_before_any_work(tmp_path):
    os.mkfifo(tmp_path / "pipe.gif")
    (tmp_path / "file").write_text("")
    with pytest.raises(CegisError, match="is a folder"):
        output_file(tmp_path, "--gif")
    with pytest.raises(CegisError, match="not a regular file"):
        output_file(tmp_path / "pipe.gif", "--gif")
    with pytest.raises(CegisError, match="no folder"):
        output_file(tmp_path / "none" / "x.gif", "--gif")
    with pytest.raises(CegisError, match="is a file, not a folder"):
        output_folder(tmp_path / "file" / "run", "--out")
    assert output_file(tmp_path / "x.gif", "--gif") == tmp_path / "x.gif"
    assert output_folder(tmp_path / "a" / "b", "--out") == tmp_path / "a" / "b"


def test_a_campaign_store_that_is_a_pipe_is_refused_not_waited_on(tmp_path):
    from cegis.runtime.falsify.store import Store

    os.mkfifo(tmp_path / "store.sqlite")
    outcome = within(5, Store, tmp_path / "store.sqlite")
    assert "not a regular file" in str(outcome["error"])
