"""The .scn checks of the surrogate model: state, alpha, init, dynamics, perceive, phi_M."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

from cegis.lang import ast
from cegis.lang.analysis import Symbol
from cegis.lang.context import Context, suggest
from cegis.lang.exprs import (
    ANY,
    Binding,
    ExprCompiler,
    Scope,
    Type,
    constant,
    of_dim,
)
from cegis.lang.scn_base import CheckerBase, keyword
from cegis.lang.units import div
from cegis.runtime import expr as rx
from cegis.runtime import scenario as sc

T = TypeVar("T")


class SurrogateChecks(CheckerBase):
    """The surrogate model M and its map alpha."""

    def _surrogate(self, node: ast.SurrogateDecl | None) -> sc.Surrogate | None:
        self.states = {}
        if node is None:
            return None
        blocks: dict[str, Any] = {}
        for item in node.items:
            key = item.kind if isinstance(item, ast.AssignBlock) else type(item).__name__
            if key in blocks:
                self.ctx.error(
                    item.span,
                    "E502",
                    f"a second {keyword(item)!r} in the surrogate",
                    f"the first is at line {blocks[key].span.line}",
                )
                continue
            blocks[key] = item
        names = {
            "StateDecl": "state",
            "alpha": "alpha",
            "init": "init",
            "DynamicsBlock": "dynamics",
            "perceive": "perceive",
            "RequireDecl": "require",
        }
        for key, word in names.items():
            if key not in blocks:
                self.ctx.error(node.span, "E508", f"the surrogate has no {word!r} block")
        state_symbols: dict[str, Symbol] = {}
        shown = self._alpha_preview(blocks.get("alpha"))
        for ident in blocks["StateDecl"].names if "StateDecl" in blocks else ():
            detail = f"surrogate state {ident.name}" + shown.get(ident.name, "")
            symbol = self._declare(ident, "state", detail)
            if symbol is not None:
                state_symbols[ident.name] = symbol
        # alpha: simulator observables -> model state (gives each state its unit)
        alpha = self._state_block(blocks.get("alpha"), state_symbols, self._observables(), {})
        self.states = {n: t for n, (_, t) in alpha.items()}
        for name in state_symbols:
            self.states.setdefault(name, ANY)
        state_scope = {n: Binding(self.states[n], n, s) for n, s in state_symbols.items()}
        initial = self._state_block(
            blocks.get("init"), state_symbols, self._param_scope(), self.states
        )
        dynamics = self._dynamics(blocks.get("DynamicsBlock"), state_symbols, state_scope)
        perceive = self._perceive(blocks.get("perceive"), state_scope)
        specs = []
        if "RequireDecl" in blocks:
            provided = {
                **self.states,
                **{n: t for n, (_, t, _) in self.outputs.items()},
                **{n: t for n, (t, _) in self.controls.items()},
                **{n: t for n, (t, _) in self.controller_states.items()},
            }
            for ident in blocks["RequireDecl"].names:
                spec = self._spec(ident)
                if spec is not None:
                    self._spec_signals(
                        ident,
                        spec,
                        provided,
                        "the surrogate",
                        "phi_M may read surrogate states, perception outputs, controls and the "
                        "controller's states",
                    )
                    specs.append(spec)
        return sc.Surrogate(
            state=tuple(state_symbols),
            alpha={n: e for n, (e, _) in alpha.items()},
            initial={n: e for n, (e, _) in initial.items()},
            dynamics=dynamics,
            perceive=perceive,
            specs=tuple(specs),
            units={n: t.show() for n, t in self.states.items() if t.kind == "dim"},
        )

    def _alpha_preview(self, block: ast.AssignBlock | None) -> dict[str, str]:
        """For hover text: each state's unit and alpha, read before the states are declared
        (the findings of this read are dropped; the real pass below reports them)."""
        if block is None:
            return {}
        scratch = Context(self.ctx.file, self.ctx.text)
        compiler = ExprCompiler(scratch, Scope(self._observables().bindings, "observables"))
        shown = {}
        for item in block.items:
            _, t = compiler.number(item.value)
            unit = f" : {t.show()}" if t.kind == "dim" else ""
            shown[item.target.name] = f"{unit} = alpha({self.ctx.source(item.value.span)})"
        return shown

    def _state_block(
        self,
        block: ast.AssignBlock | None,
        states: dict[str, Symbol],
        scope: Scope,
        want: dict[str, Type],
    ) -> dict[str, tuple[rx.Expr, Type]]:
        if block is None:
            return {}
        return self._equations(
            block,
            states,
            lambda name: f"{name!r} is defined twice in {block.kind}",
            lambda name: (
                f"state {name!r} has no {block.kind} equation",
                f"add `{name} = ...` to the {block.kind} block",
            ),
            lambda name, item: self._compile(scope, item.value, want.get(name), f"{name}"),
        )

    def _equations(
        self,
        block: ast.AssignBlock | ast.DynamicsBlock,
        states: dict[str, Symbol],
        twice: Callable[[str], str],
        missing: Callable[[str], tuple[str, str | None]],
        define: Callable[[str, Any], T],
    ) -> dict[str, T]:
        """One equation per state: `define` each, reporting unknown states, repeats (`twice`)
        and, unless a name was misspelt, states left without one (`missing`)."""
        out: dict[str, T] = {}
        misspelt = False
        for item in block.items:
            name = item.target.name
            if name not in states:
                misspelt = True
                self.ctx.error(
                    item.target.span,
                    "E201",
                    f"{name!r} is not a surrogate state",
                    suggest(name, states, "states"),
                )
                continue
            if name in out:
                self.ctx.error(item.target.span, "E202", twice(name))
                continue
            self.ctx.refer(item.target.span, states[name])
            out[name] = define(name, item)
        for name in states:
            if name not in out and not misspelt:
                self.ctx.error(block.span, "E506", *missing(name))
        return out

    def _dynamics(
        self,
        block: ast.DynamicsBlock | None,
        states: dict[str, Symbol],
        bindings: dict[str, Binding],
    ) -> tuple[sc.Dynamics, ...]:
        if block is None:
            return ()
        controls = {n: Binding(t, n) for n, t in self.actuators.items()}
        controls.update({n: Binding(t, n, s) for n, (t, s) in self.controls.items()})
        scope = self._scope({**bindings, **controls}, "states and controls")

        def define(name: str, item: Any) -> sc.Dynamics:
            state_t = self.states[name]
            want = of_dim(div(state_t.dim, (0, 1, 0))) if state_t.kind == "dim" else None
            rhs, disturbance = item.value, None
            if isinstance(rhs, ast.BinOp) and rhs.op == "+" and isinstance(rhs.right, ast.ListExpr):
                disturbance = self._disturbance(rhs.right, want)
                rhs = rhs.left
            expr, _ = self._compile(scope, rhs, want, f"{name}'")
            return sc.Dynamics(name, expr, disturbance)

        out = self._equations(
            block,
            states,
            lambda name: f"{name}' is defined twice",
            lambda name: (f"state {name!r} has no equation {name}' = ...", None),
            define,
        )
        return tuple(out[n] for n in states if n in out)

    def _disturbance(self, node: ast.ListExpr, want: Type | None) -> tuple[float, float] | None:
        if len(node.items) != 2:
            self.ctx.error(node.span, "E403", "a disturbance is an interval [low, high]")
            return None
        low, high = (constant(self.ctx, i, "a disturbance bound", want) for i in node.items)
        if low is None or high is None:
            return None
        if not low <= 0 <= high or math.isinf(low) or math.isinf(high):
            self.ctx.error(node.span, "E401", "a disturbance interval must be finite and contain 0")
            return None
        return (low, high)

    def _perceive(
        self, block: ast.AssignBlock | None, bindings: dict[str, Binding]
    ) -> tuple[sc.PerceptionRelation, ...]:
        if block is None:
            return ()
        scope = self._scope(bindings, "surrogate states")
        out: dict[str, sc.PerceptionRelation] = {}
        misspelt = False
        for item in block.items:
            name = item.target.name
            if name in self.poisoned:
                continue
            if name not in self.outputs:
                misspelt = True
                self.ctx.error(
                    item.target.span,
                    "E201",
                    f"{name!r} is not a perception output",
                    suggest(name, self.outputs, "perception outputs"),
                )
                continue
            if name in out:
                self.ctx.error(item.target.span, "E202", f"{name!r} is defined twice in perceive")
                continue
            binding, want, symbol = self.outputs[name]
            self.ctx.refer(item.target.span, symbol)
            nominal, inputs, units = item.value, None, ()
            if (
                isinstance(nominal, ast.BinOp)
                and nominal.op == "+"
                and isinstance(nominal.right, ast.CallExpr)
                and nominal.right.fn.name == "E"
            ):
                inputs, units = self._error_features(nominal.right, scope)
                nominal = nominal.left
            expr, _ = self._compile(scope, nominal, want, name)
            out[name] = sc.PerceptionRelation(name, expr, inputs, units)
        for name in self.outputs:
            if name not in out and not misspelt:
                self.ctx.error(
                    block.span,
                    "E507",
                    f"perception output {name!r} has no relation in perceive",
                    f"add `{name} = <state> + E(<states>)`, or `{name} = <state>` if exact",
                )
        return tuple(out[n] for n in self.outputs if n in out)

    def _error_features(
        self, call: ast.CallExpr, scope: Scope
    ) -> tuple[tuple[rx.Expr, ...], tuple[str, ...]]:
        """E's arguments, the features the error is learned over: expressions of the surrogate
        states (any unit each; a plain state is the paper's form), and their units."""
        features, units = [], []
        for arg in call.args:
            reported = len(self.ctx.diagnostics)
            expr, t = self._compile(scope, arg, None, "an input of E(...)")
            if len(self.ctx.diagnostics) > reported:
                continue
            if not rx.free_names(expr) - set(rx.CONSTANTS):
                self.ctx.error(
                    arg.span,
                    "E402",
                    "an input of E(...) must read a surrogate state",
                    "write the states the error depends on, e.g. E(d, theta) or "
                    "E(d + 6 m * sin(theta))",
                )
                continue
            features.append(expr)
            units.append(t.show() if t.kind == "dim" else "")
        if not call.args:
            self.ctx.error(
                call.span, "E206", "E(...) takes the surrogate states the error depends on"
            )
        return tuple(features), tuple(units)
