"""PNG figures of a learned error model (matplotlib, no display needed).

For each output with an `E(...)` term:
- `<output>_clusters.png`, the paper's Fig. 6: the data (x, e) coloured by cluster, the points
  where nothing was detected drawn in a row marked "inf" above the finite errors;
- `<output>_model.png`, the paper's Fig. 7: the learned relation. For one E input the bands
  [low_j(x), up_j(x)] over their domains, e = 0 where no cluster holds x and the miss regions
  shaded as "inf possible"; for two or more a heat map over the first two inputs of the spread
  of E(x) (highest up minus lowest low of the bands holding x, 0 where E = {0}) and of the
  largest |e| possible, with the cluster boxes outlined and the miss boxes hatched.

A point is coloured by the narrowest band that holds it (the learner's own labels are not in the
model file); points held by none (E = {0} with e = 0) are grey.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cegis.runtime.learning.coverage import check_matches
from cegis.runtime.learning.data import PointSet, point_sets
from cegis.runtime.scenario import Scenario
from cegis.runtime.surrogate.error_model import TOLERANCE, Domain, ErrorModel, OutputModel, Polytope
from cegis.runtime.trace import Trace

_GRID = 160
#: Legend entries per column of the 1-input band plot (more clusters: more columns, wider figure).
_LEGEND_ROWS = 22


def plot_model(
    model: ErrorModel,
    scenario: Scenario,
    out_dir: str | Path,
    traces: Sequence[Trace] | None = None,
    region: str | None = None,
) -> list[Path]:
    """Write the figures of every modelled output into `out_dir` (made if needed) and return
    their paths; without `traces` only the learned relation is drawn. `region` defaults to the
    one the model was learned on."""
    check_matches(model, scenario)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    region = region or model.provenance.get("learner", {}).get("region", "safe")
    units = dict(model.provenance.get("units", {}))
    data = point_sets(scenario, traces, region) if traces else {}
    written = []
    for name, output in model.outputs.items():
        points = data.get(name)
        if points is not None and len(points):
            written.append(_clusters_figure(output, points, units, out / f"{name}_clusters.png"))
        written.append(_model_figure(output, points, units, out / f"{name}_model.png"))
    return written


def assign(output: OutputModel, X: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Each point's cluster (the narrowest band holding it), J + m for the first miss region m
    holding an inf point, -1 for a point no region holds."""
    J = len(output.clusters)
    labels = np.full(len(e), -1)
    if len(e) == 0:
        return labels
    b = output.bands(X)
    finite = np.isfinite(e)
    slack = TOLERANCE * (1 + np.abs(np.where(finite, e, 0)))[:, None]
    holds = b.active & (e[:, None] >= b.low - slack) & (e[:, None] <= b.up + slack)
    if J:
        width = np.where(holds, b.up - b.low, np.inf)
        labels = np.where(holds.any(-1) & finite, np.argmin(width, axis=-1), -1)
    if b.miss.shape[-1]:
        missing = ~finite & b.miss.any(-1)
        labels = np.where(missing, J + np.argmax(b.miss, axis=-1), labels)
    return labels


def _colour(label: int) -> tuple[float, float, float, float]:
    from matplotlib import colormaps

    if label < 0:
        return (0.6, 0.6, 0.6, 1.0)
    return colormaps["tab10"](label % 10)


def _axis_label(name: str, units: dict[str, str]) -> str:
    unit = units.get(name, "")
    return f"{name} ({unit})" if unit else name


def _inf_row(e: np.ndarray) -> tuple[float, float]:
    """Where to draw inf above the finite errors, and the span of the finite ones."""
    finite = e[np.isfinite(e)]
    low, high = (float(finite.min()), float(finite.max())) if len(finite) else (-1.0, 1.0)
    span = max(high - low, 1e-6)
    return high + 0.12 * span, span


def _clusters_figure(
    output: OutputModel, points: PointSet, units: dict[str, str], path: Path
) -> Path:
    from matplotlib.figure import Figure

    labels = assign(output, points.X, points.e)
    colours = np.array([_colour(int(j)) for j in labels])
    k = len(output.inputs)
    error_name = f"error of {output.output} ({units.get(output.output, '')})".replace(" ()", "")
    finite = np.isfinite(points.e)
    row, _ = _inf_row(points.e)
    shown_e = np.where(finite, points.e, row)
    panels = [(i, None) for i in range(k)] + ([(0, 1)] if k >= 2 else [])
    fig = Figure(figsize=(max(8.5, 5.2 * len(panels)), 4.8), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (i, j) in zip(axes, panels, strict=True):
        if j is None:
            ax.scatter(points.X[finite, i], shown_e[finite], c=colours[finite], s=7, lw=0)
            ax.scatter(points.X[~finite, i], shown_e[~finite], c=colours[~finite], marker="x", s=14)
            ax.set_xlabel(_axis_label(output.inputs[i], units))
            ax.set_ylabel(error_name)
            if (~finite).any():
                ax.axhline(row, color="0.8", lw=0.6, zorder=0)
                ax.text(1.0, row, " inf", transform=ax.get_yaxis_transform(), va="center")
        else:
            ax.scatter(points.X[:, i], points.X[:, j], c=colours, s=7, lw=0)
            ax.set_xlabel(_axis_label(output.inputs[i], units))
            ax.set_ylabel(_axis_label(output.inputs[j], units))
            ax.set_title("states, coloured by cluster", fontsize=9)
    fig.suptitle(
        f"{output.output}: {len(points)} points, {len(output.clusters)} clusters and "
        f"{len(output.miss_regions)} miss regions\n(each point coloured by the narrowest band "
        "holding it; grey: no band; x: no detection)",
        fontsize=9,
    )
    fig.savefig(path, dpi=110)
    return path


def _model_figure(
    output: OutputModel, points: PointSet | None, units: dict[str, str], path: Path
) -> Path:
    if len(output.inputs) == 1:
        return _bands_1d(output, points, units, path)
    return _heat_maps(output, points, units, path)


def _extent(output: OutputModel, points: PointSet | None) -> tuple[np.ndarray, np.ndarray]:
    """The range of the inputs to draw: every box and every point, padded by 5%."""
    lows = [np.asarray(r.domain.low) for r in (*output.clusters, *output.miss_regions)]
    highs = [np.asarray(r.domain.high) for r in (*output.clusters, *output.miss_regions)]
    if points is not None and len(points):
        lows.append(points.X.min(axis=0))
        highs.append(points.X.max(axis=0))
    if not lows:
        k = len(output.inputs)
        return -np.ones(k), np.ones(k)
    low, high = np.min(lows, axis=0), np.max(highs, axis=0)
    pad = np.maximum(0.05 * (high - low), 1e-3)
    return low - pad, high + pad


def _bands_1d(
    output: OutputModel, points: PointSet | None, units: dict[str, str], path: Path
) -> Path:
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    low_x, high_x = _extent(output, points)
    grid = np.linspace(low_x[0], high_x[0], _GRID * 4)[:, None]
    bands = output.bands(grid)
    entries = len(output.clusters) + 1 + bool(output.miss_regions)
    columns = math.ceil(entries / _LEGEND_ROWS)
    fig = Figure(figsize=(10 + 1.6 * (columns - 1), 4.8), layout="constrained")
    ax = fig.subplots()
    handles = []
    for j, cluster in enumerate(output.clusters):
        x = np.linspace(cluster.domain.low[0], cluster.domain.high[0], 200)[:, None]
        colour = _colour(j)
        ax.fill_between(x[:, 0], cluster.low(x), cluster.up(x), color=colour, alpha=0.35, lw=0)
        ax.plot(x[:, 0], cluster.low(x), color=colour, lw=1)
        ax.plot(x[:, 0], cluster.up(x), color=colour, lw=1)
        handles.append(Patch(color=colour, alpha=0.5, label=f"cluster {j + 1} ({cluster.points})"))
    exact = np.where(bands.exact, 0.0, np.nan)
    (zero,) = ax.plot(grid[:, 0], exact, color="k", lw=2, label="E = {0} (no cluster)")
    handles.append(zero)
    if points is not None and len(points):
        finite = np.isfinite(points.e)
        ax.scatter(points.X[finite, 0], points.e[finite], s=3, color="0.3", alpha=0.4, lw=0)
    values = [0.0]
    for c in output.clusters:
        ends = np.array([c.domain.low, c.domain.high])
        values += [*c.low(ends), *c.up(ends)]
    if points is not None:
        values += list(points.e[np.isfinite(points.e)])
    top, bottom = max(values), min(values)
    row = top + 0.12 * max(top - bottom, 1e-6)
    for m, region in enumerate(output.miss_regions):
        ax.axvspan(region.domain.low[0], region.domain.high[0], ymin=0.9, color="k", alpha=0.25)
        ax.text(
            region.domain.low[0], row, f" inf possible ({region.points})", va="bottom", fontsize=8
        )
        if m == 0:
            handles.append(Patch(color="k", alpha=0.25, label="inf possible (no detection)"))
    ax.set_ylim(bottom - 0.05 * (row - bottom), row + 0.15 * (row - bottom))
    ax.set_xlim(low_x[0], high_x[0])
    ax.set_xlabel(_axis_label(output.inputs[0], units))
    ax.set_ylabel(f"E: {output.output} - nominal ({units.get(output.output, '')})")
    ax.legend(
        handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), ncols=columns
    )
    ax.set_title(
        f"learned perception error model of {output.output} (bands over their domains)", fontsize=9
    )
    fig.savefig(path, dpi=110)
    return path


def _outline(domain: Domain) -> np.ndarray:
    """The domain's outline in its first two inputs, counter-clockwise: a box's rectangle, or
    the convex hull of a polytope's corners projected there."""
    if not isinstance(domain, Polytope):
        (x0, y0), (x1, y1) = domain.low[:2], domain.high[:2]
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    from scipy.spatial import ConvexHull, QhullError

    corners = domain.vertices()[:, :2]
    try:
        return corners[ConvexHull(corners).vertices]
    except (QhullError, ValueError):  # flat: its extreme corners along the first input
        return corners[[np.argmin(corners[:, 0]), np.argmax(corners[:, 0])]]


def _number_domains(ax: Any, outlines: list[np.ndarray]) -> int:
    """Each domain's number (from 1, as `cegis model show`) at its centre, the largest domains
    first, leaving out a number that would cover one already placed (40 leaves crowd the
    staircase's risers); returns how many are shown."""
    from matplotlib.patheffects import withStroke

    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    room = np.array([0.035 * abs(x1 - x0), 0.05 * abs(y1 - y0)])  # a 7-point label, 2 digits
    areas = [np.ptp(o[:, 0]) * np.ptp(o[:, 1]) for o in outlines]
    placed: list[np.ndarray] = []
    for j in sorted(range(len(outlines)), key=lambda j: -areas[j]):
        centre = outlines[j].mean(0)
        if any((np.abs(centre - other) < room).all() for other in placed):
            continue
        placed.append(centre)
        ax.text(
            *centre, str(j + 1), color=_colour(j), fontsize=7, ha="center", va="center",
            path_effects=[withStroke(linewidth=2.5, foreground="w")],
        )  # fmt: skip
    return len(placed)


def _heat_maps(
    output: OutputModel, points: PointSet | None, units: dict[str, str], path: Path
) -> Path:
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon, Rectangle

    low_x, high_x = _extent(output, points)
    k = len(output.inputs)
    a = np.linspace(low_x[0], high_x[0], _GRID)
    b = np.linspace(low_x[1], high_x[1], _GRID)
    A, B = np.meshgrid(a, b)
    rest = (low_x[2:] + high_x[2:]) / 2 if k > 2 else np.zeros(0)
    X = np.column_stack([A.ravel(), B.ravel(), np.tile(rest, (A.size, 1))])
    bands = output.bands(X)
    lows = np.where(bands.active, bands.low, np.inf).min(-1) if bands.active.shape[-1] else None
    ups = np.where(bands.active, bands.up, -np.inf).max(-1) if bands.active.shape[-1] else None
    if lows is None:
        spread = largest = np.zeros(A.size)
    else:
        anywhere = bands.active.any(-1)
        spread = np.where(anywhere, ups - lows, 0.0)
        largest = np.where(anywhere, np.maximum(np.abs(lows), np.abs(ups)), 0.0)
    fig = Figure(figsize=(11, 4.6), layout="constrained")
    axes = fig.subplots(1, 2)
    unit = units.get(output.output, "")
    for ax, values, title in (
        (axes[0], spread, f"spread of E (highest up - lowest low) {unit}"),
        (axes[1], largest, f"largest |error| possible {unit}"),
    ):
        image = ax.pcolormesh(A, B, values.reshape(A.shape), cmap="viridis", shading="auto")
        fig.colorbar(image, ax=ax)
        outlines = [_outline(cluster.domain) for cluster in output.clusters]
        for j, outline in enumerate(outlines):
            ax.add_patch(Polygon(outline, closed=True, fill=False, ec=_colour(j), lw=1.4))
        numbered = _number_domains(ax, outlines)
        for region in output.miss_regions:
            (x0, y0), (x1, y1) = region.domain.low[:2], region.domain.high[:2]
            ax.add_patch(
                Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="w", hatch="//", lw=0.8)
            )
        if points is not None and len(points):
            ax.scatter(points.X[:, 0], points.X[:, 1], s=2, color="w", alpha=0.5, lw=0)
        ax.set_xlabel(_axis_label(output.inputs[0], units))
        ax.set_ylabel(_axis_label(output.inputs[1], units))
        ax.set_title(title, fontsize=9)
    others = ", ".join(f"{n} = {v:.3g}" for n, v in zip(output.inputs[2:], rest, strict=True))
    shown = "numbered" if numbered == len(outlines) else f"{numbered} numbered, as room allows"
    fig.suptitle(
        f"learned perception error model of {output.output}: 0 where E = {{0}}; outlines: "
        f"cluster domains ({shown}), hatched: inf possible; dots: data"
        + (f"; {others}" if others else ""),
        fontsize=9,
    )
    fig.savefig(path, dpi=110)
    return path
