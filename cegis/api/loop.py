"""The steps of Algorithm 1 from Python: `simulate`, `synthesize`, `learn`, `check`.

Each returns a typed object whose fields are those of the JSON the command writes (its
`to_json()` is that record, exactly), and the commands (cegis/commands/) are thin wrappers over
these functions: they parse flags, call, print and write. Values in and out are in the
scenario's declared units; a scenario is a .scn path or a loaded Scenario.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cegis.diagnostics import CegisError
from cegis.files import output_file, output_folder
from cegis.runtime.scenario import Scenario, Value

if TYPE_CHECKING:
    from cegis.runtime.surrogate.error_model import ErrorModel
    from cegis.runtime.trace import Trace


class _Record:
    """A typed JSON record: one field per key of the file, in its order."""

    @classmethod
    def from_json(cls, record: Mapping[str, Any], **extra: Any) -> Any:
        names = [f.name for f in dataclasses.fields(cls) if f.init and f.name not in extra]  # type: ignore[arg-type]
        return cls(**{n: record[n] for n in names}, **extra)

    def to_json(self) -> dict[str, Any]:
        """The record as the command writes it."""
        return {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
            if f.metadata.get("json", True)
        }


_NOT_JSON: dict[str, Any] = {"json": False}


def scenario_of(scenario: str | Path | Scenario) -> Scenario:
    """A loaded scenario: `scenario` itself, or the .scn file it names."""
    if isinstance(scenario, Scenario):
        return scenario
    if not Path(scenario).is_file():
        raise CegisError(f"{scenario}: no such scenario file")
    from cegis.lang import load

    return load(scenario)


def controller_si(scenario: Scenario, values: Mapping[str, float] | None) -> dict[str, float]:
    """Checked SI values of every controller parameter from `values` in declared units; the
    ones not given keep their initial values."""
    template = scenario.controller
    known = {p.name: p for p in template.params}
    out = template.initial()
    for name, value in (values or {}).items():
        if name not in known:
            names = ", ".join(known) or "none"
            raise CegisError(f"controller {template.name} has no parameter {name!r} ({names})")
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise CegisError(f"controller parameter {name}: {value!r} is not a number")
        out[name] = known[name].check(float(value) * known[name].scale)
    return out


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


@dataclass(frozen=True)
class Simulation(_Record):
    """One closed-loop episode on the simulator (`cegis simulate --json`): parameters and
    controller in declared units, robustness per spec (None where infinite), and the trace's
    series as lists; `trace` is the Trace itself and `values` the exact robustness."""

    scenario: str
    params: dict[str, Value]
    controller: dict[str, float]
    dt: float
    robustness: dict[str, float | None]
    signals: dict[str, list]
    perception: dict[str, dict[str, Any]]
    controls: dict[str, list]
    trace: Trace = dataclasses.field(repr=False, metadata=_NOT_JSON)
    values: dict[str, float] = dataclasses.field(default_factory=dict, metadata=_NOT_JSON)

    @property
    def violated(self) -> bool:
        """Some spec does not hold (its robustness, `values` exactly, is not >= 0)."""
        return not all(v >= 0 for v in self.values.values())


def simulate(
    scenario: str | Path | Scenario,
    params: Mapping[str, Value] | None = None,
    controller: Mapping[str, float] | None = None,
    *,
    camera: tuple[int, int] | None = None,
    on_frame: Callable[[Any], None] | None = None,
) -> Simulation:
    """Run one episode: `params` (declared units; the others take their range's midpoint, the
    mean, the first option) with `controller` (declared units; the others their initial
    values); `camera` (width, height) renders every camera at that size; `on_frame` sees
    each step's camera frame."""
    loaded = scenario_of(scenario)
    given = {}
    for name, value in (params or {}).items():
        param = loaded.params[name]
        given[name] = value if isinstance(value, str) else param.from_unit(float(value))
    return run_simulation(
        loaded, loaded.params.complete(given), controller_si(loaded, controller), camera, on_frame
    )


def run_simulation(
    scenario: Scenario,
    params: Mapping[str, Value],
    controller: Mapping[str, float],
    camera: tuple[int, int] | None = None,
    on_frame: Callable[[Any], None] | None = None,
) -> Simulation:
    """`simulate` on checked SI values (what `cegis simulate` calls after parsing its flags)."""
    from cegis.runtime.mtl.monitor import evaluate_specs
    from cegis.runtime.sim.episode import EpisodeOptions, run_episode

    options = EpisodeOptions(camera_size=camera, on_frame=on_frame)
    trace = run_episode(scenario, dict(params), dict(controller), options)
    robustness = evaluate_specs(scenario.specs, trace)
    record = trace.to_json()
    template = scenario.controller
    return Simulation(
        scenario=scenario.name,
        params={p.name: p.in_unit(params[p.name]) for p in scenario.params.params},
        controller={p.name: p.in_unit(trace.controller[p.name]) for p in template.params},
        dt=trace.dt,
        robustness={k: _finite(v) for k, v in robustness.items()},
        signals=record["signals"],
        perception=record["perception"],
        controls=record["controls"],
        trace=trace,
        values=dict(robustness),
    )


@dataclass(frozen=True)
class SynthesisRecord(_Record):
    """Robust controller synthesis on the surrogate (`cegis synth`'s synthesis.json): status
    "success" or "failure", the controller (declared units), its robustness, the worst case."""

    status: str
    reason: str
    controller: dict[str, float | str]
    robustness: dict[str, Any]
    worst_case: dict[str, Any]
    objective: dict[str, Any]
    disturbance: str
    perception: str
    inner_iterations: int
    scenarios: dict[str, int]
    seed: int
    time_s: float

    @property
    def success(self) -> bool:
        return self.status == "success"


def synthesize(
    scenario: str | Path | Scenario,
    model: str | Path | ErrorModel | None = None,
    controller: Mapping[str, float] | None = None,
    *,
    seed: int | None = None,
    out: str | Path | None = None,
    progress: bool = False,
) -> SynthesisRecord:
    """Controller parameters for which every surrogate closed loop the attack finds satisfies
    phi_M, against the perception error model `model` (a model file or ErrorModel; None:
    exact perception); `controller` (declared units) is the current one; `seed` defaults to
    the scenario's `synthesize` line. With `out`, writes OUT/synthesis.json."""
    loaded = scenario_of(scenario)
    return run_synthesis(loaded, model, controller_si(loaded, controller), seed, out, progress)


def run_synthesis(
    scenario: Scenario,
    model: str | Path | ErrorModel | None,
    controller: Mapping[str, float],
    seed: int | None = None,
    out: str | Path | None = None,
    progress: bool = False,
    notes: Callable[[str], None] | None = None,
) -> SynthesisRecord:
    """`synthesize` from a checked SI controller (what `cegis synth` calls after parsing);
    `notes` gets a remark when the model was learned from another version of the scenario's
    files (it is still used: that may be what the user wants)."""
    from cegis.runtime.surrogate.error_model import ErrorModel
    from cegis.runtime.surrogate.error_model import load as load_model
    from cegis.runtime.synthesis.progress import SynthesisProgress
    from cegis.runtime.synthesis.search import synthesize as search

    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise CegisError(f"the seed must be a whole number >= 0, not {seed!r}")
    folder = None if out is None else output_folder(out, "--out")
    learned = model if isinstance(model, ErrorModel) or model is None else load_model(model)
    shown = SynthesisProgress(scenario.synthesize.iterations) if progress else None
    try:
        result = search(scenario, learned, dict(controller), seed=seed, progress=shown)
    finally:
        if shown is not None:
            shown.close()
    if learned is not None and notes is not None:  # a model synthesis accepted for scenario
        name = model if isinstance(model, str | Path) else "the model"
        for note in _model_notes(name, learned, scenario):
            notes(note)
    record = SynthesisRecord.from_json(result.to_json(scenario))
    if folder is not None:
        from cegis.files import write_json

        write_json(folder / "synthesis.json", record.to_json())
    return record


def _model_notes(name: str | Path, model: ErrorModel, scenario: Scenario) -> list[str]:
    """A note when `model` was learned from another version of the scenario's files."""
    from cegis.runtime.inputs import changed_inputs

    recorded = model.provenance.get("scenario")
    recorded = recorded if isinstance(recorded, dict) else {}
    changed = changed_inputs(scenario, recorded.get("inputs"), recorded.get("sha256"))
    if not changed:
        return []
    return [
        f"note: {name} was learned from another version of the scenario "
        f"(differing: {', '.join(changed)})"
    ]


def learn(
    runs: Sequence[str | Path],
    *,
    out: str | Path | None = None,
    scenario: str | Path | None = None,
    include_safe: bool = False,
    region: str | None = None,
    folds: int | None = None,
    choose: str | None = None,
    calibrate: str | None = None,
    notes: Callable[[str], None] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> ErrorModel:
    """The perception error model learned from the counterexample traces of falsification run
    folders (`cegis model fit`): the scenario from the runs' config unless `scenario` is
    given, the learner from its `learn` line (`region` "safe" or "all", `folds`, the
    held-out coverage's cross-validation, `choose` "width" or "score", how the number of
    clusters is chosen, and `calibrate` "conformal" or "none", whether the bands are widened by
    the held-out distances, override it), the safe
    samples too with `include_safe` (simulated again). With `out`, writes the model file; its
    `to_json()` is that file's record. `notes` gets each remark about the runs."""
    from cegis.runtime.learning.learn import fit_model
    from cegis.runtime.learning.runs import read_run, run_notes, run_scenario, run_traces
    from cegis.runtime.surrogate.error_model import ErrorModel

    if isinstance(runs, str | Path):
        runs = [runs]
    target = None if out is None else output_file(out, "--out")
    read = [read_run(folder) for folder in _distinct([str(r) for r in runs])]
    loaded = scenario_of(run_scenario(read, None if scenario is None else str(scenario)))
    remarks = run_notes(loaded, read)
    for remark in remarks:
        (notes or (lambda _: None))(remark)
    traces, labels = run_traces(loaded, read, include_safe, progress=progress)
    if not traces:
        safe = "" if include_safe else " (--include-safe also learns from the safe ones)"
        shown = ", ".join(str(r) for r in runs)
        raise CegisError(f"{shown}: no counterexample traces, nothing to learn from{safe}")
    settings = loaded.learn
    if region:
        settings = dataclasses.replace(settings, region=region)
    if folds is not None:
        settings = dataclasses.replace(settings, folds=folds)
    if choose:
        settings = dataclasses.replace(settings, choose=choose)
    if calibrate:
        settings = dataclasses.replace(settings, calibrate=calibrate)
    folders = [str(r.folder.resolve()) for r in read]  # readable from any working folder
    model = fit_model(loaded, traces, settings, folders, labels)
    provenance = dict(model.provenance)
    provenance["data"] = {**provenance["data"], "include_safe": bool(include_safe)}
    model = ErrorModel(model.outputs, provenance)
    if target is not None:
        model.save(target)
    return model


def _distinct(folders: list[str]) -> list[str]:
    """The run folders, each once: the same run given twice would count its data twice."""
    seen: dict[Path, str] = {}
    for folder in folders:
        key = Path(folder).resolve()
        if key in seen:
            also = f" (also as {seen[key]})" if seen[key] != folder else ""
            raise CegisError(f"run {folder} is given twice{also}")
        seen[key] = folder
    return folders


@dataclass(frozen=True)
class CheckResult(_Record):
    """Algorithm 1 end to end (`cegis check`'s result.json): `status` success, failure or
    inconclusive and its `reason`, the last controller (declared units), one record per
    iteration, totals, the last model file, the settings; `out` is the run folder."""

    format: str
    version: int
    scenario: str
    scenario_from_run: str
    name: str
    scenario_sha256: str
    seed: int
    max_iterations: int
    status: str
    reason: str
    controller: dict[str, float]
    controller_units: dict[str, str]
    iterations: list[dict[str, Any]]
    simulations: int
    counterexamples: int
    model: str | None
    settings: dict[str, Any]
    certificate: dict[str, Any] | None
    time_s: float
    out: Path = dataclasses.field(metadata=_NOT_JSON)


def check(
    scenario: str | Path | Scenario,
    *,
    seed: int = 0,
    out: str | Path | None = None,
    max_iterations: int = 10,
    workers: int | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    resume: bool = False,
    certify: int | None = None,
    report: bool = True,
    on_phase: Callable[[str, int, Any], None] | None = None,
) -> CheckResult:
    """Run (or, with `resume`, continue) Algorithm 1 in the folder `out` (default
    runs/<scenario>-<time>): synthesize, falsify on the simulator, learn, repeat. `workers`,
    `executor` and `scheduler` say where episodes run (never what they give); `certify`
    overrides the worlds of the certificate that follows a campaign without counterexamples,
    whose violations the loop learns from (default: the scenario's `certify` line; 0: none);
    `report` writes OUT/report.html; `on_phase(phase, iteration, record)` sees the loop's
    progress (record: the iteration's IterationRecord, or None)."""
    from cegis.runtime.falsify.run import Execution
    from cegis.runtime.loop.algorithm import CheckOptions
    from cegis.runtime.loop.algorithm import check as algorithm_1
    from cegis.runtime.scenario import CertifySettings
    from cegis.runtime.settings import check_fields

    loaded = scenario_of(scenario)
    if max_iterations < 1:
        raise CegisError(f"--max-iterations must be at least 1, got {max_iterations}")
    if certify is not None:
        check_fields(CertifySettings(n=certify), lambda name: "--certify")
    default = f"runs/{loaded.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    folder = output_folder(default if out is None else out, "--out")
    execution = Execution(executor, workers, scheduler)
    options = CheckOptions(seed, max_iterations, execution, resume, certify)
    record = algorithm_1(loaded, folder, options, on_phase)
    if report:
        from cegis.runtime.report.html import write_report

        write_report(folder, loaded)
    return CheckResult.from_json(record, out=folder)


@dataclass(frozen=True)
class Certificate(_Record):
    """A statistical certificate on the simulator (`cegis certify`'s certificate.json): k
    `violations` of `n` i.i.d. worlds, failed simulations (`errors`, counted as violations in the
    bound), the exact Clopper-Pearson `upper_bound` at `confidence`, violations per spec, the
    worlds' `seed`, and the positive control's rates and McNemar test under `against` (None
    without one); `out` is the certificate's folder."""

    n: int
    violations: int
    errors: int
    confidence: float
    upper_bound: float
    specs: dict[str, int]
    seed: int
    against: dict[str, Any] | None
    out: Path = dataclasses.field(metadata=_NOT_JSON)


def certify(
    scenario: str | Path | Scenario,
    controller: Mapping[str, float],
    *,
    out: str | Path | None = None,
    n: int | None = None,
    confidence: float | None = None,
    against: Mapping[str, float] | None = None,
    seed: int | None = None,
    workers: int | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    camera: tuple[int, int] | None = None,
    resume: bool = False,
) -> Certificate:
    """Run `controller` (declared units) on `n` worlds drawn i.i.d. from the scenario's
    parameter distribution (the scenario's `certify` line unless given), with `against` as the
    positive control on the same worlds, and return the certificate (also written to
    OUT/certificate.json; `resume` continues its stored campaigns). The default `seed` is the
    stream `cegis check --seed 0` certifies on, which no campaign of the loop uses."""
    from cegis.commands.values import parse_controller
    from cegis.runtime.falsify.certify import CONTROLLER, CertifyConfig, certificate_seed
    from cegis.runtime.falsify.certify import certify as run_certificate
    from cegis.runtime.falsify.run import Execution

    loaded = scenario_of(scenario)
    text = lambda values: ",".join(f"{k}={v}" for k, v in values.items())  # noqa: E731
    gains = parse_controller(loaded, [text(controller)])
    control = None if against is None else parse_controller(loaded, [text(against)])
    settings = loaded.certify
    if n is None and settings.n == 0:
        raise CegisError(f"{loaded.source}: its certify line sets n 0 (no certificate); pass --n N")
    config = CertifyConfig(
        n=settings.n if n is None else n,
        confidence=settings.confidence if confidence is None else confidence,
        seed=certificate_seed(0) if seed is None else seed,
    )
    if resume and out is None:
        raise CegisError("--resume needs --out DIR, the folder of the certificate to continue")
    default = f"runs/{loaded.name}-certify-{time.strftime('%Y%m%d-%H%M%S')}"
    folder = output_folder(default if out is None else out, "--out")
    if resume and not (folder / CONTROLLER / "store.sqlite").exists():
        raise CegisError(f"{folder}: no certificate to resume (no {CONTROLLER}/store.sqlite)")
    execution = Execution(executor, workers, scheduler, camera)
    record = run_certificate(loaded, gains, folder, config, control, execution, resume)
    return Certificate.from_json(record, out=folder)
