"""`cegis lsp`: the language server for .scn and .mtl files, over stdin/stdout.

Editors start it themselves (see docs/editors.md); it prints nothing but protocol on stdout.
Exit code 0 after a `shutdown` request followed by `exit`, 1 when the client went away without one.
"""

import argparse

from cegis.diagnostics import CegisError

MAX_CHARS = 100_000  # the server's default (cegis.lang.lsp.server.MAX_CHARS, kept equal by a test)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--stdio",
        action="store_true",
        help="talk LSP over stdin/stdout (the default and only transport; accepted because "
        "some editors pass it)",
    )
    parser.add_argument(
        "--max-chars",
        type=int,
        default=MAX_CHARS,
        metavar="N",
        help=f"documents longer than N characters get one warning instead of an analysis "
        f"(default {MAX_CHARS:,})",
    )


def run(args: argparse.Namespace) -> int:
    if args.max_chars < 1:
        raise CegisError(f"cegis lsp: --max-chars must be positive, not {args.max_chars}")
    from cegis.lang.lsp.server import serve

    return serve(args.max_chars)
