"""How well the surrogate dynamics f_M over-approximate the simulator (`cegis identify`).

Episodes of the simulator (random world parameters from the scenario's distributions, random
controller parameters within their bounds, all from one seed) give transitions
alpha(x_S(i)) -> alpha(x_S(i+1)) under the applied control u(i). For each, f_M is integrated
over one step from alpha(x_S(i)) with u(i) held (RK4) and compared with alpha(x_S(i+1)). The
mismatch divided by the step is the disturbance w the surrogate needs in x' = f(x, u) + w.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from cegis.runtime.expr import evaluate
from cegis.runtime.scenario import Scenario
from cegis.runtime.sim.episode import EpisodeOptions, run_episode
from cegis.runtime.sim.sampling import sample_params
from cegis.runtime.trace import Trace

_RK4_SUBSTEPS = 4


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

    def to_json(self) -> dict:
        return {
            "episodes": self.episodes,
            "transitions": self.transitions,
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
    traces = []
    for i in range(episodes):
        params = sample_params(scenario.params, rng)
        gains = {p.name: float(rng.uniform(p.low, p.high)) for p in scenario.controller.params}
        if not random_gains:
            gains = scenario.controller.initial()
        traces.append(run_episode(scenario, params, gains, options))
        if progress:
            progress(i + 1, episodes)
    return traces


def one_step_disturbance(scenario: Scenario, traces: list[Trace]) -> dict[str, np.ndarray]:
    """Per state, w = (x(i+1) - f_M integrated over one step from x(i)) / dt, all transitions."""
    states = scenario.surrogate.state
    rhs = {d.state: d.rhs for d in scenario.surrogate.dynamics}
    now, after, env = _transitions(scenario, traces)
    dt = scenario.step
    h = dt / _RK4_SUBSTEPS
    x = {s: now[s].copy() for s in states}

    def derivative(point: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        with np.errstate(all="ignore"):
            return {
                s: np.broadcast_to(evaluate(rhs[s], {**env, **point}), now[s].shape) for s in states
            }

    for _ in range(_RK4_SUBSTEPS):
        k1 = derivative(x)
        k2 = derivative({s: x[s] + h / 2 * k1[s] for s in states})
        k3 = derivative({s: x[s] + h / 2 * k2[s] for s in states})
        k4 = derivative({s: x[s] + h * k3[s] for s in states})
        x = {s: x[s] + h / 6 * (k1[s] + 2 * k2[s] + 2 * k3[s] + k4[s]) for s in states}
    return {s: (after[s] - x[s]) / dt for s in states}


def _transitions(scenario: Scenario, traces: list[Trace]):
    """Stacked (x(i), x(i+1), environment of step i) over every trace's transitions."""
    states = scenario.surrogate.state
    now: dict[str, list[np.ndarray]] = {s: [] for s in states}
    after: dict[str, list[np.ndarray]] = {s: [] for s in states}
    env: dict[str, list[np.ndarray]] = {}
    for trace in traces:
        n = trace.length - 1
        for s in states:
            now[s].append(trace.signals[s][:-1])
            after[s].append(trace.signals[s][1:])
        values = {**trace.controls, **{k: p.values for k, p in trace.perception.items()}}
        values.update({k: np.full(n + 1, v) for k, v in trace.controller.items()})
        values.update(
            {k: np.full(n + 1, v) for k, v in trace.params.items() if not isinstance(v, str)}
        )
        for name, series in values.items():
            env.setdefault(name, []).append(np.asarray(series, dtype=float)[:-1])
    stack = lambda table: {k: np.concatenate(v) for k, v in table.items()}  # noqa: E731
    return stack(now), stack(after), stack(env)


def identify(
    scenario: Scenario,
    episodes: int = 20,
    seed: int = 0,
    options: EpisodeOptions | None = None,
    progress: Callable[[int, int], None] | None = None,
    random_gains: bool = True,
) -> Identification:
    """Sample the simulator and measure the surrogate dynamics' one-step mismatch."""
    traces = sample_traces(scenario, episodes, seed, options, progress, random_gains)
    return summarize(scenario, traces, seed)


def summarize(scenario: Scenario, traces: list[Trace], seed: int) -> Identification:
    """Per state: the one-step errors and the disturbance interval the transitions need,
    checked against the declared one (none declared counts as [0, 0])."""
    w = one_step_disturbance(scenario, traces)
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
    transitions = sum(t.length - 1 for t in traces)
    return Identification(transitions, len(traces), seed, tuple(fits))
