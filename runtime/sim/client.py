"""The one PyBullet client of this process, connected on first use.

PyBullet keeps one physics server per client; a child forked after connecting would share a copy
of the parent's world, and connect/disconnect cycles leak memory. So each process connects once,
lazily, and every episode rebuilds its world with `resetSimulation` (bitwise reproducible).
"""

from __future__ import annotations

import os
import sys
from functools import cache
from types import ModuleType


def _quiet_import() -> ModuleType:
    """Import pybullet with C-level stdout and stderr closed: it prints a build-time line (to
    stdout or stderr, by build), which would corrupt JSON output and clutter progress lines."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    try:
        with open(os.devnull, "w") as devnull:
            for fd in saved:
                os.dup2(devnull.fileno(), fd)
            import pybullet
    finally:
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
    return pybullet


def pybullet() -> ModuleType:
    """The pybullet module (imported quietly)."""
    return _quiet_import()


@cache
def _connect(pid: int) -> int:
    p = pybullet()
    return p.connect(p.DIRECT)


def client() -> int:
    """This process's physics client id (DIRECT mode: headless, TinyRenderer)."""
    return _connect(os.getpid())


def reset(time_step: float) -> int:
    """An empty world with gravity and a fixed time step; returns the client id."""
    p = pybullet()
    cid = client()
    p.resetSimulation(physicsClientId=cid)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    # 10 solver iterations, Bullet's own default (PyBullet's is 50): the cars' braking and
    # cornering are as accurate (measured), and a car held by its brakes costs a fifth.
    p.setPhysicsEngineParameter(
        fixedTimeStep=time_step,
        numSubSteps=1,
        numSolverIterations=10,
        deterministicOverlappingPairs=1,
        physicsClientId=cid,
    )
    return cid
