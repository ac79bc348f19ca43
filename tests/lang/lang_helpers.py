"""A minimal scenario that checks clean, in parts: HEAD (lines 1-8), a one-line CONTROLLER (lines
9-10) and TAIL (the surrogate and the requirement, from line 11), importing MTL as "m.mtl"."""

from collections.abc import Callable

MTL = """\
signal d : m
spec ok = always (abs(d) <= 1 m)
"""

HEAD = """\
scenario mini
import "m.mtl"
world pybullet.straight_road
step 50 ms
terminate after 2 s
param d0 = Range(-0.4, 0.4) m
ego = new Car with lane_offset d0
perception lane_camera -> d_hat
"""

CONTROLLER = """\
controller c(k in [-2, 0] = -1)
  steer = k * d_hat / 1 m
"""

TAIL = """\
surrogate
  state d, v
  alpha
    d = ego.lane_offset
    v = ego.speed
  init
    d = d0
    v = 5 m/s
  dynamics
    d' = v * sin(steer)
    v' = 0
  perceive
    d_hat = d + E(d)
  require ok
require ok
"""


def files(mtl: str = MTL) -> Callable[[str], str | None]:
    """A `read` for analyze: the scenario's import from memory."""
    return lambda path: mtl if path.endswith("m.mtl") else None
