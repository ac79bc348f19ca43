"""Benchmark of the MTL monitors: exact numpy vs RTAMT 0.4.10, and the torch batch monitor.

    python bench/mtl.py [--sizes 1000 100000 1000000] [--timeout 60] [--seed 0]
                        [--no-torch | --torch-only]

Prints one row per formula and trace length: our CPU time, RTAMT's CPU time (offline discrete
time, `evaluate` only; in a child process stopped after --timeout seconds) and the ratio. CPU
time (not wall time) so that a loaded machine does not distort the ratio.
Then the torch monitor on a batch of 256 traces x 100 samples of the lane-keeping specs of
specs/lane.mtl, forward and backward, on one thread, exact and smooth.
"""

from __future__ import annotations

import argparse
import logging
import math
import multiprocessing as mp
import queue as queue_module
import resource
import statistics
import time
import warnings
from pathlib import Path

import numpy as np

FORMULAS = (
    "always[0:10]((x >= 0) and (eventually[0:5](y > 1)))",
    "always[0:1000](x >= 0)",
    "(x > 0) until[0:100] (y > 0)",
)
ROOT = Path(__file__).resolve().parent.parent


def signals(n: int, seed: int) -> dict[str, np.ndarray]:
    """Random-walk signals x, y of n samples (same for both monitors)."""
    rng = np.random.default_rng(seed)
    return {
        "x": np.cumsum(rng.normal(0.0, 0.3, n)) * 0.1 + rng.normal(0.5, 1.0, n),
        "y": np.cumsum(rng.normal(0.0, 0.3, n)) * 0.1 + rng.normal(0.5, 1.0, n),
    }


def ours(text: str, n: int, seed: int, repeats: int = 5) -> tuple[float, np.ndarray]:
    """Median CPU time of cegis' numpy monitor (parsing excluded) and its result."""
    from cegis.lang import parse_formula
    from cegis.runtime.mtl.monitor import robustness

    formula = parse_formula(text)
    data = signals(n, seed)
    times, rho = [], None
    for _ in range(repeats):
        start = time.process_time()
        rho = robustness(formula, data, 1.0)
        times.append(time.process_time() - start)
    return statistics.median(times), rho


def _rtamt_child(text: str, n: int, seed: int, timeout: float, out: mp.Queue) -> None:
    warnings.simplefilter("ignore")
    logging.disable(logging.WARNING)
    import rtamt

    spec = rtamt.StlDiscreteTimeSpecification()
    spec.declare_var("x", "float")
    spec.declare_var("y", "float")
    spec.spec = text
    spec.parse()
    data = {k: v.tolist() for k, v in signals(n, seed).items()}
    data["time"] = list(range(n))
    # The kernel stops this process (SIGXCPU) once `evaluate` has used `timeout` CPU seconds.
    used = time.process_time()
    resource.setrlimit(resource.RLIMIT_CPU, (math.ceil(used + timeout), resource.RLIM_INFINITY))
    start = time.process_time()
    result = spec.evaluate(data)
    elapsed = time.process_time() - start
    out.put((elapsed, np.array([r for _, r in result])))


def rtamt_time(text: str, n: int, seed: int, timeout: float) -> tuple[float | None, np.ndarray]:
    """RTAMT's CPU time for `evaluate` in a child process; None if it exceeded `timeout`."""
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    child = ctx.Process(target=_rtamt_child, args=(text, n, seed, timeout, queue))
    child.start()
    result = None
    while result is None and (child.is_alive() or not queue.empty()):
        try:
            result = queue.get(timeout=1.0)
        except queue_module.Empty:
            continue
    child.join()
    if result is None or result[0] > timeout:
        return None, None
    return result


def exact_bench(sizes: list[int], timeout: float, seed: int) -> None:
    print(f"{'formula':<52} {'samples':>9} {'ours s':>10} {'rtamt s':>12} {'ratio':>10}")
    print("(CPU seconds; rtamt = RTAMT 0.4.10 StlDiscreteTimeSpecification.evaluate)")
    for text in FORMULAS:
        slow = False
        for n in sizes:
            mine, rho = ours(text, n, seed)
            if slow:
                theirs, ratio, agree = f"n/a (>{timeout:g} s)", "n/a", ""
            else:
                seconds, reference = rtamt_time(text, n, seed, timeout)
                if seconds is None:
                    slow = True
                    theirs = f"n/a (>{timeout:g} s)"
                    ratio = f">{timeout / mine:.0f}x"
                    agree = ""
                else:
                    theirs, ratio = f"{seconds:.4f}", f"{seconds / mine:.0f}x"
                    same = np.allclose(rho, reference, rtol=0, atol=1e-9)
                    agree = "" if same else "  RESULTS DIFFER"
            print(f"{text:<52} {n:>9} {mine:>10.5f} {theirs:>12} {ratio:>10}{agree}", flush=True)


def torch_bench(batch: int, samples: int, seed: int, repeats: int = 20) -> None:
    import torch

    from cegis.lang import load_specs
    from cegis.runtime.mtl.torch_monitor import robustness

    torch.set_num_threads(1)
    specs = load_specs(ROOT / "specs" / "lane.mtl").specs
    dt = 0.05  # scenarios/lane.scn: step 50 ms
    gen = torch.Generator().manual_seed(seed)
    base = {
        "d": torch.randn(batch, samples, generator=gen, dtype=torch.float64) * 0.5,
        "theta": torch.randn(batch, samples, generator=gen, dtype=torch.float64) * 0.1,
    }
    print(
        f"\ntorch monitor: {batch} traces x {samples} samples, specs/lane.mtl "
        f"({', '.join(s.name for s in specs)}), dt {dt} s, 1 thread"
    )
    print(f"{'mode':<22} {'forward ms':>11} {'fwd+bwd ms':>11}   (CPU, median of {repeats})")
    for label, temperature in (("exact", None), ("smooth (T = 0.05)", 0.05)):
        forward, both = [], []
        for _ in range(repeats):
            inputs = {k: v.clone().requires_grad_(True) for k, v in base.items()}
            start = time.process_time()
            total = sum(robustness(s.formula, inputs, dt, temperature)[:, 0].sum() for s in specs)
            middle = time.process_time()
            total.backward()
            end = time.process_time()
            forward.append(middle - start)
            both.append(end - start)
        print(
            f"{label:<22} {statistics.median(forward) * 1e3:>11.2f} "
            f"{statistics.median(both) * 1e3:>11.2f}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 100_000, 1_000_000])
    parser.add_argument("--timeout", type=float, default=60.0, help="cap on one RTAMT run (s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-torch", action="store_true", help="skip the torch batch bench")
    parser.add_argument("--torch-only", action="store_true", help="only the torch batch bench")
    args = parser.parse_args()
    if not args.torch_only:
        exact_bench(args.sizes, args.timeout, args.seed)
    if not args.no_torch:
        torch_bench(256, 100, args.seed)


if __name__ == "__main__":
    main()
