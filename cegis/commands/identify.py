"""Not yet available: this subcommand is filled in by its own issue."""

import argparse

from cegis.diagnostics import CegisError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)


def run(args: argparse.Namespace) -> int:
    raise CegisError("cegis identify is not yet available")
