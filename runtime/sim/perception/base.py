"""The perception module interface (plugins implement it too; see docs/plugins.md).

An episode constructs each module once as `Module(options)` (the binding's options, evaluated,
SI), calls `reset()` at the start, and at every control step `estimate(sensors)`, where
`sensors.frame` is the image of the camera the module asked for in its `camera` attribute
(None if it needs none) and `sensors.observables` the world's observables (what exact sensors,
a compass or a speedometer, read). `estimate` returns a float, +inf for "nothing detected".
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from cegis.diagnostics import CegisError
from cegis.runtime.builtins import CAMERA_OPTIONS
from cegis.runtime.sim.camera import CameraSpec, Frame


@dataclass(frozen=True)
class Sensors:
    """What a module may read at one step: its camera frame and the world's observables."""

    frame: Frame | None
    observables: Mapping[str, float]
    ego: str = "ego"

    def observable(self, name: str) -> float:
        try:
            return float(self.observables[name])
        except KeyError:
            raise CegisError(f"this world has no observable {name}") from None


class PerceptionModule:
    """Base class: override `estimate`; set `camera` to the CameraSpec you need rendered."""

    camera: CameraSpec | None = None
    known_options: tuple[str, ...] = ()

    def __init__(self, options: Mapping[str, float] | None = None) -> None:
        self.options = dict(options or {})
        unknown = sorted(set(self.options) - set(self.known_options))
        if unknown:
            allowed = ", ".join(self.known_options) or "none"
            raise CegisError(
                f"{type(self).__name__}: unknown option {unknown[0]!r} (options: {allowed})"
            )

    def reset(self) -> None:
        """Forget everything from a previous episode."""

    def estimate(self, sensors: Sensors) -> float:
        raise NotImplementedError


class CameraModule(PerceptionModule):
    """A module that reads the front camera; options `width` and `height` set its resolution."""

    default_camera = CameraSpec(width=128, height=96)
    known_options = ("width", "height")

    def __init__(self, options: Mapping[str, float] | None = None) -> None:
        super().__init__(options)
        size = {"width": self.default_camera.width, "height": self.default_camera.height}
        size.update(self.options)
        checked = {q.name: int(q.value(size, type(self).__name__)) for q in CAMERA_OPTIONS}
        self.camera = self.default_camera.resized(checked["width"], checked["height"])
