"""Benchmark of `cegis prove`'s interval reachability against immrax (a public interval
reachability tool, JAX) on the same problem.

    pip install -e ".[bench]"      # immrax (JAX); see pyproject.toml's bench extra
    python bench/prove.py [--boxes 64] [--widths 0.1,0.03]

The problem: the lane-keeping surrogate (scenarios/lane.scn) in closed loop with the documented
final controller (p1, p2) = (-3.23, -0.229) on exact perception (E = {0}), 80 steps of 50 ms,
each a zero-order-hold step of 4 RK4 substeps: the discrete-time map x(i+1) = F(x(i)) that
cegis integrates. immrax gets that same map written in JAX as a discrete-time `System`, and
bounds it with its natural inclusion (`natemb`) and its mixed-Jacobian inclusion (`mjacemb`),
each step's interval [x] -> [F]([x]). cegis bounds it with `reach` (plain intervals intersected
with a first-order form carried by the mean-value form, outward rounding).

For boxes of X_M^0 of each side `width` (a share of each parameter's range) at random places
(seed 0), the figures are: wall seconds per batch of boxes (immrax: vmapped and jitted, compile
time apart), the mean width of d and theta at the last sample (tightness), and how many boxes
each proves (lower bound of both specs > 0, the specs evaluated by cegis's interval MTL algebra
on either tool's intervals).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
P1, P2 = -3.23, -0.229


def _boxes(problem, n: int, width: float, rng) -> list:
    from cegis.runtime.proof.search import Box

    q = len(problem.continuous)
    low = rng.uniform(0, 1 - width, (n, q))
    return [Box(lo, lo + width, (), 1.0, np.zeros(0)) for lo in low]


def _cegis(problem, boxes):
    from cegis.runtime.proof.search import _bound, dimensions

    start = time.perf_counter()
    traces, bounds = _bound(problem, {"p1": P1, "p2": P2}, dimensions(problem), boxes)
    return time.perf_counter() - start, traces.signals, bounds


def _step_map(scenario):
    """The lane closed loop's zero-order-hold step in JAX, as the scenario writes it."""
    import jax.numpy as jnp

    dt, substeps, wheelbase = scenario.step, 4, 2.5
    h = dt / substeps

    def f(t, x):
        d, theta, v = x[0], x[1], x[2]
        steer = jnp.clip(P1 * theta + P2 * d, -0.5, 0.5)

        def rhs(state):
            return jnp.array(
                [state[2] * jnp.sin(state[1]), state[2] / wheelbase * jnp.tan(steer), 0.0]
            )

        state = jnp.array([d, theta, v])
        for _ in range(substeps):
            k1 = rhs(state)
            k2 = rhs(state + h / 2 * k1)
            k3 = rhs(state + h / 2 * k2)
            k4 = rhs(state + h * k3)
            state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return state

    return f


def _immrax(scenario, problem, boxes, embedding: str):
    import immrax as irx
    import jax
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)
    step = _step_map(scenario)

    class Lane(irx.System):
        def __init__(self) -> None:
            self.evolution = "discrete"
            self.xlen = 3

        def f(self, t, x):
            return step(t, x)

    system = Lane()
    embedded = irx.natemb(system) if embedding == "natural" else irx.mjacemb(system)
    low, high = problem.support()
    lo = np.array([low + b.low * (high - low) for b in boxes])
    hi = np.array([low + b.high * (high - low) for b in boxes])
    steps = scenario.steps - 1

    def one(lo, hi):
        x0 = irx.i2ut(irx.interval(lo, hi))
        return embedded.compute_trajectory(0, steps, x0).ys[: steps + 1]

    run = jax.jit(jax.vmap(one))
    run(jnp.asarray(lo[:1]), jnp.asarray(hi[:1])).block_until_ready()  # compile
    run(jnp.asarray(lo), jnp.asarray(hi)).block_until_ready()
    start = time.perf_counter()
    ys = np.asarray(run(jnp.asarray(lo), jnp.asarray(hi)).block_until_ready())
    elapsed = time.perf_counter() - start
    return elapsed, ys  # [B, samples, 6]: lower bounds then upper bounds


def _bounds_of(problem, ys):
    """cegis's interval MTL lower bounds on immrax's intervals (NaN or inf: nothing proved)."""
    from cegis.runtime.interval import Interval
    from cegis.runtime.proof.reach import Reach, lower_bounds

    names = problem.scenario.surrogate.state
    n = len(names)
    signals = {s: Interval(ys[..., k], ys[..., n + k]) for k, s in enumerate(names)}
    invalid = ~np.isfinite(ys).all(axis=(1, 2))
    return lower_bounds(problem, Reach(signals, invalid, {}))


def main() -> None:
    from cegis.lang import load
    from cegis.runtime.synthesis.problem import compile_problem

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--boxes", type=int, default=64)
    parser.add_argument("--widths", default="0.1,0.03")
    args = parser.parse_args()
    scenario = load(ROOT / "scenarios" / "lane.scn")
    problem = compile_problem(scenario, None, scenario.synthesize)
    print(f"lane, (p1, p2) = ({P1}, {P2}), E = {{0}}, {args.boxes} boxes per width")
    print("| width | tool | s per batch | mean width d (m) | mean width theta (rad) | proved |")
    print("|---|---|---|---|---|---|")
    for width in (float(w) for w in args.widths.split(",")):
        boxes = _boxes(problem, args.boxes, width, np.random.default_rng(0))
        rows = []
        elapsed, signals, bounds = _cegis(problem, boxes)
        d, theta = signals["d"], signals["theta"]
        rows.append(("cegis", elapsed, d.width[:, -1], theta.width[:, -1], bounds.min(-1) > 0))
        for embedding in ("natural", "mixed Jacobian"):
            elapsed, ys = _immrax(scenario, problem, boxes, embedding)
            bounds = _bounds_of(problem, ys)
            rows.append(
                (
                    f"immrax {embedding}",
                    elapsed,
                    ys[:, -1, 3] - ys[:, -1, 0],
                    ys[:, -1, 4] - ys[:, -1, 1],
                    bounds.min(-1) > 0,
                )
            )
        for tool, seconds, wd, wt, proved in rows:
            print(
                f"| {width:g} | {tool} | {seconds:.2f} | {np.nanmean(wd):.3g} | "
                f"{np.nanmean(wt):.3g} | {int(proved.sum())}/{len(proved)} |"
            )


if __name__ == "__main__":
    main()
