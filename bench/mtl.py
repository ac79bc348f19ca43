"""Benchmark of the MTL monitors: exact numpy vs RTAMT 0.4.10, and the torch batch monitor.

    python bench/mtl.py [--sizes 1000 100000 1000000] [--timeout 60] [--seed 0]

Prints one row per formula and trace length: our time, RTAMT's time (offline discrete time,
`evaluate` only; run in a child process and stopped after --timeout seconds) and the ratio.
Then the torch monitor on a batch of 256 traces x 100 samples of the lane-keeping specs of
specs/lane.mtl, forward and backward, on one thread, exact and smooth.
"""

from __future__ import annotations

import argparse
import logging
import multiprocessing as mp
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
    """Median wall time of cegis' numpy monitor (parsing excluded) and its result."""
    from cegis.runtime.mtl.monitor import as_formula, robustness

    formula = as_formula(text)
    data = signals(n, seed)
    times, rho = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        rho = robustness(formula, data, 1.0)
        times.append(time.perf_counter() - start)
    return statistics.median(times), rho


def _rtamt_child(text: str, n: int, seed: int, out: mp.Queue) -> None:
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
    start = time.perf_counter()
    result = spec.evaluate(data)
    elapsed = time.perf_counter() - start
    out.put((elapsed, np.array([r for _, r in result])))


def rtamt_time(text: str, n: int, seed: int, timeout: float) -> tuple[float | None, np.ndarray]:
    """RTAMT's wall time for `evaluate` in a child process; None if it exceeded `timeout`."""
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    child = ctx.Process(target=_rtamt_child, args=(text, n, seed, queue))
    child.start()
    try:
        elapsed, rho = queue.get(timeout=timeout + 30)  # + start-up and parse
    except Exception:
        elapsed, rho = None, None
    child.join(1)
    if child.is_alive():
        child.terminate()
        child.join()
    if elapsed is not None and elapsed > timeout:
        return None, rho
    return elapsed, rho


def exact_bench(sizes: list[int], timeout: float, seed: int) -> None:
    print(f"{'formula':<52} {'samples':>9} {'ours s':>10} {'rtamt s':>12} {'ratio':>10}")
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
    print(f"{'mode':<22} {'forward ms':>11} {'fwd+bwd ms':>11}")
    for label, temperature in (("exact", None), ("smooth (T = 0.05)", 0.05)):
        forward, both = [], []
        for _ in range(repeats):
            inputs = {k: v.clone().requires_grad_(True) for k, v in base.items()}
            start = time.perf_counter()
            total = sum(robustness(s.formula, inputs, dt, temperature)[:, 0].sum() for s in specs)
            middle = time.perf_counter()
            total.backward()
            end = time.perf_counter()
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
    args = parser.parse_args()
    exact_bench(args.sizes, args.timeout, args.seed)
    if not args.no_torch:
        torch_bench(256, 100, args.seed)


if __name__ == "__main__":
    main()
