"""The server's own parts, in process: guarded handlers, safe analysis, repaired input."""

import io
import logging

from cegis.diagnostics import Severity
from cegis.lang import analyze
from cegis.lang.analysis import Analysis
from cegis.lang.lsp.server import guarded, path_key, safe_analysis
from cegis.lang.lsp.stdio import RepairingReader


def test_a_failing_handler_answers_empty_and_logs(caplog):
    @guarded(list)
    def definition(ls, params):
        raise KeyError("nothing here")

    with caplog.at_level(logging.ERROR, logger="cegis.lsp"):
        assert definition(None, None) == []
    assert "definition failed" in caplog.text and "nothing here" in caplog.text


def test_a_working_handler_is_untouched():
    @guarded(lambda: None)
    def hover(ls, params):
        return ("hover", params)

    assert hover(None, 3) == ("hover", 3)


def test_a_failing_analysis_becomes_one_warning(caplog):
    def broken(text, file, read=None):
        raise RecursionError("too deep")

    with caplog.at_level(logging.ERROR, logger="cegis.lsp"):
        result = safe_analysis(broken, "signal d", "/w/a.mtl", lambda path: None, 100)
    [warning] = result.diagnostics
    assert warning.code == "LSP002" and warning.severity is Severity.WARNING
    assert "too deep" in warning.message and warning.line == 1
    assert "too deep" in caplog.text


def test_a_long_document_is_not_analysed():
    def never(text, file, read=None):
        raise AssertionError("analyze must not run")

    result = safe_analysis(never, "x" * 101, "/w/a.mtl", lambda path: None, 100)
    assert [d.code for d in result.diagnostics] == ["LSP001"]


def test_the_reader_is_passed_to_analyze():
    asked = []

    def read(path):
        asked.append(path)
        return "signal d : m\nspec safe = always (d >= 0 m)\n"

    text = 'scenario s\nimport "specs.mtl"\nrequire safe\n'
    result = safe_analysis(analyze, text, "/w/s.scn", read, 10_000)
    assert isinstance(result, Analysis)
    assert asked and path_key(asked[0]) == path_key("/w/specs.mtl")
    assert "safe" in {s.name for s in result.scope}


def test_reads_that_are_not_utf8_are_repaired():
    reader = RepairingReader(io.BytesIO(b"Content-Length: 3\r\n\r\nA\xe9B"))
    assert reader.readline() == b"Content-Length: 3\r\n"
    assert reader.readline() == b"\r\n"
    assert reader.read(4).decode("utf-8") == "A\ufffdB"


def test_utf8_reads_pass_through_unchanged():
    data = "é😀".encode()
    assert RepairingReader(io.BytesIO(data)).read(len(data)) == data
