"""Falsification benchmark: cegis's samplers vs VerifAI 2.2.0 and PSY-TaLiRo 3.2.0.

Every sampler searches the same black boxes (evaluated here, in this process, by the same code)
for a first counterexample; per problem and sampler it reports the falsification rate over the
seeds and the mean number of simulations to the first counterexample (over the seeds that found
one). The peers run in their own virtual environments (bash bench/peers/setup.sh) as
subprocesses that speak JSON lines (bench/peers/protocol.py); a peer whose environment is
missing is left out with a note.

    python bench/falsify.py --problems all --jobs 2  # everything, on 2 cores (~15 min)
    python bench/falsify.py                          # CC1-CC5, branin, hartmann6 (~16 min)
    python bench/falsify.py --problems lane,braking  # the closed loops (~12 min)
    python bench/falsify.py --seeds 3 --problems CC1,branin --budget 100
    python bench/falsify.py --first-seed 10                  # other seeds, same problems
    python bench/falsify.py --rates --problems lane,braking   # the controller criterion

Without --jobs the bench uses one core. Every sampler runs 10 seeds; VerifAI's bo, at seconds
a proposal, gets a budget of 30.

Our campaigns run in batches (--batch, default 4) and stop after the batch holding the first
counterexample; "simulations to the first counterexample" is its index + 1, as for the peers,
which propose one sample at a time (a batch can only delay an adaptive sampler's first find).

Chasing cars (CC1-CC5) follow the competition's Simulink model and its "instance 2" inputs (see
runtime/falsify/chasing_cars.py); uniform random inputs violate CC1 about 1% of the time, CC2
1.5%, CC3 3%, CC4 never (1500 samples) and CC5 1%, bang-bang ones (a random corner of the input
box, 300 of them: what the corners sampler tries) CC1 26%, CC2 11%, CC3 64%, CC4 never, CC5
0.3%. VerifAI's halton sampler is the plain Halton sequence (not scrambled): the same points for
every seed; its first point puts every brake input at 1/p for the primes p = 73..173, which
falsifies CC1 at once (and its first point also falsifies braking).

Closed-loop problems (lane, braking) run the scenarios at a 64x48 camera, with a smaller
budget: pass them with --problems lane,braking. Their controllers were chosen by a
criterion fixed before any sampler was compared on them: the first of CANDIDATES whose
violation rate (any spec) over 60 uniform random scenario samples (seed 1000) lies in [5%, 20%].
Measured with `--rates` (lead's simulator as of the sim_ready flag): lane keeping with
p1 = -2, p2 = -1 violates 4/60 (7%, 95% CI 2-16%); emergency braking with the paper's
p1 = 16.5 m, p2 = 7.6 m/s violates 12/60 (20%, 95% CI 11-32%), both the first candidates.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from cegis.runtime.falsify.analysis import violation_rate
from cegis.runtime.falsify.campaign import Campaign, CampaignConfig
from cegis.runtime.falsify.executors import InlineEngine
from cegis.runtime.falsify.problems import ChasingCarsProblem, ScenarioProblem, SyntheticProblem
from cegis.runtime.falsify.store import Store

HERE = Path(__file__).parent
VENVS = HERE / ".venvs"
OURS = ["random", "halton", "sobol", "corners", "cross-entropy", "annealing", "bayesian"]
PEERS = {
    "verifai": ["random", "halton", "ce", "mab", "bo"],
    "staliro": ["UniformRandom", "DualAnnealing"],
}
DEFAULT_PROBLEMS = "CC1,CC2,CC3,CC4,CC5,branin,hartmann6"
ALL_PROBLEMS = DEFAULT_PROBLEMS + ",lane,braking"
# With --jobs, problems start longest first (seconds on one core, measured: 442, 374, 363, 332,
# 154, 107, 63, 39, 34), so that the processes finish together.
LONGEST_FIRST = ["lane", "CC2", "CC4", "braking", "CC5", "CC1", "hartmann6", "branin", "CC3"]
# Closed loops at a 64x48 camera: the scenario's controller with these parameters (SI). A
# falsification benchmark needs a controller that is safe on most of the space, so each loop's
# controller is the first of its CANDIDATES (listed before any sampler was compared) whose
# violation rate over RATE_SAMPLES uniform random scenario samples (seed RATE_SEED) lies in
# RATE_WINDOW; `--rates` measures them (figures in the module docstring).
CANDIDATES = {
    "lane": [{"p1": -2.0, "p2": -1.0}, {"p1": -1.5, "p2": -1.0}, {"p1": -3.0, "p2": -1.5}],
    # The paper's braking controller first (it fails only for orange broken cars).
    "braking": [{"p1": 16.5, "p2": 7.6}, {"p1": 20.0, "p2": 7.6}, {"p1": 12.0, "p2": 7.6}],
}
RATE_SAMPLES, RATE_SEED, RATE_WINDOW = 60, 1000, (0.05, 0.20)
CLOSED_LOOPS = {"lane": CANDIDATES["lane"][0], "braking": CANDIDATES["braking"][0]}
# An episode costs about a second: the closed loops run a smaller budget and leave out VerifAI's bo
# (seconds per proposal on top).
LOOP_LEFT_OUT = {("verifai", "bo"), ("cegis", "sobol")}


def make_problem(name: str, controller: dict[str, float] | None = None):
    if name.startswith("CC"):
        return ChasingCarsProblem(name)
    if name in ("branin", "hartmann6"):
        return SyntheticProblem(name)
    if name in CLOSED_LOOPS:
        from cegis.lang import load

        scenario = load(HERE.parent / "scenarios" / f"{name}.scn")
        chosen = CLOSED_LOOPS[name] if controller is None else controller
        return ScenarioProblem(scenario, {**scenario.controller.initial(), **chosen}, (64, 48))
    raise SystemExit(f"unknown problem {name!r}")


def measure_rates(names: list[str]) -> int:
    """The violation rate of every candidate controller of the closed loops `names` (the
    selection criterion of CANDIDATES), with a 95% Clopper-Pearson interval."""
    low, high = RATE_WINDOW
    for name in names:
        chosen = None
        for controller in CANDIDATES[name]:
            t0 = time.perf_counter()
            config = CampaignConfig(
                sampler="random", budget=RATE_SAMPLES, seed=RATE_SEED, batch=4, timeout=None
            )
            with (
                tempfile.TemporaryDirectory() as folder,
                Store(Path(folder) / "s.sqlite") as store,
                InlineEngine() as engine,
            ):
                result = Campaign(make_problem(name, controller), config, store).run(engine)
            rate = violation_rate(result.samples)
            ok = low <= rate.rate <= high
            if ok and chosen is None:
                chosen = controller
            print(
                f"{name:8s} {json.dumps(controller):30s} violated {rate.violations}/{rate.trials} "
                f"({rate.rate:.0%}, 95% CI {rate.low:.0%}-{rate.high:.0%})"
                f"{'  in the window' if ok else ''}  ({time.perf_counter() - t0:.0f} s)",
                flush=True,
            )
        print(f"{name}: first candidate in [{low:.0%}, {high:.0%}]: {json.dumps(chosen)}")
    return 0


def bounds_of(problem) -> list[list[float]]:
    return [[p.distribution.low, p.distribution.high] for p in problem.space.params]


def run_ours(problem, sampler: str, seed: int, budget: int, batch: int) -> int | None:
    """Simulations to the first counterexample, or None within the budget."""
    config = CampaignConfig(sampler=sampler, budget=budget, seed=seed, batch=batch, timeout=None)
    with (
        tempfile.TemporaryDirectory() as folder,
        Store(Path(folder) / "s.sqlite") as store,
        InlineEngine() as engine,
    ):
        result = Campaign(problem, config, store).run(engine, stop_when_found=True)
    return result.first_counterexample


class Peer:
    """A peer runner subprocess in its own virtual environment."""

    def __init__(self, name: str) -> None:
        python = VENVS / name / "bin" / "python"
        self.process = subprocess.Popen(
            [str(python), str(HERE / "peers" / f"{name}_runner.py")],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            bufsize=1,
            env={**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"},
        )

    def run(self, objective: Callable[[list[float]], float], job: dict) -> int | None:
        assert self.process.stdin and self.process.stdout
        self.process.stdin.write(json.dumps(job) + "\n")
        used, first = 0, None
        while True:
            line = self.process.stdout.readline()
            if not line:
                raise RuntimeError("the peer runner exited")
            message = json.loads(line)
            if message.get("done"):
                return first
            used += 1
            rho = objective(message["x"])
            if rho < 0 and first is None:
                first = used
            self.process.stdin.write(json.dumps({"rho": rho}) + "\n")

    def close(self) -> None:
        if self.process.stdin:
            self.process.stdin.close()
        self.process.wait(timeout=30)


def objective_of(problem) -> Callable[[list[float]], float]:
    names = problem.space.names

    def objective(x: list[float]) -> float:
        robustness, _ = problem.evaluate(dict(zip(names, x, strict=True)))
        return min(robustness.values())

    return objective


def summarize(firsts: list[int | None]) -> tuple[float, float]:
    found = [f for f in firsts if f is not None]
    rate = len(found) / len(firsts)
    return rate, (sum(found) / len(found) if found else math.nan)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", default=DEFAULT_PROBLEMS, help='names, or "all"')
    parser.add_argument("--jobs", type=int, default=1, help="problems run in this many processes")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--first-seed", type=int, default=0, help="seeds run from this one on")
    parser.add_argument("--budget", type=int, default=200)
    parser.add_argument(
        "--bo-budget", type=int, default=30, help="VerifAI bo costs seconds a sample"
    )
    parser.add_argument("--bo-seeds", type=int, help="seeds for VerifAI bo (as --seeds)")
    parser.add_argument("--batch", type=int, default=4, help="our campaigns' batch size")
    parser.add_argument("--loop-seeds", type=int, default=10, help="seeds for lane and braking")
    parser.add_argument("--loop-budget", type=int, default=40, help="budget for lane, braking")
    parser.add_argument("--tools", default="cegis,verifai,staliro", help="which tools to run")
    parser.add_argument("--json", type=Path, help="also write the raw results here")
    parser.add_argument(
        "--rates", action="store_true", help="measure the closed loops' candidate controllers"
    )
    args = parser.parse_args(argv)
    if args.rates:
        return measure_rates([p for p in args.problems.split(",") if p in CANDIDATES])

    problems = (ALL_PROBLEMS if args.problems == "all" else args.problems).split(",")
    if args.jobs > 1:
        return run_jobs(problems, args)
    tools = args.tools.split(",")
    peers = {}
    for name in (p for p in PEERS if p in tools):
        if (VENVS / name / "bin" / "python").exists():
            peers[name] = Peer(name)
        else:
            print(f"note: {name} left out (run bash bench/peers/setup.sh)", file=sys.stderr)
    rows = []
    started = time.perf_counter()
    try:
        for problem_name in problems:
            problem = make_problem(problem_name)
            objective = objective_of(problem)
            entries = [("cegis", s) for s in OURS] if "cegis" in tools else []
            entries += [(peer, s) for peer in peers for s in PEERS[peer]]
            loop = problem_name in CLOSED_LOOPS
            if loop:
                entries = [e for e in entries if e not in LOOP_LEFT_OUT]
            for tool, sampler in entries:
                slow = (tool, sampler) == ("verifai", "bo")
                budget = args.loop_budget if loop else args.bo_budget if slow else args.budget
                bo_seeds = args.seeds if args.bo_seeds is None else args.bo_seeds
                seeds = args.loop_seeds if loop else bo_seeds if slow else args.seeds
                t0 = time.perf_counter()
                firsts = []
                for seed in range(args.first_seed, args.first_seed + seeds):
                    if tool == "cegis":
                        firsts.append(run_ours(problem, sampler, seed, budget, args.batch))
                    else:
                        job = {
                            "sampler": sampler,
                            "bounds": bounds_of(problem),
                            "budget": budget,
                            "seed": seed,
                        }
                        firsts.append(peers[tool].run(objective, job))
                rate, mean = summarize(firsts)
                row = {
                    "problem": problem_name,
                    "tool": tool,
                    "sampler": sampler,
                    "budget": budget,
                    "seeds": seeds,
                    "rate": rate,
                    "mean_sims": mean,
                    "firsts": firsts,
                    "seconds": round(time.perf_counter() - t0, 1),
                }
                rows.append(row)
                print(
                    f"{problem_name:10s} {tool:8s} {sampler:14s} budget {budget:4d}  "
                    f"falsified {rate * seeds:4.0f}/{seeds}  "
                    f"mean sims to first {mean:7.1f}  ({row['seconds']} s)",
                    flush=True,
                )
    finally:
        for peer in peers.values():
            peer.close()
    print(f"total {time.perf_counter() - started:.0f} s")
    print_table(rows)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


def run_jobs(problems: list[str], args: argparse.Namespace) -> int:
    """Each problem in a process of its own, `args.jobs` at a time (longest first); their rows
    are printed as each finishes, then the one table over all."""
    order = sorted(problems, key=lambda p: LONGEST_FIRST.index(p) if p in LONGEST_FIRST else 99)
    own = {"problems", "jobs", "json", "rates"}  # set per process here, or not for a process
    passed = []
    for name, value in vars(args).items():
        if name not in own and value is not None:
            passed += [f"--{name.replace('_', '-')}", str(value)]
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:

        def one(problem: str) -> list[dict]:
            out = Path(folder) / f"{problem}.json"
            command = [sys.executable, __file__, "--problems", problem, "--json", str(out)]
            done = subprocess.run(command + passed, capture_output=True, text=True, check=False)
            rows = done.stdout.split("\ntotal ")[0].strip()
            print(rows if done.returncode == 0 else done.stderr.strip(), flush=True)
            return json.loads(out.read_text()) if done.returncode == 0 else []

        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            results = dict(zip(order, pool.map(one, order), strict=True))
    rows = [row for problem in problems for row in results[problem]]
    print(f"total {time.perf_counter() - started:.0f} s on {args.jobs} processes")
    print_table(rows)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0 if all(results.values()) else 1


def print_table(rows: list[dict]) -> None:
    """Markdown table: one row per problem, best of ours vs best peer by mean simulations."""
    print()
    print("| problem | best cegis sampler | rate | mean sims | best peer | rate | mean sims |")
    print("|---|---|---|---|---|---|---|")
    for problem in dict.fromkeys(r["problem"] for r in rows):
        mine = [r for r in rows if r["problem"] == problem and r["tool"] == "cegis"]
        theirs = [r for r in rows if r["problem"] == problem and r["tool"] != "cegis"]
        cells = []
        for group in (mine, theirs):
            if not group:
                cells += ["-", "-", "-"]
                continue
            best = min(group, key=lambda r: (-r["rate"], _mean(r)))
            cells += [
                f"{best['tool']}:{best['sampler']}",
                f"{round(best['rate'] * best['seeds'])}/{best['seeds']}",
                f"{best['mean_sims']:.1f}",
            ]
        print(f"| {problem} | " + " | ".join(cells) + " |")


def _mean(row: dict) -> float:
    return math.inf if math.isnan(row["mean_sims"]) else row["mean_sims"]


if __name__ == "__main__":
    sys.exit(main())
