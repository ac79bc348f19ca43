"""lark tree -> lang.ast dataclasses, in one pass, with a span on every node."""

from __future__ import annotations

from typing import Any

from lark import Token, Transformer, Tree, v_args

from cegis.diagnostics import Span
from cegis.lang import ast
from cegis.lang.units import NUMBER


def build(tree: Tree, text: str, file: str, language: str) -> Any:
    """The ast node of a parse tree (an MtlFile, ScnFile or, for `formula_only`, a formula)."""
    return _Builder(text, file, language).transform(tree)


def _code(line: str) -> str:
    """A line without its comment and trailing blanks."""
    quoted = False
    for i, char in enumerate(line):
        if char == '"':
            quoted = not quoted
        elif char == "#" and not quoted:
            return line[:i].rstrip()
    return line.rstrip()


@v_args(meta=True)
class _Builder(Transformer):
    def __init__(self, text: str, file: str, language: str) -> None:
        super().__init__()
        self.text = text
        self.lines = text.split("\n")
        self.file = file
        self.language = language

    # ------------------------------------------------------------ spans

    def tok(self, token: Token) -> Span:
        return Span(self.file, token.line, token.column, token.end_line, token.end_column)

    def meta(self, meta: Any) -> Span:
        return Span(self.file, meta.line, meta.column, meta.end_line, meta.end_column)

    def stmt(self, meta: Any, children: list[Any]) -> Span:
        """A statement's span: from its first token to the end of the code on the line of its
        last part (not the comment, newline and indentation after it)."""
        last = meta.line
        for child in children:
            if isinstance(child, Token) and child.type not in ("_NL", "_INDENT", "_DEDENT"):
                last = max(last, child.end_line)
            elif isinstance(child, tuple):
                last = max([last, *(c.span.end_line for c in child if hasattr(c, "span"))])
            elif hasattr(child, "span"):
                last = max(last, child.span.end_line)
        line = self.lines[last - 1] if last - 1 < len(self.lines) else ""
        end = len(_code(line)) + 1
        if last == meta.line:
            end = max(end, meta.column + 1)
        return Span(self.file, meta.line, meta.column, last, end)

    def ident(self, token: Token) -> ast.Ident:
        return ast.Ident(self.tok(token), str(token))

    def unit_text(self, meta: Any) -> ast.UnitText:
        return ast.UnitText(self.meta(meta), self.text[meta.start_pos : meta.end_pos])

    # ------------------------------------------------------------ expressions

    def number(self, meta, children):
        return ast.Number(self.meta(meta), float(children[0]))

    def quantity(self, meta, children):
        token: Token = children[0]
        text = str(token)
        match = NUMBER.match(text)
        assert match is not None
        rest = text[match.end() :]
        offset = match.end() + len(rest) - len(rest.lstrip())
        unit_span = Span(
            self.file, token.line, token.column + offset, token.end_line, token.end_column
        )
        unit = ast.UnitText(unit_span, rest.strip())
        return ast.Quantity(self.tok(token), float(match.group(0)), unit)

    def name(self, meta, children):
        parts = tuple(self.ident(t) for t in children)
        return ast.NameRef(self.meta(meta), ".".join(p.name for p in parts), parts)

    def call(self, meta, children):
        fn, args = children
        return ast.CallExpr(self.meta(meta), self.ident(fn), tuple(args or ()))

    def args(self, meta, children):
        return tuple(children)

    def _binary(op: str):  # noqa: N805
        def method(self, meta, children):
            return ast.BinOp(self.meta(meta), op, children[0], children[1])

        return method

    add, sub, mul, div, pow = _binary("+"), _binary("-"), _binary("*"), _binary("/"), _binary("^")

    def neg(self, meta, children):
        return ast.UnaryOp(self.meta(meta), "-", children[0])

    def pos(self, meta, children):
        return ast.UnaryOp(self.meta(meta), "+", children[0])

    def compare(self, meta, children):
        left, op, right = children
        return ast.Comparison(self.meta(meta), str(op), left, right)

    def and_expr(self, meta, children):
        return ast.BoolOp(self.meta(meta), "and", children[0], children[1])

    def or_expr(self, meta, children):
        return ast.BoolOp(self.meta(meta), "or", children[0], children[1])

    def not_expr(self, meta, children):
        return ast.UnaryOp(self.meta(meta), "not", children[0])

    def if_expr(self, meta, children):
        return ast.IfExpr(self.meta(meta), *children)

    def list(self, meta, children):
        return ast.ListExpr(self.meta(meta), tuple(children[0] or ()))

    def string(self, meta, children):
        return ast.StringLit(self.meta(meta), str(children[0])[1:-1])

    def unit(self, meta, children):
        return self.unit_text(meta)

    def unit_factor(self, meta, children):
        return None

    def signed_int(self, meta, children):
        return None

    # ------------------------------------------------------------ formulas

    def bounds(self, meta, children):
        return ast.Bounds(self.meta(meta), children[0], children[1])

    def f_true(self, meta, children):
        return ast.FConst(self.meta(meta), True)

    def f_false(self, meta, children):
        return ast.FConst(self.meta(meta), False)

    def f_compare(self, meta, children):
        left, op, right = children
        return ast.FCompare(self.meta(meta), str(op), left, right)

    def f_name(self, meta, children):
        return ast.FName(self.meta(meta), children[0])

    def f_not(self, meta, children):
        return ast.FNot(self.meta(meta), children[0])

    def _bool(op: str):  # noqa: N805
        def method(self, meta, children):
            return ast.FBool(self.meta(meta), op, children[0], children[1])

        return method

    f_and, f_or, f_implies = _bool("and"), _bool("or"), _bool("implies")

    def _temporal(op: str):  # noqa: N805
        def method(self, meta, children):
            bounds, arg = children if len(children) == 2 else (None, children[0])
            return ast.FUnaryTemporal(self.meta(meta), op, bounds, arg)

        return method

    f_always, f_eventually = _temporal("always"), _temporal("eventually")
    f_historically, f_once = _temporal("historically"), _temporal("once")
    f_next, f_prev = _temporal("next"), _temporal("prev")

    def f_until(self, meta, children):
        left, bounds, right = children
        return ast.FBinaryTemporal(self.meta(meta), "until", bounds, left, right)

    def f_since(self, meta, children):
        left, bounds, right = children
        return ast.FBinaryTemporal(self.meta(meta), "since", bounds, left, right)

    def formula_only(self, meta, children):
        return children[0]

    # ------------------------------------------------------------ .mtl

    def start(self, meta, children):
        statements = tuple(c for c in children if not isinstance(c, Token))
        return ast.MtlFile(statements) if self.language == "mtl" else ast.ScnFile(statements)

    def signal_decl(self, meta, children):
        name, unit = children
        return ast.SignalDecl(self.stmt(meta, children), self.ident(name), unit)

    def spec_decl(self, meta, children):
        name, formula = children
        return ast.SpecDecl(self.stmt(meta, children), self.ident(name), formula)

    # ------------------------------------------------------------ .scn

    def scenario_decl(self, meta, children):
        return ast.ScenarioDecl(self.stmt(meta, children), self.ident(children[0]))

    def import_decl(self, meta, children):
        token = children[0]
        return ast.ImportDecl(self.stmt(meta, children), str(token)[1:-1], self.tok(token))

    def world_decl(self, meta, children):
        name, *props = children
        ident = ast.Ident(name.span, name.name)
        return ast.WorldDecl(self.stmt(meta, children), ident, tuple(props))

    def step_decl(self, meta, children):
        return ast.StepDecl(self.stmt(meta, children), children[0])

    def terminate_decl(self, meta, children):
        return ast.TerminateDecl(self.stmt(meta, children), children[0])

    def param_decl(self, meta, children):
        name, dist, args, unit = children
        return ast.ParamDecl(
            self.stmt(meta, children), self.ident(name), self.ident(dist), tuple(args or ()), unit
        )

    def property(self, meta, children):
        name, value = children
        return ast.Property(self.meta(meta), self.ident(name), value)

    def ahead(self, meta, children):
        reference, distance = children
        return ast.PlacementNode(self.meta(meta), "ahead", self.ident(reference), distance)

    def behind(self, meta, children):
        reference, distance = children
        return ast.PlacementNode(self.meta(meta), "behind", self.ident(reference), distance)

    def agent_decl(self, meta, children):
        name, kind, *rest = children
        placements = [r for r in rest if isinstance(r, ast.PlacementNode)]
        props = tuple(r for r in rest if isinstance(r, ast.Property))
        return ast.AgentDecl(
            self.stmt(meta, children),
            self.ident(name),
            self.ident(kind),
            placements[0] if placements else None,
            props,
        )

    def perception_decl(self, meta, children):
        module, output, *options = children
        return ast.PerceptionDecl(
            self.stmt(meta, children), self.ident(module), self.ident(output), tuple(options)
        )

    def controller_param(self, meta, children):
        name, low, high, unit, initial = children
        return ast.ControllerParamDecl(self.meta(meta), self.ident(name), low, high, unit, initial)

    def controller_decl(self, meta, children):
        name, *rest = children
        params = tuple(r for r in rest if isinstance(r, ast.ControllerParamDecl))
        body = next((r for r in rest if isinstance(r, tuple)), ())
        head = [c for c in children if not isinstance(c, tuple)]
        return ast.ControllerDecl(self.stmt(meta, head), self.ident(name), params, body)

    def controller_body(self, meta, children):
        return tuple(c for c in children if not isinstance(c, Token))

    def controller_state(self, meta, children):
        name, unit, initial = children
        return ast.ControllerStateDecl(self.stmt(meta, children), self.ident(name), unit, initial)

    def state_update(self, meta, children):
        target, value = children
        return ast.StateUpdate(self.stmt(meta, children), self.ident(target), value)

    def assignments(self, meta, children):
        return tuple(c for c in children if isinstance(c, ast.Assignment))

    def assignment(self, meta, children):
        target, value = children
        return ast.Assignment(self.stmt(meta, children), self.ident(target), value)

    derivatives = assignments
    derivative = assignment

    def observe_decl(self, meta, children):
        items = children[0] if children else ()
        return ast.ObserveDecl(self._head(meta, "observe"), items)

    def surrogate_decl(self, meta, children):
        items = children[0] if children else ()
        return ast.SurrogateDecl(self._head(meta, "surrogate"), items)

    def surrogate_body(self, meta, children):
        return tuple(c for c in children if not isinstance(c, Token))

    def state_decl(self, meta, children):
        return ast.StateDecl(self.stmt(meta, children), tuple(self.ident(t) for t in children))

    def _block(kind: str):  # noqa: N805
        def method(self, meta, children):
            items = children[0] if children else ()
            return ast.AssignBlock(self._head(meta, kind), kind, items)

        return method

    alpha_block, init_block, perceive_block = _block("alpha"), _block("init"), _block("perceive")

    def dynamics_block(self, meta, children):
        items = children[0] if children else ()
        return ast.DynamicsBlock(self._head(meta, "dynamics"), items)

    def require_decl(self, meta, children):
        return ast.RequireDecl(self.stmt(meta, children), tuple(self.ident(t) for t in children))

    model_require = require_decl

    def perception_setting(self, meta, children):
        """`perception step`: the key is a reserved word, so the grammar names it apart."""
        return self.setting(meta, [_word("perception", meta), children[0]])

    def step_value(self, meta, children):
        return _word("step", meta)

    def setting(self, meta, children):
        key, value = children
        if isinstance(value, Token):
            span = self.tok(value)
            if value.type == "NUMBER":
                number = float(value)
                return ast.Setting(self.meta(meta), self.ident(key), number, span)
            if value.type == "QUANTITY":
                quantity = self.quantity(meta, [value])
                return ast.Setting(
                    self.meta(meta), self.ident(key), quantity.value, span, unit=quantity.unit
                )
            if value.type == "STRING":
                return ast.Setting(self.meta(meta), self.ident(key), str(value)[1:-1], span)
            return ast.Setting(self.meta(meta), self.ident(key), str(value), span, is_name=True)
        return ast.Setting(self.meta(meta), self.ident(key), *value)

    def compound_name(self, meta, children):
        """A registered name with dashes or dots, `cross-entropy`, as written."""
        return (self.text[meta.start_pos : meta.end_pos], self.meta(meta))

    def negative(self, meta, children):
        return (-float(children[0]), self.meta(meta))

    def negative_quantity(self, meta, children):
        quantity = self.quantity(meta, children)
        return (-quantity.value, self.meta(meta), False, quantity.unit)

    def true(self, meta, children):
        return (True, self.meta(meta))

    def false(self, meta, children):
        return (False, self.meta(meta))

    def falsify_decl(self, meta, children):
        return ast.SettingsDecl(self.stmt(meta, children), "falsify", tuple(children))

    def synthesize_decl(self, meta, children):
        return ast.SettingsDecl(self.stmt(meta, children), "synthesize", tuple(children))

    def learn_decl(self, meta, children):
        return ast.SettingsDecl(self.stmt(meta, children), "learn", tuple(children))

    def certify_decl(self, meta, children):
        return ast.SettingsDecl(self.stmt(meta, children), "certify", tuple(children))

    def _head(self, meta: Any, keyword: str) -> Span:
        return Span(self.file, meta.line, meta.column, meta.line, meta.column + len(keyword))


def _word(text: str, meta: Any) -> Token:
    """A NAME token for a reserved word used as a setting key or value, where it starts."""
    token = Token("NAME", text, line=meta.line, column=meta.column)
    token.end_line, token.end_column = meta.line, meta.column + len(text)
    return token
