"""`cegis certify`: a statistical certificate of a controller on the simulator.

N worlds drawn i.i.d. from the scenario's parameter distributions; the number of violations, the
exact Clopper-Pearson upper bound on the violation probability (failed simulations counted as
violations), the violations per spec, and with `--against` a positive control on the same worlds
(both rates, the paired table, the exact McNemar p-value). Writes DIR/certificate.json and one
campaign folder per controller (DIR/controller, DIR/against). Exit 0: no violation, 1: some,
2: bad input, 3: no violation but some simulations failed.
"""

from __future__ import annotations

import argparse
import sys
import time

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
        required=True,
        help="the controller to certify, in declared units (others keep their initial values)",
    )
    parser.add_argument("--n", type=int, help="worlds drawn (default: the scenario's certify n)")
    parser.add_argument(
        "--confidence", type=float, help="confidence of the bound (default: the scenario's)"
    )
    parser.add_argument(
        "--against",
        metavar="p1=V,p2=V",
        help="the positive control: a controller run on the same worlds",
    )
    parser.add_argument(
        "--seed",
        type=seed,
        help="seed of the campaign that draws the worlds (default: the one `cegis check` "
        "with seed 0 uses)",
    )
    parser.add_argument(
        "--out", metavar="DIR", help="output folder (default: runs/<scenario>-certify-<time>)"
    )
    add_execution_arguments(parser)
    parser.add_argument("--resume", action="store_true", help="continue the certificate in --out")
    parser.add_argument(
        "--camera", metavar="WxH", help="render every camera at this size (quick, low-resolution)"
    )


def run(args: argparse.Namespace) -> int:
    from cegis.commands.values import parse_controller
    from cegis.runtime.falsify.certify import (
        CONTROLLER,
        CertifyConfig,
        certificate_seed,
        certify,
        describe,
    )
    from cegis.runtime.falsify.run import Execution

    scenario = scenario_of(args.scenario)
    controller = parse_controller(scenario, [args.controller])
    against = None if args.against is None else parse_controller(scenario, [args.against])
    settings = scenario.certify
    if args.n is None and settings.n == 0:
        raise CegisError(f"{args.scenario}: its certify line sets n 0 (no certificate); pass --n N")
    config = CertifyConfig(
        n=settings.n if args.n is None else args.n,
        confidence=settings.confidence if args.confidence is None else args.confidence,
        seed=certificate_seed(0) if args.seed is None else args.seed,
    )
    if args.resume and not args.out:
        raise CegisError("--resume needs --out DIR, the folder of the certificate to continue")
    stamp = time.strftime("%Y%m%d-%H%M%S")
    out = output_folder(args.out or f"runs/{scenario.name}-certify-{stamp}", "--out")
    if args.resume and not (out / CONTROLLER / "store.sqlite").exists():
        raise CegisError(f"{out}: no certificate to resume (no {CONTROLLER}/store.sqlite)")
    execution = Execution(args.executor, args.workers, args.scheduler, camera_size(args.camera))
    record = certify(scenario, controller, out, config, against, execution, args.resume)
    units = {p.name: p.unit for p in scenario.controller.params}
    for line in describe(record, units):
        print(line)
    print(f"wrote {out / 'certificate.json'}")
    sys.stdout.flush()
    if record["violations"]:
        return 1
    return NO_VERDICT if record["errors"] else 0
