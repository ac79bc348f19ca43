"""What a plugin declares: worlds, agent kinds and perception modules, as metadata.

These declarations hold names, units, docs and a "module:attribute" string for each factory, so
lang/ can check a scenario against them without importing pybullet or torch. The built-in
entries (cegis.runtime.builtins) and every plugin (docs/plugins.md) are made of them;
cegis.runtime.registry collects them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from cegis.diagnostics import CegisError
from cegis.runtime.scenario import Value


@dataclass(frozen=True)
class Quantity:
    """A named quantity with its SI unit ("" for a plain number, "name" for a symbolic value)
    and what a run accepts: an inclusive range `low`..`high` (SI), whole numbers only, less
    than the world's property `below` (a car's `lane` < the road's `lanes`). `default` is the
    value a run takes when a scenario does not set it. This one declaration serves lint, the
    language server and the runtime: worlds and modules read their values through `value`."""

    name: str
    unit: str
    doc: str = ""
    default: float | None = None
    low: float | None = None
    high: float | None = None
    integer: bool = False
    below: str = ""

    def problem(self, value: Value, limits: Mapping[str, float] | None = None) -> str | None:
        """Why a run would refuse `value` (SI) for this quantity, or None. `limits` holds the
        values of the properties that `below` names."""
        if self.unit == "name":
            return None if isinstance(value, str) else f"takes a name, not {value!r}"
        if isinstance(value, str):
            return f"takes a number, not the name {value!r}"
        number = float(value)
        if not math.isfinite(number):
            return f"must be a finite number, not {number}"
        if self.integer and not number.is_integer():
            return f"must be a whole number, not {number:g}"
        if (self.low is not None and number < self.low) or (
            self.high is not None and number > self.high
        ):
            return f"must be {self.accepted()}, not {self.show(number)}"
        limit = (limits or {}).get(self.below) if self.below else None
        if limit is not None and not number < limit:
            return f"must be less than {self.below} ({limit:g}), not {number:g}"
        return None

    def value(
        self, given: Mapping[str, Value], owner: str, limits: Mapping[str, float] | None = None
    ) -> float:
        """The checked value of this quantity in `given` (SI), or its default; a CegisError
        naming `owner` and the quantity when a run cannot take it."""
        raw = given.get(self.name, self.default)
        if raw is None:
            raise CegisError(f"{owner}: {self.name} must be given")
        why = self.problem(raw, limits)
        if why is not None:
            raise CegisError(f"{owner}: {self.name} {why}")
        return float(raw)

    def accepted(self) -> str:
        """What a run accepts, in words: "a whole number in [1, 8]", "at least 0 m/s"."""
        whole = "a whole number" if self.integer else ""
        if self.low is not None and self.high is not None:
            span = f"in [{self.show(self.low)}, {self.show(self.high)}]"
            return f"{whole or 'a number'} {span}"
        if self.low is not None:
            return f"{whole + ', ' if whole else ''}at least {self.show(self.low)}"
        if self.high is not None:
            return f"{whole + ', ' if whole else ''}at most {self.show(self.high)}"
        return whole or "a finite number"

    def show(self, number: float) -> str:
        return f"{number:g} {self.unit}" if self.unit else f"{number:g}"


@dataclass(frozen=True)
class AgentKindInfo:
    """An agent type: `new Car with speed v0` sets `properties`; the controller drives
    `actuators`; `observables` are readable as `<agent>.<name>` in alpha and observe blocks."""

    name: str
    doc: str
    properties: tuple[Quantity, ...]
    observables: tuple[Quantity, ...]
    actuators: tuple[Quantity, ...]
    single: bool = False  # a world holds at most one agent of this kind
    placed: tuple[str, str] | None = None  # the placement it takes, if any: ("ahead", "ego")


def placement_words(relation: str, reference: str) -> str:
    """How a .scn file writes a placement: `ahead of ego`, `behind ego`."""
    return f"ahead of {reference}" if relation == "ahead" else f"{relation} {reference}"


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
    physics_dt: float = 1.0 / 240.0  # s: a scenario's step is a whole number of these

    def quantity(self, name: str) -> Quantity | None:
        return next((q for q in self.properties if q.name == name), None)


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
