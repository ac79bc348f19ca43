"""`cegis synth SCENARIO --out DIR`: robust controller synthesis on the surrogate model.

Finds controller parameters for which every closed loop of the surrogate the attack can find
satisfies phi_M (the surrogate's `require`), against the perception error model of --model
(without one, exact perception: the paper's h*_M). Writes DIR/synthesis.json (docs/synthesis.md).
Exit 0: success, 1: failure (no p reaches the margin; the best one found is reported), 2: bad
input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="the .scn file")
    parser.add_argument(
        "--model",
        metavar="MODEL.json",
        help="the learned perception error model (default: exact perception, E = {0})",
    )
    parser.add_argument(
        "--controller",
        metavar="p1=V,p2=V",
        default="",
        help="the current controller in declared units (default: the template's initial "
        "values); the first restart, and the reference of `select nearest`",
    )
    parser.add_argument(
        "--seed", type=int, help="seed of every random choice (default: the scenario's)"
    )
    parser.add_argument("--out", metavar="DIR", required=True, help="folder for synthesis.json")


def run(args: argparse.Namespace) -> int:
    from cegis.api.loop import run_synthesis, scenario_of
    from cegis.commands.values import parse_controller

    if not Path(args.scenario).is_file():
        raise CegisError(f"{args.scenario}: no such scenario file")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise CegisError(f"--out {out}: exists and is not a folder")
    if args.seed is not None and args.seed < 0:
        raise CegisError(f"--seed must be a whole number >= 0, not {args.seed}")
    scenario = scenario_of(args.scenario)
    controller = parse_controller(scenario, [args.controller] if args.controller else [])
    record = run_synthesis(scenario, args.model, controller, args.seed, out, True).to_json()
    _print(record, out / "synthesis.json")
    return 0 if record["status"] == "success" else 1


def _print(record: dict[str, Any], path: Path) -> None:
    from cegis.runtime.synthesis.result import worst_case_lines

    controller = ", ".join(f"{k} = {v:g}" for k, v in record["controller"].items())
    print(f"{record['status']}: {controller}")
    print(f"  {record['reason']}")
    if record["status"] != "success":
        for line in worst_case_lines(record["worst_case"]):
            print(f"  {line}")
    print(
        f"  {record['inner_iterations']} inner iterations, {record['scenarios']['attacked']} "
        f"scenarios attacked, {record['scenarios']['checked']} checked, {record['time_s']:.1f} s"
    )
    print(f"wrote {path}")
    sys.stdout.flush()
