"""The independent check of a `cegis check` run (docs/case-studies.md): fresh campaigns, with
seeds the loop never used, against the run's final controller and, as the positive control,
its first controller.

    python bench/independent_check.py runs/lane-keeping-...        # 1,000 random + 300 corners
    python bench/independent_check.py RUN --random 200 --corners 60   # a quicker look

Each campaign is a plain `cegis falsify` run folder under RUN/independent/. Prints, per
controller and campaign, the simulations and counterexamples, and for the random campaign the
95% Clopper-Pearson interval of the violation rate over the scenario's parameter distributions:
its worlds are i.i.d. draws from them. The corners campaign (the box's corners, then Sobol
points) is no i.i.d. sample of anything, so it gets no interval: it searches the box's edges.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from cegis.lang import load
from cegis.runtime.falsify.analysis import clopper_pearson
from cegis.runtime.falsify.campaign import CampaignConfig
from cegis.runtime.falsify.run import Execution, falsify

SEEDS = {"random": 1_000_001, "corners": 1_000_002}  # never used by a check run's derivation


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="a folder written by `cegis check`")
    parser.add_argument("--random", type=int, default=1000, help="random samples (1000)")
    parser.add_argument("--corners", type=int, default=300, help="corners samples (300)")
    parser.add_argument("--workers", type=int, help="parallel episodes (one per core)")
    args = parser.parse_args(argv)
    result = json.loads((args.run / "result.json").read_text())
    scenario = load(result["scenario"])
    template = scenario.controller
    ran = [it for it in result["iterations"] if "falsification" in it]
    controllers = {"final": ran[-1]["controller"], "first": ran[0]["controller"]}
    print(f"{result['name']}: {result['status']} ({result['reason']})")
    print(f"{'controller':<42} {'campaign':<8} {'sims':>5} {'cex':>4} {'95% CP interval':>21}")
    for label, declared in controllers.items():
        si = {p.name: p.from_unit(declared[p.name]) for p in template.params}
        shown = ", ".join(f"{k}={v:.4g}" for k, v in declared.items())
        for sampler, budget in (("random", args.random), ("corners", args.corners)):
            config = CampaignConfig(sampler=sampler, budget=budget, seed=SEEDS[sampler])
            out = args.run / "independent" / f"{label}-{sampler}"
            done, summary = falsify(
                scenario,
                si,
                out,
                config,
                Execution(workers=args.workers, progress=False),
                resume=(out / "store.sqlite").exists(),
            )
            found = len(done.counterexamples)
            bound = "no bound (not i.i.d.)"
            if sampler == "random":
                low, high = clopper_pearson(found, summary["violation_rate"]["trials"])
                bound = f"[{low:.4f}, {high:.4f}]"
            print(
                f"{label + ' (' + shown + ')':<42} {sampler:<8} {len(done.samples):>5} "
                f"{found:>4} {bound:>21}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
