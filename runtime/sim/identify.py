"""How well the surrogate dynamics f_M over-approximate the simulator (`cegis identify`).

Episodes of the simulator (random world parameters from the scenario's distributions, random
controller parameters uniform in their declared box, all from one seed) give transitions
alpha(x_S(i)) -> alpha(x_S(i+1)) under the applied control u(i). For each, f_M is integrated
over one step from alpha(x_S(i)) with u(i) held (the surrogate's one step, RK4: see
cegis.runtime.surrogate.rollout) and compared with alpha(x_S(i+1)). The
mismatch divided by the step is the disturbance w the surrogate needs in x' = f(x, u) + w.

The region sampled is, by default, the safe set of phi_M: the state invariants `always P` among
the surrogate's specs. A trace counts up to its first step outside them, because from there on
phi_M is already violated and the surrogate's behaviour no longer decides anything (a car whose
lane detector failed and that left the road is not a kinematic bicycle on the road any more).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cegis.runtime.cube import CubeEncoding
from cegis.runtime.mtl.formula import Formula
from cegis.runtime.mtl.formula import to_text as formula_text
from cegis.runtime.scenario import Scenario
from cegis.runtime.sim.episode import EpisodeOptions, run_episode
from cegis.runtime.surrogate.rollout import integrate
from cegis.runtime.surrogate.safe_set import counted, safe_set
from cegis.runtime.trace import Trace, numeric


@dataclass(frozen=True)
class StateFit:
    """One state's one-step mismatch (state units) and the disturbance (units/s) it needs."""

    state: str
    max_error: float
    p99_error: float
    needed: tuple[float, float]  # smallest [low, high] covering every transition's w
    declared: tuple[float, float] | None
    outside: int  # transitions whose w lies outside the declared interval

    @property
    def holds(self) -> bool:
        return self.declared is not None and self.outside == 0


@dataclass(frozen=True)
class Identification:
    transitions: int
    episodes: int
    seed: int
    states: tuple[StateFit, ...]
    region: str = "everywhere"  # where transitions were counted (see `safe_set`)
    excluded: int = 0  # transitions left out: at or after a trace's first exit from the region

    def to_json(self) -> dict:
        return {
            "episodes": self.episodes,
            "transitions": self.transitions,
            "excluded_transitions": self.excluded,
            "region": self.region,
            "seed": self.seed,
            "states": {
                s.state: {
                    "max_error": s.max_error,
                    "p99_error": s.p99_error,
                    "needed_disturbance": list(s.needed),
                    "declared_disturbance": list(s.declared) if s.declared else None,
                    "outside_declared": s.outside,
                }
                for s in self.states
            },
        }


def sample_traces(
    scenario: Scenario,
    episodes: int,
    seed: int,
    options: EpisodeOptions | None = None,
    progress: Callable[[int, int], None] | None = None,
    random_gains: bool = True,
) -> list[Trace]:
    """`episodes` simulator traces with random parameters and controller gains (uniform in
    their bounds, or the template's initial values)."""
    rng = np.random.default_rng(seed)
    cube = CubeEncoding(scenario.params)  # uniform in the cube: draws from the distributions
    traces = []
    for i in range(episodes):
        (params,) = cube.decode_all(cube.snap(rng.random((1, cube.dim))))  # rng shared with gains
        gains = {p.name: float(rng.uniform(p.low, p.high)) for p in scenario.controller.params}
        if not random_gains:
            gains = scenario.controller.initial()
        traces.append(run_episode(scenario, params, gains, options))
        if progress:
            progress(i + 1, episodes)
    return traces


def region_text(scenario: Scenario, restrict: bool = True) -> str:
    """A one-line description of where `identify` counts transitions."""
    invariants = safe_set(scenario) if restrict else ()
    if not invariants:
        return "everywhere"
    return "safe set of phi_M: " + " and ".join(formula_text(f) for f in invariants)


def one_step_disturbance(
    scenario: Scenario, traces: list[Trace], restrict: bool = False
) -> dict[str, np.ndarray]:
    """Per state, w = (x(i+1) - f_M integrated over one step from x(i)) / dt, over every
    transition (with `restrict`, only those before a trace first leaves phi_M's safe set)."""
    states = scenario.surrogate.state
    now, after, env = _transitions(scenario, traces, safe_set(scenario) if restrict else ())
    with np.errstate(all="ignore"):
        x = integrate(scenario.surrogate.dynamics, now, env, scenario.step)
    return {s: (after[s] - x[s]) / scenario.step for s in states}


def _transitions(scenario: Scenario, traces: list[Trace], invariants: tuple[Formula, ...]):
    """Stacked (x(i), x(i+1), environment of step i) over the counted transitions."""
    states = scenario.surrogate.state
    now: dict[str, list[np.ndarray]] = {s: [] for s in states}
    after: dict[str, list[np.ndarray]] = {s: [] for s in states}
    env: dict[str, list[np.ndarray]] = {}
    for trace in traces:
        n = counted(scenario, trace, invariants)
        for s in states:
            now[s].append(trace.signals[s][:n])
            after[s].append(trace.signals[s][1 : n + 1])
        values = {**trace.controls, **{k: p.values for k, p in trace.perception.items()}}
        values.update({k: np.full(n + 1, v) for k, v in trace.controller.items()})
        values.update({k: np.full(n + 1, v) for k, v in numeric(trace.params).items()})
        for name, series in values.items():
            env.setdefault(name, []).append(np.asarray(series, dtype=float)[:n])
    stack = lambda table: {k: np.concatenate(v) for k, v in table.items()}  # noqa: E731
    return stack(now), stack(after), stack(env)


def identify(
    scenario: Scenario,
    episodes: int = 20,
    seed: int = 0,
    options: EpisodeOptions | None = None,
    progress: Callable[[int, int], None] | None = None,
    random_gains: bool = True,
    restrict: bool = True,
) -> Identification:
    """Sample the simulator and measure the surrogate dynamics' one-step mismatch (within
    phi_M's safe set unless `restrict` is off)."""
    traces = sample_traces(scenario, episodes, seed, options, progress, random_gains)
    return summarize(scenario, traces, seed, restrict)


def summarize(
    scenario: Scenario, traces: list[Trace], seed: int, restrict: bool = True
) -> Identification:
    """Per state: the one-step errors and the disturbance interval the counted transitions
    need, checked against the declared one (none declared counts as [0, 0])."""
    w = one_step_disturbance(scenario, traces, restrict)
    declared = {d.state: d.disturbance for d in scenario.surrogate.dynamics}
    fits = []
    for state in scenario.surrogate.state:
        values = w[state][np.isfinite(w[state])]
        if values.size == 0:
            values = np.zeros(1)
        error = np.abs(values) * scenario.step
        bound = declared.get(state)
        low, high = bound if bound is not None else (0.0, 0.0)
        slack = 1e-9 * max(1.0, abs(low), abs(high))
        outside = int(np.sum((values < low - slack) | (values > high + slack)))
        needed = (float(min(values.min(), 0.0)), float(max(values.max(), 0.0)))
        fits.append(
            StateFit(
                state, float(error.max()), float(np.percentile(error, 99)), needed, bound, outside
            )
        )
    invariants = safe_set(scenario) if restrict else ()
    transitions = sum(counted(scenario, t, invariants) for t in traces)
    excluded = sum(t.length - 1 for t in traces) - transitions
    region = region_text(scenario, restrict)
    return Identification(transitions, len(traces), seed, tuple(fits), region, excluded)
