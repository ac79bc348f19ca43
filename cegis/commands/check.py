"""`cegis check SCENARIO`: Algorithm 1 end to end, with a run folder that survives a crash.

Synthesize controller parameters on the surrogate, falsify them on the simulator, learn the
perception model from every counterexample so far, repeat. A campaign that finds nothing is
followed by a statistical certificate of the controller on fresh worlds (DIR/iter-NN/certificate):
its violations send the loop on, and a success is a certificate without one. Writes
DIR/result.json, one folder per iteration, and DIR/report.html. Exit 0: success (neither the
falsifier nor the certificate found a counterexample), 1: failure
(synthesis infeasible, model unchanged, or the iteration cap), 2: bad input, 3: no verdict
(some simulations failed and none found a counterexample).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cegis.commands.values import add_execution_arguments, seed
from cegis.diagnostics import CegisError

if TYPE_CHECKING:
    from cegis.runtime.loop.record import IterationRecord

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
        help="worlds of the certificate after a campaign that finds nothing (default: the "
        "scenario's certify n; 0: none, success when the campaign finds nothing)",
    )
    parser.add_argument(
        "--prove",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="after a success, prove phi_M on the surrogate for the final controller against "
        "the model it was synthesized for (cegis prove), splitting for SECONDS; writes "
        "DIR/proof.json and DIR/proof.png (default 0: no proof)",
    )
    add_execution_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from cegis.api.loop import check, scenario_of
    from cegis.runtime.falsify.certify import describe
    from cegis.runtime.report.html import REPORT, write_report

    scenario = scenario_of(args.scenario)
    if args.resume and args.out is None:
        raise CegisError("--resume needs --out DIR, the folder of the run to continue")
    cap = 10 if args.max_iterations is None else args.max_iterations
    if not (args.prove >= 0 and args.prove < float("inf")):
        raise CegisError(f"--prove must be a number of seconds >= 0, not {args.prove:g}")
    result = check(
        scenario,
        seed=0 if args.seed is None else args.seed,
        out=args.out,
        max_iterations=cap,
        workers=args.workers,
        executor=args.executor,
        scheduler=args.scheduler,
        resume=args.resume,
        certify=args.certify,
        report=False,
        on_phase=_Table(scenario),
    )
    if result.status == "success" and args.prove > 0:
        prove_final(scenario, result.out, result.to_json(), args.prove)
    write_report(result.out, scenario)
    print(
        f"{result.status} ({result.reason}) after {len(result.iterations)} "
        f"iterations, {result.simulations} simulations, "
        f"{result.counterexamples} counterexamples"
    )
    if result.certificate is not None:
        for line in describe(result.certificate, result.controller_units):
            print(line)
    print(f"wrote {result.out / 'result.json'}, {result.out / REPORT}")
    sys.stdout.flush()
    return EXIT[result.status]


def prove_final(scenario: Any, out: Path, result: dict[str, Any], budget: float) -> dict[str, Any]:
    """`cegis prove` on a successful run's final controller, against the model of the iteration
    before the last (the one it was synthesized for; E = {0} after one iteration); the report
    shows its boxes."""
    from cegis.commands.prove import prove_and_write
    from cegis.runtime.surrogate.error_model import load as load_model

    last = len(result["iterations"])
    path = out / f"iter-{last - 1:02d}" / "model.json"
    model = load_model(path) if last > 1 else None
    declared = result["iterations"][-1]["controller"]
    controller = {p.name: p.from_unit(declared[p.name]) for p in scenario.controller.params}
    return prove_and_write(scenario, model, controller, None, budget, out)


class _Table:
    """Phase lines on stderr while the loop runs; a row per finished iteration on stdout."""

    def __init__(self, scenario: Any) -> None:
        self.scenario = scenario
        self.header = False

    def __call__(self, phase: str, k: int, record: IterationRecord | None) -> None:
        if phase in ("synthesis", "falsification", "learning", "certification"):
            print(f"iteration {k}: {phase}", file=sys.stderr, flush=True)
        elif phase == "done" and record is not None:
            self._row(record)

    def _row(self, record: IterationRecord) -> None:
        if not self.header:
            print(
                f"{'iter':>4}  {'controller':<28} {'sims':>5} {'cex new/total':>13} "
                f"{'clusters':>8}  {'a/b/c/d':<9} verdict"
            )
            self.header = True
        template = self.scenario.controller
        shown = ", ".join(f"{p.name}={record.controller[p.name]:.4g}" for p in template.params)
        falsified = record.falsification or {}
        found = record.counterexamples
        counted = f"{found['new']}/{found['total']}" if found else "-"
        classes = record.classification
        clusters = record.regions()
        print(
            f"{record.iteration:>4}  {shown:<28} {falsified.get('simulations', '-'):>5} "
            f"{counted:>13} {clusters:>8}  "
            f"{'/'.join(str(v) for v in classes.values()) if classes else '-':<9} "
            f"{_verdict(record)}",
            flush=True,
        )
        if not record.synthesized:
            from cegis.runtime.synthesis.result import worst_case_lines

            for line in worst_case_lines(record.synthesis["worst_case"], self.scenario.step):
                print(f"        {line}", flush=True)


def _verdict(record: IterationRecord) -> str:
    if not record.synthesized:
        return f"synthesis failed ({record.synthesis.get('reason')})"
    falsified = record.falsification or {}
    certificate = record.certificate or {}
    unchanged = "" if record.changed is not False else ", model unchanged"
    if falsified.get("counterexamples"):
        return "falsified" + unchanged
    if certificate.get("violations"):
        return f"certificate: {certificate['violations']} of {certificate['n']} violate" + unchanged
    if falsified.get("errors") or certificate.get("errors"):
        return "simulation errors"
    return "no counterexample"
