"""Perception modules h_S: rendered sensor data of the ego -> one estimate each.

The interface every module (built in or from a plugin) implements is `PerceptionModule` in
`cegis.runtime.sim.perception.base`.
"""
