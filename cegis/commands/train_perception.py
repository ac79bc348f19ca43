"""`cegis train-perception MODULE`: train or calibrate a perception module on rendered frames.

    cegis train-perception cone_detector [--seed 0] [--frames 400] [--epochs 20] [--out FILE]
    cegis train-perception lane_camera   [--seed 0] [--frames 400] [--out FILE]

Deterministic for a seed. Without --out the result replaces the shipped weights in
runtime/sim/weights/ (what the shipped files were made with is recorded inside them).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from cegis.diagnostics import CegisError

MODULES = ("cone_detector", "lane_camera")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("module", choices=MODULES, help="the perception module")
    parser.add_argument("--seed", type=int, default=0, help="seed of the scenes (0)")
    parser.add_argument("--frames", type=int, default=400, help="rendered frames (400)")
    parser.add_argument("--epochs", type=int, default=20, help="training epochs (cone_detector)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (1)")
    parser.add_argument("--out", metavar="FILE", help="where to write (default: shipped weights)")


def run(args: argparse.Namespace) -> int:
    if args.frames < 10:
        raise CegisError(f"--frames must be at least 10, not {args.frames}")
    if args.epochs < 1:
        raise CegisError(f"--epochs must be at least 1, not {args.epochs}")
    weights = Path(__file__).resolve().parents[2] / "runtime" / "sim" / "weights"
    default = weights / (
        "cone_detector.pt" if args.module == "cone_detector" else "lane_camera.json"
    )
    out = Path(args.out) if args.out else default
    if not out.parent.is_dir():
        raise CegisError(f"--out: no directory {out.parent}")
    if args.module == "cone_detector":
        import torch

        from cegis.runtime.sim.perception.cone_training import train

        torch.set_num_threads(max(1, args.threads))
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
