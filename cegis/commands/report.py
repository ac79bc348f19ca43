"""`cegis report DIR`: render DIR/report.html again from a check run's folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from cegis.diagnostics import CegisError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run", metavar="DIR", help="the folder `cegis check` wrote")
    parser.add_argument(
        "--scenario", help="the .scn file, if it is no longer where the run recorded it"
    )


def run(args: argparse.Namespace) -> int:
    from cegis.lang import load
    from cegis.runtime.loop.rundir import read_result
    from cegis.runtime.report.html import write_report

    root = Path(args.run)
    if not root.is_dir():
        raise CegisError(f"{root}: no such run folder")
    if args.scenario:
        if not Path(args.scenario).is_file():
            raise CegisError(f"{args.scenario}: no such scenario file")
        source = Path(args.scenario)
    else:
        source = Path(read_result(root)["scenario"])
        if not source.is_file():
            raise CegisError(f"{source}: the run's scenario file is gone (pass --scenario)")
    print(f"wrote {write_report(root, load(source))}")
    return 0
