"""`cegis train-perception MODULE`: train or calibrate a perception module on rendered frames.

    cegis train-perception cone_detector [--seed 0] [--frames 400] [--epochs 20] --out FILE
    cegis train-perception lane_camera   [--seed 0] [--frames 400] --out FILE

Deterministic for a seed (and, for the network, a number of --threads). The result goes to
--out; replacing the weights the package ships (runtime/sim/weights/) takes --replace-shipped
instead. What the shipped files were made with is recorded inside them.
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

MODULES = ("cone_detector", "lane_camera")
MAX_FRAMES = 20_000  # rendered frames are held in memory: 37 kB each at 128x96
MAX_THREADS = 64


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("module", choices=MODULES, help="the perception module")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the scenes (0)")
    parser.add_argument(
        "--frames", type=int, default=400, help=f"rendered frames, 10 to {MAX_FRAMES:,} (400)"
    )
    parser.add_argument("--epochs", type=int, default=20, help="training epochs (cone_detector)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (1)")
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument("--out", metavar="FILE", help="where to write the result")
    target.add_argument(
        "--replace-shipped",
        action="store_true",
        help="overwrite the weights this installation of cegis ships (runtime/sim/weights/)",
    )


def run(args: argparse.Namespace) -> int:
    if not 10 <= args.frames <= MAX_FRAMES:
        raise CegisError(f"--frames must be from 10 to {MAX_FRAMES:,}, not {args.frames}")
    if args.epochs < 1:
        raise CegisError(f"--epochs must be at least 1, not {args.epochs}")
    if not 1 <= args.threads <= MAX_THREADS:
        raise CegisError(f"--threads must be from 1 to {MAX_THREADS}, not {args.threads}")
    if args.replace_shipped:
        name = "cone_detector.pt" if args.module == "cone_detector" else "lane_camera.json"
        shipped = resources.files("cegis.runtime.sim").joinpath("weights", name)
        out = output_file(Path(str(shipped)), "--replace-shipped")
    else:
        out = output_file(args.out, "--out")
    if args.module == "cone_detector":
        import torch

        from cegis.runtime.sim.perception.cone_training import train

        torch.set_num_threads(args.threads)
        model = train(args.seed, args.frames, args.epochs, progress=_progress)
        model.save(out)
        a, c, e = model.distance
        print(
            f"wrote {out}: final loss {model.info['final_loss']:.4g}, "
            f"box height = {a:.4g} / (d + {c:.3g}) + {e:.3g}"
        )
    else:
        from cegis.runtime.sim.perception.lane_calibration import calibrate

        calibration = calibrate(
            args.seed, args.frames, progress=lambda i, n: _progress("render", i, n)
        )
        out.write_text(json.dumps(calibration.to_json(), indent=1) + "\n")
        rms = calibration.info["inlier_rms_m"]
        print(
            f"wrote {out}: inlier RMS error " + ", ".join(f"{k} {v:.3g} m" for k, v in rms.items())
        )
    return 0


def _progress(phase: str, done: int, total: int) -> None:
    if done == total or done % max(1, total // 10) == 0:
        print(f"  {phase} {done}/{total}", file=sys.stderr, flush=True)
