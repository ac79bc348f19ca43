"""Benchmark of surrogate learning: fitting the error model to counterexample traces.

    python bench/learn.py [RUN_DIR ...] [--traces 40] [--repeat 5] [--method tree|gmm|kmeans]
        [--domain cell|box|oblique|hull] [--scenario SCN]

RUN_DIRs are run folders of `cegis falsify` of one scenario (their counterexamples are pooled in
order), e.g. the paper's first braking controller (--controller p1=25,p2=7.02 --sampler random
--budget 200 --seed 8), or lane's first controller for `--traces 200` (two 200-sample Bayesian
campaigns of p1=-0.5,p2=-0.8 hold about 300 counterexample traces). Without one, a campaign of
120 random samples of the braking controller is run first into a temporary folder (a few
minutes). Prints the data size, then the median wall and CPU time of `fit_model` over --repeat
fits of the first --traces counterexample traces with the scenario's `learn` settings, and the
clusters found. Goals: 40 braking traces under 5 s, 200 lane traces under 10 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="*", help="run folders of one scenario (default: make one)")
    parser.add_argument("--traces", type=int, default=40)
    parser.add_argument("--scenario", help="the .scn file (default: the runs' own, if one)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--method", choices=("tree", "gmm", "kmeans"))
    parser.add_argument("--domain", choices=("cell", "box", "oblique", "hull"))
    args = parser.parse_args()

    from cegis.lang import load
    from cegis.runtime.learning.data import point_sets
    from cegis.runtime.learning.learn import fit_model
    from cegis.runtime.learning.runs import read_run, run_scenario, run_traces

    folders = [Path(r) for r in args.runs] or [_campaign()]
    runs = [read_run(folder) for folder in folders]
    scenario = load(run_scenario(runs, args.scenario))
    traces, _ = run_traces(scenario, runs)
    traces = traces[: args.traces]
    folder = ", ".join(str(f) for f in folders)
    if len(traces) < args.traces:
        print(f"note: {folder} hold only {len(traces)} counterexample traces", file=sys.stderr)
    settings = scenario.learn
    if args.method:  # with the method's own domain unless --domain says otherwise
        settings = dataclasses.replace(settings, method=args.method, domain="auto")
    if args.domain:
        settings = dataclasses.replace(settings, domain=args.domain)
    data = point_sets(scenario, traces, settings.region)
    sizes = ", ".join(f"{o}: {len(p)} points" for o, p in data.items())
    print(f"{scenario.name}: {len(traces)} counterexample traces of {folder} ({sizes})")
    print(f"learn settings: {dataclasses.asdict(settings)}")
    walls, cpus = [], []
    for _ in range(args.repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        model = fit_model(scenario, traces, settings)
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    print(
        f"fit_model: median {statistics.median(walls):.2f} s wall, "
        f"{statistics.median(cpus):.2f} s CPU over {args.repeat} fits "
        f"(min {min(walls):.2f} s, max {max(walls):.2f} s wall)"
    )
    for name, output in model.outputs.items():
        fit = model.provenance["fit"][name]
        print(
            f"  {name}: {len(output.clusters)} clusters, {len(output.miss_regions)} miss regions,"
            f" worst cluster mean width {fit['worst_mean_width']:.3g}"
            f" (bound met: {fit['bound_met']})"
        )
    return 0


def _campaign() -> Path:
    """A random campaign of the paper's first braking controller in a temporary folder."""
    from cegis.lang import load
    from cegis.runtime.falsify.campaign import CampaignConfig
    from cegis.runtime.falsify.run import Execution, falsify

    scenario = load(ROOT / "scenarios" / "braking.scn")
    out = Path(tempfile.mkdtemp(prefix="bench-learn-")) / "braking"
    print(f"running 120 braking episodes into {out} ...", file=sys.stderr)
    config = CampaignConfig(sampler="random", budget=120, seed=8)
    falsify(scenario, {"p1": 25.0, "p2": 7.02}, out, config, Execution(progress=False))
    return out


if __name__ == "__main__":
    sys.exit(main())
