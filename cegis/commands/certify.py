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
from typing import Any

from cegis.api.loop import scenario_of
from cegis.cli import NO_VERDICT
from cegis.commands.values import add_execution_arguments, camera_size, seed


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
    from cegis.api.loop import certify
    from cegis.runtime.falsify.certify import describe

    scenario = scenario_of(args.scenario)
    controller = _values(scenario, args.controller)
    against = None if args.against is None else _values(scenario, args.against)
    result = certify(
        scenario,
        controller,
        out=args.out,
        n=args.n,
        confidence=args.confidence,
        against=against,
        seed=args.seed,
        workers=args.workers,
        executor=args.executor,
        scheduler=args.scheduler,
        camera=camera_size(args.camera),
        resume=args.resume,
    )
    units = {p.name: p.unit for p in scenario.controller.params}
    for line in describe(result.to_json(), units):
        print(line)
    print(f"wrote {result.out / 'certificate.json'}")
    sys.stdout.flush()
    if result.violations:
        return 1
    return NO_VERDICT if result.errors else 0


def _values(scenario: Any, text: str) -> dict[str, float]:
    """`--controller p1=V,...` as values in the declared units (checked against the box)."""
    from cegis.commands.values import parse_controller

    si = parse_controller(scenario, [text])
    params = {p.name: p for p in scenario.controller.params}
    return {name: params[name].in_unit(value) for name, value in si.items()}
