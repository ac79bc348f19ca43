"""Read ratios of the cone detectors: d_hat / d by true distance and broken-car hue.

    python bench/detectors.py                                  # cone_detector, cone_detector_400
    python bench/detectors.py --modules cone_detector_400 --yaws 0

One rendered frame per cell (128x96, the modules' default camera): the ego centred in lane 0 and
aligned with the road, the cones d ahead of its front bumper, the broken car 7 m behind them at
each yaw of --yaws, traffic unshifted. A cell is the lowest ratio over the yaws (the reading
most dangerous for the follower behind the ego); `inf` when no yaw gave a detection. Every
module reads the same frames, through its registered factory, as an episode runs it. Prints one
markdown table per module.
"""

from __future__ import annotations

import argparse
import math
import sys

HUES = (0.0, 0.04, 0.07, 0.1, 0.15, 0.25, 0.4, 0.6, 0.8, 0.92, 0.97)
DISTANCES = (3.0, 5.0, 8.0, 12.0, 16.0, 20.0, 25.0, 30.0, 35.0, 40.0, 50.0)
YAWS = (0.0, 0.5)  # rad


def read_ratios(
    modules: list[str],
    hues: tuple[float, ...],
    distances: tuple[float, ...],
    yaws: tuple[float, ...],
) -> dict[str, list[list[float]]]:
    """Module -> rows (one per hue) of the lowest d_hat / d over the yaws, per distance."""
    from cegis.runtime.registry import load_factory, registry
    from cegis.runtime.sim.perception.base import Sensors
    from cegis.runtime.sim.perception.cone_training import blockade_world, place_ego

    built = {}
    for name in modules:
        info = registry().perception.get(name)
        if info is None or info.estimates != "blockade.distance":
            raise ValueError(f"{name} is not a registered cone detector")
        built[name] = load_factory(info.factory)({})
    ratios = {name: [[math.inf] * len(distances) for _ in hues] for name in modules}
    for i, hue in enumerate(hues):
        for yaw in yaws:
            world = blockade_world(hue, yaw, 0.0)
            for j, distance in enumerate(distances):
                place_ego(world, distance, 0.0, 0.0)
                frames = {}
                for name, module in built.items():
                    if module.camera not in frames:
                        frames[module.camera] = world.render(module.camera)
                    d_hat = module.estimate(Sensors(frames[module.camera], {}))
                    ratios[name][i][j] = min(ratios[name][i][j], d_hat / distance)
    return ratios


def table(rows: list[list[float]], hues: tuple[float, ...], distances: tuple[float, ...]) -> str:
    """A markdown table: a row per hue, a column per distance."""
    lines = [
        "| hue | " + " | ".join(f"{d:g} m" for d in distances) + " |",
        "|---|" + "---|" * len(distances),
    ]
    for hue, row in zip(hues, rows, strict=True):
        cells = ("inf" if math.isinf(r) else f"{r:.2f}" for r in row)
        lines.append(f"| {hue:.2f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _numbers(text: str, name: str, low: float, high: float) -> tuple[float, ...]:
    """Comma-separated numbers in [low, high], or a one-line error."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"{name} must be comma-separated numbers, not {text!r}") from None
    if not all(low <= v <= high for v in values):
        raise ValueError(f"{name} must lie in [{low:g}, {high:g}], not {text!r}")
    return values


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--modules", nargs="+", default=["cone_detector", "cone_detector_400"], metavar="MODULE"
    )
    parser.add_argument("--hues", default=",".join(map(str, HUES)), help="in [0, 1]")
    parser.add_argument(
        "--distances", default=",".join(map(str, DISTANCES)), help="m, in [2, 70] (trained on)"
    )
    parser.add_argument("--yaws", default=",".join(map(str, YAWS)), help="rad, of the broken car")
    args = parser.parse_args(argv)
    try:
        hues = _numbers(args.hues, "--hues", 0.0, 1.0)
        distances = _numbers(args.distances, "--distances", 2.0, 70.0)
        yaws = _numbers(args.yaws, "--yaws", -math.pi, math.pi)
        ratios = read_ratios(args.modules, hues, distances, yaws)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    for name, rows in ratios.items():
        print(f"{name}: d_hat / d, the lower over yaws {', '.join(f'{y:g}' for y in yaws)} rad")
        print(table(rows, hues, distances))
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
