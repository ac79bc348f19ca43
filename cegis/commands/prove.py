"""`cegis prove SCENARIO --controller p1=V,... --out DIR`: a proof of phi_M on the surrogate.

Sound interval reachability of the surrogate closed loop over the whole of X_M^0 and of the
perception relation h_M of --model (without one, exact perception), splitting into boxes until
every box is proved or --budget seconds are spent (cegis.runtime.proof). Writes DIR/proof.json
and DIR/proof.png (the proved and unproved boxes). Exit 0: proved, 1: not proved, 2: bad input.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError
from cegis.files import write_json

DEFAULT_BUDGET = 60.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="the .scn file")
    parser.add_argument(
        "--controller",
        metavar="p1=V,p2=V",
        required=True,
        help="the controller to prove, in declared units (parameters not given keep the "
        "template's initial values)",
    )
    parser.add_argument(
        "--model",
        metavar="MODEL.json",
        help="the learned perception error model (default: exact perception, E = {0})",
    )
    parser.add_argument(
        "--perception",
        choices=("step", "episode"),
        help="step: any value of the bands at every step (the paper's semantics); episode: "
        "one band position per cluster for the whole trace (default: the scenario's "
        "synthesize setting)",
    )
    parser.add_argument(
        "--budget",
        type=float,
        default=DEFAULT_BUDGET,
        metavar="SECONDS",
        help=f"seconds of box splitting (default {DEFAULT_BUDGET:g})",
    )
    parser.add_argument("--out", metavar="DIR", required=True, help="folder for proof.json")


def run(args: argparse.Namespace) -> int:
    from cegis.commands.values import parse_controller
    from cegis.lang import load
    from cegis.runtime.surrogate.error_model import load as load_model

    if not Path(args.scenario).is_file():
        raise CegisError(f"{args.scenario}: no such scenario file")
    if not (math.isfinite(args.budget) and args.budget > 0):
        raise CegisError(f"--budget must be a positive number of seconds, not {args.budget:g}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise CegisError(f"--out {out}: exists and is not a folder")
    scenario = load(args.scenario)
    model = load_model(args.model) if args.model else None
    controller = parse_controller(scenario, [args.controller])
    record = prove_and_write(scenario, model, controller, args.perception, args.budget, out)
    return 0 if record["status"] == "proved" else 1


def prove_and_write(
    scenario: Any,
    model: Any,
    controller: dict[str, float],
    perception: str | None,
    budget: float,
    out: Path,
) -> dict[str, Any]:
    """Prove phi_M for `controller` (SI) against `model` (None: E = {0}) under `perception`
    (None: the scenario's), write out/proof.json and out/proof.png, print the answer; returns
    the proof.json record. What `cegis prove` and `cegis check --prove` run."""
    from cegis.runtime.proof.search import prove
    from cegis.runtime.report.plots import plot_proof
    from cegis.runtime.synthesis.problem import compile_problem

    settings = scenario.synthesize
    if perception:
        settings = dataclasses.replace(settings, perception=perception)
    problem = compile_problem(scenario, model, settings)
    proof = prove(problem, controller, budget, settings.seed)
    record = proof.to_json(problem)
    write_json(out / "proof.json", record)
    title = f"{scenario.name}: {_controller(scenario, controller)}"
    plot_proof(record, title, out / "proof.png")
    _print(record, out)
    return record


def _controller(scenario: Any, controller: dict[str, float]) -> str:
    params = {p.name: p for p in scenario.controller.params}
    return ", ".join(f"{k} = {v / params[k].scale:.4g}" for k, v in controller.items())


def _print(record: dict[str, Any], out: Path) -> None:
    boxes = record["boxes"]
    bound = record["lower_bound"]
    specs = ", ".join(
        f"{k} >= {v:.4g}" if isinstance(v, float) else f"{k} >= {v}"
        for k, v in bound["specs"].items()
    )
    if record["status"] == "proved":
        print(f"proved: phi_M holds on all of X_M^0 ({record['perception']} perception)")
    else:
        print(
            f"not proved: {100 * record['unproved_share']:.3g}% of X_M^0 unproved "
            f"({boxes['unproved']} boxes, {record['perception']} perception)"
        )
    print(f"  lower bounds: {specs}; {boxes['proved']} boxes proved, {record['time_s']:.1f} s")
    example = record.get("counterexample")
    if example is not None:
        start = ", ".join(
            f"{k} = {v['value']:.4g} {v['unit']}".rstrip()
            for k, v in example["initial_state"].items()
        )
        spec = example["spec"]
        print(f"  counterexample: {spec} {example['robustness'][spec]:.4g} from {start}")
    print(f"wrote {out / 'proof.json'}, {out / 'proof.png'}")
    sys.stdout.flush()
