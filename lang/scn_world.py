"""The .scn checks of parameters, the world, agents, perception bindings and observe."""

from __future__ import annotations

import math

from cegis.lang import ast
from cegis.lang.context import suggest
from cegis.lang.exprs import (
    ANY,
    BARE,
    Binding,
    Scope,
    Type,
    constant,
    of_dim,
    type_of_unit,
)
from cegis.lang.scn_base import CheckerBase
from cegis.lang.scn_values import first_refusal
from cegis.lang.units import DIMENSIONLESS
from cegis.runtime import expr as rx
from cegis.runtime import scenario as sc
from cegis.runtime.plugin import Quantity, placement_words

DISTRIBUTIONS = ("Range", "Options", "Normal", "TruncatedNormal")


class WorldChecks(CheckerBase):
    """Parameters, world, agents, perception and observed signals."""

    # ------------------------------------------------------------ parameters and world

    def _param(self, node: ast.ParamDecl) -> None:
        unit, scale, t = self._unit(node.unit)
        dist = self._distribution(node, t, scale)
        detail = "param " + self.ctx.source(node.span)[len("param ") :]
        symbol = self._declare(node.name, "param", detail)
        if dist is None or symbol is None:
            self.poisoned.add(node.name.name)
            return
        if isinstance(dist, sc.Options) and any(isinstance(v, str) for v in dist.values):
            t = ANY
        elif t is ANY:
            t = BARE if unit == "" else t
        self.params[node.name.name] = (sc.Param(node.name.name, dist, unit, scale), t, symbol)

    def _distribution(
        self, node: ast.ParamDecl, unit: Type, scale: float
    ) -> sc.Distribution | None:
        name, args = node.distribution.name, node.args
        if name not in DISTRIBUTIONS:
            self.ctx.error(
                node.distribution.span,
                "E212",
                f"unknown distribution {name!r}",
                suggest(name, DISTRIBUTIONS, "distributions"),
            )
            return None
        value = lambda a: constant(self.ctx, a, f"a bound of {node.name.name}", unit, scale)  # noqa: E731
        if name == "Options":
            if len(args) != 1 or not isinstance(args[0], ast.ListExpr) or not args[0].items:
                self.ctx.error(
                    node.distribution.span,
                    "E403",
                    "Options takes one non-empty list: Options([a, b, ...])",
                )
                return None
            values: list[sc.Value] = []
            for item in args[0].items:
                v = item.value if isinstance(item, ast.StringLit) else value(item)
                if v is None:
                    return None
                values.append(v)
            return sc.Options(tuple(values))
        wanted = {"Range": (2,), "Normal": (4,), "TruncatedNormal": (4,)}[name]
        if len(args) not in wanted:
            hint = {"Range": "Range(low, high)"}.get(name, f"{name}(mean, std, low, high)")
            message = f"{name} takes {wanted[0]} arguments, got {len(args)}"
            if name == "Normal" and len(args) == 2:
                message = "a Normal parameter must be truncated to a finite range"
            self.ctx.error(node.distribution.span, "E403", message, f"write {hint}")
            return None
        numbers = [value(a) for a in args]
        if any(v is None for v in numbers):
            return None
        low, high = (numbers[0], numbers[1]) if name == "Range" else (numbers[2], numbers[3])
        if any(math.isinf(v) for v in numbers) or math.isinf(high - low):  # type: ignore[operator]
            self.ctx.error(node.span, "E401", "a parameter's range must be finite")
            return None
        if low > high:  # type: ignore[operator]
            self.ctx.error(
                node.span,
                "E401",
                f"the range of {node.name.name} is empty (low > high)",
                "write the smaller bound first",
            )
            return None
        if name == "Range":
            return sc.Range(low, high)  # type: ignore[arg-type]
        mean, std = numbers[0], numbers[1]
        if std <= 0:  # type: ignore[operator]
            self.ctx.error(args[1].span, "E401", "the standard deviation must be positive")
            return None
        return sc.Normal(mean, std, low, high)  # type: ignore[arg-type]

    def _world(self, node: ast.WorldDecl) -> None:
        info = self.registry.worlds.get(node.name.name)
        self.world = sc.WorldSpec(node.name.name, {})
        if info is None:
            worlds = self.registry.worlds
            self.ctx.unknown(node.name.span, "E210", "world", node.name.name, worlds, "worlds")
            return
        self.world_info = info
        props = self._properties(node.properties, info.properties, f"world {info.name}")
        self.world = sc.WorldSpec(info.name, props)

    def _properties(
        self, nodes: tuple[ast.Property, ...], declared: tuple[Quantity, ...], owner: str
    ) -> dict[str, rx.Expr]:
        """Each `with NAME VALUE`, compiled and checked against its declaration: its unit,
        and that a run accepts it for every parameter value it reads (E406)."""
        known = {q.name: q for q in declared}
        out: dict[str, rx.Expr] = {}
        for prop in nodes:
            name = prop.name.name
            if name not in known:
                self.ctx.error(
                    prop.name.span,
                    "E211",
                    f"{owner} has no property {name!r}",
                    suggest(name, known, "properties"),
                )
                continue
            if name in out:
                self.ctx.error(prop.name.span, "E202", f"property {name!r} is set twice")
                continue
            quantity = known[name]
            before = len(self.ctx.diagnostics)
            out[name], t = self._compile(
                self._param_scope(), prop.value, type_of_unit(quantity.unit), f"property {name}"
            )
            if quantity.unit == "" and t.kind == "dim" and t.dim != DIMENSIONLESS:
                self.ctx.error(
                    prop.value.span, "E302", f"{name} is a plain number, not in {t.show()}"
                )
            if any(d.is_error for d in self.ctx.diagnostics[before:]) or not self._accepted(
                prop.value, quantity, out[name], self._limits(quantity)
            ):
                self.refused.add(f"{owner}.{name}")
        return out

    def _limits(self, quantity: Quantity) -> dict[str, rx.Expr]:
        """The world property a quantity must stay below (`lane` < `lanes`), as an expression."""
        if not quantity.below or self.world_info is None:
            return {}
        if f"world {self.world_info.name}.{quantity.below}" in self.refused:
            return {}  # already an error: no cascade
        value = self.world.properties.get(quantity.below)
        if value is None:
            declared = self.world_info.quantity(quantity.below)
            if declared is None or declared.default is None:
                return {}
            value = rx.Num(declared.default)
        return {quantity.below: value}

    def _accepted(
        self, node: ast.Expr, quantity: Quantity, value: rx.Expr, limits: dict[str, rx.Expr]
    ) -> bool:
        """Whether a run accepts `value` for `quantity`; an error at `node` if not."""
        params = {n: p for n, (p, _, _) in self.params.items()}
        why = first_refusal(quantity, value, params, limits)
        if why is not None:
            self.ctx.error(node.span, "E406", f"{quantity.name} {why}")
        return why is None

    # ------------------------------------------------------------ agents and perception

    def _agent(self, node: ast.AgentDecl) -> None:
        kind = self.registry.agent_kinds.get(node.kind.name)
        symbol = self._declare(node.name, "agent", self.ctx.source(node.span))
        if kind is None:
            self.poisoned.add(node.name.name)
            kinds = self.registry.agent_kinds
            self.ctx.unknown(
                node.kind.span, "E213", "agent kind", node.kind.name, kinds, "agent kinds"
            )
            return
        if self.world_info is not None and kind.name not in self.world_info.agent_kinds:
            self.ctx.error(
                node.kind.span,
                "E214",
                f"world {self.world_info.name} has no agents of kind {kind.name}",
                f"it has {', '.join(self.world_info.agent_kinds)}",
            )
        if kind.single and any(a.kind == kind.name for a, _ in self.agents.values()):
            self.ctx.error(
                node.kind.span, "E214", f"a world holds at most one {kind.name}", "remove one"
            )
        props = self._properties(node.properties, kind.properties, f"a {kind.name}")
        placement = None
        if node.placement is not None and kind.placed is not None:
            rel, ref = node.placement.relation, node.placement.reference.name
            if (rel, ref) != kind.placed:
                self.ctx.error(
                    node.placement.span,
                    "E214",
                    f"a {kind.name} is placed {placement_words(*kind.placed)}, "
                    f"not {placement_words(rel, ref)}",
                )
        if node.placement is not None:
            ref = node.placement.reference
            if ref.name not in self.agents:
                self.ctx.error(
                    ref.span,
                    "E201",
                    f"unknown agent {ref.name!r}",
                    suggest(ref.name, self.agents, "agents declared above"),
                )
            else:
                self.ctx.refer(ref.span, self.agents[ref.name][1])
            distance, _ = self._compile(
                self._param_scope(), node.placement.distance, of_dim((1, 0, 0), "m"), "the distance"
            )
            placement = sc.Placement(node.placement.relation, ref.name, distance)
        if symbol is not None:
            self.agents[node.name.name] = (
                sc.AgentSpec(node.name.name, kind.name, props, placement),
                symbol,
            )

    def _observables(self) -> Scope:
        bindings: dict[str, Binding] = {}
        for name, (agent, symbol) in self.agents.items():
            kind = self.registry.agent_kinds[agent.kind]
            for q in kind.observables:
                bindings[f"{name}.{q.name}"] = Binding(
                    type_of_unit(q.unit), f"{name}.{q.name}", symbol
                )
        if self.world_info is not None:
            for q in self.world_info.observables:
                bindings[q.name] = Binding(type_of_unit(q.unit), q.name)
        return self._scope(bindings, "observables")

    def _perception(self, node: ast.PerceptionDecl) -> None:
        info = self.registry.perception.get(node.module.name)
        if info is None:
            modules, name = self.registry.perception, node.module.name
            self.ctx.unknown(
                node.module.span, "E217", "perception module", name, modules, "perception modules"
            )
            self._declare(node.output, "perception", self.ctx.source(node.span))
            self.poisoned.add(node.output.name)
            return
        if info.worlds and self.world_info is not None and self.world_info.name not in info.worlds:
            self.ctx.error(
                node.module.span,
                "E218",
                f"{info.name} does not work in world {self.world_info.name}",
                f"it works in {', '.join(info.worlds)}",
            )
        options = self._properties(node.options, info.options, f"perception module {info.name}")
        detail = f"perception {info.name} -> {node.output.name}"
        detail += f" ({info.unit})" if info.unit else ""
        symbol = self._declare(node.output, "perception", f"{detail}: {info.doc}")
        if symbol is not None:
            binding = sc.PerceptionBinding(info.name, node.output.name, options)
            self.outputs[node.output.name] = (binding, type_of_unit(info.unit), symbol)

    def _observe(self, node: ast.ObserveDecl) -> None:
        scope = self._observables()
        for item in node.items:
            out, t = self._compile(scope, item.value)
            symbol = self._declare(item.target, "observe", f"observe {self.ctx.source(item.span)}")
            if symbol is not None:
                self.observe[item.target.name] = (out, t, symbol)
