"""A straight multi-lane road along +x: gray asphalt, grass, and painted markings the camera sees.

Lanes are numbered from the right (lane 0) when driving along +x (left is +y): the road's right
edge is y = 0, so lane k's centre is y = (k + 0.5) * lane_width. Markings are thin white visual
boxes: solid edge lines and dashed lines between lanes. Only the ground has a collision shape.
"""

from __future__ import annotations

from dataclasses import dataclass

from cegis.runtime.sim.client import pybullet

PAINT_WIDTH = 0.2  # m
DASH, GAP = 4.0, 2.0  # m, the dashed lines between lanes (short gaps: a low camera sees
# only a few metres of road per image row)
GROUND_GROUP = 1  # collision group of the ground (cars collide with it, not with each other)
SHOULDER = 20.0  # m of paved shoulder on each side
_MAX_SHAPES = 16  # createVisualShapeArray crashes past 16 shapes


@dataclass(frozen=True)
class Road:
    """The road's layout: `lanes` lanes of `lane_width` m from x = start to x = end."""

    lanes: int = 3
    lane_width: float = 3.5
    start: float = -50.0
    end: float = 400.0
    asphalt: float = 0.28  # gray level of the asphalt (0 black .. 1 white)
    light: float = 1.0  # scales every colour of the road (dusk < 1 < glare)

    @property
    def width(self) -> float:
        return self.lanes * self.lane_width

    def lane_center(self, lane: int) -> float:
        """y of lane `lane`'s centre line."""
        return (lane + 0.5) * self.lane_width

    def build(self, cid: int) -> None:
        """Add the ground, asphalt, grass and markings to the current world."""
        p = pybullet()
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        ground = p.createMultiBody(0, plane, physicsClientId=cid)
        p.changeDynamics(ground, -1, lateralFriction=1.0, physicsClientId=cid)
        p.setCollisionFilterGroupMask(ground, -1, GROUND_GROUP, 0xFFFF, physicsClientId=cid)
        p.changeVisualShape(ground, -1, rgbaColor=(0, 0, 0, 0), physicsClientId=cid)
        length = self.end - self.start
        middle = (self.start + self.end) / 2
        gray = min(self.asphalt * self.light, 1.0)
        # One slab: asphalt with wide shoulders (a second, grass slab would double the fill cost).
        shoulders = 2 * SHOULDER + self.width
        self._slab(cid, middle, self.width / 2, length, shoulders, 0.001, (gray, gray, gray, 1))
        boxes = [(middle, 0.0, length), (middle, self.width, length)]
        for k in range(1, self.lanes):
            x = self.start
            while x + DASH <= self.end:
                boxes.append((x + DASH / 2, k * self.lane_width, DASH))
                x += DASH + GAP
        for i in range(0, len(boxes), _MAX_SHAPES):
            self._paint(cid, boxes[i : i + _MAX_SHAPES], self.light)

    @staticmethod
    def _slab(cid: int, x: float, y: float, length: float, width: float, z: float, rgba) -> None:
        p = pybullet()
        shape = p.createVisualShape(
            p.GEOM_BOX,
            halfExtents=(length / 2, width / 2, 0.0005),
            rgbaColor=rgba,
            physicsClientId=cid,
        )
        p.createMultiBody(0, -1, shape, (x, y, z), physicsClientId=cid)

    @staticmethod
    def _paint(cid: int, boxes: list[tuple[float, float, float]], light: float) -> None:
        p = pybullet()
        n = len(boxes)
        shape = p.createVisualShapeArray(
            [p.GEOM_BOX] * n,
            halfExtents=[(length / 2, PAINT_WIDTH / 2, 0.0005) for _, _, length in boxes],
            visualFramePositions=[(x, y, 0.002) for x, y, _ in boxes],
            rgbaColors=[(*[min(0.94 * light, 1.0)] * 3, 1)] * n,
            physicsClientId=cid,
        )
        p.createMultiBody(0, -1, shape, (0, 0, 0), physicsClientId=cid)
