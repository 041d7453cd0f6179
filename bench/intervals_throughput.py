"""Elementwise interval throughput against plain float numpy, on 10^6 elements."""

from __future__ import annotations

import numpy as np

from fuzzloc import _kernels
from fuzzloc.intervals import IntervalArray

from .common import best_time

N = 10**6


def _inputs(rng):
    a = rng.uniform(-10, 10, N)
    b = rng.uniform(-10, 10, N)
    w = rng.uniform(0, 0.1, N)
    return a, b, w


def run(rng=None):
    """Rows of (operation, float ns/elt, {backend: ns/elt}) for each kernel backend."""
    rng = rng or np.random.default_rng(0)
    a, b, w = _inputs(rng)
    pa, pb = np.abs(a) + 0.5, np.abs(b) + 0.5
    float_ops = {
        "a + b": lambda: a + b,
        "a * b": lambda: a * b,
        "a * b + a": lambda: a * b + a,
        "a / b (b > 0)": lambda: a / pb,
        "sqrt(a) (a > 0)": lambda: np.sqrt(pa),
        "exp(a)": lambda: np.exp(a),
        "sin(a)": lambda: np.sin(a),
        "atan2(a, b)": lambda: np.arctan2(a, b),
    }
    backends = [be for be in (_kernels.crival_backend, _kernels.numpy_backend) if be is not None]
    rows = []
    for name, fop in float_ops.items():
        t_float = best_time(fop, repeat=5)
        per = {}
        for be in backends:
            A = (a, a + w)
            B = (b, b + w)
            PA = (pa, pa + w)
            PB = (pb, pb + w)
            ops = {
                "a + b": lambda: be.add(*A, *B),
                "a * b": lambda: be.mul(*A, *B),
                "a * b + a": lambda: be.add(*be.mul(*A, *B), *A),
                "a / b (b > 0)": lambda: be.div(*A, *PB),
                "sqrt(a) (a > 0)": lambda: be.sqrt(*PA),
                "exp(a)": lambda: be.exp(*A),
                "sin(a)": lambda: be.sin(*A),
                "atan2(a, b)": lambda: be.atan2(*A, *B),
            }
            per[be.name] = best_time(ops[name], repeat=5) / N * 1e9
        rows.append((name, t_float / N * 1e9, per))
    # The IntervalArray layer adds object creation on top of the kernels.
    X, Y = IntervalArray(a, a + w), IntervalArray(b, b + w)
    t = best_time(lambda: X * Y + X, repeat=5)
    rows.append(("IntervalArray X * Y + X", best_time(float_ops["a * b + a"], repeat=5) / N * 1e9, {"IntervalArray": t / N * 1e9}))
    return rows
