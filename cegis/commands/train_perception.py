"""`cegis train-perception MODULE`: train or calibrate a perception module on rendered frames.

    cegis train-perception cone_detector     [--seed 0] [--frames 2000] [--epochs 20] --out FILE
    cegis train-perception cone_detector_400 [--seed 0] [--frames 400] [--epochs 20] --out FILE
    cegis train-perception lane_camera       [--seed 0] [--frames 400] --out FILE

Deterministic for a seed (and, for a network, a number of --threads). The defaults are what the
module's shipped file was made with, so `--replace-shipped` alone remakes it; the result goes to
--out, or with --replace-shipped over the module's own file in runtime/sim/weights/ (the one its
registry entry reads). What the shipped files were made with is recorded inside them.
"""

from __future__ import annotations

import argparse
import json
import sys
from importlib import resources
from pathlib import Path

from cegis.commands.values import seed
from cegis.diagnostics import CegisError
from cegis.files import output_file
from cegis.runtime.builtins import BUILTINS

# The frames each module's shipped file was made from: the defaults remake it.
FRAMES = {"cone_detector": 2000, "cone_detector_400": 400, "lane_camera": 400}
MAX_FRAMES = 20_000  # rendered frames are held in memory: 37 kB each at 128x96
MAX_THREADS = 64


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("module", choices=tuple(FRAMES), help="the perception module")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the scenes (0)")
    parser.add_argument(
        "--frames",
        type=int,
        help=f"rendered frames, 10 to {MAX_FRAMES:,} (the shipped file's: "
        + ", ".join(f"{n:,} for {m}" for m, n in FRAMES.items())
        + ")",
    )
    parser.add_argument("--epochs", type=int, default=20, help="training epochs (cone detectors)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (1)")
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument("--out", metavar="FILE", help="where to write the result")
    target.add_argument(
        "--replace-shipped",
        action="store_true",
        help="overwrite the weights this installation of cegis ships (runtime/sim/weights/)",
    )


def run(args: argparse.Namespace) -> int:
    frames = FRAMES[args.module] if args.frames is None else args.frames
    if not 10 <= frames <= MAX_FRAMES:
        raise CegisError(f"--frames must be from 10 to {MAX_FRAMES:,}, not {frames}")
    if args.epochs < 1:
        raise CegisError(f"--epochs must be at least 1, not {args.epochs}")
    if not 1 <= args.threads <= MAX_THREADS:
        raise CegisError(f"--threads must be from 1 to {MAX_THREADS}, not {args.threads}")
    if args.replace_shipped:
        (data,) = next(m for m in BUILTINS.perception if m.name == args.module).data
        package, _, relative = data.partition(":")
        out = output_file(
            Path(str(resources.files(package).joinpath(relative))), "--replace-shipped"
        )
    else:
        out = output_file(args.out, "--out")
    if args.module != "lane_camera":
        import torch

        from cegis.runtime.sim.perception.cone_training import train

        torch.set_num_threads(args.threads)
        model = train(args.module, args.seed, frames, args.epochs, progress=_progress)
        model.save(out)
        a, c, e = model.distance
        print(
            f"wrote {out}: final loss {model.info['final_loss']:.4g}, "
            f"box height = {a:.4g} / (d + {c:.3g}) + {e:.3g}"
        )
    else:
        from cegis.runtime.sim.perception.lane_calibration import calibrate

        calibration = calibrate(args.seed, frames, progress=lambda i, n: _progress("render", i, n))
        out.write_text(json.dumps(calibration.to_json(), indent=1) + "\n")
        rms = calibration.info["inlier_rms_m"]
        print(
            f"wrote {out}: inlier RMS error " + ", ".join(f"{k} {v:.3g} m" for k, v in rms.items())
        )
    return 0


def _progress(phase: str, done: int, total: int) -> None:
    if done == total or done % max(1, total // 10) == 0:
        print(f"  {phase} {done}/{total}", file=sys.stderr, flush=True)
