"""Benchmark of controller synthesis on the surrogate against brute force.

    python bench/synth.py [--problems lane,braking] [--models exact,5] [--perception episode]
                          [--grid 21] [--chunk 8] [--skip-grid]

For each scenario and error model (exact perception, E = 0, the hand-made 5-cluster models
in bench/models/, written after measuring the two detectors (docs/synthesis.md, Figures), or
the path of a model.json, for example one a `cegis check` run learned):
- the grid: every point of a grid of N points per parameter over the controller box, judged by
  the attack (`Attack` with structured-scenario seed 1, random-scenario seed 5), `chunk` points
  at a time;
- synthesis with `select robust` (so that its robustness compares with the grid's best), then
  its p judged by that same attack;
- synthesis with the scenario's own settings (`select nearest` by default) from the template's
  initial controller.
Times are wall seconds on this machine (torch on one thread, as synthesize runs it). Goals
(issue 12): E = 0 under 20 s, 5 clusters under 60 s, and the robust synthesis reaching at least
the grid's robustness in at most a fifth of the grid's time.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parent.parent
GOALS = {"exact": 20.0, "5": 60.0}
LEARNED_GOAL = 60.0


def _problem(name: str, model_name: str, perception: str):
    from cegis.lang import load
    from cegis.runtime.surrogate.error_model import load as load_model

    scenario = load(ROOT / "scenarios" / f"{name}.scn")
    scenario = dataclasses.replace(
        scenario, synthesize=dataclasses.replace(scenario.synthesize, perception=perception)
    )
    model = None
    if model_name.endswith(".json"):
        model = load_model(Path(model_name))
    elif model_name != "exact":
        model = load_model(ROOT / "bench" / "models" / f"{name}_{model_name}.json")
    return scenario, model


def _shown(scenario, p) -> str:
    return ", ".join(
        f"{c.name}={c.show(v)}" for c, v in zip(scenario.controller.params, p, strict=True)
    )


def run(name: str, model_name: str, args: argparse.Namespace) -> dict:
    from cegis.runtime.synthesis.attack import Attack
    from cegis.runtime.synthesis.grid import grid
    from cegis.runtime.synthesis.problem import compile_problem
    from cegis.runtime.synthesis.search import synthesize

    scenario, model = _problem(name, model_name, args.perception)
    robust = dataclasses.replace(scenario.synthesize, select="robust")
    problem = compile_problem(scenario, model, robust)
    attack = Attack(problem, np.random.default_rng(1))
    row: dict = {"problem": name, "model": model_name}
    torch.set_num_threads(1)
    if not args.skip_grid:
        started = time.perf_counter()
        table = grid(problem, attack, seed=5, n=args.grid, chunk=args.chunk)
        row["grid_time"] = time.perf_counter() - started
        row["grid_feasible"] = int(table.feasible.sum())
        row["grid_points"] = len(table.points)
        row["grid_shape"] = " x ".join([str(args.grid)] * len(problem.controller))
        row["grid_best"] = float(table.worst[table.best])
        row["grid_p"] = _shown(scenario, table.points[table.best])
    started = time.perf_counter()
    result = synthesize(scenario, model, {}, robust)
    row["synth_time"] = time.perf_counter() - started
    p = np.array([result.controller[c.name] for c in problem.controller])
    row["synth_p"] = _shown(scenario, p)
    row["synth_status"] = result.status
    row["synth_own"] = result.robustness
    row["synth_judged"] = float(attack(p[None], np.random.default_rng(5)).overall[0])
    started = time.perf_counter()
    default = synthesize(scenario, model, {})
    row["default_time"] = time.perf_counter() - started
    row["default_p"] = _shown(scenario, [default.controller[c.name] for c in problem.controller])
    row["default_status"] = default.status
    row["default_robustness"] = default.robustness
    row["default_rule"] = scenario.synthesize.select
    return row


def report(row: dict, args: argparse.Namespace) -> None:
    goal = GOALS.get(row["model"], LEARNED_GOAL)
    print(f"\n{row['problem']}, model {row['model']} (perception {args.perception})")
    if "grid_time" in row:
        print(
            f"  grid {row['grid_shape']}: {row['grid_time']:.1f} s, "
            f"{row['grid_feasible']}/{row['grid_points']} feasible, "
            f"best {row['grid_p']} worst-case robustness {row['grid_best']:.5g}"
        )
    print(
        f"  synth (select robust): {row['synth_time']:.1f} s, {row['synth_status']}, "
        f"{row['synth_p']}, robustness {row['synth_own']:.5g} (its own worst case), "
        f"{row['synth_judged']:.5g} (the grid's attack)"
    )
    verdicts = [f"time {'ok' if row['synth_time'] <= goal else 'MISSED'} (goal {goal:g} s)"]
    if "grid_time" in row:
        ratio = row["grid_time"] / row["synth_time"]
        reached = row["synth_judged"] >= row["grid_best"] - 1e-9
        verdicts.append(f"{ratio:.1f}x faster than the grid (goal 5x)")
        verdicts.append(f"robustness {'>=' if reached else '<'} the grid's")
    print("  " + "; ".join(verdicts))
    print(
        f"  synth (select {row['default_rule']}, from the initial controller): "
        f"{row['default_time']:.1f} s, {row['default_status']}, {row['default_p']}, "
        f"robustness {row['default_robustness']:.5g}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", default="lane,braking")
    parser.add_argument("--models", default="exact,5")
    parser.add_argument("--perception", choices=("episode", "step"), default="episode")
    parser.add_argument("--grid", type=int, default=21)
    parser.add_argument("--chunk", type=int, default=8, help="grid points per attack call")
    parser.add_argument("--skip-grid", action="store_true")
    args = parser.parse_args()
    for name in args.problems.split(","):
        for model_name in args.models.split(","):
            report(run(name, model_name, args), args)


if __name__ == "__main__":
    main()
