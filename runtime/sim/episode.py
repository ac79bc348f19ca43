"""One closed-loop episode on the simulator: x_S(i+1) = f_S(x_S(i), u(i)), y(i) = h_S(x_S(i)),
u(i) = pi(p, y(i), z(i)), sampled every scenario step for the horizon, returned as a Trace. A
controller with state starts every episode from z(0) and updates z once per step, after the law.

Every scenario expression (agent properties, world properties, alpha, observe, the controller
law) is evaluated with `cegis.runtime.expr.evaluate`; nothing from a file is executed. The world is
rebuilt from scratch in this process's one PyBullet client (`resetSimulation`), so an episode is
bit-for-bit reproducible and any number of them can run in one process.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.expr import evaluate
from cegis.runtime.registry import load_factory, registry
from cegis.runtime.scenario import Scenario, Value
from cegis.runtime.sim import client
from cegis.runtime.sim.camera import CameraSpec, Frame
from cegis.runtime.sim.perception.base import PerceptionModule, Sensors
from cegis.runtime.sim.world import AgentSetup, World
from cegis.runtime.surrogate.rollout import (
    advance_state,
    apply_law,
    check_controls,
    control_names,
    initial_state,
    law_names,
)
from cegis.runtime.trace import PerceptionTrace, Trace, numeric


@dataclass(frozen=True)
class EpisodeOptions:
    """Knobs that do not change the scenario: a camera size for every camera (tests and quick
    runs), a shorter horizon (s), and a callback that sees each step's camera frame."""

    camera_size: tuple[int, int] | None = None
    horizon: float | None = None
    on_frame: Callable[[Frame], None] | None = None  # sees the first camera's frame each step


def run_episode(
    scenario: Scenario,
    params: Mapping[str, Value],
    controller: Mapping[str, float],
    options: EpisodeOptions | None = None,
) -> Trace:
    """Simulate `scenario` with world parameters `params` (complete, SI) and controller
    parameters `controller` (SI; missing ones take their initial values)."""
    options = options or EpisodeOptions()
    gains = controller_values(scenario, controller)
    session = Episode(scenario, dict(params), options)
    return session.run(gains)


def controller_values(scenario: Scenario, controller: Mapping[str, float]) -> dict[str, float]:
    """The controller parameters: `controller` checked against the template, initial values for
    the ones not given."""
    template = scenario.controller
    values = template.initial()
    for name, value in controller.items():
        if name not in values:
            known = ", ".join(template.param_names) or "none"
            raise CegisError(f"controller {template.name} has no parameter {name!r} ({known})")
        values[name] = float(value)
    return values


class Episode:
    """A built world with its perception modules, ready to run one closed loop."""

    def __init__(self, scenario: Scenario, params: dict[str, Value], options: EpisodeOptions):
        self.scenario = scenario
        self.params = params
        self.options = options
        info = _lookup(registry().worlds, scenario.world.name, "world")
        world_class = load_factory(info.factory)
        cid = client.reset(world_class.physics_dt)
        properties = {k: _scalar(evaluate(e, params)) for k, e in scenario.world.properties.items()}
        self.world: World = world_class(cid, properties, agent_setups(scenario, params))
        self.ego = self.world.ego_name
        self.actuators = control_names(scenario)
        self.modules = [
            (binding.output, binding.module, self._module(binding.module, binding.options))
            for binding in scenario.perception
        ]

    def _module(self, name: str, option_exprs: Mapping) -> PerceptionModule:
        info = _lookup(registry().perception, name, "perception module")
        values = {k: float(_scalar(evaluate(e, self.params))) for k, e in option_exprs.items()}
        module = load_factory(info.factory)(values)
        if module.camera is not None and self.options.camera_size is not None:
            module.camera = module.camera.resized(*self.options.camera_size)
        module.reset()
        return module

    def run(self, gains: dict[str, float]) -> Trace:
        scenario = self.scenario
        horizon = scenario.horizon if self.options.horizon is None else self.options.horizon
        steps = int(round(horizon / scenario.step)) + 1
        observed: dict[str, list[float]] = {}
        estimates: dict[str, list[float]] = {output: [] for output, _, _ in self.modules}
        template = scenario.controller
        controls: dict[str, list[float]] = {name: [] for name in law_names(template)}
        with np.errstate(all="ignore"):
            state = {k: float(v) for k, v in initial_state(template, gains).items()}
        for i in range(steps):
            observables = self.world.observables()
            for name, value in observables.items():
                observed.setdefault(name, []).append(value)
            frames: dict[CameraSpec, Frame] = {}
            env: dict[str, float] = {**gains, **state}
            for output, _, module in self.modules:
                frame = None
                if module.camera is not None:
                    if module.camera not in frames:
                        frames[module.camera] = self.world.render(module.camera)
                    frame = frames[module.camera]
                value = float(module.estimate(Sensors(frame, observables, self.ego)))
                estimates[output].append(value)
                env[output] = value
            if self.options.on_frame is not None and frames:
                self.options.on_frame(next(iter(frames.values())))
            with np.errstate(all="ignore"):
                values = {k: float(v) for k, v in apply_law(template, env).items()}
            for name, value in (*values.items(), *state.items()):
                controls[name].append(value)
            check_controls(values, self.actuators, i * scenario.step)
            if i + 1 < steps:
                with np.errstate(all="ignore"):
                    state = {k: float(v) for k, v in advance_state(template, env).items()}
                self.world.apply(values)
                self.world.advance(scenario.step)
        return self._trace(observed, estimates, controls, gains)

    def _trace(self, observed, estimates, controls, gains) -> Trace:
        scenario = self.scenario
        table = {name: np.asarray(values, dtype=float) for name, values in observed.items()}
        env = {**table, **numeric(self.params)}
        n = len(next(iter(table.values())))
        signals: dict[str, np.ndarray] = {}
        with np.errstate(all="ignore"):
            for state, expr in scenario.surrogate.alpha.items():
                signals[state] = _series(evaluate(expr, env), n)
            for name, expr in scenario.observe.items():
                signals[name] = _series(evaluate(expr, env), n)
        perception = {}
        for output, module_name, _ in self.modules:
            truth = scenario.truth_of(output)
            if truth in signals:
                true_values = signals[truth]
            else:
                estimated = registry().perception[module_name].estimates
                key = estimated if "." in estimated else f"{self.ego}.{estimated}"
                true_values = table.get(key, np.full(n, math.nan))
            perception[output] = PerceptionTrace(
                truth,
                np.asarray(estimates[output], dtype=float),
                np.asarray(true_values, dtype=float),
            )
        return Trace(
            dt=scenario.step,
            signals=signals,
            observables=table,
            perception=perception,
            controls={k: np.asarray(v, dtype=float) for k, v in controls.items()},
            params=dict(self.params),
            controller=dict(gains),
        )


def agent_setups(scenario: Scenario, params: Mapping[str, Value]) -> list[AgentSetup]:
    """The scenario's agents with their property and placement expressions evaluated."""
    setups = []
    for agent in scenario.agents:
        properties = {k: _scalar(evaluate(e, params)) for k, e in agent.properties.items()}
        placement = None
        if agent.placement is not None:
            distance = float(_scalar(evaluate(agent.placement.distance, params)))
            placement = (agent.placement.relation, agent.placement.reference, distance)
        setups.append(AgentSetup(agent.name, agent.kind, properties, placement))
    return setups


def _lookup(table: Mapping, name: str, what: str):
    try:
        return table[name]
    except KeyError:
        known = ", ".join(sorted(table)) or "none"
        raise CegisError(f"unknown {what} {name!r} (registered: {known})") from None


def _scalar(value) -> Value:
    return value if isinstance(value, str) else float(np.asarray(value, dtype=float))


def _series(value, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
