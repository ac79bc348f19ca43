"""The plots of a check run: traces against the specs' safe sets, and the loop's progress.

Matplotlib with the Agg backend (no display); every function writes one PNG and returns its path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from cegis.runtime.expr import Call, Name, Num, Unary  # noqa: E402
from cegis.runtime.loop.record import IterationRecord  # noqa: E402
from cegis.runtime.mtl.formula import Always, Predicate, Spec, children  # noqa: E402
from cegis.runtime.scenario import Scenario  # noqa: E402
from cegis.runtime.trace import Trace  # noqa: E402


def thresholds(specs: Sequence[Spec]) -> dict[str, list[tuple[float, str, str, bool]]]:
    """Per signal, the constant bounds its specs' predicates put on it: (value, op, spec name,
    invariant), for predicates `s op c`, `abs(s) op c` (both signs) and their mirrors `c op s`;
    `invariant` when the spec is `always P` from time 0 on (a safe set: leaving it violates)."""
    found: dict[str, list[tuple[float, str, str, bool]]] = {}

    def visit(formula: Any, spec: str, invariant: bool) -> None:
        if isinstance(formula, Predicate):
            for side, other, op in (
                (formula.left, formula.right, formula.op),
                (formula.right, formula.left, _mirror(formula.op)),
            ):
                value = _constant(other)
                if value is None:
                    continue
                if isinstance(side, Name):
                    found.setdefault(side.id, []).append((value, op, spec, invariant))
                elif isinstance(side, Call) and side.fn == "abs" and isinstance(side.args[0], Name):
                    name = side.args[0].id
                    found.setdefault(name, []).append((value, op, spec, invariant))
                    found[name].append((-value, _mirror(op), spec, invariant))
            return
        for child in children(formula):
            visit(child, spec, invariant)

    for spec in specs:
        f = spec.formula
        always = isinstance(f, Always) and f.interval.lo == 0 and not f.interval.bounded
        visit(f.arg if always else f, spec.name, always)
    return found


def _mirror(op: str) -> str:
    return {"<": ">", "<=": ">=", ">": "<", ">=": "<=", "==": "==", "!=": "!="}[op]


def _constant(expr: Any) -> float | None:
    if isinstance(expr, Num):
        return float(expr.value)
    if isinstance(expr, Unary) and expr.op == "-" and isinstance(expr.arg, Num):
        return -float(expr.arg.value)
    return None


def plot_traces(scenario: Scenario, traces: Sequence[Trace], title: str, path: Path) -> Path:
    """Each spec signal of phi_S over time for `traces` (the worst first) against the specs'
    constant bounds: a safe set's bound (`always P`) as a solid line with the side it forbids
    shaded, other bounds (a target to reach, say) dotted; a perception estimate of a plotted
    signal is drawn dashed over its truth."""
    bounds = thresholds(scenario.specs)
    names = [n for n in bounds if traces and n in traces[0].signals]
    estimates = {p.truth: output for output, p in (traces[0].perception.items() if traces else ())}
    fig, axes = plt.subplots(
        len(names) or 1, 1, figsize=(7.5, 2.3 * max(len(names), 1)), sharex=True, squeeze=False
    )
    colours = plt.cm.viridis(np.linspace(0, 0.85, max(len(traces), 1)))
    for ax, name in zip(axes[:, 0], names, strict=False):
        for trace, colour in zip(traces, colours, strict=False):
            t = trace.times
            ax.plot(t, trace.signals[name], color=colour, lw=1.6)
            output = estimates.get(name)
            if output is not None:
                shown = np.where(
                    np.isfinite(trace.perception[output].values),
                    trace.perception[output].values,
                    np.nan,
                )
                ax.plot(t, shown, color=colour, lw=1.0, ls="--")
        low, high = ax.get_ylim()
        labelled: set[str] = set()
        for value, op, spec, invariant in bounds[name]:
            if not math.isfinite(value):
                continue
            colour = "crimson" if invariant else "darkorange"
            ax.axhline(value, color=colour, lw=1.0, ls="-" if invariant else ":")
            if invariant and op in ("<", "<="):
                ax.axhspan(value, max(high, value), color=colour, alpha=0.08)
            elif invariant and op in (">", ">="):
                ax.axhspan(min(low, value), value, color=colour, alpha=0.08)
            if spec not in labelled and low <= value <= high:  # a bound out of view: no label
                labelled.add(spec)
                ax.annotate(
                    spec,
                    (1.0, value),
                    xycoords=("axes fraction", "data"),
                    fontsize=7,
                    color=colour,
                    ha="right",
                    va="bottom",
                )
        ax.set_ylim(low, high)
        unit = scenario.signal_units.get(name, "")
        ax.set_ylabel(f"{name} [{unit}]" if unit else name)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    note = "\n(dashed: the perception estimate)" if any(n in estimates for n in names) else ""
    axes[0, 0].set_title(title + note, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_progress(iterations: Sequence[IterationRecord], path: Path) -> Path:
    """Per iteration: the campaign's lowest robustness and its counterexamples."""
    done = [(it.iteration, it.falsification) for it in iterations if it.falsification]
    ks = [k for k, _ in done]
    rho = [f["min_robustness"] for _, f in done]
    found = [f["counterexamples"] for _, f in done]
    fig, left = plt.subplots(figsize=(6.5, 3.0))
    left.bar(ks, found, width=0.5, color="tab:orange", alpha=0.7, label="counterexamples")
    left.set_xlabel("iteration")
    left.set_ylabel("counterexamples", color="tab:orange")
    left.set_xticks(ks)
    left.set_ylim(0, max([1, *found]) * 1.1)  # counts: from 0, whole numbers
    left.yaxis.set_major_locator(MaxNLocator(integer=True))
    right = left.twinx()
    right.plot(ks, [np.nan if r is None else r for r in rho], "o-", color="tab:blue")
    right.axhline(0, color="grey", lw=0.8, ls=":")
    right.set_ylabel("lowest robustness", color="tab:blue")
    left.set_title("Falsification per iteration", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_proof(record: dict[str, Any], title: str, path: Path) -> Path:
    """The boxes of proof.json in two of X_M^0's dimensions: proved ones green, unproved ones red
    (drawn over them, so a red patch is where some slice along the other dimensions is
    unproved), the counterexample's start as a black cross. The two dimensions are the ones the
    unproved boxes were split along most (the first two when every box is proved). Boxes that
    differ only in the other dimensions project to one rectangle, drawn once with its edges, so
    the splits show."""
    boxes = record["boxes"]
    dims = boxes["dimensions"]
    items = boxes["list"]
    params = [j for j, d in enumerate(dims) if "position" not in d["name"]] or list(
        range(len(dims))
    )
    unproved = [b for b in items if not b["proved"]]
    if len(params) > 2 and unproved:

        def spread(j: int) -> float:
            span = dims[j]["high"] - dims[j]["low"]
            return float(np.mean([(b["high"][j] - b["low"][j]) / span for b in unproved]))

        params = sorted(params[:], key=spread)[:2]
        params.sort()
    shown = params[:2]
    fig, ax = plt.subplots(figsize=(6.5, 5.0))
    for proved, colour, edge in ((True, "tab:green", "darkgreen"), (False, "tab:red", "darkred")):
        rectangles = {
            (
                b["low"][shown[0]],
                b["high"][shown[0]],
                *((b["low"][shown[1]], b["high"][shown[1]]) if len(shown) > 1 else (0.0, 1.0)),
            )
            for b in items
            if b["proved"] == proved
        }
        patches = [plt.Rectangle((x0, y0), x1 - x0, y1 - y0) for x0, x1, y0, y1 in rectangles]
        lw = 0.4 if len(rectangles) <= 2000 else 0.0  # beyond, edges would hide the faces
        alpha = 0.55 if proved else 0.8
        ax.add_collection(
            PatchCollection(patches, facecolor=colour, edgecolor=edge, lw=lw, alpha=alpha)
        )
    example = record.get("counterexample")
    names = [dims[j]["name"] for j in shown]
    if example is not None and all(n in example["params"] for n in names):
        point = [example["params"][n] for n in names] + ([0.5] if len(shown) == 1 else [])
        ax.plot(*point[:2], marker="x", color="black", ms=10, mew=2, label="counterexample")
        ax.legend(loc="upper right", fontsize=8)
    label = [
        f"{dims[j]['name']} [{dims[j]['unit']}]" if dims[j]["unit"] else dims[j]["name"]
        for j in shown
    ]
    ax.set_xlim(dims[shown[0]]["low"], dims[shown[0]]["high"])
    ax.set_xlabel(label[0])
    if len(shown) > 1:
        ax.set_ylim(dims[shown[1]]["low"], dims[shown[1]]["high"])
        ax.set_ylabel(label[1])
    else:
        ax.set_ylim(0, 1)
        ax.set_yticks([])
    share = 100 * record["unproved_share"]
    status = "proved" if record["status"] == "proved" else f"not proved: {share:.3g}% unproved"
    caption = (
        f"{status} ({boxes['proved']} boxes proved, green; {boxes['unproved']} unproved, red), "
        f"{record['perception']} perception"
    )
    ax.set_title("\n".join([*_wrapped(title), *_wrapped(caption)]), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _wrapped(text: str, width: int = 70) -> list[str]:
    """`text` in lines of at most about `width` characters (what fits a 6.5 inch title at 9
    points), broken only after a comma so that a value keeps its unit."""
    lines: list[str] = []
    for part in text.split(", "):
        if lines and len(lines[-1]) + 2 + len(part) <= width:
            lines[-1] += ", " + part
        else:
            if lines:
                lines[-1] += ","
            lines.append(part)
    return lines
