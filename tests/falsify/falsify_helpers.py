"""Problems for the campaign tests, importable by spawned workers (the tests put this folder on
sys.path): a quick 2-d black box, deliberately faulty ones, and a slow wrapper for kill tests.
Only light modules are imported at the top, so a fresh worker starts quickly."""

from __future__ import annotations

import os
import signal
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from cegis.runtime.falsify.problems import ChasingCarsProblem
from cegis.runtime.scenario import Options, Param, ParamSpace, Range
from cegis.runtime.trace import Trace


@dataclass(frozen=True)
class Bowl:
    """rho = distance of (x, y) from a target, minus 0.1: violated near (0.8, colour-dependent)."""

    @property
    def space(self) -> ParamSpace:
        return ParamSpace(
            (
                Param("x", Range(0.0, 10.0), "m"),
                Param("colour", Options(("red", "green", "blue"))),
            )
        )

    @property
    def specs(self) -> tuple[str, ...]:
        return ("near", "far")

    def evaluate(self, params: Mapping[str, Any]) -> tuple[dict[str, float], Trace | None]:
        x = float(params["x"])
        target = {"red": 8.0, "green": 2.0, "blue": 5.0}[params["colour"]]
        trace = Trace(dt=1.0, signals={"x": np.array([x, x])}, params=dict(params))
        return {"near": abs(x - target) - 0.3, "far": 9.5 - x}, trace

    def describe(self) -> dict[str, Any]:
        return {"kind": "bowl"}


@dataclass(frozen=True)
class Faulty:
    """x in [0, 1]: raises for x < 0.1, hangs for 0.1 <= x < 0.15, kills its worker process for
    0.15 <= x < 0.2; otherwise rho = x - 0.5."""

    hang: float = 60.0

    @property
    def space(self) -> ParamSpace:
        return ParamSpace((Param("x", Range(0.0, 1.0)),))

    @property
    def specs(self) -> tuple[str, ...]:
        return ("spec",)

    def evaluate(self, params: Mapping[str, Any]) -> tuple[dict[str, float], Trace | None]:
        x = float(params["x"])
        if x < 0.1:
            raise RuntimeError("broken episode")
        if x < 0.15:
            time.sleep(self.hang)
        if x < 0.2:
            os._exit(3)
        return {"spec": x - 0.5}, None

    def describe(self) -> dict[str, Any]:
        return {"kind": "faulty"}


@dataclass(frozen=True)
class Stuck:
    """x in [0, 1]: for x < 0.3 the episode blocks the alarm signal and hangs, as a simulator
    stuck in native code would; otherwise rho = x - 0.5."""

    @property
    def space(self) -> ParamSpace:
        return ParamSpace((Param("x", Range(0.0, 1.0)),))

    @property
    def specs(self) -> tuple[str, ...]:
        return ("spec",)

    def evaluate(self, params: Mapping[str, Any]) -> tuple[dict[str, float], Trace | None]:
        x = float(params["x"])
        if x < 0.3:
            signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGALRM])
            time.sleep(120)
        return {"spec": x - 0.5}, None

    def describe(self) -> dict[str, Any]:
        return {"kind": "stuck"}


@dataclass(frozen=True)
class Slow:
    """Another problem, `delay` seconds slower per episode."""

    inner: Any
    delay: float

    @property
    def space(self) -> ParamSpace:
        return self.inner.space

    @property
    def specs(self) -> tuple[str, ...]:
        return self.inner.specs

    def evaluate(self, params: Mapping[str, Any]) -> tuple[dict[str, float], Trace | None]:
        time.sleep(self.delay)
        return self.inner.evaluate(params)

    def describe(self) -> dict[str, Any]:
        return {"kind": "slow", "inner": self.inner.describe()}


KILL_CONFIG = {"sampler": "bayesian", "budget": 40, "seed": 7, "batch": 4}


def kill_problem(delay: float) -> Slow:
    return Slow(ChasingCarsProblem("CC3"), delay)


def drive(out: str, delay: float, resume: bool) -> None:
    """The campaign the kill-and-resume test runs in a subprocess."""
    from cegis.runtime.falsify.campaign import Campaign, CampaignConfig
    from cegis.runtime.falsify.executors import LocalEngine
    from cegis.runtime.falsify.store import Store

    with LocalEngine(2) as engine, Store(out) as store:
        config = CampaignConfig(**KILL_CONFIG)
        Campaign(kill_problem(delay), config, store).run(engine, resume=resume)


if __name__ == "__main__":
    drive(sys.argv[1], float(sys.argv[2]), sys.argv[3] == "resume")
