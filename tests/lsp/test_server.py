"""`cegis lsp` driven by pytest-lsp as a real client over stdio, on the case studies.

One server process serves the module and each test opens its own documents (the copy of the case
study is opened once). Starting, stopping and raw bytes are in test_lifecycle.py.
"""

import asyncio
import shutil
import sys
from pathlib import Path

import pytest
import pytest_asyncio
import pytest_lsp
from lsprotocol import types
from pytest_lsp import ClientServerConfig, LanguageClient
from shipped import shipped_scenario

ROOT = Path(__file__).resolve().parents[2]
LANE_SCN = ROOT / "scenarios" / "lane.scn"
LANE_MTL = ROOT / "specs" / "lane.mtl"
SERVER = [sys.executable, "-m", "cegis", "lsp"]

pytestmark = pytest.mark.asyncio(loop_scope="module")


@pytest_lsp.fixture(config=ClientServerConfig(server_command=SERVER), scope="module")
async def client(lsp_client: LanguageClient):
    @lsp_client.feature(types.CLIENT_REGISTER_CAPABILITY)
    def register(params: types.RegistrationParams) -> None:
        lsp_client.registrations = params.registrations

    await lsp_client.initialize_session(
        types.InitializeParams(capabilities=pytest_lsp.client_capabilities("visual-studio-code"))
    )
    yield
    await lsp_client.shutdown_session()


def where(text: str, needle: str, nth: int = 0, offset: int = 0) -> types.Position:
    """The LSP position of the nth occurrence of `needle` in `text` (UTF-16 units), + offset."""
    at = -1
    for _ in range(nth + 1):
        at = text.index(needle, at + 1)
    at += offset
    line = text.count("\n", 0, at)
    start = text.rfind("\n", 0, at) + 1
    prefix = text[start:at]
    return types.Position(line=line, character=len(prefix.encode("utf-16-le")) // 2)


async def open_document(client: LanguageClient, path: Path, text: str | None = None):
    """Open `path` (its text from disk unless given) and wait for its diagnostics."""
    uri = path.as_uri()
    client.diagnostics.pop(uri, None)
    client.text_document_did_open(
        types.DidOpenTextDocumentParams(
            text_document=types.TextDocumentItem(
                uri=uri,
                language_id=path.suffix[1:],
                version=1,
                text=path.read_text(encoding="utf-8") if text is None else text,
            )
        )
    )
    return await diagnostics_of(client, uri)


async def diagnostics_of(client: LanguageClient, uri: str, accept=lambda found: True):
    """The diagnostics last published for `uri`, once some that `accept` approves arrived."""
    for _ in range(1500):
        found = client.diagnostics.get(uri)
        if found is not None and accept(list(found)):
            return list(found)
        await asyncio.sleep(0.02)
    raise AssertionError(f"no acceptable diagnostics for {uri}: {client.diagnostics.get(uri)}")


def change(client: LanguageClient, path: Path, version: int, text: str) -> None:
    client.text_document_did_change(
        types.DidChangeTextDocumentParams(
            text_document=types.VersionedTextDocumentIdentifier(uri=path.as_uri(), version=version),
            content_changes=[types.TextDocumentContentChangeWholeDocument(text=text)],
        )
    )


def errors(diagnostics) -> list[types.Diagnostic]:
    return [d for d in diagnostics if d.severity == types.DiagnosticSeverity.Error]


def doc(path: Path) -> types.TextDocumentIdentifier:
    return types.TextDocumentIdentifier(uri=path.as_uri())


@pytest.fixture(scope="module")
def case_study(tmp_path_factory) -> tuple[Path, Path]:
    """A copy of the lane-keeping scenario and its specs (tests may edit the copy's buffers)."""
    root = tmp_path_factory.mktemp("case")
    (root / "scenarios").mkdir()
    (root / "specs").mkdir()
    scn = root / "scenarios" / "lane.scn"
    mtl = root / "specs" / "lane.mtl"
    shutil.copy(LANE_SCN, scn)
    shutil.copy(LANE_MTL, mtl)
    return scn, mtl


@pytest_asyncio.fixture(scope="module", loop_scope="module")
async def opened(client: LanguageClient, case_study) -> tuple[Path, Path]:
    """The copied case study, open in the editor (both files)."""
    scn, mtl = case_study
    assert errors(await open_document(client, scn)) == []
    assert errors(await open_document(client, mtl)) == []
    return scn, mtl


async def test_the_case_study_opens_without_errors(client: LanguageClient, opened):
    scn, mtl = opened
    assert errors(client.diagnostics[scn.as_uri()]) == []
    assert errors(client.diagnostics[mtl.as_uri()]) == []


async def test_diagnostics_are_those_of_cegis_lint(client, tmp_path):
    from cegis.lang import lint_paths

    text = LANE_SCN.read_text(encoding="utf-8").replace('"../specs/lane.mtl"', f'"{LANE_MTL}"')
    text = text.replace("Range(15, 25) km/h", "Range(15, 25) km/s^2")  # wrong dimension
    text = text.replace("clip(p1 * theta_hat", "clip(p1 * thetta_hat")  # misspelt name
    text = text.replace("require bounded, settles    ", "require bounded, setles  ")
    path = tmp_path / "faulty.scn"
    path.write_text(text, encoding="utf-8")
    expected = [
        (d.line - 1, d.column - 1, d.code, d.message + (f" (hint: {d.hint})" if d.hint else ""))
        for d in lint_paths([path])
    ]
    found = await open_document(client, path)
    assert [(d.range.start.line, d.range.start.character, d.code, d.message) for d in found] == (
        expected
    )
    assert {"E201", "E220", "E302"} <= {d.code for d in found}


async def test_a_bad_controller_state_is_shown_where_it_is_typed_and_a_state_hovers(
    client, tmp_path
):
    """scenarios/lane_pid.scn with a misspelt read in an update, a `next` of an undeclared name
    and a state no `next` updates: the diagnostics of `cegis lint`, at their positions."""
    from cegis.lang import lint_paths

    text = shipped_scenario(
        "lane_pid",
        {
            "integral + d_hat * 50 ms": "integral + d_hut * 50 ms",
            "  next integral": "  state held : m = 0\n  next hold = held\n  next integral",
        },
    )
    path = tmp_path / "pid.scn"
    path.write_text(text, encoding="utf-8")
    expected = [(d.line - 1, d.column - 1, d.code) for d in lint_paths([path])]
    found = await open_document(client, path)
    assert [(d.range.start.line, d.range.start.character, d.code) for d in found] == expected
    at = {d.code: d.range.start for d in found}
    assert at["E201"] == where(text, "d_hut")
    assert at["E223"] == where(text, "hold =")
    assert at["W610"] == where(text, "held :")
    hover = await hover_text(client, path, text, "integral +", offset=2)
    assert "controller state integral : m*s = 0" in hover


async def test_a_broken_file_gets_located_errors_and_still_answers(client, tmp_path):
    path = tmp_path / "broken.scn"
    text = 'scenario broken\nimport "nowhere.mtl"\nparam d0 = Range(-0.4, 0.4 m\nparam = \n'
    found = errors(await open_document(client, path, text))
    assert [(d.range.start.line, d.code) for d in found] == [(1, "E207"), (2, "E103"), (3, "E101")]
    assert found[1].range.start == where(text, "(")  # the bracket that is never closed
    symbols = await client.text_document_document_symbol_async(
        types.DocumentSymbolParams(text_document=doc(path))
    )
    assert [s.name for s in symbols] == ["broken"]  # what could be read is still outlined
    hover = await client.text_document_hover_async(
        types.HoverParams(text_document=doc(path), position=where(text, "broken", offset=2))
    )
    assert "scenario broken" in hover.contents.value
    items = await client.text_document_completion_async(
        types.CompletionParams(text_document=doc(path), position=where(text, "param = ", offset=6))
    )
    assert "param" in {item.label for item in items}


async def test_change_updates_and_clears_diagnostics(client, tmp_path):
    path = tmp_path / "edit.mtl"
    good = "signal d : m\nspec ok = always (d >= 0 m)\n"
    assert await open_document(client, path, good) == []
    change(client, path, 2, "signal d : m\nspec ok = always (d >= \n")
    broken = await diagnostics_of(client, path.as_uri(), errors)
    assert broken[0].range.start.line == 1
    change(client, path, 3, good)
    assert await diagnostics_of(client, path.as_uri(), lambda found: not found) == []


async def hover_text(client, path: Path, text: str, needle: str, nth=0, offset=1) -> str:
    result = await client.text_document_hover_async(
        types.HoverParams(text_document=doc(path), position=where(text, needle, nth, offset))
    )
    assert result is not None, f"no hover on {needle!r}"
    return result.contents.value


async def test_hover_shows_range_and_unit_signal_unit_and_formula(client, opened):
    scn, mtl = opened
    text = scn.read_text(encoding="utf-8")
    assert "Range(-0.4, 0.4) m" in await hover_text(client, scn, text, "d0", 1)  # a use
    assert "km/h" in await hover_text(client, scn, text, "v0 ")
    assert "[m] signed distance" in await hover_text(client, scn, text, "ego.lane_offset", offset=6)
    spec = await hover_text(client, scn, text, "bounded")  # required spec, from lane.mtl
    assert "always" in spec and "abs(d)" in spec
    mtl_text = mtl.read_text(encoding="utf-8")
    assert "signal d : m" in await hover_text(client, mtl, mtl_text, "abs(d)", offset=4)


async def test_completion_offers_keywords_and_names_in_scope(client, opened):
    scn, _ = opened
    text = scn.read_text(encoding="utf-8")
    position = where(text, "require bounded, settles  ")  # the start of a statement line
    items = await client.text_document_completion_async(
        types.CompletionParams(text_document=doc(scn), position=position)
    )
    labels = {item.label for item in (items.items if hasattr(items, "items") else items)}
    assert {"param", "perception", "require"} <= labels  # keywords
    assert {"d0", "theta0", "v0", "d_hat", "bounded", "settles", "d", "theta"} <= labels
    after_require = await client.text_document_completion_async(
        types.CompletionParams(
            text_document=doc(scn), position=where(text, "require bounded, settles  ", offset=8)
        )
    )
    assert {item.label for item in after_require} == {"bounded", "settles"}
    observables = await client.text_document_completion_async(
        types.CompletionParams(
            text_document=doc(scn),
            position=where(text, "ego.lane_offset", offset=4),
            context=types.CompletionContext(
                trigger_kind=types.CompletionTriggerKind.TriggerCharacter, trigger_character="."
            ),
        )
    )
    assert {"lane_offset", "heading", "speed"} <= {item.label for item in observables}


async def test_definition_of_a_spec_jumps_into_the_mtl(client, opened):
    scn, mtl = opened
    text = scn.read_text(encoding="utf-8")
    [location] = await client.text_document_definition_async(
        types.DefinitionParams(text_document=doc(scn), position=where(text, "settles", offset=2))
    )
    assert location.uri == mtl.as_uri()
    mtl_text = mtl.read_text(encoding="utf-8")
    assert location.range.start == where(mtl_text, "settles")


async def test_definition_of_an_import_opens_the_file(client, opened):
    scn, mtl = opened
    text = scn.read_text(encoding="utf-8")
    [location] = await client.text_document_definition_async(
        types.DefinitionParams(text_document=doc(scn), position=where(text, "lane.mtl"))
    )
    assert location.uri == mtl.as_uri() and location.range.start.line == 0


async def test_definition_of_a_signal_and_a_param(client, opened):
    scn, mtl = opened
    mtl_text = mtl.read_text(encoding="utf-8")
    [signal] = await client.text_document_definition_async(
        types.DefinitionParams(text_document=doc(mtl), position=where(mtl_text, "abs(theta)", 0, 5))
    )
    assert signal.uri == mtl.as_uri() and signal.range.start == where(mtl_text, "theta")
    text = scn.read_text(encoding="utf-8")
    [param] = await client.text_document_definition_async(
        types.DefinitionParams(text_document=doc(scn), position=where(text, "d0", 1))
    )
    assert param.uri == scn.as_uri() and param.range.start == where(text, "d0")


async def test_document_symbols_outline_the_scenario(client, opened):
    scn, _ = opened
    symbols = await client.text_document_document_symbol_async(
        types.DocumentSymbolParams(text_document=doc(scn))
    )
    names = [s.name for s in symbols]
    for name in ("lane_keeping", "d0", "theta0", "v0", "ego", "d_hat", "lane_feedback", "d"):
        assert name in names
    assert names.index("d0") < names.index("ego") < names.index("lane_feedback")
    controller = symbols[names.index("lane_feedback")]
    assert [s.name for s in controller.children] == ["p1", "p2", "steer"]


async def test_unsaved_mtl_edits_reach_the_scenario(client, tmp_path):
    mtl = tmp_path / "specs.mtl"
    scn = tmp_path / "s.scn"
    mtl_text = "signal d : m\nspec safe = always (d >= 0 m)\n"
    mtl.write_text(mtl_text, encoding="utf-8")
    scn_text = LANE_SCN.read_text(encoding="utf-8").replace('"../specs/lane.mtl"', '"specs.mtl"')
    scn_text = scn_text.replace("bounded, settles", "safe")
    scn.write_text(scn_text, encoding="utf-8")
    await open_document(client, scn)
    clean = await open_document(client, mtl)
    assert clean == []
    # The scenario is re-checked against the unsaved buffer: `safe` is gone.
    change(client, mtl, 2, mtl_text.replace("safe", "unsafe"))
    missing = errors(await diagnostics_of(client, scn.as_uri(), errors))
    assert any("safe" in d.message for d in missing)
    # Closing the .mtl without saving: the scenario sees the file on disk again.
    client.text_document_did_close(types.DidCloseTextDocumentParams(text_document=doc(mtl)))
    await diagnostics_of(client, scn.as_uri(), lambda found: not errors(found))


async def test_astral_characters_count_as_two_utf16_units(client, tmp_path):
    path = tmp_path / "emoji.mtl"
    text = "signal d : m  # 😀😀\nspec s = always (d >= 0 m) and 😀\n"
    [diagnostic] = errors(await open_document(client, path, text))
    assert diagnostic.range.start == where(text, "😀", 2)


async def test_an_imported_file_that_is_not_utf8_is_reported_at_the_import(client, tmp_path):
    (tmp_path / "latin1.mtl").write_bytes("signal café : m\n".encode("latin-1"))
    text = 'scenario s\nimport "latin1.mtl"\n'
    found = errors(await open_document(client, tmp_path / "s.scn", text))
    assert [(d.range.start.line, d.code) for d in found if d.code == "E207"] == [(1, "E207")]


async def test_an_import_of_a_pipe_or_a_device_is_an_error_at_once_not_a_hang(client, tmp_path):
    import os

    os.mkfifo(tmp_path / "pipe.mtl")
    (tmp_path / "zero.mtl").symlink_to("/dev/zero")
    text = 'scenario s\nimport "pipe.mtl"\nimport "zero.mtl"\n'
    found = await asyncio.wait_for(open_document(client, tmp_path / "s.scn", text), 30)
    imports = [(d.range.start.line, d.code) for d in errors(found) if d.code == "E207"]
    assert imports == [(1, "E207"), (2, "E207")]
    assert all("not a regular file" in d.message for d in errors(found) if d.code == "E207")


async def test_a_value_a_run_would_refuse_is_shown_where_it_is_typed(client, tmp_path):
    text = (ROOT / "scenarios" / "lane.scn").read_text()
    text = text.replace('"../specs/lane.mtl"', f'"{ROOT / "specs" / "lane.mtl"}"')
    text = text.replace("with lanes 3", "with lanes 0")
    [diagnostic] = errors(await open_document(client, tmp_path / "lanes.scn", text))
    assert diagnostic.code == "E406" and diagnostic.range.start == where(text, "lanes 0", 0, 6)


async def test_requests_about_unknown_documents_get_empty_answers(client, tmp_path):
    unknown = types.TextDocumentIdentifier(uri=(tmp_path / "never-opened.scn").as_uri())
    at = types.Position(line=0, character=0)
    assert await client.text_document_hover_async(types.HoverParams(unknown, at)) is None
    assert await client.text_document_definition_async(types.DefinitionParams(unknown, at)) == []
    assert await client.text_document_completion_async(types.CompletionParams(unknown, at)) == []
    assert (
        await client.text_document_document_symbol_async(types.DocumentSymbolParams(unknown)) == []
    )


async def test_positions_past_the_end_and_odd_text_never_fail(client, tmp_path):
    path = tmp_path / "odd.scn"
    text = "scenario x\nparam \ud800 = Range(0, 1)\n\x00\x1b[31m\n" + "(" * 2000 + "\n"
    found = await open_document(client, path, text)
    assert errors(found)
    far = types.Position(line=10_000, character=10_000)  # clamped to the end of the text
    assert await client.text_document_hover_async(types.HoverParams(doc(path), far)) is None
    assert await client.text_document_definition_async(types.DefinitionParams(doc(path), far)) == []
    items = await client.text_document_completion_async(types.CompletionParams(doc(path), far))
    assert "scenario" in {item.label for item in items}


async def test_a_huge_document_gets_one_warning(client, tmp_path):
    path = tmp_path / "huge.mtl"
    text = "signal d : m\n" + "# padding padding padding padding padding padding padding\n" * 6000
    [warning] = await open_document(client, path, text)
    assert warning.code == "LSP001" and warning.severity == types.DiagnosticSeverity.Warning
    hover = await client.text_document_hover_async(
        types.HoverParams(doc(path), types.Position(line=0, character=8))
    )
    assert hover is None


async def test_an_mtl_changed_on_disk_rechecks_the_scenarios_that_import_it(client, tmp_path):
    [registration] = client.registrations
    assert registration.method == types.WORKSPACE_DID_CHANGE_WATCHED_FILES
    mtl = tmp_path / "disk.mtl"
    mtl.write_text("signal d : m\nspec safe = always (d >= 0 m)\n", encoding="utf-8")
    scn = tmp_path / "disk.scn"
    text = 'scenario s\nimport "disk.mtl"\nrequire safe\n'
    assert not [d for d in await open_document(client, scn, text) if d.code == "E220"]
    mtl.write_text("signal d : m\nspec other = always (d >= 0 m)\n", encoding="utf-8")
    client.workspace_did_change_watched_files(
        types.DidChangeWatchedFilesParams(
            changes=[types.FileEvent(uri=mtl.as_uri(), type=types.FileChangeType.Changed)]
        )
    )
    found = await diagnostics_of(client, scn.as_uri(), lambda ds: any(d.code == "E220" for d in ds))
    assert any("safe" in d.message for d in found)
