"""One falsification campaign of a scenario, start to finish: what `cegis falsify` and the
Algorithm 1 loop call. Writes OUT/store.sqlite, OUT/samples.csv and OUT/falsification.json."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError
from cegis.runtime.falsify.analysis import explain, violation_rate, write_csv
from cegis.runtime.falsify.campaign import Campaign, CampaignConfig, CampaignResult
from cegis.runtime.falsify.executors import default_workers, open_engine
from cegis.runtime.falsify.problems import ScenarioProblem
from cegis.runtime.falsify.progress import progress_for
from cegis.runtime.falsify.store import STORE, Store
from cegis.runtime.scenario import Scenario

UNITS_NOTE = "parameter and controller values are in the units declared in the scenario"
MAX_WORKERS_PER_CORE = 4  # more only contend for the cores, and each costs memory


@dataclass(frozen=True)
class Execution:
    """Where the episodes run; none of it changes the results."""

    executor: str = "local"  # or "dask"
    workers: int | None = None  # default: one per core (local) or per LocalCluster worker
    scheduler: str | None = None  # a Dask scheduler address
    camera_size: tuple[int, int] | None = None  # (width, height) for quick low-res runs
    progress: bool = True

    def __post_init__(self) -> None:
        if self.workers is not None and self.workers < 1:
            raise CegisError(f"--workers must be at least 1, got {self.workers}")
        most = MAX_WORKERS_PER_CORE * default_workers()
        if self.executor == "local" and self.workers is not None and self.workers > most:
            raise CegisError(
                f"--workers: at most {most} local workers ({MAX_WORKERS_PER_CORE} per core; each "
                f"holds a simulator of about 100 MB), not {self.workers}"
            )


def falsify(
    scenario: Scenario,
    controller: Mapping[str, float],
    out: str | Path,
    config: CampaignConfig,
    execution: Execution = Execution(),
    resume: bool = False,
) -> tuple[CampaignResult, dict[str, Any]]:
    """Run (or resume) a campaign against `controller` (SI values) and write its run folder;
    returns the result and the falsification.json record."""
    out = Path(out)
    problem = ScenarioProblem(scenario, dict(controller), execution.camera_size)
    path = out / STORE
    new = [folder for folder in (out, *out.parents) if not folder.exists()]
    fresh = not path.exists()
    try:
        with Store(path) as store:
            campaign = Campaign(problem, config, store)
            campaign.prepare(resume)
            with open_engine(execution.executor, execution.workers, execution.scheduler) as engine:
                progress = progress_for(config.budget) if execution.progress else None
                campaign.on_sample = progress
                try:
                    result = campaign.run(engine, resume)
                finally:
                    if progress is not None:
                        progress.close()
    except BaseException:
        if fresh:
            _discard(path, new)
        raise
    summary = summarize(problem, config, result, execution.executor)
    write_csv(result.samples, scenario.params, problem.specs, out / "samples.csv")
    (out / "falsification.json").write_text(json.dumps(summary, indent=2) + "\n")
    return result, summary


def _discard(path: Path, folders: list[Path]) -> None:
    """Undo a campaign that failed before its first sample was stored (a bad scheduler, a
    worker pool that would not start, an interrupt): its store and the folders it made, so
    that the same command can run again."""
    if path.exists():
        with Store(path) as store:
            if store.samples():
                return
        for suffix in ("", "-wal", "-shm", "-journal"):
            Path(f"{path}{suffix}").unlink(missing_ok=True)
    for folder in folders:  # deepest first
        try:
            folder.rmdir()
        except OSError:  # not empty, or not ours to remove
            return


def _number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def summarize(
    problem: ScenarioProblem, config: CampaignConfig, result: CampaignResult, executor: str
) -> dict[str, Any]:
    """The falsification.json record (JSON-ready; non-finite numbers become null)."""
    scenario = problem.scenario
    space = scenario.params
    rate = violation_rate(result.samples)
    template = scenario.controller
    return {
        "scenario": str(scenario.source),
        "name": scenario.name,
        "units": UNITS_NOTE,
        "controller": {p.name: p.in_unit(problem.controller[p.name]) for p in template.params},
        "controller_units": {p.name: p.unit for p in template.params},
        "param_units": {p.name: p.unit for p in space.params},
        "specs": list(problem.specs),
        "sampler": config.sampler,
        "seed": config.seed,
        "budget": config.budget,
        "batch": config.batch,
        "executor": executor,
        "verdict": result.verdict,
        "simulations": len(result.samples),
        "errors": len(result.errors),
        "counterexamples": len(result.counterexamples),
        "min_robustness": _number(result.min_robustness),
        "violation_rate": {
            "rate": _number(rate.rate),
            "violations": rate.violations,
            "trials": rate.trials,
            "interval": [rate.low, rate.high],
            "confidence": rate.confidence,
            "method": "Clopper-Pearson",
        },
        "rules": explain(result.samples, space, seed=config.seed),
        "counterexample_samples": [
            {
                "index": s.index,
                "params": {p.name: p.in_unit(s.params[p.name]) for p in space.params},
                "robustness": {k: _number(v) for k, v in s.robustness.items()},
                "violated": s.violated_specs,
            }
            for s in result.counterexamples
        ],
        "store": STORE,
        "table": "samples.csv",
        "elapsed_s": round(result.elapsed, 3),
    }
