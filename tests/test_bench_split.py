"""bench.common.best_level_split: the bound the n = 14 row of docs/benchmarks.md quotes."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from bench.common import best_level_split


def _brute(counts, threads):
    best = sum(counts)
    for owners in itertools.product(range(threads), repeat=len(counts)):
        loads = [0] * threads
        for c, t in zip(counts, owners):
            loads[t] += c
        best = min(best, max(loads))
    return best


def test_the_measured_levels_of_n14():
    counts = [6373, 6838, 7645, 10584, 21846, 5, 3, 3, 3, 1]
    assert best_level_split(counts, 2) == 28219  # {21846, 6373}; the cheap tails beside 25067
    assert best_level_split(counts, 1) == sum(counts)


@pytest.mark.parametrize("seed", range(20))
def test_equals_every_assignment_tried(seed):
    rng = np.random.default_rng(seed)
    counts = list(rng.integers(100, 10_000, size=int(rng.integers(1, 8))))
    threads = int(rng.integers(1, 4))
    assert best_level_split(counts, threads) == _brute(counts, threads)
