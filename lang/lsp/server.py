"""`cegis lsp`: the language server for .scn and .mtl files (pygls 2.x, stdio, full sync).

The server keeps one Analysis per open document, made by `cegis.lang.analyze` with a reader that
prefers the editor's open buffers to the disk, and remembers which files each analysis read: when
an .mtl changes (typed, closed or changed on disk) the open documents that read it are analysed
again and their diagnostics re-published. Every handler is guarded: a request it cannot answer
gets an empty result and the error goes to the log (stderr), never to the protocol.
"""

from __future__ import annotations

import asyncio
import functools
import logging
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

from lsprotocol import types
from pygls import uris
from pygls.lsp.server import LanguageServer

from cegis.diagnostics import Diagnostic, Severity, Span
from cegis.files import FileError
from cegis.lang.analysis import Analysis
from cegis.lang.lsp import features
from cegis.lang.lsp.positions import LineIndex
from cegis.lang.lsp.stdio import RepairingReader, protocol_stdout

logger = logging.getLogger("cegis.lsp")

Analyze = Callable[..., Analysis]  # analyze(text, file, read=...) -> Analysis
Handler = TypeVar("Handler", bound=Callable[..., Any])

# Longer documents get one warning instead of an analysis. The editor waits for an analysis on
# every pause in typing: 99,000 characters of specs (1,350) took 1.7-3 s on a loaded 2-core
# machine, 245,000 (3,300) 5 s.
MAX_CHARS = 100_000
CHANGE_DELAY = 0.15  # seconds of quiet typing before a changed document is analysed


@dataclass
class Entry:
    """One analysed version of an open document."""

    version: int | None
    text: str
    analysis: Analysis
    index: LineIndex
    reads: frozenset[str] = field(default_factory=frozenset)  # keys of the files analyze read


def path_key(path: str) -> str:
    """One spelling per file, to compare the paths analyze asks for with open documents."""
    return os.path.normcase(os.path.realpath(path))


def document_file(uri: str) -> str:
    """The file name analyze sees for a URI: its path for file: URIs, else the URI itself."""
    return uris.to_fs_path(uri) or uri


def safe_analysis(
    analyze: Analyze, text: str, file: str, read: Callable[[str], str | None], max_chars: int
) -> Analysis:
    """`analyze(text, file, read=read)`, but a document over `max_chars` or a failing analysis
    becomes one warning on the first line (the failure is logged) instead of an exception."""
    if len(text) > max_chars:
        message = f"not analysed: longer than {max_chars:,} characters"
        return Analysis(file, [_note(file, "LSP001", message)])
    try:
        return analyze(text, file, read=read)
    except Exception as error:  # analyze should never raise; if it does, say so in place
        logger.exception("cegis lsp: analysing %s failed", file)
        return Analysis(file, [_note(file, "LSP002", f"internal error while analysing: {error!r}")])


def guarded(empty: Callable[[], Any]) -> Callable[[Handler], Handler]:
    """Make a handler answer `empty()` instead of failing (the error is logged)."""

    def wrap(handler: Handler) -> Handler:
        @functools.wraps(handler)
        def run(ls: CegisLanguageServer, params: Any) -> Any:
            try:
                return handler(ls, params)
            except Exception:
                logger.exception("cegis lsp: %s failed", handler.__name__)
                return empty()

        return run  # type: ignore[return-value]

    return wrap


class CegisLanguageServer(LanguageServer):
    """The open documents, their analyses and who read what."""

    def __init__(
        self,
        analyze: Analyze,
        keywords: dict[str, tuple[str, ...]],
        names: features.Names,
        functions: tuple[str, ...] = (),
        units: dict[str, str] | None = None,
        max_chars: int = MAX_CHARS,
        change_delay: float = CHANGE_DELAY,
    ) -> None:
        super().__init__(
            "cegis", _version(), text_document_sync_kind=types.TextDocumentSyncKind.Full
        )
        self.analyze = analyze
        self.keywords = keywords
        self.names = names
        self.functions = functions
        self.units = units or {}
        self.max_chars = max_chars
        self.change_delay = change_delay
        self.entries: dict[str, Entry] = {}
        self.pending: dict[str, asyncio.TimerHandle] = {}
        self.was_shut_down = False

    # documents and analyses

    @property
    def encoding(self) -> str:
        encoding = self.workspace.position_encoding or types.PositionEncodingKind.Utf16
        return getattr(encoding, "value", str(encoding))

    def open_text(self, path: str) -> str | None:
        """The editor's buffer of `path`, if it is open."""
        key = path_key(path)
        for document in list(self.workspace.text_documents.values()):
            if document.path and path_key(document.path) == key:
                return document.source
        return None

    def read(self, path: str) -> str:
        """Another file's text: the open buffer if there is one, else the disk (what `cegis
        lint` reads: a FileError when it is not a regular UTF-8 file of bounded size)."""
        from cegis.lang.loader import read_disk

        text = self.open_text(path)
        return text if text is not None else read_disk(path)

    def current(self, uri: str) -> Entry | None:
        """The analysis of the open document's current text (made now if it is stale)."""
        document = self.workspace.text_documents.get(uri)
        if document is None:
            return None
        text = document.source
        entry = self.entries.get(uri)
        if entry is None or entry.version != document.version or entry.text is not text:
            entry = self._analyse(uri, text, document.version)
            self.entries[uri] = entry
        return entry

    def _analyse(self, uri: str, text: str, version: int | None) -> Entry:
        file = document_file(uri)
        reads: set[str] = set()

        def read(path: str) -> str | None:
            reads.add(path_key(path))
            return self.read(path)

        analysis = safe_analysis(self.analyze, text, file, read, self.max_chars)
        return Entry(version, text, analysis, LineIndex(text, self.encoding), frozenset(reads))

    def publish(self, uri: str) -> None:
        """Analyse an open document if needed and publish its diagnostics."""
        entry = self.current(uri)
        if entry is None:
            return
        self.text_document_publish_diagnostics(
            types.PublishDiagnosticsParams(
                uri=uri,
                version=entry.version,
                diagnostics=features.to_diagnostics(entry.analysis, entry.index),
            )
        )

    def publish_readers(self, path: str, *, besides: str | None = None) -> None:
        """Analyse again and publish every open document (but `besides`) that read `path`."""
        key = path_key(path)
        for uri, entry in list(self.entries.items()):
            if uri != besides and key in entry.reads:
                del self.entries[uri]
                self.publish(uri)

    def changed(self, uri: str) -> None:
        """Publish a document and its readers once typing pauses for `change_delay`."""
        if (handle := self.pending.pop(uri, None)) is not None:
            handle.cancel()
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            self.refresh(uri)
            return
        self.pending[uri] = loop.call_later(self.change_delay, self.refresh, uri)

    def refresh(self, uri: str) -> None:
        """Publish a document and then the open documents that read it."""
        self.pending.pop(uri, None)
        try:
            self.publish(uri)
            self.publish_readers(document_file(uri), besides=uri)
        except Exception:
            logger.exception("cegis lsp: publishing %s failed", uri)

    def locate(self, span: Span) -> types.Location | None:
        """An LSP location of a span in any file (an open buffer, or the disk)."""
        key = path_key(span.file)
        for uri in list(self.entries):
            entry = self.current(uri)
            if entry is not None and path_key(entry.analysis.file) == key:
                return types.Location(uri=uri, range=entry.index.range(span))
        try:
            text = self.read(span.file)
        except FileError:
            return None
        uri = uris.from_fs_path(os.path.abspath(span.file)) or span.file
        return types.Location(uri=uri, range=LineIndex(text, self.encoding).range(span))

    def locate_file(self, path: str) -> list[types.Location]:
        """The start of a file that exists (or is open), for going to an imported file."""
        path = os.path.normpath(path)
        if self.open_text(path) is None and not os.path.isfile(path):
            return []
        start = types.Position(line=0, character=0)
        uri = uris.from_fs_path(os.path.abspath(path)) or path
        return [types.Location(uri=uri, range=types.Range(start=start, end=start))]

    def position(self, uri: str, position: types.Position) -> tuple[Entry, int, int] | None:
        """The current analysis of a document and an LSP position in it as (line, column)."""
        entry = self.current(uri)
        if entry is None:
            return None
        line, column = entry.index.from_lsp(position)
        return entry, line, column


def _note(file: str, code: str, message: str) -> Diagnostic:
    """A finding of the server itself about a whole document (shown on its first line)."""
    return Diagnostic(file, 1, 1, 2, 1, Severity.WARNING, code, message)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("cegis")
    except PackageNotFoundError:
        return "0"


def register(server: CegisLanguageServer) -> None:
    """Attach the protocol handlers to a server."""
    _register_documents(server)
    _register_features(server)


def _register_documents(server: CegisLanguageServer) -> None:
    """The lifecycle: shutdown, the client's watch on .mtl files, documents opened, changed
    and closed, watched files changed on disk."""

    @server.feature(types.SHUTDOWN)
    def shutdown(ls: CegisLanguageServer, params: Any) -> None:
        ls.was_shut_down = True
        for handle in ls.pending.values():
            handle.cancel()
        ls.pending.clear()

    @server.feature(types.INITIALIZED)
    @guarded(lambda: None)
    def initialized(ls: CegisLanguageServer, params: types.InitializedParams) -> None:
        watch = ls.client_capabilities.workspace
        watch = watch.did_change_watched_files if watch else None
        if watch and watch.dynamic_registration:
            ls.client_register_capability(
                types.RegistrationParams(
                    registrations=[
                        types.Registration(
                            id="cegis-watch-mtl",
                            method=types.WORKSPACE_DID_CHANGE_WATCHED_FILES,
                            register_options=types.DidChangeWatchedFilesRegistrationOptions(
                                watchers=[types.FileSystemWatcher(glob_pattern="**/*.mtl")]
                            ),
                        )
                    ]
                )
            )

    @server.feature(types.TEXT_DOCUMENT_DID_OPEN)
    @guarded(lambda: None)
    def did_open(ls: CegisLanguageServer, params: types.DidOpenTextDocumentParams) -> None:
        ls.refresh(params.text_document.uri)

    @server.feature(types.TEXT_DOCUMENT_DID_CHANGE)
    @guarded(lambda: None)
    def did_change(ls: CegisLanguageServer, params: types.DidChangeTextDocumentParams) -> None:
        ls.changed(params.text_document.uri)

    @server.feature(types.TEXT_DOCUMENT_DID_CLOSE)
    @guarded(lambda: None)
    def did_close(ls: CegisLanguageServer, params: types.DidCloseTextDocumentParams) -> None:
        uri = params.text_document.uri
        if (handle := ls.pending.pop(uri, None)) is not None:
            handle.cancel()
        ls.entries.pop(uri, None)
        ls.text_document_publish_diagnostics(
            types.PublishDiagnosticsParams(uri=uri, diagnostics=[])
        )
        ls.publish_readers(document_file(uri))

    @server.feature(types.WORKSPACE_DID_CHANGE_WATCHED_FILES)
    @guarded(lambda: None)
    def watched(ls: CegisLanguageServer, params: types.DidChangeWatchedFilesParams) -> None:
        for change in params.changes:
            path = uris.to_fs_path(change.uri)
            if path and ls.open_text(path) is None:
                ls.publish_readers(path)


def _register_features(server: CegisLanguageServer) -> None:
    """What the editor asks about a position or a document: hover, definition, completion,
    symbols."""

    @server.feature(types.TEXT_DOCUMENT_HOVER)
    @guarded(lambda: None)
    def hover(ls: CegisLanguageServer, params: types.HoverParams) -> types.Hover | None:
        found = ls.position(params.text_document.uri, params.position)
        if found is None:
            return None
        entry, line, column = found
        member = features.member_hover(entry.analysis, entry.index, line, column, ls.names)
        return member or features.hover(entry.analysis, entry.index, line, column)

    @server.feature(types.TEXT_DOCUMENT_DEFINITION)
    @guarded(list)
    def definition(ls: CegisLanguageServer, params: types.DefinitionParams) -> list[types.Location]:
        found = ls.position(params.text_document.uri, params.position)
        if found is None:
            return []
        entry, line, column = found
        written = features.import_at(entry.index.lines[line - 1], column)
        if written is not None:
            return ls.locate_file(os.path.join(os.path.dirname(entry.analysis.file), written))
        return features.definition(entry.analysis, line, column, ls.locate)

    @server.feature(
        types.TEXT_DOCUMENT_COMPLETION, types.CompletionOptions(trigger_characters=["."])
    )
    @guarded(list)
    def completion(
        ls: CegisLanguageServer, params: types.CompletionParams
    ) -> list[types.CompletionItem]:
        uri = params.text_document.uri
        found = ls.position(uri, params.position)
        if found is None:
            return []
        entry, line, column = found
        line_text = entry.index.lines[line - 1][: column - 1]
        return features.completion(
            entry.analysis,
            line_text,
            ls.keywords.get(features.language_of(uri), ()),
            ls.names if features.language_of(uri) == "scn" else features.NO_NAMES,
            ls.functions,
            ls.units,
        )

    @server.feature(types.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    @guarded(list)
    def symbols(
        ls: CegisLanguageServer, params: types.DocumentSymbolParams
    ) -> list[types.DocumentSymbol]:
        entry = ls.current(params.text_document.uri)
        if entry is None:
            return []
        return features.document_symbols(entry.analysis, entry.index)


def build(max_chars: int = MAX_CHARS) -> CegisLanguageServer:
    """The server with the real checker, keywords, registry names and expression functions."""
    from cegis.lang import KEYWORDS, analyze
    from cegis.lang.units import UNITS
    from cegis.runtime.expr import CONSTANTS, FUNCTIONS
    from cegis.runtime.registry import registry

    try:
        names = features.registry_names(registry())
    except Exception:
        logger.exception("cegis lsp: the registry could not be loaded; no registry completion")
        names = features.NO_NAMES
    units = {name: meaning for name, (_, _, meaning) in UNITS.items()}
    server = CegisLanguageServer(
        analyze, KEYWORDS, names, (*FUNCTIONS, *CONSTANTS), units, max_chars=max_chars
    )
    register(server)
    return server


def serve(max_chars: int = MAX_CHARS) -> int:
    """Run the server on stdin/stdout until `exit`; 0 after a `shutdown` request, else 1."""
    logging.basicConfig(stream=sys.stderr, level=logging.WARNING, format="%(name)s: %(message)s")
    stdout = protocol_stdout()
    server = build(max_chars)
    server.start_io(stdin=RepairingReader(sys.stdin.buffer), stdout=stdout)  # type: ignore[arg-type]
    return 0 if server.was_shut_down else 1
