"""`cegis monitor SPECS.mtl TRACE.csv`: robustness of each spec on a CSV trace, and why.

Exit code 0 when every spec holds (robustness >= 0), 1 when one is violated, 2 on bad input.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.mtl.formula import Spec, to_text


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("specs", metavar="SPECS.mtl", help="the .mtl file of specs")
    parser.add_argument(
        "trace",
        metavar="TRACE.csv",
        help="header of column names, one row per sample; a `time` (or `t`) column in seconds",
    )
    parser.add_argument(
        "--spec",
        metavar="NAME",
        action="append",
        help="only this spec (repeatable; default: every spec of the file)",
    )
    parser.add_argument(
        "--dt",
        metavar="S",
        type=float,
        help="sampling period in seconds (default: the uniform step of the time column)",
    )


def run(args: argparse.Namespace) -> int:
    from cegis.lang import load_specs
    from cegis.runtime.mtl.csvtrace import error, read_csv_trace, sampling_period
    from cegis.runtime.mtl.explain import explain
    from cegis.runtime.mtl.monitor import needed_signals
    from cegis.runtime.mtl.samples import check_dt

    spec_file = load_specs(args.specs)
    specs = _select(spec_file.specs, args.spec, args.specs)
    trace = read_csv_trace(args.trace)
    dt = check_dt(args.dt) if args.dt is not None else sampling_period(trace)
    for spec in specs:
        for name in needed_signals(spec.formula, trace.columns):
            if name not in trace.columns:
                have = ", ".join(trace.columns) or "none"
                raise error(
                    trace.path,
                    trace.header_line,
                    1,
                    2,
                    "E706",
                    f"no column for signal {name!r} (read by spec {spec.name}); columns: {have}",
                )
    times = trace.time if trace.time is not None and args.dt is None else None
    if times is None:
        times = np.arange(trace.length) * dt

    width = max(len("spec"), *(len(s.name) for s in specs))
    print(f"{'spec':<{width}}  {'robustness':>12}  verdict")
    violated = False
    for spec in specs:
        why = explain(spec.formula, trace.columns, dt)
        verdict = "holds" if why.holds else "VIOLATED"
        print(f"{spec.name:<{width}}  {_number(why.robustness):>12}  {verdict}")
        if not why.holds:
            violated = True
            print(f"{'':<{width}}  first violated at t = {_seconds(times, why.first_violation)}")
        cause = why.cause
        if cause.predicate is not None:
            text = to_text(cause.predicate)[1:-1]
            print(f"{'':<{width}}  set by {text} at t = {_seconds(times, cause.index)}")
        else:
            print(f"{'':<{width}}  set by {cause.note} (t = {_seconds(times, cause.index)})")
    return 1 if violated else 0


def _select(specs: tuple[Spec, ...], names: list[str] | None, path: str) -> list[Spec]:
    if not names:
        if not specs:
            raise CegisError(f"{path}: declares no spec")
        return list(specs)
    by_name = {s.name: s for s in specs}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        have = ", ".join(by_name) or "none"
        raise CegisError(f"{path}: no spec named {unknown[0]!r} (specs: {have})")
    return [by_name[n] for n in names]


def _number(value: float) -> str:
    return str(value) if math.isinf(value) else f"{value:.6g}"


def _seconds(times: np.ndarray, index: int) -> str:
    return f"{float(times[index]):g} s"
