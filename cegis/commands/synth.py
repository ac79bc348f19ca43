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
from cegis.files import output_folder, write_json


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
    from cegis.commands.values import parse_controller
    from cegis.lang import load
    from cegis.runtime.surrogate.error_model import load as load_model
    from cegis.runtime.synthesis.progress import SynthesisProgress
    from cegis.runtime.synthesis.search import synthesize

    if not Path(args.scenario).is_file():
        raise CegisError(f"{args.scenario}: no such scenario file")
    out = output_folder(args.out, "--out")
    if args.seed is not None and args.seed < 0:
        raise CegisError(f"--seed must be a whole number >= 0, not {args.seed}")
    scenario = load(args.scenario)
    model = load_model(args.model) if args.model else None
    controller = parse_controller(scenario, [args.controller] if args.controller else [])
    progress = SynthesisProgress(scenario.synthesize.iterations)
    try:
        result = synthesize(scenario, model, controller, seed=args.seed, progress=progress)
    finally:
        progress.close()
    if model is not None:  # a model the synthesis accepted: its outputs are the scenario's
        _note_model_inputs(args.model, model, scenario)
    record = result.to_json(scenario)
    path = out / "synthesis.json"
    write_json(path, record)
    _print(record, path)
    return 0 if result.success else 1


def _note_model_inputs(path: str, model: Any, scenario: Any) -> None:
    """A note on stderr when the model was learned from another version of the scenario's
    files (it is still used: a model of an earlier version may be what the user wants)."""
    from cegis.runtime.scenario import changed_inputs

    recorded = model.provenance.get("scenario")
    recorded = recorded if isinstance(recorded, dict) else {}
    changed = changed_inputs(scenario, recorded.get("inputs"), recorded.get("sha256"))
    if changed:
        print(
            f"note: {path} was learned from another version of the scenario "
            f"(differing: {', '.join(changed)})",
            file=sys.stderr,
        )


def _print(record: dict[str, Any], path: Path) -> None:
    controller = ", ".join(f"{k} = {v:g}" for k, v in record["controller"].items())
    print(f"{record['status']}: {controller}")
    print(f"  {record['reason']}")
    print(
        f"  {record['inner_iterations']} inner iterations, {record['scenarios']['attacked']} "
        f"scenarios attacked, {record['scenarios']['checked']} checked, {record['time_s']:.1f} s"
    )
    print(f"wrote {path}")
    sys.stdout.flush()
