"""Meshes built in code, handed to PyBullet as Wavefront OBJ files.

PyBullet loads a mesh file once per process and keeps it; a mesh given as vertex lists is kept
too, after every resetSimulation (0.13 MB an episode for the road markings). So every mesh is
written once, under a name made from its content, to the temporary folder.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from pathlib import Path


def mesh_file(name: str, text: str) -> Path:
    """The OBJ file holding `text` (written on first use; parallel workers may race to write the
    same file, which `os.replace` makes harmless)."""
    folder = Path(tempfile.gettempdir()) / "cegis"
    path = folder / f"{name}-{hashlib.sha256(text.encode()).hexdigest()[:16]}.obj"
    if not path.exists():
        folder.mkdir(parents=True, exist_ok=True)
        partial = folder / f"{path.name}.{os.getpid()}"
        partial.write_text(text)
        os.replace(partial, path)
    return path


def flat_rectangles(rectangles: list[tuple[float, float, float, float]], z: float) -> str:
    """OBJ text of axis-aligned rectangles (x0, x1, y0, y1) at height z, facing up."""
    lines = ["vn 0 0 1"]
    for k, (x0, x1, y0, y1) in enumerate(rectangles):
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
        a = 4 * k + 1
        lines += [f"f {a}//1 {a + 1}//1 {a + 2}//1", f"f {a}//1 {a + 2}//1 {a + 3}//1"]
    return "\n".join(lines) + "\n"


def prism(radius: float, width: float, sides: int) -> str:
    """OBJ text of a regular prism about the y axis (a wheel): TinyRenderer draws a built-in
    cylinder with many more triangles, and draws them even when the wheel is out of view."""
    lines = []
    for side in (-width / 2, width / 2):
        for k in range(sides):
            angle = 2 * math.pi * k / sides
            x, z = radius * math.cos(angle), radius * math.sin(angle)
            lines.append(f"v {x:.6f} {side:.6f} {z:.6f}")
    for k in range(sides):
        a, b = k + 1, (k + 1) % sides + 1  # this and the next vertex of the near face
        lines.append(f"f {a} {b} {b + sides} {a + sides}")
    lines.append("f " + " ".join(str(k + 1) for k in reversed(range(sides))))
    lines.append("f " + " ".join(str(k + 1 + sides) for k in range(sides)))
    return "\n".join(lines) + "\n"
