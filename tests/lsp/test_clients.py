"""The server with the capabilities real Neovim and Emacs (eglot) clients announce.

pytest-lsp ships the capabilities those editors send; Neovim prefers UTF-8 positions and Emacs
UTF-32, so the same diagnostic lands on different `character` values.
"""

import sys
from pathlib import Path

import pytest
import pytest_lsp
from lsprotocol import types
from pytest_lsp import ClientServerConfig, LanguageClient

ROOT = Path(__file__).resolve().parents[2]
SERVER = [sys.executable, "-m", "cegis", "lsp"]

pytestmark = pytest.mark.asyncio

TEXT = 'scenario x\nimport "é😀/lane.mtl" oops\n'
# `oops` starts after 21 code points: é is 2 UTF-8 bytes, the emoji 4.
EXPECTED = {"neovim": ("utf-8", 25), "emacs": ("utf-32", 21)}


@pytest_lsp.fixture(config=ClientServerConfig(server_command=SERVER), params=sorted(EXPECTED))
async def client(lsp_client: LanguageClient, request):
    @lsp_client.feature(types.CLIENT_REGISTER_CAPABILITY)
    def register(params: types.RegistrationParams) -> None:
        return None

    lsp_client.editor = request.param
    result = await lsp_client.initialize_session(
        types.InitializeParams(capabilities=pytest_lsp.client_capabilities(request.param))
    )
    lsp_client.encoding = result.capabilities.position_encoding
    yield
    await lsp_client.shutdown_session()


async def test_diagnostics_and_hover_in_the_clients_encoding(client: LanguageClient, tmp_path):
    encoding, start = EXPECTED[client.editor]
    assert client.encoding == encoding
    uri = (tmp_path / "x.scn").as_uri()
    client.text_document_did_open(
        types.DidOpenTextDocumentParams(
            text_document=types.TextDocumentItem(uri=uri, language_id="scn", version=1, text=TEXT)
        )
    )
    params = await client.wait_for_notification(types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    [diagnostic] = params.diagnostics
    assert diagnostic.code == "E101"
    assert diagnostic.range.start == types.Position(line=1, character=start)
    assert diagnostic.range.end == types.Position(line=1, character=start + 4)
    hover = await client.text_document_hover_async(
        types.HoverParams(
            text_document=types.TextDocumentIdentifier(uri=uri),
            position=types.Position(line=0, character=10),
        )
    )
    assert "scenario x" in hover.contents.value
