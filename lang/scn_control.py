"""The .scn checks of the controller template: parameters, law, controls, state."""

from __future__ import annotations

import math
from dataclasses import dataclass

from cegis.lang import ast
from cegis.lang.analysis import Symbol
from cegis.lang.context import suggest
from cegis.lang.exprs import (
    ANY,
    Binding,
    ExprCompiler,
    Scope,
    Type,
    constant,
    type_of_unit,
)
from cegis.lang.scn_base import CheckerBase
from cegis.runtime import expr as rx
from cegis.runtime import scenario as sc


@dataclass
class _State:
    """A controller state being checked: its type, declaration, initial value, update."""

    type: Type
    symbol: Symbol
    initial: rx.Expr
    unit: str
    update: rx.Expr | None = None
    update_line: int = 0


class ControllerChecks(CheckerBase):
    """The controller template pi(p, y, z) and its state z."""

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
        initial_scope = self._scope(dict(bindings), "controller parameters")
        initial_used: set[str] = set()
        for name, (_, t, symbol) in self.outputs.items():
            bindings[name] = Binding(t, name, symbol)
        ego = self.agents.get("ego")
        actuators = {}
        if ego is not None:
            actuators = {q.name: q.unit for q in self.registry.agent_kinds[ego[0].kind].actuators}
            self.actuators = {n: type_of_unit(u) for n, u in actuators.items()}
        compiler = ExprCompiler(
            self.ctx,
            self._scope(bindings, "controller parameters, perception outputs and states"),
        )
        law: list[tuple[str, rx.Expr]] = []
        states: dict[str, _State] = {}
        read: set[str] = set()  # names the law and the other states' updates read
        for item in node.body:
            if isinstance(item, ast.ControllerStateDecl):
                state = self._controller_state(item, initial_scope, compiler, initial_used)
                if state is not None:
                    states[item.name.name] = state
                continue
            out, t = compiler.number(item.value)
            if isinstance(item, ast.StateUpdate):
                self._state_update(item, out, t, states)
                read |= rx.free_names(out) - {item.target.name}
                continue
            read |= rx.free_names(out)
            target = item.target.name
            if target in states:
                self.ctx.error(
                    item.target.span,
                    "E202",
                    f"{target!r} is a state of the controller: the law reads it",
                    f"write `next {target} = ...` to give its value at the next step",
                )
                continue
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
        if not any(isinstance(item, ast.Assignment) for item in node.body):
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
        self._state_findings(states, read)
        for p in params:
            if p.name not in compiler.used | initial_used:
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
        state = tuple(
            sc.ControllerState(name, s.initial, s.update or rx.Name(name), s.unit)
            for name, s in states.items()
        )
        return sc.ControllerTemplate(node.name.name, tuple(params), tuple(law), state)

    def _controller_state(
        self, item: ast.ControllerStateDecl, scope: Scope, compiler: ExprCompiler, used: set[str]
    ) -> _State | None:
        """`state z : UNIT = INITIAL`: the initial value over the controller parameters, in the
        declared unit (E302), or in its own when no unit is declared; z joins the law's scope.
        None when the declaration is broken: a name already taken keeps its first meaning,
        and uses of any other broken state report nothing more."""
        name = item.name.name
        unit, scale, want = self._unit(item.unit)
        initial = ExprCompiler(self.ctx, scope)
        reported = len(self.ctx.diagnostics)
        value, t = initial.number(item.initial)
        used |= initial.used
        if want.kind == "dim" and t.kind == "dim" and t.dim != want.dim:
            self.ctx.error(
                item.initial.span,
                "E302",
                f"the initial value of {name} must be in {want.show()}, not {t.show()}",
            )
        if t.kind == "bare" and scale != 1.0:
            value = rx.Binary("*", value, rx.Num(scale))
        kind = want if item.unit is not None else t if t.kind == "dim" else ANY
        shown = f"{name} : {item.unit.text}" if item.unit is not None else name
        detail = f"controller state {shown} = {self.ctx.source(item.initial.span)}"
        symbol = self._declare(item.name, "controller_state", detail)
        if symbol is None:  # the name is taken: it keeps its first meaning
            return None
        if len(self.ctx.diagnostics) > reported:
            self.poisoned.add(name)
            return None
        compiler.scope.bindings[name] = Binding(kind, name, symbol)
        self.controller_states[name] = (kind, symbol)
        return _State(kind, symbol, value, unit)

    def _state_update(
        self, item: ast.StateUpdate, value: rx.Expr, t: Type, states: dict[str, _State]
    ) -> None:
        """`next z = EXPRESSION`: z's value at the next step, once per state, in z's unit."""
        name = item.target.name
        state = states.get(name)
        if state is None and name in self.poisoned:
            return
        if state is None:
            self.ctx.error(
                item.target.span,
                "E223",
                f"{name!r} is not a state of the controller declared above",
                suggest(name, states, "states")
                or f"declare it above: `state {name} : UNIT = INITIAL`",
            )
            return
        self.ctx.refer(item.target.span, state.symbol)
        if state.update is not None:
            self.ctx.error(
                item.span,
                "E502",
                f"a second `next {name}`",
                f"the first is at line {state.update_line}",
            )
            return
        want = state.type
        if want.kind == "dim" and t.kind == "dim" and t.dim != want.dim:
            self.ctx.error(
                item.value.span, "E302", f"next {name} must be in {want.show()}, not {t.show()}"
            )
        state.update, state.update_line = value, item.span.line

    def _state_findings(self, states: dict[str, _State], read: set[str]) -> None:
        """W610 for a state no `next` updates; a state that neither the law nor another state's
        update reads is left for `_unused` (W611), since a required spec may read it."""
        for name, state in states.items():
            if state.update is None:
                self.ctx.warning(
                    state.symbol.span,
                    "W610",
                    f"controller state {name!r} is never updated: it keeps its initial value",
                    f"add `next {name} = ...` below the law",
                )
            if name not in read:
                self.unread_states[name] = state.symbol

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
