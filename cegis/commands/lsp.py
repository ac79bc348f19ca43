"""`cegis lsp`: the language server for .scn and .mtl files, over stdin/stdout.

Editors start it themselves (see docs/editors.md); it prints nothing but protocol on stdout.
Exit code 0 after a `shutdown` request followed by `exit`, 1 when the client went away without one.
"""

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--stdio",
        action="store_true",
        help="talk LSP over stdin/stdout (the default and only transport; accepted because "
        "some editors pass it)",
    )


def run(args: argparse.Namespace) -> int:
    from cegis.lang.lsp.server import serve

    return serve()
