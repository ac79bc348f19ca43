"""`cegis identify SCENARIO`: how far the surrogate dynamics are from the simulator.

Samples simulator episodes (random parameters, and controller gains uniform in their declared
box, from --seed; --gains initial keeps the template's initial gains), maps them through alpha,
and prints per state the one-step mismatch against the surrogate dynamics (max and 99th
percentile) and the disturbance interval `x' = rhs + [low, high]` the surrogate needs. By
default only transitions inside phi_M's safe set count (each trace up to its first step outside
the invariants `always P` of the surrogate's specs: beyond it phi_M is violated anyway);
--region all counts every transition.
Exit 0 when every state's declared disturbance covers the samples, 1 when one does not, 2 on
bad input, 3 when there is no verdict (an episode ended in an error, or no transition counted).
"""

from __future__ import annotations

import argparse
import json
import sys

from cegis.cli import NO_VERDICT
from cegis.commands.values import seed
from cegis.diagnostics import CegisError, describe_failure


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="a .scn file")
    parser.add_argument("--episodes", type=int, default=20, help="episodes to sample (20)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the sampled episodes (0)")
    parser.add_argument(
        "--gains",
        choices=("random", "initial"),
        default="random",
        help="controller parameters of the episodes: uniform in their bounds (default) or the "
        "template's initial values",
    )
    parser.add_argument(
        "--region",
        choices=("safe", "all"),
        default="safe",
        help="transitions counted: within phi_M's safe set (default) or all",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    from cegis.lang import load
    from cegis.lang.units import per_second
    from cegis.runtime.sim.identify import identify

    if args.episodes < 1:
        raise CegisError(f"--episodes must be at least 1, not {args.episodes}")
    scenario = load(args.scenario)
    progress = None if args.json else _progress
    try:
        result = identify(
            scenario,
            args.episodes,
            args.seed,
            progress=progress,
            random_gains=args.gains == "random",
            restrict=args.region == "safe",
        )
    except Exception as error:  # an episode, not the input: no verdict
        print(f"cegis identify: no verdict: {describe_failure(error)}", file=sys.stderr)
        return NO_VERDICT
    if result.transitions == 0:
        print(
            f"cegis identify: no verdict: no transition counted in {result.region} "
            "(try more --episodes, or --region all)",
            file=sys.stderr,
        )
        return NO_VERDICT
    if args.json:
        sys.stdout.write(json.dumps({"scenario": scenario.name, **result.to_json()}) + "\n")
    else:
        units = _state_units(scenario)
        print(
            f"{scenario.name}: {result.transitions} transitions from {result.episodes} episodes "
            f"(seed {result.seed}), step {scenario.step:g} s"
        )
        print(f"  region: {result.region}; {result.excluded} transitions left out")
        print(f"  {'state':<8} {'max err':>10} {'p99 err':>10}   needed disturbance     declared")
        for s in result.states:
            unit = units.get(s.state, "")
            rate = per_second(unit or "(unit)")
            declared = f"[{s.declared[0]:.4g}, {s.declared[1]:.4g}]" if s.declared else "none"
            verdict = "ok" if s.holds else f"{s.outside} outside"
            print(
                f"  {s.state:<8} {s.max_error:>10.4g} {s.p99_error:>10.4g}   "
                f"[{s.needed[0]:.4g}, {s.needed[1]:.4g}] {rate:<6} {declared} ({verdict})"
            )
    return 0 if all(s.holds for s in result.states) else 1


def _state_units(scenario) -> dict[str, str]:
    return {s: scenario.surrogate.units.get(s, "") for s in scenario.surrogate.state}


def _progress(done: int, total: int) -> None:
    print(f"  episode {done}/{total}", file=sys.stderr, flush=True)
