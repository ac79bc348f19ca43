"""Check a .scn file against the registry and its imported .mtl files; compile it to a Scenario.

The checks follow the paper's problem statement: a parameter space with well-formed ranges; a
registered world, agents and perception modules; a controller template whose outputs are ego
actuators; a surrogate model whose every state has alpha, an initial value and an ODE with
consistent units; specs phi_S (on the simulator) and phi_M (on the surrogate) that exist and read
only signals the scenario defines.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from cegis.lang import ast
from cegis.lang.analysis import Symbol
from cegis.lang.context import Context, suggest
from cegis.lang.exprs import (
    ANY,
    BARE,
    Binding,
    ExprCompiler,
    Scope,
    Type,
    constant,
    of_dim,
    type_of_unit,
)
from cegis.lang.mtl import MtlModule, bounded_depth
from cegis.lang.units import TIME, UnitError, div, parse_unit
from cegis.runtime import expr as rx
from cegis.runtime import scenario as sc
from cegis.runtime.mtl.formula import Spec, signals
from cegis.runtime.registry import Registry, WorldInfo, registry

from cegis.diagnostics import Span

DISTRIBUTIONS = ("Range", "Options", "Normal", "TruncatedNormal")
SINGLE = (
    ast.ScenarioDecl,
    ast.WorldDecl,
    ast.StepDecl,
    ast.TerminateDecl,
    ast.ControllerDecl,
    ast.SurrogateDecl,
)

# (imported path as written, span of the path) -> checked module, or None when unreadable
ImportLoader = Callable[[str, Span], MtlModule | None]


class ScnChecker:
    """One pass over a parsed .scn file; `scenario` holds the result when there is no error."""

    def __init__(self, ctx: Context, load_import: ImportLoader) -> None:
        self.ctx = ctx
        self.load_import = load_import
        self.registry: Registry = registry()
        self.names: dict[str, Symbol] = {}  # every declared name but signals (clashes)
        self.params: dict[str, tuple[sc.Param, Type, Symbol]] = {}
        self.used_params: set[str] = set()
        self.signals: dict[str, tuple[str, Type, Symbol]] = {}
        self.specs: dict[str, tuple[Spec, Symbol, ast.ImportDecl]] = {}
        self.required: set[str] = set()
        self.agents: dict[str, tuple[sc.AgentSpec, Symbol]] = {}
        self.outputs: dict[str, tuple[sc.PerceptionBinding, Type, Symbol]] = {}
        self.controls: dict[str, tuple[Type, Symbol]] = {}
        self.observe: dict[str, tuple[rx.Expr, Type, Symbol]] = {}
        self.world_info: WorldInfo | None = None
        self.world = sc.WorldSpec("", {})
        self.states: dict[str, Type] = {}
        self.actuators: dict[str, Type] = {}  # ego's, for the surrogate dynamics
        self.intermediates: set[str] = set()
        self.poisoned: set[str] = set()  # declared, but broken: uses are not errors
        self.imports_failed = False
        self.scenario: sc.Scenario | None = None

    # ------------------------------------------------------------ driver

    def check(self, tree: ast.ScnFile) -> None:
        first: dict[type, Any] = {}
        for statement in tree.statements:
            kind = type(statement)
            if kind in SINGLE:
                if kind in first:
                    keyword = _keyword(statement)
                    self.ctx.error(
                        statement.span,
                        "E502",
                        f"a second {keyword!r} statement",
                        f"the first is at line {first[kind].span.line}",
                    )
                    continue
                first[kind] = statement
        statements = [
            s for s in tree.statements if type(s) not in SINGLE or first.get(type(s)) is s
        ]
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
        if step is not None and horizon is not None:
            if horizon < step:
                self.ctx.error(
                    first[ast.TerminateDecl].value.span,
                    "E401",
                    "the horizon is shorter than one step",
                )
            elif not math.isclose(horizon / step, round(horizon / step), abs_tol=1e-9):
                self.ctx.warning(
                    first[ast.TerminateDecl].value.span,
                    "W607",
                    f"the horizon {horizon:g} s is not a whole number of steps "
                    f"of {step:g} s; it is rounded",
                )
        for node in of(ast.AgentDecl):
            self._agent(node)
        for node in of(ast.PerceptionDecl):
            self._perception(node)
        controller = self._controller(first.get(ast.ControllerDecl))
        for node in of(ast.ObserveDecl):
            self._observe(node)
        surrogate = self._surrogate(first.get(ast.SurrogateDecl))
        phi_s = self._require_all(of(ast.RequireDecl), step, horizon)
        falsify = self._settings(of(ast.SettingsDecl), "falsify", sc.FalsifySettings)
        synthesize = self._settings(of(ast.SettingsDecl), "synthesize", sc.SynthesizeSettings)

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
                    _top(self.ctx),
                    "E501",
                    f"the scenario has no {example.split()[0]!r} statement",
                    f"add `{example}`",
                )
        if "ego" not in self.names:
            self.ctx.error(
                _top(self.ctx),
                "E503",
                "the scenario has no agent named 'ego'",
                "add `ego = new Car with ...`",
            )
        if not of(ast.RequireDecl):
            self.ctx.error(
                _top(self.ctx),
                "E509",
                "the scenario requires no spec",
                "add `require SPEC, ...` (phi_S)",
            )
        self._unused(of(ast.ImportDecl))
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
        )

    # ------------------------------------------------------------ helpers

    def _declare(self, ident: ast.Ident, kind: str, detail: str) -> Symbol | None:
        if ident.name in self.names:
            first = self.names[ident.name]
            self.ctx.error(
                ident.span,
                "E202",
                f"{ident.name!r} is already declared (as a {first.kind})",
                f"first declared at line {first.span.line}",
            )
            return None
        symbol = self.ctx.declare(ident.name, kind, ident.span, detail)
        self.names[ident.name] = symbol
        return symbol

    def _scope(self, bindings: dict[str, Binding], what: str) -> Scope:
        """A scope in which names whose declaration was broken resolve silently (no cascade)."""

        def broken(name: str) -> Binding | None:
            if name in self.poisoned or name.split(".")[0] in self.poisoned:
                return Binding(ANY, name)
            return None

        return Scope(bindings, what, broken)

    def _param_scope(self) -> Scope:
        return self._scope(
            {n: Binding(t, n, s) for n, (_, t, s) in self.params.items()}, "parameters"
        )

    def _compile(
        self, scope: Scope, node: ast.Expr, want: Type | None = None, what: str = "the value"
    ) -> tuple[rx.Expr, Type]:
        compiler = ExprCompiler(self.ctx, scope)
        out, t = compiler.number(node)
        if scope.what == "parameters":
            self.used_params |= compiler.used
        if want is not None and want.kind == "dim" and t.kind == "dim" and t.dim != want.dim:
            self.ctx.error(node.span, "E302", f"{what} must be in {want.show()}, not {t.show()}")
        return out, t

    def _time(self, node: ast.StepDecl | ast.TerminateDecl | None, what: str) -> float | None:
        if node is None:
            return None
        value = constant(self.ctx, node.value, what, of_dim(TIME, "s"))
        if value is not None and not (0 < value < math.inf):
            self.ctx.error(node.value.span, "E401", f"{what} must be a positive time")
            return None
        return value

    def _unit(self, node: ast.UnitText | None) -> tuple[str, float, Type]:
        if node is None:
            return "", 1.0, ANY
        try:
            unit = parse_unit(node.text)
        except UnitError as error:
            self.ctx.error(node.span, "E301", str(error))
            return "", 1.0, ANY
        return unit.text, unit.scale, of_dim(unit.dim, unit.text)

    # ------------------------------------------------------------ imports and specs

    def _import(self, node: ast.ImportDecl) -> None:
        module = self.load_import(node.path, node.path_span)
        if module is None:
            self.imports_failed = True
            return
        for name, entry in module.signals.items():
            if name in self.signals and self.signals[name][0] != entry[0]:
                self.ctx.error(
                    node.path_span,
                    "E202",
                    f"signal {name!r} is declared with another unit in an earlier import",
                )
            self.signals.setdefault(name, entry)
        for name, (spec, symbol) in module.specs.items():
            if name in self.specs:
                self.ctx.error(
                    node.path_span, "E202", f"spec {name!r} is also declared by an earlier import"
                )
                continue
            self.specs[name] = (spec, symbol, node)

    def _spec(self, ident: ast.Ident) -> Spec | None:
        if ident.name not in self.specs:
            if self.imports_failed:
                return None
            self.ctx.error(
                ident.span,
                "E220",
                f"unknown spec {ident.name!r}",
                suggest(ident.name, self.specs, "imported specs")
                or "import the .mtl file that declares it",
            )
            return None
        spec, symbol, _ = self.specs[ident.name]
        self.ctx.refer(ident.span, symbol)
        self.required.add(ident.name)
        return spec

    def _require_all(
        self, nodes: list[ast.RequireDecl], step: float | None, horizon: float | None
    ) -> tuple[Spec, ...]:
        provided = {
            **{n: t for n, (_, t, _) in self.observe.items()},
            **{n: t for n, (_, t, _) in self.outputs.items()},
            **{n: t for n, (t, _) in self.controls.items()},
            **self.states,
        }
        specs = []
        for node in nodes:
            for ident in node.names:
                spec = self._spec(ident)
                if spec is None:
                    continue
                self._spec_signals(
                    ident,
                    spec,
                    provided,
                    "the scenario",
                    "define it in an `observe` block or as a surrogate state",
                )
                self._depth(ident, spec, step, horizon)
                specs.append(spec)
        return tuple(specs)

    def _spec_signals(
        self, ident: ast.Ident, spec: Spec, provided: dict[str, Type], who: str, hint: str
    ) -> None:
        for name in sorted(signals(spec.formula) - set(rx.CONSTANTS)):
            if name not in provided:
                self.ctx.error(
                    ident.span,
                    "E221",
                    f"spec {spec.name!r} reads signal {name!r}, which {who} does not define",
                    hint,
                )
                continue
            declared = self.signals.get(name)
            have = provided[name]
            if (
                declared
                and declared[1].kind == "dim"
                and have.kind == "dim"
                and declared[1].dim != have.dim
            ):
                self.ctx.error(
                    ident.span,
                    "E302",
                    f"signal {name!r} is declared in {declared[1].show()} but "
                    f"{who}'s {name} is in {have.show()}",
                )

    def _depth(
        self, ident: ast.Ident, spec: Spec, step: float | None, horizon: float | None
    ) -> None:
        if step is None or horizon is None:
            return
        depth = bounded_depth(spec.formula, step)
        if depth > horizon + 1e-9:
            self.ctx.warning(
                ident.span,
                "W604",
                f"spec {spec.name!r} looks {depth:g} s ahead but episodes last {horizon:g} s",
                "its time bounds cannot all be met within the horizon",
            )

    def _unused(self, imports: list[ast.ImportDecl]) -> None:
        for name, (_, _, node) in self.specs.items():
            if name not in self.required:
                self.ctx.warning(
                    node.path_span, "W605", f"spec {name!r} of {node.path} is never required"
                )
        for name, (_, _, symbol) in self.params.items():
            if name not in self.used_params:
                self.ctx.warning(symbol.span, "W602", f"parameter {name!r} is never used")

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
        if any(math.isinf(v) for v in numbers):  # type: ignore[arg-type]
            self.ctx.error(node.span, "E401", "a parameter's range must be finite")
            return None
        low, high = (numbers[0], numbers[1]) if name == "Range" else (numbers[2], numbers[3])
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
            self.ctx.error(
                node.name.span,
                "E210",
                f"unknown world {node.name.name!r}",
                suggest(node.name.name, self.registry.worlds, "worlds"),
            )
            return
        self.world_info = info
        props = self._properties(
            node.properties, {q.name: q.unit for q in info.properties}, f"world {info.name}"
        )
        self.world = sc.WorldSpec(info.name, props)

    def _properties(
        self, nodes: tuple[ast.Property, ...], known: dict[str, str], owner: str
    ) -> dict[str, rx.Expr]:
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
            out[name], _ = self._compile(
                self._param_scope(), prop.value, type_of_unit(known[name]), f"property {name}"
            )
        return out

    # ------------------------------------------------------------ agents and perception

    def _agent(self, node: ast.AgentDecl) -> None:
        kind = self.registry.agent_kinds.get(node.kind.name)
        symbol = self._declare(node.name, "agent", self.ctx.source(node.span))
        if kind is None:
            self.poisoned.add(node.name.name)
            self.ctx.error(
                node.kind.span,
                "E213",
                f"unknown agent kind {node.kind.name!r}",
                suggest(node.kind.name, self.registry.agent_kinds, "agent kinds"),
            )
            return
        if self.world_info is not None and kind.name not in self.world_info.agent_kinds:
            self.ctx.error(
                node.kind.span,
                "E214",
                f"world {self.world_info.name} has no agents of kind {kind.name}",
                f"it has {', '.join(self.world_info.agent_kinds)}",
            )
        props = self._properties(
            node.properties, {q.name: q.unit for q in kind.properties}, f"a {kind.name}"
        )
        placement = None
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
            self.ctx.error(
                node.module.span,
                "E217",
                f"unknown perception module {node.module.name!r}",
                suggest(node.module.name, self.registry.perception, "perception modules"),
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
        options = self._properties(
            node.options, {q.name: q.unit for q in info.options}, f"perception module {info.name}"
        )
        detail = f"perception {info.name} -> {node.output.name}"
        detail += f" ({info.unit})" if info.unit else ""
        symbol = self._declare(node.output, "perception", f"{detail}: {info.doc}")
        if symbol is not None:
            binding = sc.PerceptionBinding(info.name, node.output.name, options)
            self.outputs[node.output.name] = (binding, type_of_unit(info.unit), symbol)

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
                continue
            if low > high or math.isinf(low) or math.isinf(high):
                self.ctx.error(
                    p.span, "E401", f"the bounds of {p.name.name} must be finite with low <= high"
                )
                continue
            if initial is None and p.initial is not None:
                continue
            initial = (low + high) / 2 if initial is None else initial
            if not low - 1e-12 <= initial <= high + 1e-12:
                self.ctx.error(
                    p.initial.span,
                    "E404",  # type: ignore[union-attr]
                    f"the initial value of {p.name.name} lies outside its bounds",
                    f"bounds [{self.ctx.source(p.low.span)}, {self.ctx.source(p.high.span)}]",
                )
                continue
            self.poisoned.discard(p.name.name)
            params.append(sc.ControllerParam(p.name.name, low, high, initial, unit, scale))
            bindings[p.name.name] = Binding(t, p.name.name, symbol)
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
            if "ego" in self.poisoned and target not in self.names:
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
                self.intermediates.add(target)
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

    # ------------------------------------------------------------ observe and surrogate

    def _observe(self, node: ast.ObserveDecl) -> None:
        scope = self._observables()
        for item in node.items:
            out, t = self._compile(scope, item.value)
            symbol = self._declare(item.target, "observe", f"observe {self.ctx.source(item.span)}")
            if symbol is not None:
                self.observe[item.target.name] = (out, t, symbol)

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
                    f"a second {_keyword(item)!r} in the surrogate",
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
        for ident in blocks["StateDecl"].names if "StateDecl" in blocks else ():
            symbol = self._declare(ident, "state", f"surrogate state {ident.name}")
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
            }
            for ident in blocks["RequireDecl"].names:
                spec = self._spec(ident)
                if spec is not None:
                    self._spec_signals(
                        ident,
                        spec,
                        provided,
                        "the surrogate",
                        "phi_M may read surrogate states, perception outputs and controls",
                    )
                    specs.append(spec)
        return sc.Surrogate(
            state=tuple(state_symbols),
            alpha={n: e for n, (e, _) in alpha.items()},
            initial={n: e for n, (e, _) in initial.items()},
            dynamics=dynamics,
            perceive=perceive,
            specs=tuple(specs),
        )

    def _state_block(
        self,
        block: ast.AssignBlock | None,
        states: dict[str, Symbol],
        scope: Scope,
        want: dict[str, Type],
    ) -> dict[str, tuple[rx.Expr, Type]]:
        out: dict[str, tuple[rx.Expr, Type]] = {}
        if block is None:
            return out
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
                self.ctx.error(
                    item.target.span, "E202", f"{name!r} is defined twice in {block.kind}"
                )
                continue
            self.ctx.refer(item.target.span, states[name])
            out[name] = self._compile(scope, item.value, want.get(name), f"{name}")
        for name in states:
            if name not in out and not misspelt:
                self.ctx.error(
                    block.span,
                    "E506",
                    f"state {name!r} has no {block.kind} equation",
                    f"add `{name} = ...` to the {block.kind} block",
                )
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
        out: dict[str, sc.Dynamics] = {}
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
                self.ctx.error(item.target.span, "E202", f"{name}' is defined twice")
                continue
            self.ctx.refer(item.target.span, states[name])
            state_t = self.states[name]
            want = of_dim(div(state_t.dim, (0, 1, 0))) if state_t.kind == "dim" else None
            rhs, disturbance = item.value, None
            if isinstance(rhs, ast.BinOp) and rhs.op == "+" and isinstance(rhs.right, ast.ListExpr):
                disturbance = self._disturbance(rhs.right, want)
                rhs = rhs.left
            expr, _ = self._compile(scope, rhs, want, f"{name}'")
            out[name] = sc.Dynamics(name, expr, disturbance)
        for name in states:
            if name not in out and not misspelt:
                self.ctx.error(block.span, "E506", f"state {name!r} has no equation {name}' = ...")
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
            nominal, inputs = item.value, None
            if (
                isinstance(nominal, ast.BinOp)
                and nominal.op == "+"
                and isinstance(nominal.right, ast.CallExpr)
                and nominal.right.fn.name == "E"
            ):
                inputs = self._error_inputs(nominal.right, bindings)
                nominal = nominal.left
            expr, _ = self._compile(scope, nominal, want, name)
            out[name] = sc.PerceptionRelation(name, expr, inputs)
        for name in self.outputs:
            if name not in out and not misspelt:
                self.ctx.error(
                    block.span,
                    "E507",
                    f"perception output {name!r} has no relation in perceive",
                    f"add `{name} = <state> + E(<states>)`, or `{name} = <state>` if exact",
                )
        return tuple(out[n] for n in self.outputs if n in out)

    def _error_inputs(self, call: ast.CallExpr, bindings: dict[str, Binding]) -> tuple[str, ...]:
        names = []
        for arg in call.args:
            if not isinstance(arg, ast.NameRef) or arg.name not in bindings:
                self.ctx.error(
                    arg.span,
                    "E201",
                    "the inputs of E(...) must be surrogate states",
                    suggest(getattr(arg, "name", ""), bindings, "states"),
                )
                continue
            self.ctx.refer(arg.span, bindings[arg.name].symbol)  # type: ignore[arg-type]
            names.append(arg.name)
        if not call.args:
            self.ctx.error(
                call.span, "E206", "E(...) takes the surrogate states the error depends on"
            )
        return tuple(names)

    # ------------------------------------------------------------ settings

    def _settings(self, nodes: list[ast.SettingsDecl], kind: str, cls: type) -> Any:
        fields = {f.name: f for f in dataclasses.fields(cls)}
        values: dict[str, Any] = {}
        for node in nodes:
            if node.kind != kind:
                continue
            for setting in node.settings:
                key = setting.key.name
                if key not in fields:
                    self.ctx.error(
                        setting.key.span,
                        "E222",
                        f"unknown {kind} setting {key!r}",
                        suggest(key, fields, f"{kind} settings"),
                    )
                    continue
                if key in values:
                    self.ctx.error(setting.key.span, "E202", f"setting {key!r} is given twice")
                    continue
                value = _setting_value(self.ctx, setting, type(fields[key].default))
                if value is not None:
                    values[key] = value
        return cls(**values)


def _setting_value(ctx: Context, setting: ast.Setting, want: type) -> Any:
    value, key = setting.value, setting.key.name
    if want is bool:
        if isinstance(value, bool):
            return value
        ctx.error(setting.value_span, "E405", f"{key} takes true or false")
        return None
    if want is str:
        if isinstance(value, str):
            return value
        ctx.error(setting.value_span, "E405", f"{key} takes a name")
        return None
    if isinstance(value, bool | str):
        ctx.error(setting.value_span, "E405", f"{key} takes a number")
        return None
    if want is int:
        if not float(value).is_integer():
            ctx.error(setting.value_span, "E405", f"{key} takes a whole number")
            return None
        return int(value)
    return float(value)


def _keyword(node: Any) -> str:
    return {
        ast.ScenarioDecl: "scenario",
        ast.WorldDecl: "world",
        ast.StepDecl: "step",
        ast.TerminateDecl: "terminate",
        ast.ControllerDecl: "controller",
        ast.SurrogateDecl: "surrogate",
        ast.StateDecl: "state",
        ast.DynamicsBlock: "dynamics",
        ast.RequireDecl: "require",
    }.get(type(node), getattr(node, "kind", "statement"))


def _top(ctx: Context) -> Span:
    return Span(ctx.file, 1, 1, 1, 2)
