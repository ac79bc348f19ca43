"""Problems a campaign can falsify: a scenario's closed loop, and the chasing-cars benchmarks."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cegis.runtime.falsify import chasing_cars, synthetic
from cegis.runtime.inputs import input_digests, scenario_sha256
from cegis.runtime.scenario import Param, ParamSpace, Range, Scenario, Value
from cegis.runtime.trace import Trace


@dataclass(frozen=True)
class ScenarioProblem:
    """The real closed loop: simulator + perception + the controller at fixed parameters (SI),
    judged by the scenario's phi_S specs. `camera_size` (width, height) and `horizon` (s)
    override the scenario's for quick, low-resolution campaigns."""

    scenario: Scenario
    controller: Mapping[str, float]
    camera_size: tuple[int, int] | None = None
    horizon: float | None = None

    @property
    def space(self) -> ParamSpace:
        return self.scenario.params

    @property
    def specs(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.scenario.specs)

    def evaluate(self, params: Mapping[str, Value]) -> tuple[dict[str, float], Trace | None]:
        from cegis.runtime.mtl.monitor import evaluate_specs
        from cegis.runtime.sim.episode import EpisodeOptions, run_episode

        options = EpisodeOptions(camera_size=self.camera_size, horizon=self.horizon)
        trace = run_episode(self.scenario, dict(params), dict(self.controller), options)
        return dict(evaluate_specs(self.scenario.specs, trace)), trace

    def describe(self) -> dict[str, Any]:
        """Path and content digest of the .scn file, the digests of every file the scenario
        reads (its imports, its perception modules' data), controller, specs, episode options."""
        return {
            "kind": "scenario",
            "scenario": str(Path(self.scenario.source).resolve()),
            "sha256": scenario_sha256(self.scenario),
            "inputs": input_digests(self.scenario),
            "name": self.scenario.name,
            "controller": dict(self.controller),
            "specs": list(self.specs),
            "camera_size": list(self.camera_size) if self.camera_size else None,
            "horizon": self.horizon,
        }


@dataclass(frozen=True)
class ChasingCarsProblem:
    """ARCH-COMP chasing cars, one of CC1..CC5 (see chasing_cars): 40 inputs in [0, 1]."""

    spec: str = "CC1"

    def __post_init__(self) -> None:
        if self.spec not in chasing_cars.SPECS:
            raise ValueError(f"unknown chasing-cars spec {self.spec!r}")

    @property
    def space(self) -> ParamSpace:
        return ParamSpace(tuple(Param(n, Range(0.0, 1.0)) for n in chasing_cars.input_names()))

    @property
    def specs(self) -> tuple[str, ...]:
        return (self.spec,)

    def evaluate(self, params: Mapping[str, Value]) -> tuple[dict[str, float], Trace | None]:
        inputs = [float(params[n]) for n in chasing_cars.input_names()]
        y = chasing_cars.simulate(inputs)
        rho = float(chasing_cars.SPECS[self.spec](y)[0])
        trace = Trace(
            dt=chasing_cars.DT,
            signals={f"y{i + 1}": np.asarray(y[i]) for i in range(5)},
            params=dict(params),
        )
        return {self.spec: rho}, trace

    def describe(self) -> dict[str, Any]:
        return {"kind": "chasing_cars", "spec": self.spec}


@dataclass(frozen=True)
class SyntheticProblem:
    """A classic test function with a small violation region (see synthetic): inputs u_1..u_d
    in [0, 1], one spec named after the function."""

    name: str = "branin"

    def __post_init__(self) -> None:
        if self.name not in synthetic.PROBLEMS:
            raise ValueError(f"unknown synthetic problem {self.name!r}")

    @property
    def space(self) -> ParamSpace:
        dim = synthetic.PROBLEMS[self.name][1]
        return ParamSpace(tuple(Param(f"u{i + 1}", Range(0.0, 1.0)) for i in range(dim)))

    @property
    def specs(self) -> tuple[str, ...]:
        return (self.name,)

    def evaluate(self, params: Mapping[str, Value]) -> tuple[dict[str, float], Trace | None]:
        u = [float(params[n]) for n in self.space.names]
        return {self.name: synthetic.robustness(self.name, u)}, None

    def describe(self) -> dict[str, Any]:
        return {"kind": "synthetic", "name": self.name}
