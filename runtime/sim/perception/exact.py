"""Exact sensors, as the paper assumes for heading and speed."""

from __future__ import annotations

from cegis.runtime.sim.perception.base import PerceptionModule, Sensors


class Compass(PerceptionModule):
    """The ego's heading relative to the road (compass and HD map), exactly."""

    def estimate(self, sensors: Sensors) -> float:
        road = float(sensors.observables.get("road.heading", 0.0))
        return sensors.observable(f"{sensors.ego}.heading") - road


class Speedometer(PerceptionModule):
    """The ego's forward speed, exactly."""

    def estimate(self, sensors: Sensors) -> float:
        return sensors.observable(f"{sensors.ego}.speed")
