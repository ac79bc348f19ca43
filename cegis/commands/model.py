"""`cegis model fit|show|plot`: learn the perception error model E from falsification runs,
print it in words, draw it.

    cegis model fit RUN_DIR [RUN_DIR ...] --out MODEL.json [--scenario S] [--include-safe]
                    [--region all|safe]
    cegis model show MODEL.json [--against RUN_DIR] [--include-safe] [--json]
    cegis model plot MODEL.json --out DIR

The scenario comes from the runs' config (`--scenario` overrides it) and the learner's settings
from its `learn` line. Only counterexample traces are used unless `--include-safe` (the safe
samples are then simulated again, which takes as long as the campaign did). Exit 0, or 2 on bad
input with a one-line error.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError
from cegis.files import output_folder


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", parser_class=type(parser))
    sub.required = True
    fit = sub.add_parser("fit", help="learn E from the traces of run folders")
    fit.add_argument("runs", nargs="+", metavar="RUN_DIR", help="folders written by cegis falsify")
    fit.add_argument("--out", required=True, metavar="MODEL.json", help="the model file to write")
    fit.add_argument("--scenario", help="the .scn file (default: the one the runs were made with)")
    fit.add_argument(
        "--include-safe",
        action="store_true",
        help="also learn from the safe traces (re-simulated: slow)",
    )
    fit.add_argument(
        "--region",
        choices=("safe", "all"),
        help="samples used: up to each trace's first exit from phi_M's safe set, or all "
        "(default: the scenario's learn setting)",
    )
    fit.add_argument(
        "--folds",
        type=int,
        help="also measure held-out coverage, FOLDS-fold over whole traces (default: the "
        "scenario's learn setting; 0: not measured)",
    )
    fit.add_argument(
        "--choose",
        choices=("width", "score"),
        help="how the number of clusters is chosen: by the width bound, or by the least "
        "cross-validated interval score (needs folds; default: the scenario's learn setting)",
    )
    fit.add_argument(
        "--calibrate",
        choices=("conformal", "none"),
        help="widen the bands by the conformal quantile of the held-out distances, or not "
        "(needs folds; default: the scenario's learn setting)",
    )
    show = sub.add_parser("show", help="print a model's clusters and miss regions in words")
    show.add_argument("model", metavar="MODEL.json")
    show.add_argument(
        "--against", metavar="RUN_DIR", help="also the coverage of this run's perception samples"
    )
    show.add_argument(
        "--include-safe",
        action="store_true",
        help="with --against: all traces, not only counterexamples",
    )
    show.add_argument("--json", action="store_true", help="print one JSON object")
    plot = sub.add_parser("plot", help="draw a model (and its data) as PNG files")
    plot.add_argument("model", metavar="MODEL.json")
    plot.add_argument("--out", required=True, metavar="DIR", help="folder for the PNG files")


def run(args: argparse.Namespace) -> int:
    return {"fit": _fit, "show": _show, "plot": _plot}[args.action](args)


def _fit(args: argparse.Namespace) -> int:
    from cegis.api.loop import learn
    from cegis.runtime.learning.describe import describe

    model = learn(
        args.runs,
        out=args.out,
        scenario=args.scenario,
        include_safe=args.include_safe,
        region=args.region,
        folds=args.folds,
        choose=args.choose,
        calibrate=args.calibrate,
        notes=lambda note: print(note, file=sys.stderr),
        progress=_progress("replaying safe samples") if args.include_safe else None,
    )
    print(describe(model))
    print(f"wrote {Path(args.out)}")
    return 0


def _show(args: argparse.Namespace) -> int:
    from cegis.lang import load as load_scenario
    from cegis.runtime.learning.coverage import coverage
    from cegis.runtime.learning.describe import describe
    from cegis.runtime.learning.runs import read_run, run_notes, run_scenario, run_traces
    from cegis.runtime.surrogate.error_model import load

    if args.include_safe and not args.against:
        raise CegisError("--include-safe needs --against RUN_DIR")
    model = load(args.model)
    covered = None
    if args.against:
        run = read_run(args.against)
        scenario = load_scenario(run_scenario([run]))
        for note in run_notes(scenario, [run]):
            print(note, file=sys.stderr)
        progress = _progress("replaying safe samples") if args.include_safe else None
        traces, labels = run_traces(scenario, [run], args.include_safe, progress=progress)
        region = model.provenance.get("learner", {}).get("region", "safe")
        covered = coverage(model, scenario, traces, region, labels)
    if args.json:
        record: dict[str, Any] = model.to_json()
        if covered is not None:
            record["coverage"] = {
                name: {"inside": inside, "total": total, "run": str(args.against)}
                for name, (inside, total) in covered.items()
            }
        sys.stdout.write(json.dumps(record) + "\n")
        return 0
    print(describe(model))
    if covered is not None:
        which = "all traces" if args.include_safe else "counterexample traces"
        print(f"coverage of {args.against} ({which}):")
        for name, (inside, total) in covered.items():
            share = f" ({100 * inside / total:.1f}%)" if total else ""
            print(f"  {name}: {inside} of {total} samples inside h_M{share}")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from cegis.lang import load as load_scenario
    from cegis.runtime.learning.plots import plot_model
    from cegis.runtime.learning.runs import read_run, run_traces
    from cegis.runtime.surrogate.error_model import load

    out = output_folder(args.out, "--out")
    model = load(args.model)
    source = model.provenance.get("scenario", {}).get("path")
    if not source or not Path(source).is_file():
        raise CegisError(f"{args.model}: its scenario {source!r} cannot be read")
    scenario = load_scenario(source)
    folders = [Path(f) for f in model.provenance.get("runs", [])]
    present = [f for f in folders if (f / "store.sqlite").is_file()]
    for folder in sorted(set(folders) - set(present)):
        print(f"note: run {folder} is gone; its data are not drawn", file=sys.stderr)
    traces = None
    if present:
        include_safe = bool(model.provenance.get("data", {}).get("include_safe"))
        progress = _progress("replaying safe samples") if include_safe else None
        traces, _ = run_traces(
            scenario, [read_run(f) for f in present], include_safe, None, progress
        )
    for path in plot_model(model, scenario, out, traces):
        print(f"wrote {path}")
    return 0


def _progress(what: str):
    def report(done: int, total: int) -> None:
        if done == total or done % 10 == 0:
            print(f"  {what}: {done}/{total}", file=sys.stderr, flush=True)

    return report
