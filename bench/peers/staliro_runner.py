"""Runs PSY-TaLiRo 3.2.0's optimizers for bench/falsify.py (inside bench/.venvs/staliro)."""

from __future__ import annotations

from protocol import Channel, serve
from staliro.optimizers import DualAnnealing, Optimizer, Sample, UniformRandom
from staliro.signals import Interval

OPTIMIZERS = {"UniformRandom": UniformRandom, "DualAnnealing": DualAnnealing}


class _Cost:
    """PSY-TaLiRo's ObjFunc protocol over the bench's evaluator."""

    def __init__(self, evaluate) -> None:
        self.evaluate = evaluate

    def eval_sample(self, sample: Sample) -> float:
        return self.evaluate(list(sample.values))

    def eval_samples(self, samples):
        return [self.eval_sample(s) for s in samples]


def run(job: dict, channel: Channel) -> None:
    optimizer = OPTIMIZERS[job["sampler"]](min_cost=0.0)
    bounds = [Interval(low, high) for low, high in job["bounds"]]
    params = Optimizer.Params(seed=job["seed"], budget=job["budget"], input_bounds=bounds)
    optimizer.optimize(_Cost(channel.evaluator(job["budget"])), params)


if __name__ == "__main__":
    serve(run)
