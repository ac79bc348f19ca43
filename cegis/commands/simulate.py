"""`cegis simulate SCENARIO`: one closed-loop episode on the simulator, with its robustness.

Parameter and controller values are read in the unit they are declared in; parameters not
given take their range's midpoint (or declared default), controller parameters their initial
values. Exit 0 when every spec of the scenario holds, 1 when one is violated, 2 on bad input,
3 when the episode ended in an error (no verdict).
"""

from __future__ import annotations

import argparse
import json
import sys

from cegis.cli import NO_VERDICT
from cegis.diagnostics import CegisError, describe_failure
from cegis.files import output_file


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="a .scn file")
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="world parameters in their declared units: a=1,b=2 (repeatable)",
    )
    parser.add_argument(
        "--controller",
        action="append",
        default=[],
        metavar="p1=V,p2=V",
        help="controller parameters in their declared units",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--gif", metavar="FILE", help="write the ego camera's view as a GIF")


def run(args: argparse.Namespace) -> int:
    from cegis.api.loop import run_simulation
    from cegis.commands.values import parse_controller, parse_params
    from cegis.lang import load

    scenario = load(args.scenario)
    params = scenario.params.complete(parse_params(scenario, args.param))
    controller = parse_controller(scenario, args.controller)
    if args.gif:
        output_file(args.gif, "--gif")
    frames: list = []
    try:
        episode = run_simulation(
            scenario, params, controller, on_frame=frames.append if args.gif else None
        )
    except Exception as error:  # the episode, not the input: no verdict
        print(f"cegis simulate: no verdict: {describe_failure(error)}", file=sys.stderr)
        return NO_VERDICT
    if args.gif:
        write_gif(args.gif, frames, scenario.step)
    if args.json:
        sys.stdout.write(json.dumps(episode.to_json()) + "\n")
    else:
        _print_summary(scenario, episode)
    return 1 if episode.violated else 0


def write_gif(path: str, frames: list, step: float) -> None:
    """The recorded camera frames as an animated GIF at the scenario's rate (2x enlarged)."""
    from PIL import Image

    if not frames:
        raise CegisError("--gif: the scenario has no camera to record")
    images = [
        Image.fromarray(f.rgb).resize((f.rgb.shape[1] * 2, f.rgb.shape[0] * 2)) for f in frames
    ]
    try:
        images[0].save(
            path,
            format="GIF",  # whatever the name ends with
            save_all=True,
            append_images=images[1:],
            duration=int(step * 1000),
            loop=0,
        )
    except OSError as error:
        raise CegisError(f"--gif: cannot write {path}: {error.strerror or error}") from error


def _print_summary(scenario, episode) -> None:
    def show(values: dict, declared) -> str:
        units = {p.name: p.unit for p in declared}
        return ", ".join(
            f"{k} = {v:.4g}{' ' + units[k] if units.get(k) else ''}"
            if not isinstance(v, str)
            else f"{k} = {v}"
            for k, v in values.items()
        )

    trace = episode.trace
    print(f"scenario {scenario.name}: {trace.length} samples, dt {trace.dt:g} s")
    print(f"  params      {show(episode.params, scenario.params.params)}")
    print(f"  controller  {show(episode.controller, scenario.controller.params)}")
    for name, value in episode.values.items():
        verdict = "holds" if value >= 0 else "VIOLATED"
        print(f"  spec {name:<16} robustness {value:+.4g}  {verdict}")
