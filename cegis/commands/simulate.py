"""`cegis simulate SCENARIO`: one closed-loop episode on the simulator, with its robustness.

Parameter and controller values are read in the unit they are declared in; parameters not
given take their range's midpoint (or declared default), controller parameters their initial
values. Exit 0 when every spec of the scenario holds, 1 when one is violated, 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from cegis.diagnostics import CegisError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="a .scn file")
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a world parameter in its declared unit (repeatable)",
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
    from cegis.commands.values import parse_controller, parse_params
    from cegis.lang import load
    from cegis.runtime.mtl.monitor import evaluate_specs
    from cegis.runtime.sim.episode import EpisodeOptions, run_episode

    scenario = load(args.scenario)
    params = scenario.params.complete(parse_params(scenario, args.param))
    controller = parse_controller(scenario, args.controller)
    if args.gif and not Path(args.gif).resolve().parent.is_dir():
        raise CegisError(f"--gif: no directory {Path(args.gif).resolve().parent}")
    frames: list = []
    options = EpisodeOptions(on_frame=frames.append if args.gif else None)
    trace = run_episode(scenario, params, controller, options)
    robustness = evaluate_specs(scenario.specs, trace)
    if args.gif:
        write_gif(args.gif, frames, scenario.step)
    shown_params = {p.name: _in_unit(p, params[p.name]) for p in scenario.params.params}
    shown_controller = {
        p.name: trace.controller[p.name] / p.scale for p in scenario.controller.params
    }
    if args.json:
        record = trace.to_json()
        output = {
            "scenario": scenario.name,
            "params": shown_params,
            "controller": shown_controller,
            "dt": trace.dt,
            "robustness": {k: _finite(v) for k, v in robustness.items()},
            "signals": record["signals"],
            "perception": record["perception"],
            "controls": record["controls"],
        }
        sys.stdout.write(json.dumps(output) + "\n")
    else:
        _print_summary(scenario, shown_params, shown_controller, robustness, trace)
    return 0 if all(value >= 0 for value in robustness.values()) else 1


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
            path, save_all=True, append_images=images[1:], duration=int(step * 1000), loop=0
        )
    except OSError as error:
        raise CegisError(f"--gif: cannot write {path}: {error}") from error


def _in_unit(param, value):
    return value if isinstance(value, str) else param.to_unit(float(value))


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _print_summary(scenario, params, controller, robustness, trace) -> None:
    def show(values: dict, declared) -> str:
        units = {p.name: p.unit for p in declared}
        return ", ".join(
            f"{k} = {v:.4g}{' ' + units[k] if units.get(k) else ''}"
            if not isinstance(v, str)
            else f"{k} = {v}"
            for k, v in values.items()
        )

    print(f"scenario {scenario.name}: {trace.length} samples, dt {trace.dt:g} s")
    print(f"  params      {show(params, scenario.params.params)}")
    print(f"  controller  {show(controller, scenario.controller.params)}")
    for name, value in robustness.items():
        verdict = "holds" if value >= 0 else "VIOLATED"
        print(f"  spec {name:<16} robustness {value:+.4g}  {verdict}")
