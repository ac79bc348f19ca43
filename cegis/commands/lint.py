"""`cegis lint FILE...`: check .scn and .mtl files and print their diagnostics.

Exit 0 when no file has an error (warnings and notes allowed), 1 when any has, 2 for usage
errors or a missing file.
"""

from __future__ import annotations

import argparse
import sys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE", help=".scn or .mtl files")
    parser.add_argument(
        "--format",
        choices=("text", "json", "sarif"),
        default="text",
        help="text (file:line:col: severity[CODE]: message), a JSON list, or SARIF 2.1.0",
    )


def run(args: argparse.Namespace) -> int:
    from cegis.lang.lint import lint_paths, to_json, to_sarif, to_text

    diagnostics = lint_paths(args.files)
    render = {"text": to_text, "json": to_json, "sarif": to_sarif}[args.format]
    sys.stdout.write(render(diagnostics))
    return 1 if any(d.is_error for d in diagnostics) else 0
