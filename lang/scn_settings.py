"""The `falsify`, `synthesize` and `learn` statements: keys are the fields of the runtime's
settings dataclasses (an unknown key is an error at its position, with a did-you-mean hint).
A field's metadata may limit its values: `choices` (a tuple of names), `min` and `max`."""

from __future__ import annotations

import dataclasses
from typing import Any

from cegis.lang import ast
from cegis.lang.context import Context, suggest
from cegis.runtime import scenario as sc

#: statement keyword -> the settings dataclass whose fields are its keys
SETTINGS: dict[str, type] = {
    "falsify": sc.FalsifySettings,
    "synthesize": sc.SynthesizeSettings,
    "learn": sc.LearnSettings,
}


def settings(ctx: Context, nodes: list[ast.SettingsDecl], kind: str, cls: type) -> Any:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    values: dict[str, Any] = {}
    for node in nodes:
        if node.kind != kind:
            continue
        for setting in node.settings:
            key = setting.key.name
            if key not in fields:
                ctx.error(
                    setting.key.span,
                    "E222",
                    f"unknown {kind} setting {key!r}",
                    suggest(key, fields, f"{kind} settings"),
                )
                continue
            if key in values:
                ctx.error(setting.key.span, "E202", f"setting {key!r} is given twice")
                continue
            value = _setting_value(ctx, setting, type(fields[key].default))
            if value is not None and _allowed(ctx, setting, fields[key].metadata, value):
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


def _allowed(ctx: Context, setting: ast.Setting, limits: Any, value: Any) -> bool:
    """Whether `value` meets the field's metadata; if not, an E406 error at the value."""
    key = setting.key.name
    choices = limits.get("choices")
    if choices is not None and value not in choices:
        ctx.error(
            setting.value_span,
            "E406",
            f"{key} takes one of {', '.join(choices)}, not {value!r}",
            suggest(value, choices, f"{key} choices"),
        )
        return False
    low, high = limits.get("min"), limits.get("max")
    if low is not None and value < low:
        ctx.error(setting.value_span, "E406", f"{key} must be at least {low:g}, not {value:g}")
        return False
    if high is not None and value > high:
        ctx.error(setting.value_span, "E406", f"{key} must be at most {high:g}, not {value:g}")
        return False
    return True
