"""What a .scn file can name: worlds, agent kinds and perception modules.

The registry holds metadata only (names, units, docs) and a "module:attribute" string for each
factory, so lang/ can check a scenario against it without importing pybullet or torch. Plugins add
entries through package entry points (see docs/plugins.md):

    [project.entry-points."cegis.plugins"]
    my_detector = "my_package.cegis_plugin:PLUGIN"

where PLUGIN is a `cegis.runtime.plugin.Plugin` (WorldInfo, AgentKindInfo and PerceptionInfo
objects).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from functools import cache
from importlib.metadata import entry_points
from typing import Any

from cegis.diagnostics import CegisError
from cegis.runtime.builtins import BUILTINS
from cegis.runtime.plugin import AgentKindInfo, PerceptionInfo, Plugin, WorldInfo

ENTRY_POINT_GROUP = "cegis.plugins"


@dataclass
class Registry:
    worlds: dict[str, WorldInfo] = field(default_factory=dict)
    agent_kinds: dict[str, AgentKindInfo] = field(default_factory=dict)
    perception: dict[str, PerceptionInfo] = field(default_factory=dict)

    def add(self, plugin: Plugin) -> None:
        for table, entries in (
            (self.worlds, plugin.worlds),
            (self.agent_kinds, plugin.agent_kinds),
            (self.perception, plugin.perception),
        ):
            for entry in entries:
                table[entry.name] = entry


def load_factory(path: str) -> Any:
    """Import the object a "module:attribute" factory string names."""
    module, _, attribute = path.partition(":")
    try:
        return getattr(importlib.import_module(module), attribute)
    except (ImportError, AttributeError) as error:
        raise CegisError(f"cannot load {path}: {error}") from error


@cache
def registry() -> Registry:
    """The built-in entries plus every installed plugin's (read once per process)."""
    result = Registry()
    result.add(BUILTINS)
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        plugin = entry.load()
        if not isinstance(plugin, Plugin):
            raise CegisError(f"plugin {entry.name} ({entry.value}) is not a cegis Plugin")
        result.add(plugin)
    return result
