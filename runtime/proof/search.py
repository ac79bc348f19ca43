"""`prove`: split X_M^0 (and the episode band positions) into boxes until phi_M is proved on
every box or the budget is spent; then look for a violating rollout inside what is left.

The boxes live in the unit cube of the split dimensions: the continuous parameters of X_M^0 (0
is a parameter's low end) and, under the `episode` perception, the band position of every
cluster of every modelled output; each combination of the categorical parameters' options is a
cube of its own, of equal weight. A box is proved when the lower bound of every spec's robustness
over its interval traces (cegis.runtime.proof.reach) is above 0. An unproved box is split in two
(in 2^k pieces while the queue is shorter than a batch) at the middle of its widest dimension
among those that matter there (the parameters, and the
positions of the clusters that may have given an error in its traces); the first centre whose
rollout violates phi_M is the counterexample, and splitting goes on, so that the unproved share
approaches the share that violates. Boxes are taken breadth first,
so the unproved share falls as fast as the budget allows. The numpy rollouts that look for a
counterexample (at the boxes' centres, then `SAMPLES` points inside the unproved boxes drawn by
volume) are the exact robustness synthesis uses (cegis.runtime.synthesis.closed_loop.exact).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from cegis.runtime.interval import Interval
from cegis.runtime.proof.reach import lower_bounds, reach
from cegis.runtime.synthesis import scenarios as scenario_sets
from cegis.runtime.synthesis.closed_loop import exact
from cegis.runtime.synthesis.problem import Problem
from cegis.runtime.synthesis.result import _number, describe
from cegis.runtime.synthesis.scenarios import Scenarios

#: Boxes per interval rollout (one numpy batch).
BATCH = 1024
#: Points sampled inside the unproved boxes to look for a violating rollout.
SAMPLES = 10_000
#: A box whose widest relevant side is below this (unit cube) is not split further.
MIN_WIDTH = 1e-6


@dataclass(frozen=True)
class Dimension:
    """One split dimension: a continuous parameter of X_M^0, or a band position."""

    kind: str  # "param" or "position"
    name: str  # the parameter, or the output
    cluster: int = -1


@dataclass
class Box:
    low: np.ndarray  # [D] unit cube
    high: np.ndarray  # [D]
    option: tuple[int, ...]  # index of each categorical parameter's option
    weight: float  # share of the whole set
    bounds: np.ndarray  # [K] lower bound per spec (the parent's until evaluated)
    proved: bool = False

    @property
    def bound(self) -> float:
        return float(self.bounds.min()) if self.bounds.size else math.inf


@dataclass
class Proof:
    """The answer: `proved` or not, the lowest lower bound per spec and overall, the unproved
    share of the volume, every final box, and a violating rollout when one was found."""

    proved: bool
    specs: dict[str, float]
    unproved_share: float
    boxes: list[Box]
    dimensions: list[Dimension]
    perception: str
    time_s: float
    counterexample: dict[str, Any] | None

    @property
    def lower_bound(self) -> float:
        return min(self.specs.values()) if self.specs else math.inf

    def to_json(self, problem: Problem) -> dict[str, Any]:
        """proof.json: values in the scenario's declared units; infinities as strings."""
        record: dict[str, Any] = {
            "status": "proved" if self.proved else "not_proved",
            "lower_bound": {
                "overall": _number(self.lower_bound),
                "specs": {k: _number(v) for k, v in self.specs.items()},
            },
            "unproved_share": self.unproved_share,
            "boxes": {
                "proved": sum(b.proved for b in self.boxes),
                "unproved": sum(not b.proved for b in self.boxes),
                "dimensions": [_dimension_json(problem, d) for d in self.dimensions],
                "list": [_box_json(problem, self.dimensions, b) for b in self.boxes],
            },
            "perception": self.perception,
            "time_s": round(self.time_s, 3),
        }
        if self.counterexample is not None:
            record["counterexample"] = self.counterexample
        return record


def dimensions(problem: Problem) -> list[Dimension]:
    """The split dimensions: the continuous parameters of X_M^0, then under `episode` the band
    position of every cluster of every modelled output."""
    dims = [Dimension("param", p.name) for p in problem.continuous]
    if problem.settings.perception == "episode":
        for name, model in problem.models.items():
            dims += [Dimension("position", name, j) for j in range(len(model.clusters))]
    return dims


def prove(problem: Problem, controller: Mapping[str, float], budget: float, seed: int) -> Proof:
    """Prove phi_M for `controller` (SI) over X_M^0 and h_M, splitting for `budget` seconds."""
    began = time.monotonic()
    dims = dimensions(problem)
    k = len(problem.specs)
    combos = list(
        itertools.product(*(range(len(p.distribution.values)) for p in problem.categorical))
    )  # type: ignore[union-attr]
    queue = [
        Box(np.zeros(len(dims)), np.ones(len(dims)), c, 1 / len(combos), np.full(k, -math.inf))
        for c in combos
    ]
    done: list[Box] = []
    p = np.array([controller[c.name] for c in problem.controller])
    rng = np.random.default_rng(seed)
    counterexample = None
    while queue and time.monotonic() - began < budget:
        batch, queue = queue[:BATCH], queue[BATCH:]
        traces, bounds = _bound(problem, controller, dims, batch)
        open_boxes = []
        for j, box in enumerate(batch):
            box.bounds = bounds[j]
            box.proved = bool((bounds[j] > 0).all())
            (done if box.proved else open_boxes).append(box)
        if not open_boxes:
            continue
        centres = _scenarios(problem, dims, open_boxes, rng, centre=True)
        rho = exact(problem, np.broadcast_to(p, (len(open_boxes), len(p))), centres)
        index = {id(b): j for j, b in enumerate(batch)}
        # While the queue is short, cut each box into 2^times pieces: a batch costs about the
        # same for few boxes as for BATCH of them.
        times = max(1, int(math.log2(max(BATCH / (len(queue) + 2 * len(open_boxes)), 1))) + 1)
        for j, box in enumerate(open_boxes):
            if rho[j].min() < 0 and counterexample is None:
                counterexample = _counterexample(problem, p, centres.take([j]), rho[j], seed)
            active = {name: a[index[id(box)]] for name, a in traces.active.items()}
            pieces = [box]
            for _ in range(times):
                halves = [_split(b, dims, active) for b in pieces]
                if not all(halves):
                    break
                pieces = [h for pair in halves for h in pair]
            (queue.extend(pieces) if len(pieces) > 1 else done.append(box))
    done += queue
    unproved = [b for b in done if not b.proved]
    if unproved and counterexample is None:
        counterexample = _sample(problem, dims, p, unproved, rng, seed)
    specs = {s.name: float(min(b.bounds[i] for b in done)) for i, s in enumerate(problem.specs)}
    return Proof(
        proved=not unproved,
        specs=specs,
        unproved_share=float(sum(b.weight for b in unproved)),
        boxes=done,
        dimensions=dims,
        perception=problem.settings.perception,
        time_s=time.monotonic() - began,
        counterexample=counterexample,
    )


def _bound(
    problem: Problem, controller: Mapping[str, float], dims: list[Dimension], boxes: list[Box]
) -> tuple[Any, np.ndarray]:
    """The interval traces of the boxes and their lower bounds [B, K]."""
    low = np.stack([b.low for b in boxes])
    high = np.stack([b.high for b in boxes])
    options = np.array([b.option for b in boxes], dtype=int).reshape(len(boxes), -1)
    params: dict[str, Any] = {}
    support_low, support_high = problem.support()
    for j, param in enumerate(problem.continuous):
        d = dims.index(Dimension("param", param.name))
        unit = Interval(low[:, d], high[:, d])
        span = support_high[j] - support_low[j]
        params[param.name] = unit * span + support_low[j]
    for j, param in enumerate(problem.categorical):
        table = np.asarray(param.distribution.values, dtype=float)  # type: ignore[union-attr]
        params[param.name] = Interval(table[options[:, j]])
    position = {}
    for name in problem.models:
        columns = [d for d, dim in enumerate(dims) if dim.kind == "position" and dim.name == name]
        if columns:
            position[name] = Interval(low[:, columns], high[:, columns])
    traces = reach(problem, controller, params, position)
    return traces, lower_bounds(problem, traces)


def _split(box: Box, dims: list[Dimension], active: Mapping[str, np.ndarray]) -> list[Box]:
    """The box's two halves across its widest side among the parameters and the positions of
    the clusters that may have given an error; none when that side is below MIN_WIDTH."""
    width = box.high - box.low
    relevant = np.array(
        [d.kind == "param" or bool(active[d.name][d.cluster]) for d in dims], dtype=bool
    )
    if not relevant.any():
        return []
    widths = np.where(relevant, width, -1.0)
    d = int(np.argmax(widths))
    if widths[d] < MIN_WIDTH:
        return []
    middle = (box.low[d] + box.high[d]) / 2
    left_high, right_low = box.high.copy(), box.low.copy()
    left_high[d] = right_low[d] = middle
    half = box.weight / 2
    return [
        Box(box.low.copy(), left_high, box.option, half, box.bounds.copy()),
        Box(right_low, box.high.copy(), box.option, half, box.bounds.copy()),
    ]


def _scenarios(
    problem: Problem,
    dims: list[Dimension],
    boxes: list[Box],
    rng: np.random.Generator,
    centre: bool,
) -> Scenarios:
    """One adversary scenario per box: at its centre, or uniform inside it; the perception's
    other choices (priorities, misses, per-step positions under `step`) random, as synthesis
    draws them."""
    out = scenario_sets.random(
        problem, len(boxes), rng, "proof: centre" if centre else "proof: sample"
    )
    low = np.stack([b.low for b in boxes])
    high = np.stack([b.high for b in boxes])
    u = np.full(low.shape, 0.5) if centre else rng.uniform(size=low.shape)
    point = low + u * (high - low)
    for j, param in enumerate(problem.continuous):
        out.start[:, j] = point[:, dims.index(Dimension("param", param.name))]
    if problem.categorical:
        out.options = np.array([b.option for b in boxes], dtype=int)
    for d, dim in enumerate(dims):
        if dim.kind == "position":
            out.position[dim.name][:, :, dim.cluster] = point[:, d, None]
    return out


def _sample(
    problem: Problem,
    dims: list[Dimension],
    p: np.ndarray,
    boxes: list[Box],
    rng: np.random.Generator,
    seed: int,
) -> dict[str, Any] | None:
    """The worst of SAMPLES rollouts inside the boxes (drawn by volume), if it violates phi_M."""
    weights = np.array([b.weight for b in boxes])
    chosen = rng.choice(len(boxes), size=SAMPLES, p=weights / weights.sum())
    worst, worst_rho, worst_set = math.inf, None, None
    for start in range(0, SAMPLES, 2000):
        picked = [boxes[i] for i in chosen[start : start + 2000]]
        batch = _scenarios(problem, dims, picked, rng, centre=False)
        rho = exact(problem, np.broadcast_to(p, (len(picked), len(p))), batch)
        j = int(np.argmin(rho.min(-1)))
        if rho[j].min() < worst:
            worst, worst_rho, worst_set = float(rho[j].min()), rho[j], batch.take([j])
    if worst >= 0 or worst_set is None:
        return None
    return _counterexample(problem, p, worst_set, worst_rho, seed)


def _counterexample(
    problem: Problem, p: np.ndarray, scenario: Scenarios, rho: np.ndarray, seed: int
) -> dict[str, Any]:
    """A violating rollout: its scenario (as synthesis.json's worst_case), its robustness, and
    the seed of the sampling that found it."""
    spec = problem.specs[int(np.argmin(rho))].name
    record = describe(problem, p, scenario, spec).to_json(problem.scenario)
    record["robustness"] = {s.name: _number(r) for s, r in zip(problem.specs, rho, strict=True)}
    record["seed"] = seed
    return record


def _dimension_json(problem: Problem, dim: Dimension) -> dict[str, Any]:
    if dim.kind == "position":
        return {"name": f"{dim.name} position {dim.cluster}", "unit": "", "low": 0.0, "high": 1.0}
    param = problem.scenario.params[dim.name]
    return {
        "name": dim.name,
        "unit": param.unit,
        "low": param.to_unit(param.distribution.low),  # type: ignore[union-attr]
        "high": param.to_unit(param.distribution.high),  # type: ignore[union-attr]
    }


def _box_json(problem: Problem, dims: list[Dimension], box: Box) -> dict[str, Any]:
    """A box in declared units (positions in [0, 1]), its option values and lower bound."""
    low, high = [], []
    for d, dim in enumerate(dims):
        if dim.kind == "position":
            low.append(float(box.low[d]))
            high.append(float(box.high[d]))
            continue
        param = problem.scenario.params[dim.name]
        a, b = param.distribution.low, param.distribution.high  # type: ignore[union-attr]
        low.append(param.to_unit(a + box.low[d] * (b - a)))
        high.append(param.to_unit(a + box.high[d] * (b - a)))
    return {
        "low": low,
        "high": high,
        "option": {
            p.name: p.distribution.values[i]  # type: ignore[union-attr]
            for p, i in zip(problem.categorical, box.option, strict=True)
        },
        "proved": box.proved,
        "lower_bound": _number(box.bound),
    }
