"""Falsification run folders as the learner's data: the scenario a run was made with and its
traces (the counterexamples the store keeps, and on request the safe ones, re-simulated).

A run folder is what `cegis falsify` writes; its store's config names the scenario file and its
sha256. The store keeps only counterexample traces, so `include_safe` replays every other
successful sample on the simulator (episodes are bit-for-bit reproducible) and checks that each
replay gives the stored robustness.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError
from cegis.runtime.falsify.store import Sample, Store
from cegis.runtime.scenario import Scenario
from cegis.runtime.trace import Trace


@dataclass(frozen=True)
class Run:
    """One run folder: the campaign's problem record, its samples and counterexample traces
    (with the index of the sample each belongs to)."""

    folder: Path
    problem: dict[str, Any]
    samples: tuple[Sample, ...]
    counterexamples: tuple[tuple[int, Trace], ...]

    @property
    def scenario_path(self) -> Path:
        return Path(self.problem["scenario"])


def read_run(folder: str | Path) -> Run:
    """A run folder of `cegis falsify`; anything else is a one-line CegisError."""
    folder = Path(folder)
    path = folder / "store.sqlite"
    if not path.is_file():
        raise CegisError(f"{folder}: not a run folder of cegis falsify (no store.sqlite)")
    try:
        with Store(path) as store:
            config = store.config()
            samples = store.samples()
            traces = store.counterexamples()
    except (ValueError, KeyError, TypeError) as error:
        raise CegisError(f"{path}: unreadable campaign store ({error})") from None
    problem = (config or {}).get("problem")
    if not isinstance(problem, dict) or problem.get("kind") != "scenario":
        raise CegisError(f"{path}: not a campaign of a scenario (no scenario in its config)")
    violated = [s.index for s in samples if s.violated]
    if len(violated) != len(traces):
        raise CegisError(
            f"{path}: {len(violated)} counterexamples but {len(traces)} traces in the store"
        )
    return Run(folder, problem, tuple(samples), tuple(zip(violated, traces, strict=True)))


def digest(path: str | Path) -> str | None:
    """The sha256 of a file's bytes (None if there is no such file)."""
    path = Path(path)
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None


def run_scenario(runs: Sequence[Run], override: str | Path | None = None) -> tuple[Path, list[str]]:
    """The scenario file of the runs (all must name the same file) or `override`, and notes for
    the user (a scenario file changed since a run). The caller loads it (runtime never reads
    .scn text)."""
    if override is not None:
        return Path(override), []
    if not runs:
        raise CegisError("no run folder given")
    paths = {r.scenario_path for r in runs}
    if len(paths) > 1:
        shown = ", ".join(sorted(str(p) for p in paths))
        raise CegisError(f"the runs come from different scenarios ({shown}); pass --scenario")
    (path,) = paths
    if not path.is_file():
        raise CegisError(f"{runs[0].folder}: its scenario {path} is gone; pass --scenario FILE")
    now = digest(path)
    notes = [
        f"note: {path} changed since run {r.folder} (sha256 {str(r.problem.get('sha256'))[:12]} "
        f"then, {str(now)[:12]} now); its traces are read with the file as it is now"
        for r in runs
        if r.problem.get("sha256") != now
    ]
    return path, notes


def run_traces(
    scenario: Scenario,
    runs: Sequence[Run],
    include_safe: bool = False,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[list[Trace], list[str]]:
    """The runs' traces, by run and sample index, with labels "FOLDER sample N": the
    counterexamples, and with `include_safe` every other successful sample replayed."""
    traces: list[tuple[str, int, Trace]] = []
    for run in runs:
        traces += [(str(run.folder), i, t) for i, t in run.counterexamples]
        if include_safe:
            traces += [
                (str(run.folder), i, t) for i, t in _replayed(scenario, run, workers, progress)
            ]
    traces.sort(key=lambda item: (item[0], item[1]))
    return [t for _, _, t in traces], [f"{folder} sample {i}" for folder, i, _ in traces]


def _replayed(
    scenario: Scenario,
    run: Run,
    workers: int | None,
    progress: Callable[[int, int], None] | None,
) -> list[tuple[int, Trace]]:
    """The run's safe samples simulated again, each checked against its stored robustness."""
    from cegis.runtime.falsify.executors import open_engine
    from cegis.runtime.falsify.problems import ScenarioProblem

    camera = run.problem.get("camera_size")
    problem = ScenarioProblem(
        scenario,
        dict(run.problem.get("controller", {})),
        tuple(camera) if camera else None,
        run.problem.get("horizon"),
    )
    safe = [s for s in run.samples if s.status == "ok" and not s.violated]
    replayed = []
    with open_engine("local", workers) as engine:
        futures = [engine.executor.submit(problem.evaluate, s.params) for s in safe]
        for done, (sample, future) in enumerate(zip(safe, futures, strict=True), 1):
            where = f"{run.folder} sample {sample.index}"
            try:
                robustness, trace = future.result()
            except Exception as error:  # the episode itself failed in the worker
                raise CegisError(f"{where}: replaying it failed ({error})") from None
            robustness = {k: float(v) for k, v in robustness.items()}
            if trace is None or not _same(robustness, sample.robustness):
                raise CegisError(
                    f"{where}: its replay gives robustness {json.dumps(robustness)}, the store "
                    f"{json.dumps(sample.robustness)} (the simulator or the scenario changed)"
                )
            replayed.append((sample.index, trace))
            if progress:
                progress(done, len(safe))
    return replayed


def _same(a: dict[str, float], b: dict[str, float]) -> bool:
    return a.keys() == b.keys() and all(
        a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])) for k in a
    )
