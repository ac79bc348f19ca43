"""The `falsify`, `synthesize`, `learn` and `certify` statements: keys are the fields of the
runtime's settings dataclasses (an unknown key is an error at its position, with a
did-you-mean hint), values are checked against each field's declaration
(cegis.runtime.settings: choices, min, max), and settings that cannot go together (the
dataclass's `conflict()`) are an error at the statement, so lint refuses every line the run
would. A setting in a unit the scenario fixes (learn's `bound`, in the learned outputs' unit)
may be written with one, `bound 15 cm`, and is converted to SI; every other number is plain."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from cegis.lang import ast
from cegis.lang.context import Context, suggest
from cegis.lang.exprs import Type
from cegis.lang.units import parse_unit
from cegis.runtime import scenario as sc
from cegis.runtime.settings import choices, problem

#: statement keyword -> the settings dataclass whose fields are its keys
SETTINGS: dict[str, type] = {
    "falsify": sc.FalsifySettings,
    "synthesize": sc.SynthesizeSettings,
    "learn": sc.LearnSettings,
    "certify": sc.CertifySettings,
}


def settings(
    ctx: Context,
    nodes: list[ast.SettingsDecl],
    kind: str,
    cls: type,
    units: Mapping[str, tuple[Type | None, str]] | None = None,
) -> Any:
    """The `kind` statements' settings as a `cls`; `units` maps a key that may carry a unit to
    the type its value must have (None: no one unit fits) and the words that say whose it is."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    values: dict[str, Any] = {}
    mine = [node for node in nodes if node.kind == kind]
    refused = False
    for node in mine:
        for setting in node.settings:
            key = setting.key.name
            if key not in fields:
                ctx.error(
                    setting.key.span,
                    "E222",
                    f"unknown {kind} setting {key!r}",
                    suggest(key, fields, f"{kind} settings"),
                )
                refused = True
                continue
            if key in values:
                ctx.error(setting.key.span, "E202", f"setting {key!r} is given twice")
                continue
            value = _setting_value(ctx, setting, type(fields[key].default))
            if value is not None and setting.unit is not None:
                value = _in_si(ctx, setting, value, (units or {}).get(key), kind)
            if value is not None and _declared(ctx, setting, value, fields[key], kind):
                values[key] = value
            else:
                refused = True
    result = cls(**values)
    conflict = getattr(result, "conflict", None)
    why = conflict() if conflict and mine and not refused else None
    if why:
        ctx.error(mine[-1].span, "E406", why)
    return result


def _declared(
    ctx: Context, setting: ast.Setting, value: Any, field: dataclasses.Field, kind: str
) -> bool:
    """Whether `value` keeps to its field's declaration; an error at the value if not."""
    key = field.name
    why = problem(value, field.metadata)
    if why is None:
        return True
    allowed = choices(field.metadata)
    if allowed is not None:
        ctx.error(
            setting.value_span,
            "E407",
            f"unknown {key} {value!r}",
            suggest(str(value), allowed, f"{key}s"),
        )
    else:
        ctx.error(setting.value_span, "E406", f"{kind} {key} {why}, not {_shown(value)}")
    return False


def _in_si(
    ctx: Context,
    setting: ast.Setting,
    value: float,
    unit: tuple[Type | None, str] | None,
    kind: str,
) -> float | None:
    """`value` written with `setting.unit`, in SI, if the setting takes that unit; else None
    and an error at the unit."""
    key, written = setting.key.name, setting.unit
    assert written is not None
    if unit is None:
        ctx.error(
            written.span, "E405", f"{kind} {key} takes a plain number, without {written.text}"
        )
        return None
    want, whose = unit
    if want is None:
        ctx.error(written.span, "E405", f"{kind} {key} has no one unit ({whose}): write it in SI")
        return None
    parsed = parse_unit(written.text)  # the grammar's QUANTITY admits known units only
    if parsed.dim != want.dim:
        ctx.error(
            written.span,
            "E302",
            f"{kind} {key} is in {want.show()} ({whose}), not {written.text}",
        )
        return None
    return value * parsed.scale


def _shown(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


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
