"""What a .scn file can name: worlds, agent kinds and perception modules.

The registry holds metadata only (names, units, docs) and a "module:attribute" string for each
factory, so lang/ can check a scenario against it without importing pybullet or torch. Plugins add
entries through package entry points (see docs/plugins.md):

    [project.entry-points."cegis.plugins"]
    my_detector = "my_package.cegis_plugin:PLUGIN"

where PLUGIN is a `Plugin` (a list of WorldInfo, AgentKindInfo and PerceptionInfo objects).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from functools import cache
from importlib.metadata import entry_points
from typing import Any

from cegis.diagnostics import CegisError

ENTRY_POINT_GROUP = "cegis.plugins"


@dataclass(frozen=True)
class Quantity:
    """A named quantity with its SI unit ("" for dimensionless, "name" for a symbolic value)."""

    name: str
    unit: str
    doc: str = ""


@dataclass(frozen=True)
class AgentKindInfo:
    """An agent type: `new Car with speed v0` sets `properties`; the controller drives
    `actuators`; `observables` are readable as `<agent>.<name>` in alpha and observe blocks."""

    name: str
    doc: str
    properties: tuple[Quantity, ...]
    observables: tuple[Quantity, ...]
    actuators: tuple[Quantity, ...]


@dataclass(frozen=True)
class WorldInfo:
    """A world: its own properties (`world W with lanes 3`), the agent kinds it can hold, and
    world-level observables (`road.heading`, `cones.distance`)."""

    name: str
    doc: str
    factory: str
    properties: tuple[Quantity, ...]
    agent_kinds: tuple[str, ...]
    observables: tuple[Quantity, ...] = ()


@dataclass(frozen=True)
class PerceptionInfo:
    """A perception module h_S: rendered sensor data of the ego -> one estimate.

    `estimates` names the ego observable it estimates (its truth), e.g. "lane_offset".
    """

    name: str
    doc: str
    factory: str
    unit: str
    estimates: str
    worlds: tuple[str, ...] = ()  # worlds it works in; empty means any
    options: tuple[Quantity, ...] = ()


@dataclass(frozen=True)
class Plugin:
    """What one package contributes."""

    worlds: tuple[WorldInfo, ...] = ()
    agent_kinds: tuple[AgentKindInfo, ...] = ()
    perception: tuple[PerceptionInfo, ...] = ()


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
    from cegis.runtime.builtins import BUILTINS

    result = Registry()
    result.add(BUILTINS)
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        plugin = entry.load()
        if not isinstance(plugin, Plugin):
            raise CegisError(f"plugin {entry.name} ({entry.value}) is not a cegis Plugin")
        result.add(plugin)
    return result
