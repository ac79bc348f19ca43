"""The .scn checks of the controller template: parameters, law, controls."""

from __future__ import annotations

import math

from cegis.lang import ast
from cegis.lang.exprs import (
    ANY,
    Binding,
    ExprCompiler,
    constant,
    type_of_unit,
)
from cegis.lang.scn_base import CheckerBase
from cegis.runtime import scenario as sc


class ControllerChecks(CheckerBase):
    """The controller template pi(p, y)."""

    # ------------------------------------------------------------ controller

    def _controller(self, node: ast.ControllerDecl | None) -> sc.ControllerTemplate | None:
        if node is None:
            return None
        self._declare(
            node.name,
            "controller",
            "controller " + self.ctx.source(node.span)[len("controller ") :],
        )
        params, bindings = [], {}
        for p in node.params:
            checked = self._controller_param(p)
            if checked is not None:
                params.append(checked[0])
                bindings[p.name.name] = checked[1]
        for name, (_, t, symbol) in self.outputs.items():
            bindings[name] = Binding(t, name, symbol)
        ego = self.agents.get("ego")
        actuators = {}
        if ego is not None:
            actuators = {q.name: q.unit for q in self.registry.agent_kinds[ego[0].kind].actuators}
            self.actuators = {n: type_of_unit(u) for n, u in actuators.items()}
        compiler = ExprCompiler(
            self.ctx, self._scope(bindings, "controller parameters and perception outputs")
        )
        law = []
        for item in node.law:
            out, t = compiler.number(item.value)
            target = item.target.name
            if target in bindings or target in self.controls:
                self.ctx.error(item.target.span, "E202", f"{target!r} is already defined")
                continue
            no_ego = "ego" in self.poisoned or "ego" not in self.names
            if no_ego and target not in self.names:
                symbol = self._declare(item.target, "control", f"control {target}")
                if symbol is not None:
                    self.controls[target] = (ANY, symbol)
            elif target in actuators:
                want = type_of_unit(actuators[target])
                if want.kind == "dim" and t.kind == "dim" and t.dim != want.dim:
                    self.ctx.error(
                        item.value.span,
                        "E302",
                        f"{target} is in {want.show()}, but this is in {t.show()}",
                    )
                t = want if want.kind == "dim" else t
                symbol = self._declare(
                    item.target,
                    "control",
                    f"control {target} ({actuators[target]}) = {self.ctx.source(item.value.span)}",
                )
                if symbol is not None:
                    self.controls[target] = (t, symbol)
            else:
                symbol = self._declare(
                    item.target, "control", f"{target} = {self.ctx.source(item.value.span)}"
                )
            if symbol is not None:
                compiler.scope.bindings[target] = Binding(t, target, symbol)
            law.append((target, out))
        if not node.law:
            self.ctx.error(
                node.name.span,
                "E505",
                f"controller {node.name.name} has no control law",
                "write the law indented below, e.g. `  steer = p1 * d_hat`",
            )
        elif not self.controls and ego is not None:
            self.ctx.error(
                node.name.span,
                "E504",
                "the control law sets no actuator of ego",
                f"assign one of: {', '.join(actuators) or '(none)'}",
            )
        for p in params:
            if p.name not in compiler.used:
                self.ctx.warning(
                    bindings[p.name].symbol.span,
                    "W602",  # type: ignore[union-attr]
                    f"controller parameter {p.name!r} is never used",
                )
        for name, (_, _, symbol) in self.outputs.items():
            if name not in compiler.used:
                self.ctx.note(
                    symbol.span, "I603", f"perception output {name!r} is not read by the controller"
                )
        return sc.ControllerTemplate(node.name.name, tuple(params), tuple(law))

    def _controller_param(
        self, p: ast.ControllerParamDecl
    ) -> tuple[sc.ControllerParam, Binding] | None:
        """One `p in [lo, hi] = init` of the controller's head, checked (E401, E404), or None
        (the name then stays poisoned: its uses report nothing more)."""
        unit, scale, t = self._unit(p.unit)
        what = f"a bound of {p.name.name}"
        low = constant(self.ctx, p.low, what, t, scale)
        high = constant(self.ctx, p.high, what, t, scale)
        initial = (
            None
            if p.initial is None
            else constant(self.ctx, p.initial, f"the initial value of {p.name.name}", t, scale)
        )
        symbol = self._declare(p.name, "controller_param", self.ctx.source(p.span))
        self.poisoned.add(p.name.name)
        if low is None or high is None or symbol is None:
            return None
        if low > high or math.isinf(high - low):
            self.ctx.error(
                p.span, "E401", f"the bounds of {p.name.name} must be finite with low <= high"
            )
            return None
        if initial is None and p.initial is not None:
            return None
        initial = (low + high) / 2 if initial is None else initial
        if not low - 1e-12 <= initial <= high + 1e-12:
            self.ctx.error(
                p.initial.span,
                "E404",  # type: ignore[union-attr]
                f"the initial value of {p.name.name} lies outside its bounds",
                f"bounds [{self.ctx.source(p.low.span)}, {self.ctx.source(p.high.span)}]",
            )
            return None
        self.poisoned.discard(p.name.name)
        param = sc.ControllerParam(p.name.name, low, high, initial, unit, scale)
        return param, Binding(t, p.name.name, symbol)
