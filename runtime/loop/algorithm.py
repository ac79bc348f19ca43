"""Algorithm 1 of the paper: counterexample-guided synthesis of a perception model and control.

    model <- h*_M (E = {0}); p <- the template's initial values; Xi* <- {}
    repeat
        synthesize p on the surrogate against the model      (failure: synthesis_infeasible)
        falsify p on the simulator, a full campaign
        none found: certify p on N fresh i.i.d. worlds        (no violation: success)
        classify the counterexamples; did any leave the model? (none did: model_unchanged)
        Xi* <- Xi* + counterexamples; model <- learn(Xi*)
    until max_iterations                                     (failure: max_iterations)

The certificate is the last falsifier: a controller that fails in a small share of worlds can
pass a campaign of a few hundred samples, and the certificate's violating worlds are
counterexamples like the campaign's. The success's certificate, on worlds no other step used,
runs the first p on the same worlds as the positive control (`certify n 0`: no certificate,
the paper's loop).

Every step reads its inputs from the run folder and writes its output there before the next step
starts (see rundir), so the loop always continues from what is on disk: a resumed run and an
uninterrupted one take the same values, and a run killed at any moment loses at most the step in
flight (a falsification campaign resumes sample by sample).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, replace
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np

from cegis.files import FolderLock, write_json
from cegis.runtime.falsify.campaign import CampaignConfig
from cegis.runtime.falsify.certify import CONTROLLER, CertifyConfig, certificate_seed, certify
from cegis.runtime.falsify.run import Execution, falsify
from cegis.runtime.falsify.store import STORE, Store
from cegis.runtime.inputs import input_digests, scenario_sha256
from cegis.runtime.learning.coverage import coverage
from cegis.runtime.learning.data import exact_model
from cegis.runtime.learning.learn import fit_model
from cegis.runtime.loop.classify import OUTSIDE_MODEL, classify, count
from cegis.runtime.loop.record import IterationRecord
from cegis.runtime.loop.rundir import RunDir, read_json
from cegis.runtime.scenario import Scenario
from cegis.runtime.sim.episode import run_episode
from cegis.runtime.surrogate.error_model import ErrorModel, load
from cegis.runtime.synthesis.progress import SynthesisProgress
from cegis.runtime.synthesis.search import synthesize
from cegis.runtime.trace import Trace

#: Where the loop's phases report: (phase, iteration, record so far; None before synthesis).
Listener = Callable[[str, int, IterationRecord | None], None]


@dataclass(frozen=True)
class CheckOptions:
    """What a check run needs besides the scenario. `seed` and `max_iterations` define the run's
    results; `execution` only where the episodes run. `certify` overrides the scenario's
    certificate size (0: no certificate, the paper's loop)."""

    seed: int = 0
    max_iterations: int = 10
    execution: Execution = Execution()
    resume: bool = False
    certify: int | None = None

    def certificate_worlds(self, scenario: Scenario) -> int:
        return scenario.certify.n if self.certify is None else self.certify


def derived_seed(seed: int, iteration: int, step: str) -> int:
    """The seed of one step of one iteration, a pure function of the run's seed."""
    key = {"synthesize": 1, "falsify": 2, "learn": 3}[step]
    return int(np.random.SeedSequence([seed, iteration, key]).generate_state(1)[0])


def identity(scenario: Scenario, options: CheckOptions) -> dict[str, Any]:
    """What a resumed run must match: the content of every file the scenario reads (the .scn,
    its imports, its perception modules' weights and calibration), the seed, the cap, the
    version."""
    return {
        "scenario": str(Path(scenario.source).resolve()),
        "scenario_sha256": scenario_sha256(scenario),
        "inputs": input_digests(scenario),
        "seed": options.seed,
        "max_iterations": options.max_iterations,
        "certify": options.certificate_worlds(scenario),
        "cegis": version("cegis"),
    }


def check(
    scenario: Scenario, out: str | Path, options: CheckOptions, on_phase: Listener | None = None
) -> dict[str, Any]:
    """Run (or resume) Algorithm 1 in the folder `out`; returns the result.json record.

    Where the episodes run is checked first (a Dask scheduler must answer), and the folder is
    locked while the run works in it (a second process is refused). A run that fails before
    its first simulation is stored (an interrupt, say) removes what it wrote (the folder it
    made, or the contents of the empty folder it was given), so that the same command can run
    again."""
    options.execution.preflight()
    run = RunDir(out)
    existed, fresh = run.root.exists(), run.empty()
    lock = FolderLock(run.root).acquire()
    try:
        run.prepare(identity(scenario, options), options.resume)
        return _algorithm_1(scenario, run, options, on_phase or (lambda *_: None))
    except BaseException:
        if fresh and not _stored_any(run):
            lock.release()
            run.clear(keep_root=existed)
        raise
    finally:
        lock.release()


def _stored_any(run: RunDir) -> bool:
    """Whether the run's first campaign has stored a sample."""
    path = run.store(1)
    if not path.is_file():
        return False
    with Store(path) as store:
        return bool(store.samples())


def _algorithm_1(
    scenario: Scenario, run: RunDir, options: CheckOptions, tell: Listener
) -> dict[str, Any]:
    controller = scenario.controller.initial()
    first: dict[str, float] = {}  # iteration 1's controller: a clean certificate's control
    model = exact_model(scenario)
    pool: list[Trace] = []
    iterations: list[IterationRecord] = []
    status, reason = "failure", "max_iterations"
    for k in range(1, options.max_iterations + 1):
        step = _Iteration(scenario, run, k, options, tell)
        record = step.synthesis(model, controller)
        iterations.append(record)
        if not record.synthesized:
            status, reason = "failure", "synthesis_infeasible"
            step.finish(record)
            break
        controller = step.controller
        first = first or dict(controller)
        found = step.falsification(controller, record)
        if not found and options.certificate_worlds(scenario):
            attempt = sum(it.certificate is not None for it in iterations)
            found = step.certification(controller, record, attempt, first)
        if not found:
            step.keep_worst_trace(controller)
            status, reason = step.verdict(record)
            step.finish(record)
            break
        model, changed = step.learning(model, pool, found, controller, record)
        step.finish(record)
        if not changed:
            status, reason = "failure", "model_unchanged"
            break
    result = _result(scenario, options, status, reason, controller, iterations, run)
    result["time_s"] = _total_time(iterations)
    write_json(run.result, result)
    return result


class _Iteration:
    """One pass of the loop's body, each step persisted before the next."""

    def __init__(
        self, scenario: Scenario, run: RunDir, k: int, options: CheckOptions, tell: Listener
    ) -> None:
        self.scenario = scenario
        self.run = run
        self.k = k
        self.options = options
        self.tell = tell
        self.controller: dict[str, float] = {}
        self.samples: list = []

    def synthesis(self, model: ErrorModel, current: Mapping[str, float]) -> IterationRecord:
        """Synthesize p against `model` (or reuse this iteration's stored synthesis)."""
        path = self.run.synthesis(self.k)
        record = read_json(path)
        if record is None:
            self.tell("synthesis", self.k, None)
            seed = derived_seed(self.options.seed, self.k, "synthesize")
            progress = SynthesisProgress(self.scenario.synthesize.iterations)
            try:
                result = synthesize(
                    self.scenario, model, dict(current), seed=seed, progress=progress
                )
            finally:
                progress.close()
            write_json(path, result.to_json(self.scenario))
            record = read_json(path)
        template = self.scenario.controller
        self.controller = {
            p.name: p.from_unit(record["controller"][p.name]) for p in template.params
        }
        summary = IterationRecord(
            iteration=self.k,
            controller=dict(record["controller"]),
            synthesis=record,
            times={"synthesis_s": record.get("time_s")},
        )
        self.tell("synthesized", self.k, summary)
        return summary

    def falsification(self, controller: Mapping[str, float], record: IterationRecord) -> list:
        """A full campaign against p; returns the counterexamples (sample, trace) pairs."""
        seed = derived_seed(self.options.seed, self.k, "falsify")
        config = CampaignConfig.of(self.scenario.falsify, seed=seed)
        out = self.run.campaign(self.k)
        resume = self.run.store(self.k).exists()
        self.tell("falsification", self.k, record)
        result, summary = falsify(
            self.scenario, controller, out, config, self.options.execution, resume
        )
        record.falsification = {
            key: summary[key]
            for key in (
                "sampler",
                "seed",
                "budget",
                "simulations",
                "errors",
                "counterexamples",
                "min_robustness",
                "violation_rate",
                "rules",
                "elapsed_s",
            )
        }
        record.times["falsification_s"] = summary["elapsed_s"]
        self.samples = result.samples
        with Store(self.run.store(self.k)) as store:
            return [(sample, store.trace(sample.index)) for sample in result.counterexamples]

    def certification(
        self,
        controller: Mapping[str, float],
        record: IterationRecord,
        attempt: int,
        first: Mapping[str, float],
    ) -> list:
        """The certificate of p on worlds of its own (seed stream `attempt` of the run: 0 for
        its first certificate), after a campaign that found nothing; returns its violating
        worlds as (sample, trace) pairs. A certificate without a violation runs the loop's
        controller `first` (SI) on the same worlds as the positive control (none when p is
        `first`)."""
        self.tell("certification", self.k, record)
        started = time.perf_counter()
        scenario, execution = self.scenario, self.options.execution
        config = CertifyConfig(
            self.options.certificate_worlds(scenario),
            scenario.certify.confidence,
            certificate_seed(self.options.seed, attempt),
        )
        out = self.run.certificate(self.k)
        record.certificate = certify(scenario, controller, out, config, None, execution, True)
        if not record.certificate["violations"] and first != dict(controller):
            record.certificate = certify(scenario, controller, out, config, first, execution, True)
        record.times["certificate_s"] = round(time.perf_counter() - started, 3)
        with Store(out / CONTROLLER / STORE) as store:
            violating = [sample for sample in store.samples() if sample.violated]
            return [(sample, store.trace(sample.index)) for sample in violating]

    def keep_worst_trace(self, controller: Mapping[str, float]) -> None:
        """A campaign without counterexamples stores no trace: simulate its lowest-robustness
        sample again (episodes are deterministic) so the report can show how close it came."""
        path = self.run.worst_trace(self.k)
        ran = [s for s in self.samples if s.status == "ok" and s.robustness]
        if path.is_file() or not ran:
            return
        worst = min(ran, key=lambda s: min(s.robustness.values()))
        trace = run_episode(self.scenario, worst.params, dict(controller))
        write_json(path, trace.to_json())

    def verdict(self, record: IterationRecord) -> tuple[str, str]:
        """No counterexample: success, unless some simulations (of the campaign or the
        certificate) failed (no verdict on those)."""
        assert record.falsification is not None
        if record.falsification["errors"] or (record.certificate or {}).get("errors"):
            return "inconclusive", "simulation_errors"
        return "success", "no_counterexample"

    def learning(
        self,
        model: ErrorModel,
        pool: list[Trace],
        found: list,
        controller: Mapping[str, float],
        record: IterationRecord,
    ) -> tuple[ErrorModel, bool]:
        """Classify the new counterexamples against the model synthesis assumed, add them to
        Xi*, learn the model from all of Xi*; `changed` is whether any new counterexample left
        the previous model (class outside_model: if none did, learning cannot change the
        outcome)."""
        self.tell("learning", self.k, record)
        started = time.perf_counter()
        settings = self.scenario.learn
        region = settings.region
        traces = [trace for _, trace in found]
        classes = [
            classify(self.scenario, trace, sample.violated_specs, model, controller, region)
            for sample, trace in found
        ]
        held_out = coverage(model, self.scenario, traces, region=region)
        changed = OUTSIDE_MODEL in classes
        pool.extend(traces)
        path = self.run.model(self.k)
        if not path.is_file():
            learn = replace(settings, seed=derived_seed(self.options.seed, self.k, "learn"))
            # the model file names its runs from any working folder
            runs = [str(self.run.campaign(i).resolve()) for i in range(1, self.k + 1)]
            fit_model(self.scenario, pool, learn, runs).save(path)
        learned = load(path)
        record.counterexamples = {"new": len(traces), "total": len(pool)}
        record.classification = count(classes)
        record.held_out_coverage = {
            name: {"inside": inside, "total": total} for name, (inside, total) in held_out.items()
        }
        record.changed = changed
        record.model = {
            "path": self.run.relative(path),
            "outputs": {
                name: {"clusters": len(m.clusters), "miss_regions": len(m.miss_regions)}
                for name, m in learned.outputs.items()
            },
        }
        record.times["learning_s"] = round(time.perf_counter() - started, 3)
        return learned, changed

    def finish(self, record: IterationRecord) -> None:
        """Write the iteration's record; a resumed run keeps the times its first run measured."""
        path = self.run.summary(self.k)
        stored = read_json(path)
        if isinstance(stored, dict) and isinstance(stored.get("times"), dict):
            record.times = stored["times"]
        write_json(path, record.to_json())
        self.tell("done", self.k, record)


def _total_time(iterations: list[IterationRecord]) -> float:
    """The run's time (s): the sum of its steps' times, each as measured when it ran, so that
    a resume neither loses nor re-measures them."""
    times = [t for it in iterations for t in it.times.values() if isinstance(t, int | float)]
    return round(sum(times), 3)


def _result(
    scenario: Scenario,
    options: CheckOptions,
    status: str,
    reason: str,
    controller: Mapping[str, float],
    iterations: list[IterationRecord],
    run: RunDir,
) -> dict[str, Any]:
    template = scenario.controller
    last_model = next((it.model["path"] for it in reversed(iterations) if it.model), None)
    ran = [it.falsification for it in iterations if it.falsification]
    certified = [it.certificate for it in iterations if it.certificate]
    last = iterations[-1].certificate
    return {
        "format": "cegis-check",
        "version": 1,
        "scenario": str(Path(scenario.source).resolve()),
        "scenario_from_run": os.path.relpath(Path(scenario.source).resolve(), run.root.resolve()),
        "name": scenario.name,
        "scenario_sha256": scenario_sha256(scenario),
        "seed": options.seed,
        "max_iterations": options.max_iterations,
        "status": status,
        "reason": reason,
        "controller": {p.name: p.in_unit(controller[p.name]) for p in template.params},
        "controller_units": {p.name: p.unit for p in template.params},
        "iterations": [it.to_json() for it in iterations],
        "simulations": sum(f["simulations"] for f in ran) + sum(c["n"] for c in certified),
        "counterexamples": sum(f["counterexamples"] for f in ran)
        + sum(c["violations"] for c in certified),
        "model": last_model,
        "settings": {
            "falsify": asdict(scenario.falsify),
            "synthesize": asdict(scenario.synthesize),
            "learn": asdict(scenario.learn),
        },
        "certificate": last if status != "failure" else None,
    }
