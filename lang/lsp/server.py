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
from typing import Any, BinaryIO, TypeVar

from cegis.lang.analysis import Analysis
from cegis.lang.lsp import features
from cegis.lang.lsp.positions import LineIndex
from lsprotocol import types
from pygls import uris
from pygls.lsp.server import LanguageServer

from cegis.diagnostics import Diagnostic, Severity, Span

logger = logging.getLogger("cegis.lsp")

Analyze = Callable[..., Analysis]  # analyze(text, file, read=...) -> Analysis
Handler = TypeVar("Handler", bound=Callable[..., Any])

MAX_CHARS = 2_000_000  # longer documents get one diagnostic instead of an analysis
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

    def read(self, path: str) -> str | None:
        """Another file's text: the open buffer if there is one, else the disk."""
        from cegis.lang.loader import read_disk  # what `cegis lint` reads: None if not UTF-8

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

        if len(text) > self.max_chars:
            analysis = Analysis(
                file,
                [_note(file, "LSP001", f"not analysed: longer than {self.max_chars:,} characters")],
            )
        else:
            try:
                analysis = self.analyze(text, file, read=read)
            except Exception as error:  # analyze should never raise; if it does, say so here
                logger.exception("cegis lsp: analysing %s failed", uri)
                analysis = Analysis(
                    file, [_note(file, "LSP002", f"internal error while analysing: {error!r}")]
                )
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
        text = self.read(span.file)
        if text is None:
            return None
        uri = uris.from_fs_path(os.path.abspath(span.file)) or span.file
        return types.Location(uri=uri, range=LineIndex(text, self.encoding).range(span))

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


def _language(uri: str) -> str:
    return "mtl" if uri.lower().endswith(".mtl") else "scn"


def register(server: CegisLanguageServer) -> None:
    """Attach the protocol handlers to a server."""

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

    @server.feature(types.TEXT_DOCUMENT_HOVER)
    @guarded(lambda: None)
    def hover(ls: CegisLanguageServer, params: types.HoverParams) -> types.Hover | None:
        found = ls.position(params.text_document.uri, params.position)
        if found is None:
            return None
        entry, line, column = found
        return features.hover(entry.analysis, entry.index, line, column)

    @server.feature(types.TEXT_DOCUMENT_DEFINITION)
    @guarded(list)
    def definition(ls: CegisLanguageServer, params: types.DefinitionParams) -> list[types.Location]:
        found = ls.position(params.text_document.uri, params.position)
        if found is None:
            return []
        entry, line, column = found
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
            ls.keywords.get(_language(uri), ()),
            ls.names if _language(uri) == "scn" else features.NO_NAMES,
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


def build() -> CegisLanguageServer:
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
    server = CegisLanguageServer(analyze, KEYWORDS, names, (*FUNCTIONS, *CONSTANTS), units)
    register(server)
    return server


class RepairingReader:
    """A binary stream whose reads that are not UTF-8 come back with the bad bytes as U+FFFD.

    pygls drops a message whose body is not UTF-8; repaired, a document sent in another
    encoding still opens, and the checker points at the replacement characters.
    """

    def __init__(self, stream: BinaryIO) -> None:
        self.stream = stream

    def readline(self) -> bytes:
        return self.stream.readline()

    def read(self, size: int = -1) -> bytes:
        data = self.stream.read(size)
        try:
            data.decode("utf-8")
        except UnicodeDecodeError:
            return data.decode("utf-8", errors="replace").encode("utf-8")
        return data


def serve() -> int:
    """Run the server on stdin/stdout until `exit`; 0 after a `shutdown` request, else 1."""
    logging.basicConfig(stream=sys.stderr, level=logging.WARNING, format="%(name)s: %(message)s")
    server = build()
    server.start_io(stdin=RepairingReader(sys.stdin.buffer))  # type: ignore[arg-type]
    return 0 if server.was_shut_down else 1
