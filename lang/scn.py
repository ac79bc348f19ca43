"""Check a .scn file against the registry and its imported .mtl files; compile it to a Scenario.

The checks follow the paper's problem statement: a parameter space with well-formed ranges; a
registered world, agents and perception modules; a controller template whose outputs are ego
actuators; a surrogate model whose every state has alpha, an initial value and an ODE with
consistent units; specs phi_S (on the simulator) and phi_M (on the surrogate) that exist and read
only signals the scenario defines.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from cegis.diagnostics import Span
from cegis.lang import ast
from cegis.lang.exprs import Type
from cegis.lang.scn_base import ImportLoader, keyword, top
from cegis.lang.scn_control import ControllerChecks
from cegis.lang.scn_settings import SETTINGS, settings
from cegis.lang.scn_surrogate import SurrogateChecks
from cegis.lang.scn_world import DISTRIBUTIONS, WorldChecks
from cegis.runtime import scenario as sc

SINGLE = (
    ast.ScenarioDecl,
    ast.WorldDecl,
    ast.StepDecl,
    ast.TerminateDecl,
    ast.ControllerDecl,
    ast.SurrogateDecl,
)

__all__ = ["DISTRIBUTIONS", "ImportLoader", "ScnChecker"]


class ScnChecker(WorldChecks, ControllerChecks, SurrogateChecks):
    """One pass over a parsed .scn file; `scenario` holds the result when there is no error."""

    # ------------------------------------------------------------ driver

    def check(self, tree: ast.ScnFile) -> None:
        """Check every statement, in the order each needs the others' declarations, and build
        the Scenario when nothing failed."""
        first, statements = self._singles(tree)
        of = lambda kind: [s for s in statements if isinstance(s, kind)]  # noqa: E731

        scenario = first.get(ast.ScenarioDecl)
        if scenario is not None:
            self.ctx.declare(
                scenario.name.name, "scenario", scenario.name.span, f"scenario {scenario.name.name}"
            )
        for node in of(ast.ImportDecl):
            self._import(node)
        for node in of(ast.ParamDecl):
            self._param(node)
        world = first.get(ast.WorldDecl)
        if world is not None:
            self._world(world)
        step = self._time(first.get(ast.StepDecl), "the step")
        horizon = self._time(first.get(ast.TerminateDecl), "the horizon")
        if step is not None:
            step = self._physics_step(first[ast.StepDecl].value.span, step)
        if step is not None and horizon is not None:
            horizon = self._episode(first[ast.TerminateDecl].value.span, step, horizon)
        for node in of(ast.AgentDecl):
            self._agent(node)
        for node in of(ast.PerceptionDecl):
            self._perception(node)
        controller = self._controller(first.get(ast.ControllerDecl))
        for node in of(ast.ObserveDecl):
            self._observe(node)
        surrogate = self._surrogate(first.get(ast.SurrogateDecl))
        phi_s = self._require_all(of(ast.RequireDecl), step, horizon, surrogate is not None)
        units = {"learn": {"bound": self._learned_unit(surrogate)}}
        falsify, synthesize, learn, certify = (
            settings(self.ctx, of(ast.SettingsDecl), kind, cls, units.get(kind))
            for kind, cls in SETTINGS.items()
        )
        self._missing(first, bool(of(ast.RequireDecl)))
        self._unused()
        if self.ctx.failed:
            return
        assert world is not None and step is not None and horizon is not None
        assert controller is not None and surrogate is not None and scenario is not None
        self.scenario = sc.Scenario(
            name=scenario.name.name,
            source=Path(self.ctx.file),
            world=self.world,
            step=step,
            horizon=horizon,
            params=sc.ParamSpace(tuple(p for p, _, _ in self.params.values())),
            agents=tuple(a for a, _ in self.agents.values()),
            perception=tuple(b for b, _, _ in self.outputs.values()),
            controller=controller,
            surrogate=surrogate,
            specs=phi_s,
            observe={n: e for n, (e, _, _) in self.observe.items()},
            signal_units={n: u for n, (u, _, _) in self.signals.items()},
            falsify=falsify,
            synthesize=synthesize,
            learn=learn,
            certify=certify,
        )

    def _learned_unit(self, surrogate: sc.Surrogate | None) -> tuple[Type | None, str]:
        """The unit learn's `bound` is in: that of the outputs with an `E(...)` term, if they
        share one; None and why not otherwise."""
        learned = (
            [r.output for r in surrogate.perceive if r.error_inputs is not None]
            if surrogate
            else []
        )
        types = {name: self.outputs[name][1] for name in learned if name in self.outputs}
        shown = ", ".join(f"{name}: {t.show()}" for name, t in types.items())
        dims = {t.dim for t in types.values()}
        if not types or len(dims) > 1 or any(t.kind != "dim" for t in types.values()):
            return None, shown or "no output has an E(...) term"
        return next(iter(types.values())), f"the unit of {', '.join(types)}"

    def _singles(self, tree: ast.ScnFile) -> tuple[dict[type, Any], list[Any]]:
        """The first statement of each kind a scenario has once (E502 for a second one), and
        the statements to check: all but those seconds."""
        first: dict[type, Any] = {}
        for statement in tree.statements:
            kind = type(statement)
            if kind in SINGLE:
                if kind in first:
                    self.ctx.error(
                        statement.span,
                        "E502",
                        f"a second {keyword(statement)!r} statement",
                        f"the first is at line {first[kind].span.line}",
                    )
                    continue
                first[kind] = statement
        statements = [
            s for s in tree.statements if type(s) not in SINGLE or first.get(type(s)) is s
        ]
        return first, statements

    def _missing(self, first: dict[type, Any], requires: bool) -> None:
        """The errors for what every scenario needs and this one lacks."""
        missing = [
            (ast.ScenarioDecl, "scenario NAME"),
            (ast.WorldDecl, "world NAME"),
            (ast.StepDecl, "step 50 ms"),
            (ast.TerminateDecl, "terminate after 4 s"),
            (ast.ControllerDecl, "controller NAME(p in [lo, hi] = init, ...)"),
            (ast.SurrogateDecl, "surrogate"),
        ]
        for kind, example in missing:
            if kind not in first:
                self.ctx.error(
                    top(self.ctx),
                    "E501",
                    f"the scenario has no {example.split()[0]!r} statement",
                    f"add `{example}`",
                )
        if "ego" not in self.names:
            self.ctx.error(
                top(self.ctx),
                "E503",
                "the scenario has no agent named 'ego'",
                "add `ego = new Car with ...`",
            )
        if not requires:
            self.ctx.error(
                top(self.ctx),
                "E509",
                "the scenario requires no spec",
                "add `require SPEC, ...` (phi_S)",
            )

    def _physics_step(self, span: Span, step: float) -> float | None:
        """The step, if the world can advance by it: at least one of its physics steps (a
        shorter one would run a whole physics step per control step), and a warning when it is
        not a whole number of them (the world advances by the nearest whole number)."""
        if self.world_info is None:
            return step
        dt = self.world_info.physics_dt
        if step < dt * (1 - 1e-9):
            self.ctx.error(
                span,
                "E406",
                f"the step must be at least the world's physics step ({dt * 1e3:.4g} ms), "
                f"not {step * 1e3:g} ms",
            )
            return None
        ratio = step / dt
        if ratio < 1e9 and abs(ratio - round(ratio)) > 1e-6 * ratio:
            self.ctx.warning(
                span,
                "W609",
                f"the step {step * 1e3:g} ms is not a whole number of the world's physics "
                f"steps ({dt * 1e3:.4g} ms): each step runs {round(ratio) * dt * 1e3:.4g} ms "
                "of physics",
            )
        return step

    def _episode(self, span: Span, step: float, horizon: float) -> float | None:
        """The horizon, if a run takes an episode of it: at least a step, at most the largest
        episode (cegis.runtime.scenario.episode_problem); a warning when it is not a whole
        number of steps."""
        if horizon < step:
            self.ctx.error(span, "E401", "the horizon is shorter than one step")
            return None
        why = sc.episode_problem(step, horizon)
        if why is not None:
            self.ctx.error(span, "E406", why)
            return None
        if not math.isclose(horizon / step, round(horizon / step), abs_tol=1e-9):
            self.ctx.warning(
                span,
                "W607",
                f"the horizon {horizon:g} s is not a whole number of steps "
                f"of {step:g} s; it is rounded",
            )
        return horizon
