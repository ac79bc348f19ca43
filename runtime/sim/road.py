"""A straight multi-lane road along +x: gray asphalt with paved shoulders and painted markings
the camera sees.

Lanes are numbered from the right (lane 0) when driving along +x (left is +y): the road's right
edge is y = 0, so lane k's centre is y = (k + 0.5) * lane_width. Markings are thin white
rectangles: solid edge lines and dashed lines between lanes. Only the ground collides.
"""

from __future__ import annotations

from dataclasses import dataclass

from cegis.runtime.sim.client import pybullet
from cegis.runtime.sim.meshes import flat_rectangles, mesh_file

PAINT_WIDTH = 0.2  # m
DASH, GAP = 4.0, 2.0  # m, the dashed lines between lanes (short gaps: a low camera sees
# only a few metres of road per image row)
GROUND_GROUP = 1  # collision group of the ground (cars collide with it, not with each other)
SHOULDER = 20.0  # m of paved shoulder on each side
SOLID_PIECE = 10.0  # m: solid lines are painted in pieces (TinyRenderer clips a long triangle
# that reaches behind the camera slowly)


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
        """Add the ground (collision plane, seen as the asphalt slab) and the markings."""
        p = pybullet()
        length = self.end - self.start
        middle = (self.start + self.end) / 2
        gray = min(self.asphalt * self.light, 1.0)
        # The plane collides; the camera sees only the slab: asphalt with wide shoulders. An
        # extra visible layer (the plane's own shape, a grass slab) would double the fill cost.
        slab = p.createVisualShape(
            p.GEOM_BOX,
            halfExtents=(length / 2, (2 * SHOULDER + self.width) / 2, 0.0005),
            rgbaColor=(gray, gray, gray, 1),
            visualFramePosition=(0, 0, 0.001),
            physicsClientId=cid,
        )
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        ground = p.createMultiBody(0, plane, slab, (middle, self.width / 2, 0), physicsClientId=cid)
        p.changeDynamics(ground, -1, lateralFriction=1.0, physicsClientId=cid)
        p.setCollisionFilterGroupMask(ground, -1, GROUND_GROUP, 0xFFFF, physicsClientId=cid)
        pieces = []  # (x start, x end, y) of every painted rectangle
        for y in (0.0, self.width):
            x = self.start
            while x < self.end:
                pieces.append((x, min(x + SOLID_PIECE, self.end), y))
                x += SOLID_PIECE
        for k in range(1, self.lanes):
            x = self.start
            while x + DASH <= self.end:
                pieces.append((x, x + DASH, k * self.lane_width))
                x += DASH + GAP
        self._paint(cid, pieces, min(0.94 * self.light, 1.0))

    @staticmethod
    def _paint(cid: int, pieces: list[tuple[float, float, float]], white: float) -> None:
        """All markings as one flat mesh of rectangles (one body: TinyRenderer's cost grows with
        bodies and with triangles, not with the paint's area)."""
        p = pybullet()
        half = PAINT_WIDTH / 2
        text = flat_rectangles([(x0, x1, y - half, y + half) for x0, x1, y in pieces], 0.002)
        shape = p.createVisualShape(
            p.GEOM_MESH,
            fileName=str(mesh_file("markings", text)),
            rgbaColor=(white, white, white, 1),
            physicsClientId=cid,
        )
        p.createMultiBody(0, -1, shape, (0, 0, 0), physicsClientId=cid)
