"""Meshes built in code, handed to PyBullet as Wavefront OBJ files.

PyBullet loads a mesh file once per process and keeps it; a mesh given as vertex lists is kept
too, after every resetSimulation (0.13 MB an episode for the road markings). So every mesh is
written once, under a name made from its content, to a cache folder of the user's own:
$XDG_CACHE_HOME/cegis-meshes (~/.cache/cegis-meshes), private to the user (mode 0700) and
named so that it cannot be imported (a folder called `cegis` on a Python path would shadow the
package). When that folder cannot be made or is not the user's alone, a private temporary
folder serves this process and is removed when it exits.
"""

from __future__ import annotations

import atexit
import hashlib
import math
import os
import shutil
import stat
import tempfile
from functools import cache
from pathlib import Path

FOLDER = "cegis-meshes"


def mesh_file(name: str, text: str) -> Path:
    """The OBJ file holding `text` (written on first use; parallel workers may race to write the
    same file, which `os.replace` makes harmless)."""
    folder = cache_folder()
    path = folder / f"{name}-{hashlib.sha256(text.encode()).hexdigest()[:16]}.obj"
    if not path.exists():
        fd, partial = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.")
        with os.fdopen(fd, "w") as stream:
            stream.write(text)
        os.replace(partial, path)
    return path


@cache
def cache_folder() -> Path:
    """The per-user mesh folder (made on first use), or a private temporary one."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folder = Path(base) / FOLDER
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        if _private(folder):
            return folder
    except OSError:
        pass
    private = tempfile.mkdtemp(prefix=f"{FOLDER}-")
    atexit.register(shutil.rmtree, private, ignore_errors=True)
    return Path(private)


def _private(folder: Path) -> bool:
    """A folder (not a link) of this user's that no one else may write to."""
    info = folder.lstat()
    return (
        stat.S_ISDIR(info.st_mode)
        and info.st_uid == os.getuid()
        and not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
        and os.access(folder, os.W_OK)
    )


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
