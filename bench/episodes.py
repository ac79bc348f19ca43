"""Benchmark of the simulator: CPU time per episode, render time per frame, throughput with 1 and
2 processes, and the two perception modules' error tables.

    python bench/episodes.py [--episodes 6] [--seed 0] [--skip-parallel] [--skip-tables]

Times are CPU seconds (time.process_time) of this process, medians over the episodes, so a
machine shared with other work distorts them less than wall time; throughput is wall-clock
episodes per minute and does depend on the load.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import os
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _scenario(name: str):
    from cegis.lang import load

    return load(ROOT / "scenarios" / f"{name}.scn")


def episode_cpu(name: str, episodes: int, seed: int) -> list[float]:
    """CPU seconds of `episodes` episodes with random parameters (initial controller)."""
    from cegis.runtime.falsify.samplers import RandomSampler
    from cegis.runtime.sim.episode import run_episode

    scenario = _scenario(name)
    draws = RandomSampler(scenario.params, seed)
    run_episode(scenario, scenario.params.defaults(), {})  # warm-up: imports, weights
    times = []
    for _ in range(episodes):
        params = draws.propose(1)[0]
        start = time.process_time()
        run_episode(scenario, params, {})
        times.append(time.process_time() - start)
    return times


def render_ms(frames: int = 40) -> dict[str, float]:
    """CPU milliseconds per 128x96 frame of each world."""
    from cegis.runtime.sim.camera import CameraSpec
    from cegis.runtime.sim.perception.cone_training import blockade_world
    from cegis.runtime.sim.perception.lane_calibration import lane_world

    camera = CameraSpec(width=128, height=96)
    result = {}
    for label, world in (
        ("straight_road", lane_world(1.0)),
        ("cone_blockade", blockade_world(0.6, 0.0, 0.0)),
    ):
        world.render(camera)
        start = time.process_time()
        for _ in range(frames):
            world.render(camera)
        result[label] = (time.process_time() - start) / frames * 1000
    return result


def _worker(args: tuple[str, int, int]) -> int:
    name, count, seed = args
    episode_cpu(name, count, seed)
    return count


def throughput(name: str, per_process: int, processes: int) -> float:
    """Wall-clock episodes per minute with `processes` spawn-started workers (one BLAS thread
    each, as the falsifier's workers run)."""
    for variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[variable] = "1"
    context = mp.get_context("spawn")
    with context.Pool(processes) as pool:
        pool.map(_worker, [(name, 1, 99)] * processes)  # start-up and warm-up, not timed
        start = time.perf_counter()
        done = sum(pool.map(_worker, [(name, per_process, 7 + i) for i in range(processes)]))
        elapsed = time.perf_counter() - start
    return done / elapsed * 60


def lane_table() -> str:
    from cegis.runtime.sim.perception.lane_calibration import error_grid

    offsets = [-1.2, -0.8, -0.4, -0.2, 0.0, 0.2, 0.4, 0.8, 1.2]
    headings = [-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3]
    grid = error_grid(offsets, headings)
    lines = ["theta\\d  " + " ".join(f"{d:6.2f}" for d in offsets)]
    for theta, row in zip(headings, grid, strict=True):
        lines.append(f"{theta:6.2f}   " + " ".join(f"{e:6.2f}" for e in row))
    return "\n".join(lines)


def cone_table() -> str:
    from cegis.runtime.sim.camera import CameraSpec
    from cegis.runtime.sim.perception.cone_detector import shipped_model
    from cegis.runtime.sim.perception.cone_training import blockade_world, place_ego

    model = shipped_model()
    camera = CameraSpec(width=128, height=96)
    distances = [4, 8, 12, 16, 20, 25, 30, 35, 40, 50, 60]
    lines = ["car hue   " + " ".join(f"{d:>6}" for d in distances)]
    for hue in (0.6, 0.33, 0.07, 0.0):
        world = blockade_world(hue, 0.3, 0.0)
        row = []
        for d in distances:
            place_ego(world, d, 0.0, 0.0)
            box = model.box(world.render(camera).rgb)
            value = math.inf if box is None else model.distance_of(box[2] - box[0] + 1, 96)
            row.append("   inf" if math.isinf(value) else f"{value:6.1f}")
        lines.append(f"{hue:<9} " + " ".join(row))
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--skip-parallel", action="store_true")
    parser.add_argument("--skip-tables", action="store_true")
    args = parser.parse_args()
    for name, goal in (("lane", 0.6), ("braking", 1.5)):
        times = episode_cpu(name, args.episodes, args.seed)
        print(
            f"{name} episode: median {statistics.median(times):.3f} CPU-s "
            f"(min {min(times):.3f}, max {max(times):.3f}, n={len(times)}; goal <= {goal})"
        )
    for world, ms in render_ms().items():
        print(f"render {world} 128x96: {ms:.2f} CPU-ms per frame")
    if not args.skip_parallel:
        # Three rounds, one and two processes in turn: on a shared machine a single pair of
        # few-second windows is at the mercy of a neighbour's burst.
        rounds = [(throughput("lane", 8, 1), throughput("lane", 8, 2)) for _ in range(3)]
        ratios = sorted(two / one for one, two in rounds)
        one, two = rounds[[two / one for one, two in rounds].index(ratios[1])]
        print(
            f"lane episodes per minute: 1 process {one:.1f}, 2 processes {two:.1f} "
            f"({ratios[1]:.2f}x, median of 3 rounds: "
            + ", ".join(f"{r:.2f}x" for r in ratios)
            + "; goal >= 1.8x)"
        )
    if not args.skip_tables:
        print("lane_camera: worst |d_hat - d| (m) over 4 road positions, lane 1")
        print(lane_table())
        print("cone_detector: d_hat (m) by true distance (m) and broken-car hue (yaw 0.3 rad)")
        print(cone_table())


if __name__ == "__main__":
    main()
