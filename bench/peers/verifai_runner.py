"""Runs VerifAI 2.2.0's samplers for bench/falsify.py (inside bench/.venvs/verifai)."""

from __future__ import annotations

import random

import numpy as np
from protocol import Channel, serve
from verifai.features import Box, Feature, FeatureSpace
from verifai.samplers import FeatureSampler

FACTORIES = {
    "random": FeatureSampler.randomSamplerFor,
    "halton": FeatureSampler.haltonSamplerFor,
    "ce": FeatureSampler.crossEntropySamplerFor,
    "mab": FeatureSampler.multiArmedBanditSamplerFor,
    "bo": FeatureSampler.bayesianOptimizationSamplerFor,
}


def run(job: dict, channel: Channel) -> None:
    random.seed(job["seed"])  # VerifAI draws from the global generators
    np.random.seed(job["seed"])
    space = FeatureSpace({"x": Feature(Box(*job["bounds"]))})
    sampler = FACTORIES[job["sampler"]](space)
    evaluate = channel.evaluator(job["budget"])
    feedback = None
    while True:  # until the evaluator raises Found (counterexample or budget spent)
        sample = sampler.nextSample(feedback)
        feedback = evaluate(list(sample.x))


if __name__ == "__main__":
    serve(run)
