"""`cegis check SCENARIO`: Algorithm 1 end to end, with a run folder that survives a crash.

Synthesize controller parameters on the surrogate, falsify them on the simulator, learn the
perception model from every counterexample so far, repeat; a success ends with a statistical
certificate of the final controller (DIR/certificate). Writes DIR/result.json, one folder per
iteration, and DIR/report.html. Exit 0: success (the falsifier found nothing), 1: failure
(synthesis infeasible, model unchanged, or the iteration cap), 2: bad input, 3: no verdict
(some simulations failed and none found a counterexample).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from cegis.commands.values import add_execution_arguments, load_scenario, seed
from cegis.diagnostics import CegisError
from cegis.runtime.loop.rundir import model_regions

EXIT = {"success": 0, "failure": 1, "inconclusive": 3}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="the .scn file")
    parser.add_argument("--seed", type=seed, help="seed of every random choice (default: 0)")
    parser.add_argument("--out", metavar="DIR", help="run folder (default: runs/<scenario>-<time>)")
    parser.add_argument("--resume", action="store_true", help="continue the run in --out")
    parser.add_argument(
        "--max-iterations", type=int, help="cap on the loop's iterations (default: 10)"
    )
    parser.add_argument(
        "--certify",
        metavar="N",
        type=int,
        help="worlds of a success's certificate (default: the scenario's certify n; 0: none)",
    )
    add_execution_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from cegis.runtime.falsify.certify import describe
    from cegis.runtime.falsify.run import Execution
    from cegis.runtime.loop.algorithm import CheckOptions, check
    from cegis.runtime.report.html import write_report
    from cegis.runtime.scenario import CertifySettings
    from cegis.runtime.settings import check_fields

    scenario = load_scenario(args.scenario)
    if args.resume and not args.out:
        raise CegisError("--resume needs --out DIR, the folder of the run to continue")
    first_seed = 0 if args.seed is None else args.seed
    cap = 10 if args.max_iterations is None else args.max_iterations
    if cap < 1:
        raise CegisError(f"--max-iterations must be at least 1, got {cap}")
    stamp = time.strftime("%Y%m%d-%H%M%S")
    out = Path(args.out or f"runs/{scenario.name}-{stamp}")
    execution = Execution(args.executor, args.workers, args.scheduler)
    if args.certify is not None:
        check_fields(CertifySettings(n=args.certify), lambda name: "--certify")
    options = CheckOptions(first_seed, cap, execution, args.resume, args.certify)
    table = _Table(scenario)
    result = check(scenario, out, options, table)
    report = write_report(out)
    print(
        f"{result['status']} ({result['reason']}) after {len(result['iterations'])} "
        f"iterations, {result['simulations']} simulations, "
        f"{result['counterexamples']} counterexamples"
    )
    if "certificate" in result:
        for line in describe(result["certificate"], result["controller_units"]):
            print(line)
    print(f"wrote {out / 'result.json'}, {report}")
    sys.stdout.flush()
    return EXIT[result["status"]]


class _Table:
    """Phase lines on stderr while the loop runs; a row per finished iteration on stdout."""

    def __init__(self, scenario: Any) -> None:
        self.scenario = scenario
        self.header = False

    def __call__(self, phase: str, k: int, record: dict[str, Any]) -> None:
        if phase in ("synthesis", "falsification", "learning", "certification"):
            print(f"iteration {k}: {phase}", file=sys.stderr, flush=True)
        elif phase == "done":
            self._row(record)

    def _row(self, record: dict[str, Any]) -> None:
        if not self.header:
            print(
                f"{'iter':>4}  {'controller':<28} {'sims':>5} {'cex new/total':>13} "
                f"{'clusters':>8}  {'a/b/c/d':<9} verdict"
            )
            self.header = True
        template = self.scenario.controller
        shown = ", ".join(f"{p.name}={record['controller'][p.name]:.4g}" for p in template.params)
        falsified = record.get("falsification", {})
        found = record.get("counterexamples")
        counted = f"{found['new']}/{found['total']}" if found else "-"
        classes = record.get("classification")
        clusters = model_regions(record)
        print(
            f"{record['iteration']:>4}  {shown:<28} {falsified.get('simulations', '-'):>5} "
            f"{counted:>13} {clusters:>8}  "
            f"{'/'.join(str(v) for v in classes.values()) if classes else '-':<9} "
            f"{_verdict(record)}",
            flush=True,
        )


def _verdict(record: dict[str, Any]) -> str:
    synthesis = record["synthesis"]
    if synthesis["status"] != "success":
        return f"synthesis failed ({synthesis.get('reason')})"
    falsified = record.get("falsification", {})
    if not falsified.get("counterexamples"):
        return "no counterexample" if not falsified.get("errors") else "simulation errors"
    return "falsified" + ("" if record.get("changed", True) else ", model unchanged")
