"""`cegis lsp` at the byte level: start, bodies that are not UTF-8, shutdown and exit codes."""

import json
import subprocess
import sys

import pytest

from cegis.cli import main
from cegis.commands import lsp as command
from cegis.lang.lsp import server

SERVER = [sys.executable, "-m", "cegis", "lsp"]


def frame(message: dict | None = None, body: bytes | None = None) -> bytes:
    """One LSP message: a Content-Length header and the JSON body (or raw bytes)."""
    data = json.dumps(message).encode() if body is None else body
    return b"Content-Length: %d\r\n\r\n" % len(data) + data


def messages(stdout: bytes) -> list[dict]:
    """The JSON messages the server wrote."""
    found = []
    while stdout:
        header, _, rest = stdout.partition(b"\r\n\r\n")
        length = next(
            int(line.split(b":")[1])
            for line in header.split(b"\r\n")
            if line.startswith(b"Content-Length")
        )
        found.append(json.loads(rest[:length]))
        stdout = rest[length:]
    return found


INITIALIZE = {"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"capabilities": {}}}
INITIALIZED = {"jsonrpc": "2.0", "method": "initialized", "params": {}}
SHUTDOWN = {"jsonrpc": "2.0", "id": 99, "method": "shutdown"}
EXIT = {"jsonrpc": "2.0", "method": "exit"}


def run(*frames: bytes, args: tuple[str, ...] = ()) -> tuple[int, list[dict], str]:
    """Send the frames to a fresh server; its exit code, messages and stderr."""
    command = [*SERVER, *args]
    done = subprocess.run(command, input=b"".join(frames), capture_output=True, timeout=60)
    return done.returncode, messages(done.stdout), done.stderr.decode("utf-8", "replace")


def test_shutdown_then_exit_ends_with_0_and_answers_every_request():
    code, replies, _ = run(frame(INITIALIZE), frame(INITIALIZED), frame(SHUTDOWN), frame(EXIT))
    assert code == 0
    results = {m["id"]: m for m in replies if "id" in m}
    assert results[1]["result"]["capabilities"]["hoverProvider"] is True
    assert results[1]["result"]["serverInfo"]["name"] == "cegis"
    assert results[99] == {"id": 99, "jsonrpc": "2.0", "result": None}


def test_exit_without_shutdown_ends_with_1():
    code, _, _ = run(frame(INITIALIZE), frame(EXIT))
    assert code == 1


def test_end_of_input_ends_the_server():
    code, _, _ = run(frame(INITIALIZE))
    assert code == 1


def open_raw(uri: str, text: bytes) -> bytes:
    """A didOpen message whose text is the given bytes (already escaped for a JSON string)."""
    head = json.dumps(
        {
            "jsonrpc": "2.0",
            "method": "textDocument/didOpen",
            "params": {"textDocument": {"uri": uri, "languageId": "mtl", "version": 1, "text": ""}},
        }
    ).encode()
    return frame(body=head.replace(b'"text": ""', b'"text": "' + text + b'"'))


def test_a_document_that_is_not_utf8_is_checked_with_replacement_characters():
    latin1 = "signal caf\xe9 : m\\nspec s = always (caf\xe9 >= 0 m)\\n".encode("latin-1")
    code, replies, stderr = run(
        frame(INITIALIZE),
        frame(INITIALIZED),
        open_raw("file:///nowhere/latin1.mtl", latin1),
        frame(SHUTDOWN),
        frame(EXIT),
    )
    assert code == 0, stderr
    [published] = [m for m in replies if m.get("method") == "textDocument/publishDiagnostics"]
    assert published["params"]["uri"] == "file:///nowhere/latin1.mtl"
    diagnostics = published["params"]["diagnostics"]
    assert diagnostics and diagnostics[0]["range"]["start"] == {"line": 0, "character": 10}
    assert not [m for m in replies if m.get("method") == "window/showMessage"]


@pytest.mark.parametrize("garbage", [b"{not json", b'{"jsonrpc": "2.0", "method": 5}'])
def test_malformed_messages_do_not_stop_the_server(garbage):
    code, replies, _ = run(frame(INITIALIZE), frame(body=garbage), frame(SHUTDOWN), frame(EXIT))
    assert code == 0
    assert any(m.get("id") == 99 for m in replies)


def test_the_command_default_is_the_servers_limit():
    assert command.MAX_CHARS == server.MAX_CHARS


def test_a_bad_limit_is_a_one_line_error(capsys):
    assert main(["lsp", "--max-chars", "0"]) == 2
    assert capsys.readouterr().err.strip() == "cegis lsp: --max-chars must be positive, not 0"


def test_a_lower_limit_applies_to_the_documents():
    uri = "file:///nowhere/small.mtl"
    code, replies, _ = run(
        frame(INITIALIZE),
        open_raw(uri, b"signal d : m\\nspec s = always (d >= 0 m)\\n"),
        frame(SHUTDOWN),
        frame(EXIT),
        args=("--max-chars", "10"),
    )
    [published] = [m for m in replies if m.get("method") == "textDocument/publishDiagnostics"]
    [warning] = published["params"]["diagnostics"]
    assert warning["code"] == "LSP001" and "10 characters" in warning["message"]


NOISY = """
import os
from cegis.lang.lsp import server

real_build = server.build


def build(max_chars):
    print("a plugin talking")
    os.write(1, b"a C library talking")
    return real_build(max_chars)


server.build = build
raise SystemExit(server.serve())
"""


def test_stray_writes_to_stdout_go_to_stderr():
    frames = b"".join((frame(INITIALIZE), frame(SHUTDOWN), frame(EXIT)))
    done = subprocess.run(
        [sys.executable, "-c", NOISY], input=frames, capture_output=True, timeout=60
    )
    assert done.returncode == 0
    assert [m.get("id") for m in messages(done.stdout)] == [1, 99]
    assert b"a plugin talking" in done.stderr and b"a C library talking" in done.stderr
