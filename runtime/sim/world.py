"""The world interface: what a PyBullet world (built in or from a plugin) offers an episode.

An episode builds the world once, in a freshly reset physics client, then alternates: read
`observables()`, let perception `render(camera)` the ego's view, `apply(controls)` to the ego's
actuators, `advance(step)`. A world class is named in the registry by a "module:Class" factory
string and constructed as `Class(cid, properties, agents)`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from cegis.diagnostics import CegisError
from cegis.runtime.scenario import Value
from cegis.runtime.sim.camera import CameraSpec, Frame


@dataclass(frozen=True)
class AgentSetup:
    """One agent of the scenario with its property values (SI) and, if given, its placement:
    (`ahead`/`behind`, reference agent, distance in m between facing bumpers)."""

    name: str
    kind: str
    properties: Mapping[str, Value] = field(default_factory=dict)
    placement: tuple[str, str, float] | None = None


class World:
    """Base class of worlds. Subclasses build their bodies in `__init__` and implement the four
    methods; all quantities are SI, angles in rad, observables named `<agent>.<name>` or
    `<world thing>.<name>` (e.g. `road.heading`)."""

    physics_dt: float = 1.0 / 240.0  # s; the racecar is unstable at steps >= 1/50 s
    ego_name: str = "ego"  # the agent the controller drives and the cameras ride on

    def __init__(self, cid: int, properties: Mapping[str, Value], agents: Sequence[AgentSetup]):
        self.cid = cid
        self.properties = dict(properties)
        self.agents = tuple(agents)

    def apply(self, controls: Mapping[str, float]) -> None:
        """Set the ego's actuators (e.g. `steer`, `brake`) for the coming control period."""
        raise NotImplementedError

    def advance(self, duration: float) -> None:
        """Run the physics (and every scripted agent) for `duration` seconds."""
        raise NotImplementedError

    def observables(self) -> dict[str, float]:
        """Every observable the world offers, now."""
        raise NotImplementedError

    def render(self, camera: CameraSpec) -> Frame:
        """The ego's camera image, now."""
        raise NotImplementedError


def agent_of_kind(agents: Sequence[AgentSetup], kind: str) -> AgentSetup | None:
    """The agent of `kind` (a world holds at most one of the kinds that use this)."""
    found = [a for a in agents if a.kind == kind]
    if len(found) > 1:
        raise CegisError(f"the world holds one {kind}; the scenario declares {len(found)}")
    return found[0] if found else None


def the_ego(agents: Sequence[AgentSetup]) -> AgentSetup:
    """The agent named `ego` (Scenic's convention): the one the controller drives."""
    for agent in agents:
        if agent.name == "ego":
            return agent
    raise CegisError("the scenario has no agent named ego (the car the controller drives)")
