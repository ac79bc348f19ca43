"""The compiled scenario: the plain objects lang/ produces from a .scn file and runtime/ runs.

All quantities are in SI units (m, s, rad, m/s, ...); each declaration keeps the unit it was written
in so that values can be shown and read back in the user's unit.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError
from cegis.runtime.expr import NUMPY, Backend, Compiled, Expr, Name, compile_expr, to_text
from cegis.runtime.mtl.formula import Spec
from cegis.runtime.settings import SEED

Value = float | str


@dataclass(frozen=True)
class Range:
    """Uniform over [low, high]."""

    low: float
    high: float


@dataclass(frozen=True)
class Options:
    """One of a finite set of values (numbers or names)."""

    values: tuple[Value, ...]


@dataclass(frozen=True)
class Normal:
    """A normal distribution truncated to [low, high]."""

    mean: float
    std: float
    low: float
    high: float


Distribution = Range | Options | Normal


@dataclass(frozen=True)
class Param:
    """A world parameter: one dimension of the space the falsifier searches.

    `unit` is the unit the parameter was declared in ("" if none) and `scale` converts a value in
    that unit to SI (km/h: 1/3.6).
    """

    name: str
    distribution: Distribution
    unit: str = ""
    scale: float = 1.0

    @property
    def categorical(self) -> bool:
        return isinstance(self.distribution, Options)

    def default(self) -> Value:
        """The value used when none is given: a range's midpoint, the mean, the first option."""
        d = self.distribution
        if isinstance(d, Range):
            return (d.low + d.high) / 2
        if isinstance(d, Normal):
            return d.mean
        return d.values[0]

    def check(self, value: Value) -> Value:
        """`value` (SI) if it lies in the parameter's support, else a CegisError saying why."""
        d = self.distribution
        if isinstance(d, Options):
            for option in d.values:
                if option == value or (
                    isinstance(option, float)
                    and not isinstance(value, str)
                    and math.isclose(option, float(value))
                ):
                    return option
            shown = ", ".join(self.show(v) for v in d.values)
            raise CegisError(f"parameter {self.name}: {self.show(value)} is not one of {shown}")
        return _within(f"parameter {self.name}", value, d.low, d.high, self.show)

    def from_unit(self, value: float) -> float:
        return value * self.scale

    def to_unit(self, value: float) -> float:
        return value / self.scale

    def in_unit(self, value: Value) -> Value:
        """`value` (SI) as the user reads and writes it: in the declared unit, a name as it is.
        A numeric option is rounded to 12 digits, so `Options([10, 20]) km/h` reads 10 and 20
        (what `--param` takes back), not 10.000000000000002."""
        if isinstance(value, str):
            return value
        shown = self.to_unit(float(value))
        return float(f"{shown:.12g}") if self.categorical else shown

    def show(self, value: Value) -> str:
        if isinstance(value, str):
            return repr(value)
        text = f"{self.in_unit(value):g}"
        return f"{text} {self.unit}" if self.unit else text


def _within(what: str, value: Value, low: float, high: float, show) -> float:
    """`value` as a float if it is a finite number in [low, high] (to rounding), else why not."""
    if isinstance(value, str) or not math.isfinite(float(value)):
        raise CegisError(f"{what}: {value!r} is not a finite number")
    tolerance = 1e-9 * max(1.0, abs(low), abs(high))
    if not low - tolerance <= float(value) <= high + tolerance:
        raise CegisError(f"{what}: {show(value)} is outside [{show(low)}, {show(high)}]")
    return float(value)


@dataclass(frozen=True)
class ParamSpace:
    """The scenario's parameters, in declaration order."""

    params: tuple[Param, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    def __getitem__(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise CegisError(f"unknown parameter {name!r}; the scenario has {', '.join(self.names)}")

    def __len__(self) -> int:
        return len(self.params)

    def defaults(self) -> dict[str, Value]:
        return {p.name: p.default() for p in self.params}

    def complete(self, values: Mapping[str, Value]) -> dict[str, Value]:
        """A full, checked assignment (SI): `values` with defaults for the parameters not given."""
        for name in values:
            self[name]
        return {p.name: p.check(values.get(p.name, p.default())) for p in self.params}


@dataclass(frozen=True)
class Placement:
    """Where an agent starts relative to another: `ahead of ego by 30 m`."""

    relation: str  # "ahead" or "behind"
    reference: str
    distance: Expr


@dataclass(frozen=True)
class AgentSpec:
    """`name = new Kind with prop value, ...`: an agent of a kind the world knows."""

    name: str
    kind: str
    properties: Mapping[str, Expr]
    placement: Placement | None = None


@dataclass(frozen=True)
class WorldSpec:
    """`world pybullet.straight_road with ...`: a registered world and its properties."""

    name: str
    properties: Mapping[str, Expr] = field(default_factory=dict)


@dataclass(frozen=True)
class PerceptionBinding:
    """`perception lane_camera -> d_hat`: which registered module produces which estimate."""

    module: str
    output: str
    options: Mapping[str, Expr] = field(default_factory=dict)


@dataclass(frozen=True)
class ControllerParam:
    """A tunable controller parameter: bounds and initial value in SI, declared unit kept."""

    name: str
    low: float
    high: float
    initial: float
    unit: str = ""
    scale: float = 1.0

    def check(self, value: float) -> float:
        """`value` (SI) if it lies in the parameter's bounds, else a CegisError saying why."""
        return _within(f"controller parameter {self.name}", value, self.low, self.high, self.show)

    def in_unit(self, value: float) -> float:
        """`value` (SI) in the declared unit."""
        return value / self.scale

    def from_unit(self, value: float) -> float:
        """`value` in the declared unit, in SI."""
        return value * self.scale

    def show(self, value: float) -> str:
        text = f"{self.in_unit(value):g}"
        return f"{text} {self.unit}" if self.unit else text


@dataclass(frozen=True)
class ControllerState:
    """A value the law keeps between steps: z(0) = `initial` (over the controller parameters),
    z(i+1) = `update` (over the parameters, the perception outputs, the states' values at step i
    and the law's assignments of step i). `unit` is the declared unit ("" if none)."""

    name: str
    initial: Expr
    update: Expr
    unit: str = ""


@dataclass(frozen=True)
class ControllerTemplate:
    """pi(p, y, z): assignments evaluated in order; each may read parameters, perception
    outputs, the controller's state z(i) and earlier assignments. The names that match the
    ego's actuators are the controls. After the law every state is updated at once
    (cegis.runtime.surrogate.rollout.advance_state); a memoryless law has no state."""

    name: str
    params: tuple[ControllerParam, ...]
    law: tuple[tuple[str, Expr], ...]
    state: tuple[ControllerState, ...] = ()

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    def initial(self) -> dict[str, float]:
        return {p.name: p.initial for p in self.params}

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(z.name for z in self.state)


@dataclass(frozen=True)
class Dynamics:
    """x' = rhs (+ a disturbance in [low, high]): one state's ODE in the surrogate's f_M."""

    state: str
    rhs: Expr
    disturbance: tuple[float, float] | None = None


@dataclass(frozen=True)
class PerceptionRelation:
    """y in {nominal(x_M)} + E(f(x_M)): h_M for one output; E is learned over the `features`
    f, the arguments of its `E(...)` term (expressions of the surrogate state, SI), each in its
    unit (`feature_units`, as the states' units: "m", "rad"; "" for a plain number).

    `features` is None when the output is exact (no E term).
    """

    output: str
    nominal: Expr
    features: tuple[Expr, ...] | None = None
    feature_units: tuple[str, ...] = ()

    @property
    def error_inputs(self) -> tuple[str, ...] | None:
        """The features' names: their text (a plain state is its own name), the `inputs` of a
        learned OutputModel."""
        return None if self.features is None else tuple(to_text(f) for f in self.features)

    def feature_values(self, states: Mapping[str, Any], backend: Backend = NUMPY) -> Any:
        """The features at the states (arrays or tensors of one shape [...]), stacked [..., k]."""
        return backend.stack([f(states) for f in _compiled_features(self.features or (), backend)])

    @property
    def truth(self) -> str | None:
        """The model state this output estimates, when the nominal model is that state."""
        return self.nominal.id if isinstance(self.nominal, Name) else None


@dataclass(frozen=True)
class Surrogate:
    """The surrogate model M(f_M, h_M, X_M^0) with alpha: X_S -> X_M and its own spec phi_M."""

    state: tuple[str, ...]
    alpha: Mapping[str, Expr]  # state -> expression over simulator observables
    initial: Mapping[str, Expr]  # state -> expression over scenario parameters (X_M^0)
    dynamics: tuple[Dynamics, ...]
    perceive: tuple[PerceptionRelation, ...]
    specs: tuple[Spec, ...]
    units: Mapping[str, str] = field(default_factory=dict)  # state -> its unit, from alpha


# The samplers that ship (cegis.runtime.falsify.samplers.SAMPLERS; a test keeps them equal).
BUILTIN_SAMPLERS = (
    "annealing",
    "bayesian",
    "corners",
    "cross-entropy",
    "halton",
    "random",
    "sobol",
)


def sampler_names() -> tuple[str, ...]:
    """The registered falsification samplers, a user's `register_sampler` included, without
    importing the samplers (and scipy) for `cegis lint`: only a program that imported them can
    have registered one."""
    samplers = sys.modules.get("cegis.runtime.falsify.samplers")
    return tuple(sorted(samplers.SAMPLERS)) if samplers else BUILTIN_SAMPLERS


# The fields' metadata declares what lint accepts (cegis.runtime.settings).
@dataclass(frozen=True)
class FalsifySettings:
    sampler: str = field(default="bayesian", metadata={"choices": sampler_names})
    budget: int = field(default=200, metadata={"min": 1})
    seed: int = field(default=0, metadata=SEED)


@dataclass(frozen=True)
class SynthesizeSettings:
    """The `synthesize` line (docs/synthesis.md): the adversary, the rule that picks p, budgets.

    String choices and numeric ranges are declared in each field's metadata (for lint, and
    `cegis.runtime.settings.check_fields` for settings made in Python).
    """

    perception: str = field(default="episode", metadata={"choices": ("episode", "step")})
    disturbance: str = field(
        default="nominal", metadata={"choices": ("nominal", "worst", "random")}
    )
    select: str = field(default="nearest", metadata={"choices": ("nearest", "robust", "inner")})
    margin: float = field(default=0.01, metadata={"min": 0.0, "max": 1e6})
    depth: float = field(default=0.5, metadata={"min": 0.0, "max": 1.0})
    restarts: int = field(default=8, metadata={"min": 1, "max": 256})
    steps: int = field(default=60, metadata={"min": 1, "max": 100_000})
    iterations: int = field(default=8, metadata={"min": 1, "max": 1000})
    attack: int = field(default=256, metadata={"min": 1, "max": 100_000})
    attack_steps: int = field(default=5, metadata={"min": 0, "max": 10_000})
    checks: int = field(default=10_000, metadata={"min": 0, "max": 1_000_000})
    temperature: float = field(default=0.05, metadata={"min": 1e-6, "max": 100.0})
    seed: int = field(default=0, metadata=SEED)


# The largest episode a run takes: samples per episode (horizon / step) and simulated time.
MAX_EPISODE_STEPS = 20_000
MAX_HORIZON = 3600.0  # s


def episode_problem(step: float, horizon: float) -> str | None:
    """Why a run would refuse an episode of `horizon` s sampled every `step` s, or None."""
    if not (0 < step < math.inf and 0 < horizon < math.inf):
        return "the step and the horizon must be positive, finite times"
    if horizon > MAX_HORIZON:
        return f"an episode lasts at most {MAX_HORIZON:g} s, not {horizon:g} s"
    if horizon / step > MAX_EPISODE_STEPS:
        return (
            f"an episode has at most {MAX_EPISODE_STEPS:,} steps, not {horizon / step:.4g} "
            f"({horizon:g} s in steps of {step:g} s)"
        )
    return None


#: The kinds of cluster domain D_j (`learn domain`, see runtime/learning/bands.py).
DOMAINS = ("box", "oblique", "hull", "cell")


@dataclass(frozen=True)
class LearnSettings:
    """How the perception error model E is learned from counterexamples (`learn` line).

    The clusters of each output are found by `method`: `gmm` or `kmeans` in the standardised
    X_M x Y_i space, or `tree`, the leaves of a tree over the E inputs grown by the split that
    narrows the bands most (runtime/learning/learn.py). `clusters` fixes their number; 0 chooses
    the smallest number up to `max_clusters` whose every cluster has a mean band width (over its
    own points) of at most `bound` (SI, the output's unit). `domain` is the kind of each
    cluster's domain D_j: the paper's smallest axis-aligned `box`, a box in the cluster's
    principal axes (`oblique`), its convex `hull` (see runtime/learning/bands.py), or (with
    `tree`) its leaf's whole `cell` within the box of the data, with a constant band; `auto`
    (the default) is `cell` for `tree` and `hull` for the others. Points
    where nothing was detected (+inf) form miss regions: single-linkage groups whose
    members lie within `miss_gap` (standardised X_M units) of one another. Boxes and bands are
    widened by `margin` times their leave-one-out margins (0: the paper's smallest box and
    tightest band). `region` "safe" keeps each trace up to its first exit from phi_M's safe set,
    "all" every step. `folds` > 1 also measures the model's held-out coverage: the share of each
    trace's perception samples inside the model learned without it, `folds`-fold over whole
    traces (0: not measured; it costs `folds` more fits). `choose` "score" chooses the number of
    clusters by those folds instead of `bound`: the least cross-validated interval score at
    level `coverage` (runtime/learning/coverage.py), which weighs width against held-out misses.
    `calibrate` "conformal" widens every band of an output by the conformal quantile at level
    `coverage` of the held-out distances of those folds (0 when the held-out errors already lie
    inside at that level; none with too few traces for the level): a model of a few traces
    allows what its held-out traces say it misses, one of many is the fitted one. "none" keeps
    the fitted model.
    """

    method: str = field(default="tree", metadata={"choices": ("kmeans", "gmm", "tree")})
    domain: str = field(default="auto", metadata={"choices": ("auto", *DOMAINS)})
    clusters: int = field(default=0, metadata={"min": 0, "max": 50})
    max_clusters: int = field(default=40, metadata={"min": 1, "max": 50})
    bound: float = field(default=0.5, metadata={"min": 0.0})
    miss_gap: float = field(default=0.5, metadata={"min": 0.0})
    margin: float = field(default=0.0, metadata={"min": 0.0, "max": 100.0})
    region: str = field(default="safe", metadata={"choices": ("safe", "all")})
    folds: int = field(default=5, metadata={"min": 0, "max": 20})
    choose: str = field(default="width", metadata={"choices": ("width", "score")})
    coverage: float = field(default=0.9, metadata={"min": 0.5, "max": 0.999})
    calibrate: str = field(default="conformal", metadata={"choices": ("conformal", "none")})
    seed: int = field(default=0, metadata=SEED)

    def __post_init__(self) -> None:
        if self.domain == "auto":
            object.__setattr__(self, "domain", "cell" if self.method == "tree" else "hull")

    def conflict(self) -> str | None:
        """Why these settings cannot be used together (None: they can): what no field's own
        declaration says. Lint reports it at the `learn` line; the learner refuses it."""
        if self.margin > 0 and self.domain != "box":
            return (
                f"learn margin {self.margin:g} widens box domains only: use margin 0 with domain "
                f"{self.domain}, or domain box"
            )
        if self.domain == "cell" and self.method != "tree":
            return (
                f"learn domain cell is a tree leaf's cell: it needs method tree, not method "
                f"{self.method}"
            )
        if self.choose == "score" and (self.clusters or self.folds < 2):
            return (
                "learn choose score chooses the number of clusters by cross-validation: it needs "
                f"clusters 0 and folds 2-20, not clusters {self.clusters} and folds {self.folds}"
            )
        if self.calibrate == "conformal" and self.folds < 2:
            return (
                "learn calibrate conformal widens the bands by held-out traces: it needs folds "
                f"2-20, not folds {self.folds} (or calibrate none)"
            )
        return None


@dataclass(frozen=True)
class CertifySettings:
    """The statistical certificate of a controller (`certify` line, `cegis certify`): `n`
    worlds drawn i.i.d. from the parameter distributions, the exact one-sided Clopper-Pearson
    bound on the violation probability at `confidence`. A successful `cegis check` ends with
    one; `n` 0 turns that off."""

    n: int = field(default=1000, metadata={"min": 0, "max": 1_000_000})
    confidence: float = field(default=0.95, metadata={"min": 0.5, "max": 0.9999})


@dataclass(frozen=True)
class Scenario:
    """Everything a campaign or a synthesis problem needs, checked and in SI units."""

    name: str
    source: Path
    world: WorldSpec
    step: float  # s, the controller and perception period
    horizon: float  # s
    params: ParamSpace
    agents: tuple[AgentSpec, ...]
    perception: tuple[PerceptionBinding, ...]
    controller: ControllerTemplate
    surrogate: Surrogate
    specs: tuple[Spec, ...]  # phi_S, checked on the simulator
    observe: Mapping[str, Expr]  # spec signals computed from observables besides alpha's
    signal_units: Mapping[str, str]  # declared unit of every signal of the imported .mtl files
    falsify: FalsifySettings = FalsifySettings()
    synthesize: SynthesizeSettings = SynthesizeSettings()
    learn: LearnSettings = LearnSettings()
    imports: tuple[Path, ...] = ()  # the .mtl files it imports, as read
    certify: CertifySettings = CertifySettings()

    def __post_init__(self) -> None:
        why = episode_problem(self.step, self.horizon)
        if why is not None:
            raise CegisError(f"scenario {self.name}: {why}")

    @property
    def steps(self) -> int:
        """Samples in one episode: t = 0, step, ..., horizon."""
        return int(round(self.horizon / self.step)) + 1

    def truth_of(self, output: str) -> str | None:
        """The signal a perception output estimates (from the surrogate's perceive block)."""
        for relation in self.surrogate.perceive:
            if relation.output == output:
                return relation.truth
        return None


@cache
def _compiled_features(features: tuple[Expr, ...], backend: Backend) -> tuple[Compiled, ...]:
    return tuple(compile_expr(f, backend) for f in features)
