"""`cegis.falsify`: a falsification campaign over a user's own Python model.

The objective is wrapped as a campaign problem (FunctionProblem) and run by the one campaign
machinery `cegis falsify` uses (cegis.runtime.falsify.campaign): the same seeded search, fixed
batches, the same store and analysis. Only where it runs differs by default: in this process,
since a Python objective usually costs microseconds and a process pool's start-up would
dominate; `workers=K` (K > 1) runs it in K worker processes, with the same results.
"""

from __future__ import annotations

import math
import pickle
import sys
import threading
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cegis.api.sampling import OBJECTIVE
from cegis.api.space import Space, param_space, shown
from cegis.diagnostics import CegisError
from cegis.runtime.falsify import store as stores
from cegis.runtime.falsify.analysis import Rate, explain, violation_rate
from cegis.runtime.falsify.campaign import Campaign, CampaignConfig
from cegis.runtime.falsify.executors import DaskEngine, Engine, InlineEngine, LocalEngine
from cegis.runtime.scenario import ParamSpace, Value
from cegis.runtime.trace import Trace

if TYPE_CHECKING:
    import pandas

    from cegis.runtime.mtl.formula import Formula

#: What an objective's specs may be given as (see `falsify`).
Specs = str | Mapping[str, Any] | Sequence[str] | None


@dataclass(frozen=True)
class FunctionProblem:
    """A Python objective as a campaign problem. It is called with the parameters in their
    declared units and returns, when `formulas` is empty, the robustness (a number for one
    spec, a mapping by spec name for several); otherwise the signals (a mapping of names to
    1-D arrays sampled every `dt` seconds, or a Trace) that each formula is judged on."""

    objective: Callable[[dict[str, Value]], Any]
    space: ParamSpace
    specs: tuple[str, ...] = (OBJECTIVE,)
    formulas: tuple[Formula, ...] = ()
    dt: float = 1.0

    def evaluate(self, params: Mapping[str, Value]) -> tuple[dict[str, float], Trace | None]:
        value = self.objective(shown(self.space, params))
        trace = None
        if self.formulas:
            from cegis.runtime.mtl.monitor import robustness

            trace = self._trace(value, params)
            table = trace.table()
            scores = {
                name: float(robustness(formula, table, trace.dt)[0])
                for name, formula in zip(self.specs, self.formulas, strict=True)
            }
        else:
            scores = self._scores(value)
        for name, score in scores.items():
            if not math.isfinite(score):
                raise CegisError(f"the objective gave a robustness of {score} for {name}")
        return scores, trace

    def _scores(self, value: Any) -> dict[str, float]:
        if isinstance(value, Mapping):
            missing = [s for s in self.specs if s not in value]
            if missing:
                raise CegisError(f"the objective gave no robustness for {', '.join(missing)}")
            return {s: _number(value[s], s) for s in self.specs}
        if len(self.specs) != 1:
            raise CegisError(
                f"the objective must return a mapping of robustness by spec "
                f"({', '.join(self.specs)}), not {type(value).__name__}"
            )
        return {self.specs[0]: _number(value, self.specs[0])}

    def _trace(self, value: Any, params: Mapping[str, Value]) -> Trace:
        if isinstance(value, Trace):
            return value
        if not isinstance(value, Mapping):
            raise CegisError(
                f"the objective must return its signals (a mapping of names to arrays) for the "
                f"specs to judge, not {type(value).__name__}"
            )
        signals = {str(k): np.asarray(v, dtype=float) for k, v in value.items()}
        return Trace(self.dt, signals, params=dict(params))

    def describe(self) -> dict[str, Any]:
        """The objective by its import name, the specs, dt and the space (a resumed store must
        match all of it)."""
        from cegis.runtime.mtl.formula import to_text

        function = self.objective
        name = getattr(function, "__qualname__", type(function).__qualname__)
        return {
            "kind": "python",
            "objective": f"{getattr(function, '__module__', '')}.{name}",
            "specs": {
                s: (to_text(f) if self.formulas else None)
                for s, f in zip(self.specs, self.formulas or self.specs, strict=True)
            },
            "dt": self.dt if self.formulas else None,
            "space": [
                {"name": p.name, **asdict(p.distribution), "unit": p.unit, "scale": p.scale}
                for p in self.space.params
            ],
        }


def _number(value: Any, spec: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise CegisError(
            f"the objective must return a number for {spec}, not {type(value).__name__}"
        ) from None


@dataclass(frozen=True)
class Sample:
    """One evaluation: its parameters (declared units), its robustness (the least over the
    specs; NaN when it failed), the robustness of each spec, and why it failed."""

    index: int
    params: dict[str, Value]
    robustness: float
    values: dict[str, float]
    status: str = "ok"  # "ok", "error" or "timeout"
    error: str | None = None
    duration: float = 0.0  # s, the objective's own time
    trace: Trace | None = field(default=None, repr=False)  # a counterexample's signals

    @property
    def violated(self) -> bool:
        """A counterexample: some spec's robustness is negative."""
        return self.status == "ok" and any(v < 0 for v in self.values.values())


@dataclass
class FalsifyResult:
    """Every sample of a campaign, by index, and what it found."""

    samples: list[Sample]
    space: ParamSpace
    specs: tuple[str, ...]
    sampler: str
    seed: int
    budget: int
    batch: int
    elapsed: float  # s, the whole campaign
    stored: list[stores.Sample] = field(default_factory=list, repr=False)  # SI, as stored

    @property
    def counterexamples(self) -> list[Sample]:
        return [s for s in self.samples if s.violated]

    @property
    def errors(self) -> list[Sample]:
        return [s for s in self.samples if s.status != "ok"]

    @property
    def best(self) -> Sample | None:
        """The sample of least robustness (None when every evaluation failed)."""
        ran = [s for s in self.samples if s.status == "ok"]
        return min(ran, key=lambda s: s.robustness) if ran else None

    @property
    def verdict(self) -> str:
        """ "falsified", "not falsified", or "no verdict" (every evaluation failed)."""
        if self.counterexamples:
            return "falsified"
        return "not falsified" if self.best is not None else "no verdict"

    @cached_property
    def violation_rate(self) -> Rate:
        """Violations over the samples that ran, with a 95% Clopper-Pearson interval."""
        return violation_rate(self.stored)

    @cached_property
    def rules(self) -> list[str]:
        """Decision-tree rules separating counterexamples from safe samples, declared units."""
        return explain(self.stored, self.space, seed=self.seed)

    def to_pandas(self) -> pandas.DataFrame:
        """One row per sample: the parameters, `rho_<spec>` per spec, `robustness`, `violated`,
        `status`, `error`, `duration_s` (needs pandas: pip install pandas)."""
        try:
            import pandas
        except ImportError:
            raise CegisError("to_pandas needs pandas (pip install pandas)") from None
        rows = [
            {
                "index": s.index,
                **s.params,
                **{f"rho_{k}": s.values.get(k, math.nan) for k in self.specs},
                "robustness": s.robustness,
                "violated": s.violated,
                "status": s.status,
                "error": s.error,
                "duration_s": s.duration,
            }
            for s in self.samples
        ]
        return pandas.DataFrame(rows).set_index("index")

    def __str__(self) -> str:
        best = self.best
        shown_best = "none" if best is None else f"{best.robustness:.4g} at {best.params}"
        return (
            f"{self.verdict}: {len(self.samples)} samples, {len(self.counterexamples)} "
            f"counterexamples, {len(self.errors)} errors; best robustness {shown_best}"
        )


def falsify(
    objective: Callable[[dict[str, Value]], Any],
    space: Space,
    *,
    specs: Specs = None,
    dt: float = 1.0,
    sampler: str = "bayesian",
    budget: int = 100,
    seed: int = 0,
    batch: int = 8,
    workers: int = 1,
    executor: str | Engine = "local",
    timeout: float | None = None,
    store: str | Path | None = None,
    stop_at_first: bool = False,
    progress: bool | Callable[[Sample], None] = False,
    sampler_params: Mapping[str, Any] | None = None,
) -> FalsifyResult:
    """Search `space` for parameters where `objective` violates its specs.

    `objective(params)` gets a mapping of parameter values in their declared units and returns:
    - with `specs` None: the robustness, a number (negative: violated);
    - with `specs` a list of names: a mapping of robustness by those names;
    - with `specs` an MTL formula (text or Formula), or a mapping of names to formulas: the
      signals, a mapping of names to 1-D arrays sampled every `dt` seconds (or a Trace).
    An objective that raises, returns NaN or inf, or runs past `timeout` seconds makes that
    sample an error; the campaign goes on. `sampler`, `budget`, `seed` and `batch` mean what
    `cegis falsify`'s flags mean (the same seed and batch give the same points). `workers=1`
    runs in this process; more run in worker processes (`executor` "local") or on a Dask
    cluster ("dask", or a DaskEngine), with the same samples. `store` (a path) keeps every
    sample in the SQLite store `cegis falsify` writes; called again with the same arguments it
    continues that campaign. `stop_at_first` ends after the batch holding the first
    counterexample; `progress` shows a progress line (True) or calls a function per sample."""
    problem = _problem(objective, param_space(space), specs, dt)
    config = CampaignConfig(
        sampler=sampler,
        budget=budget,
        seed=seed,
        batch=batch,
        timeout=timeout,
        retries=0,
        sampler_params=dict(sampler_params or {}),
    )
    with stores.Store(":memory:" if store is None else store) as kept:
        campaign = Campaign(problem, config, kept, _listener(progress, problem, budget))
        campaign.prepare(resume=store is not None)  # a store of another campaign: refused now
        engine, owned = _engine(executor, workers, problem, timeout)
        try:
            result = campaign.run(engine, resume=store is not None, stop_when_found=stop_at_first)
        finally:
            if owned:
                engine.close()
            if hasattr(campaign.on_sample, "close"):
                campaign.on_sample.close()  # type: ignore[union-attr]
        samples = [
            _sample(problem, s, kept.trace(s.index) if problem.formulas and s.violated else None)
            for s in result.samples
        ]
    return FalsifyResult(
        samples,
        problem.space,
        problem.specs,
        sampler,
        seed,
        budget,
        batch,
        result.elapsed,
        result.samples,
    )


def _problem(objective: Any, space: ParamSpace, specs: Specs, dt: float) -> FunctionProblem:
    if not callable(objective):
        raise CegisError(f"the objective must be callable, not {type(objective).__name__}")
    if specs is None:
        return FunctionProblem(objective, space)
    from cegis.runtime.mtl.formula import Formula
    from cegis.runtime.mtl.monitor import as_formula
    from cegis.runtime.mtl.samples import check_dt

    if isinstance(specs, str | Formula):
        return FunctionProblem(objective, space, ("spec",), (as_formula(specs),), check_dt(dt))
    if isinstance(specs, Mapping):
        names = tuple(str(k) for k in specs)
        formulas = tuple(as_formula(f) for f in specs.values())
        return FunctionProblem(objective, space, names, formulas, check_dt(dt))
    names = tuple(specs)
    if not names or not all(isinstance(n, str) and n for n in names):
        raise CegisError("specs: give spec names (strings), an MTL formula, or a mapping of both")
    return FunctionProblem(objective, space, names)


def _engine(
    executor: str | Engine, workers: int, problem: FunctionProblem, timeout: float | None
) -> tuple[Engine, bool]:
    """The engine to run on, and whether it is ours to close."""
    if isinstance(executor, Engine):
        return executor, False
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise CegisError(f"workers must be a whole number of at least 1, not {workers!r}")
    if executor == "dask":
        return DaskEngine(None, workers), True
    if executor != "local":
        raise CegisError(f"unknown executor {executor!r}; choose local or dask, or an Engine")
    why = None if workers == 1 else _unportable(problem.objective)
    if workers > 1 and why is None:
        return LocalEngine(workers), True
    if why is not None:
        _warn(
            f"the objective cannot go to worker processes ({why}); running every sample in "
            "this process instead of on the workers asked for (results are the same)"
        )
    if timeout and threading.current_thread() is not threading.main_thread():
        _warn(
            "a timeout is enforced in this process only from its main thread; here an "
            "objective that hangs is not stopped (workers=2 or more would stop it)"
        )
    return InlineEngine(), True


def _warn(message: str) -> None:
    warnings.warn(f"cegis.falsify: {message}", RuntimeWarning, stacklevel=4)


def _unportable(objective: Any) -> str | None:
    """Why a spawned worker process could not get `objective`, or None if it can."""
    try:
        pickle.dumps(objective)
    except Exception as error:
        return f"it is not picklable: {error}"
    main = sys.modules.get("__main__")
    if getattr(objective, "__module__", None) == "__main__" and not getattr(main, "__file__", None):
        return "it is defined in an interactive session, which workers cannot import"
    return None


def _listener(
    progress: bool | Callable[[Sample], None], problem: FunctionProblem, budget: int
) -> Any:
    if progress is True:
        from cegis.runtime.falsify.progress import progress_for

        return progress_for(budget)
    if callable(progress):
        return lambda sample, fresh: progress(_sample(problem, sample, None))
    return None


def _sample(problem: FunctionProblem, sample: stores.Sample, trace: Trace | None) -> Sample:
    values = dict(sample.robustness)
    rho = min(values.values()) if sample.status == "ok" and values else math.nan
    return Sample(
        sample.index,
        shown(problem.space, sample.params),
        rho,
        values,
        sample.status,
        sample.error,
        sample.duration,
        trace,
    )
