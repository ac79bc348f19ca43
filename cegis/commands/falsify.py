"""`cegis falsify`: search a scenario's parameter space for counterexamples of a controller.

Writes DIR/store.sqlite (every sample, every counterexample trace), DIR/samples.csv (the error
table) and DIR/falsification.json (the summary). Exit 0: no counterexample, 1: some, 2: bad
input, 3: no verdict (every simulation failed).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from cegis.api.loop import scenario_of
from cegis.cli import NO_VERDICT
from cegis.commands.values import add_execution_arguments, camera_size, seed
from cegis.diagnostics import CegisError
from cegis.files import output_folder


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="the .scn file")
    parser.add_argument(
        "--controller",
        metavar="p1=V,p2=V",
        default="",
        help="controller parameters in their declared units (others keep their initial values)",
    )
    parser.add_argument("--sampler", help="sampler name (default: the scenario's falsify setting)")
    parser.add_argument("--budget", type=int, help="number of simulations (default: scenario's)")
    parser.add_argument(
        "--seed", type=seed, help="seed of every random choice (default: scenario's)"
    )
    parser.add_argument(
        "--out", metavar="DIR", help="run folder (default: runs/<scenario>-falsify-<time>)"
    )
    add_execution_arguments(parser)
    parser.add_argument("--resume", action="store_true", help="continue the campaign in --out")
    parser.add_argument("--batch", type=int, default=8, help="samples proposed at once (default 8)")
    parser.add_argument(
        "--timeout", type=float, default=300.0, help="seconds per episode before it is an error"
    )
    parser.add_argument(
        "--camera",
        metavar="WxH",
        help="render every camera at this size (quick, low-resolution runs)",
    )


def run(args: argparse.Namespace) -> int:
    from cegis.commands.values import parse_controller
    from cegis.runtime.falsify.campaign import CampaignConfig
    from cegis.runtime.falsify.run import Execution, falsify

    scenario = scenario_of(args.scenario)
    controller = parse_controller(scenario, [args.controller] if args.controller else [])
    config = CampaignConfig.of(
        scenario.falsify,
        sampler=args.sampler or None,
        budget=args.budget,
        seed=args.seed,
        batch=args.batch,
        timeout=args.timeout,
    )
    if args.resume and args.out is None:
        raise CegisError("--resume needs --out DIR, the folder of the campaign to continue")
    stamp = time.strftime("%Y%m%d-%H%M%S")
    default = f"runs/{scenario.name}-falsify-{stamp}"
    out = output_folder(default if args.out is None else args.out, "--out")
    if args.resume and not (out / "store.sqlite").exists():
        raise CegisError(f"{out}: no campaign to resume (no store.sqlite)")
    execution = Execution(args.executor, args.workers, args.scheduler, camera_size(args.camera))
    result, summary = falsify(scenario, controller, out, config, execution, args.resume)
    _print_summary(summary, result.min_robustness, out)
    return {"falsified": 1, "not falsified": 0}.get(result.verdict, NO_VERDICT)


def _print_summary(summary: dict[str, Any], best: float, out: Path) -> None:
    rate = summary["violation_rate"]
    low, high = rate["interval"]
    counts = (
        f"{summary['simulations']} simulations, {summary['counterexamples']} counterexamples, "
        f"{summary['errors']} errors"
    )
    if summary["verdict"] == "no verdict":
        print(
            f"{counts}; no verdict: every simulation failed (their errors: {out / 'samples.csv'})"
        )
    else:
        print(f"{counts}; min robustness {best:.4g}")
    if rate["trials"]:
        print(
            f"violation rate {rate['rate']:.3f} ({rate['violations']}/{rate['trials']}), "
            f"95% Clopper-Pearson [{low:.3f}, {high:.3f}]"
        )
    for rule in summary["rules"]:
        print(f"  counterexamples when {rule}")
    print(f"wrote {out / 'falsification.json'}, {out / 'samples.csv'}, {out / 'store.sqlite'}")
    sys.stdout.flush()
