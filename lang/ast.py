"""The syntax tree of .mtl and .scn files: plain dataclasses, a source span on every node.

lang.build makes them from the lark tree in one pass; lang.mtl and lang.scn check and compile
them. Expressions keep numbers as written (with their unit); conversion to SI happens when
compiling.
"""

from __future__ import annotations

from dataclasses import dataclass

from cegis.diagnostics import Span


@dataclass(frozen=True)
class Ident:
    """A name as written, e.g. a declaration's name or a dotted world name."""

    span: Span
    name: str


@dataclass(frozen=True)
class UnitText:
    """A unit written after a declaration: `km/h`, `m/s^2`."""

    span: Span
    text: str


# ---------------------------------------------------------------- expressions


@dataclass(frozen=True)
class Number:
    span: Span
    value: float


@dataclass(frozen=True)
class Quantity:
    """A number with a unit: `50 ms`, `8 m/s^2`."""

    span: Span
    value: float
    unit: UnitText


@dataclass(frozen=True)
class NameRef:
    """A name or a dotted observable (`ego.speed`); `parts` are the dotted pieces."""

    span: Span
    name: str
    parts: tuple[Ident, ...]


@dataclass(frozen=True)
class UnaryOp:
    span: Span
    op: str  # "-", "+", "not"
    arg: Expr


@dataclass(frozen=True)
class BinOp:
    span: Span
    op: str  # "+", "-", "*", "/", "^"
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Comparison:
    span: Span
    op: str
    left: Expr
    right: Expr


@dataclass(frozen=True)
class BoolOp:
    span: Span
    op: str  # "and", "or"
    left: Expr
    right: Expr


@dataclass(frozen=True)
class CallExpr:
    span: Span
    fn: Ident
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class IfExpr:
    span: Span
    cond: Expr
    then: Expr
    otherwise: Expr


@dataclass(frozen=True)
class ListExpr:
    """`[a, b, ...]`: an Options list, or the disturbance bounds of a dynamics equation."""

    span: Span
    items: tuple[Expr, ...]


@dataclass(frozen=True)
class StringLit:
    span: Span
    value: str


Expr = (
    Number
    | Quantity
    | NameRef
    | UnaryOp
    | BinOp
    | Comparison
    | BoolOp
    | CallExpr
    | IfExpr
    | ListExpr
    | StringLit
)

# ---------------------------------------------------------------- formulas


@dataclass(frozen=True)
class Bounds:
    span: Span
    low: Expr
    high: Expr


@dataclass(frozen=True)
class FConst:
    span: Span
    value: bool


@dataclass(frozen=True)
class FCompare:
    span: Span
    op: str
    left: Expr
    right: Expr


@dataclass(frozen=True)
class FName:
    """An expression standing alone as a formula: the name of another spec, or an error."""

    span: Span
    expr: Expr


@dataclass(frozen=True)
class FNot:
    span: Span
    arg: FormulaNode


@dataclass(frozen=True)
class FBool:
    span: Span
    op: str  # "and", "or", "implies"
    left: FormulaNode
    right: FormulaNode


@dataclass(frozen=True)
class FUnaryTemporal:
    span: Span
    op: str  # "always", "eventually", "historically", "once", "next", "prev"
    bounds: Bounds | None
    arg: FormulaNode


@dataclass(frozen=True)
class FBinaryTemporal:
    span: Span
    op: str  # "until", "since"
    bounds: Bounds | None
    left: FormulaNode
    right: FormulaNode


FormulaNode = FConst | FCompare | FName | FNot | FBool | FUnaryTemporal | FBinaryTemporal

# ---------------------------------------------------------------- .mtl


@dataclass(frozen=True)
class SignalDecl:
    span: Span
    name: Ident
    unit: UnitText | None


@dataclass(frozen=True)
class SpecDecl:
    span: Span
    name: Ident
    formula: FormulaNode


@dataclass(frozen=True)
class MtlFile:
    statements: tuple[SignalDecl | SpecDecl, ...]


# ---------------------------------------------------------------- .scn


@dataclass(frozen=True)
class Property:
    """`with name value`."""

    span: Span
    name: Ident
    value: Expr


@dataclass(frozen=True)
class ScenarioDecl:
    span: Span
    name: Ident


@dataclass(frozen=True)
class ImportDecl:
    span: Span
    path: str
    path_span: Span


@dataclass(frozen=True)
class WorldDecl:
    span: Span
    name: Ident
    properties: tuple[Property, ...]


@dataclass(frozen=True)
class StepDecl:
    span: Span
    value: Expr


@dataclass(frozen=True)
class TerminateDecl:
    span: Span
    value: Expr


@dataclass(frozen=True)
class ParamDecl:
    span: Span
    name: Ident
    distribution: Ident
    args: tuple[Expr, ...]
    unit: UnitText | None


@dataclass(frozen=True)
class PlacementNode:
    span: Span
    relation: str  # "ahead" or "behind"
    reference: Ident
    distance: Expr


@dataclass(frozen=True)
class AgentDecl:
    span: Span
    name: Ident
    kind: Ident
    placement: PlacementNode | None
    properties: tuple[Property, ...]


@dataclass(frozen=True)
class PerceptionDecl:
    span: Span
    module: Ident
    output: Ident
    options: tuple[Property, ...]


@dataclass(frozen=True)
class ControllerParamDecl:
    span: Span
    name: Ident
    low: Expr
    high: Expr
    unit: UnitText | None
    initial: Expr | None


@dataclass(frozen=True)
class Assignment:
    span: Span
    target: Ident
    value: Expr


@dataclass(frozen=True)
class ControllerStateDecl:
    """`state z : UNIT = INITIAL` in a controller: a value the law keeps between steps."""

    span: Span
    name: Ident
    unit: UnitText | None
    initial: Expr


@dataclass(frozen=True)
class StateUpdate:
    """`next z = EXPRESSION` in a controller: the state's value at the next step."""

    span: Span
    target: Ident
    value: Expr


@dataclass(frozen=True)
class ControllerDecl:
    """The controller's head and its body in order: the law's assignments, the state
    declarations and their updates."""

    span: Span
    name: Ident
    params: tuple[ControllerParamDecl, ...]
    body: tuple[Assignment | ControllerStateDecl | StateUpdate, ...]


@dataclass(frozen=True)
class ObserveDecl:
    span: Span
    items: tuple[Assignment, ...]


@dataclass(frozen=True)
class StateDecl:
    span: Span
    names: tuple[Ident, ...]


@dataclass(frozen=True)
class AssignBlock:
    """`alpha`, `init` or `perceive` with its indented assignments."""

    span: Span
    kind: str
    items: tuple[Assignment, ...]


@dataclass(frozen=True)
class DynamicsBlock:
    span: Span
    items: tuple[Assignment, ...]  # target x for `x' = value`


@dataclass(frozen=True)
class RequireDecl:
    span: Span
    names: tuple[Ident, ...]


@dataclass(frozen=True)
class SurrogateDecl:
    span: Span
    items: tuple[StateDecl | AssignBlock | DynamicsBlock | RequireDecl, ...]


@dataclass(frozen=True)
class Setting:
    """`key value` in a falsify/synthesize/learn statement; value is a number, name, string or
    bool, and a number may carry a unit (`bound 15 cm`), which the setting's check converts."""

    span: Span
    key: Ident
    value: float | str | bool
    value_span: Span
    is_name: bool = False
    unit: UnitText | None = None


@dataclass(frozen=True)
class SettingsDecl:
    span: Span
    kind: str  # "falsify", "synthesize", "learn" or "certify"
    settings: tuple[Setting, ...]


Statement = (
    ScenarioDecl
    | ImportDecl
    | WorldDecl
    | StepDecl
    | TerminateDecl
    | ParamDecl
    | AgentDecl
    | PerceptionDecl
    | ControllerDecl
    | ObserveDecl
    | SurrogateDecl
    | RequireDecl
    | SettingsDecl
)


@dataclass(frozen=True)
class ScnFile:
    statements: tuple[Statement, ...]
