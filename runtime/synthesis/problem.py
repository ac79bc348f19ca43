"""The synthesis problem of one scenario: what the controller chooses and what the adversary does.

The controller chooses p in the template's box. The adversary chooses, for each closed loop of
the surrogate,
- the initial state x_M(0) in X_M^0: the `init` equations over the parameters they read, each
  parameter anywhere in its support (a range or a truncated normal's [low, high]; an option);
- the perception value inside h_M(x) at each step: for an output with an E term and a learned
  model, a position in the band of one cluster whose domain holds x, or +inf where a miss region
  allows it; without a model (or outside every cluster and miss region) the error is 0;
- with `disturbance worst` or `random`, w(i) inside the declared box of each state's dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.expr import free_names
from cegis.runtime.mtl.formula import Spec
from cegis.runtime.scenario import (
    ControllerParam,
    Options,
    Param,
    Scenario,
    SynthesizeSettings,
)
from cegis.runtime.surrogate.error_model import ErrorModel, OutputModel


@dataclass(frozen=True)
class Problem:
    """A scenario's surrogate, its learned error model and the synthesis settings, checked."""

    scenario: Scenario
    settings: SynthesizeSettings
    controller: tuple[ControllerParam, ...]  # the box p lies in
    continuous: tuple[Param, ...]  # parameters of X_M^0 that range over an interval
    categorical: tuple[Param, ...]  # parameters of X_M^0 that take one of their options
    models: dict[str, OutputModel]  # outputs whose error can be other than 0
    disturbance: dict[str, tuple[float, float]]  # state -> declared box (worst or random only)

    @property
    def specs(self) -> tuple[Spec, ...]:
        return self.scenario.surrogate.specs

    @property
    def samples(self) -> int:
        return self.scenario.steps

    @property
    def choice_steps(self) -> int:
        """Perception choices per trace: one per sample (`step`) or one for all (`episode`)."""
        return self.samples if self.settings.perception == "step" else 1

    @property
    def low(self) -> np.ndarray:
        return np.array([p.low for p in self.controller])

    @property
    def high(self) -> np.ndarray:
        return np.array([p.high for p in self.controller])

    def to_box(self, unit: np.ndarray) -> np.ndarray:
        """Controller values (SI) at points of the unit cube [..., k]."""
        return self.low + np.asarray(unit) * (self.high - self.low)

    def to_unit(self, values: np.ndarray) -> np.ndarray:
        """The unit-cube point of controller values (a degenerate side maps to 0)."""
        span = self.high - self.low
        return np.where(span > 0, (np.asarray(values) - self.low) / np.where(span > 0, span, 1), 0)

    def support(self) -> tuple[np.ndarray, np.ndarray]:
        """[low], [high] of the continuous parameters of X_M^0 (SI)."""
        low = np.array([p.distribution.low for p in self.continuous])  # type: ignore[union-attr]
        high = np.array([p.distribution.high for p in self.continuous])  # type: ignore[union-attr]
        return low, high


def compile_problem(
    scenario: Scenario, model: ErrorModel | None, settings: SynthesizeSettings
) -> Problem:
    """Check `model` against the scenario's perceive block and gather the adversary's choices."""
    surrogate = scenario.surrogate
    if not surrogate.specs:
        raise CegisError(f"scenario {scenario.name}: the surrogate requires no spec (phi_M)")
    if not scenario.controller.params:
        raise CegisError(f"controller {scenario.controller.name} has no parameter to synthesize")
    read = set().union(*(free_names(e) for e in surrogate.initial.values()))
    used = [p for p in scenario.params.params if p.name in read]
    for p in used:
        if isinstance(p.distribution, Options) and any(
            isinstance(v, str) for v in p.distribution.values
        ):
            raise CegisError(f"parameter {p.name}: the surrogate's init reads an option name")
    models = _models(scenario, model)
    disturbance = {}
    if settings.disturbance != "nominal":
        disturbance = {d.state: d.disturbance for d in surrogate.dynamics if d.disturbance}
    return Problem(
        scenario=scenario,
        settings=settings,
        controller=scenario.controller.params,
        continuous=tuple(p for p in used if not isinstance(p.distribution, Options)),
        categorical=tuple(p for p in used if isinstance(p.distribution, Options)),
        models=models,
        disturbance=disturbance,
    )


def _models(scenario: Scenario, model: ErrorModel | None) -> dict[str, OutputModel]:
    """The model's outputs, each checked to be an E term of the scenario with the same inputs."""
    if model is None:
        return {}
    relations = {r.output: r for r in scenario.surrogate.perceive}
    with_error = {name: r for name, r in relations.items() if r.error_inputs is not None}
    out = {}
    for name, output in model.outputs.items():
        if name not in with_error:
            known = ", ".join(sorted(with_error)) or "none"
            raise CegisError(
                f"the error model is for output {name!r}, which has no E(...) term in scenario "
                f"{scenario.name} (outputs with one: {known}): a model of another scenario?"
            )
        expected = with_error[name].error_inputs
        if tuple(output.inputs) != expected:
            raise CegisError(
                f"the error model of {name} reads E({', '.join(output.inputs)}), scenario "
                f"{scenario.name} declares E({', '.join(expected or ())})"
            )
        if output.clusters or output.miss_regions:
            out[name] = output
    return out
