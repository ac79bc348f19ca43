"""The `falsify` and `synthesize` statements: keys are the fields of the runtime's settings
dataclasses (an unknown key is an error at its position, with a did-you-mean hint)."""

from __future__ import annotations

import dataclasses
from typing import Any

from cegis.lang import ast
from cegis.lang.context import Context, suggest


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
