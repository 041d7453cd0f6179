"""Compile every kernel of the engine once, so that later processes load them from numba's cache.

``python -m fuzzloc.engine.warm`` (run by ``make demo`` and ``make test``) contracts a tiny
group with every relation and the pose relations, and prints how long it took: the first
time, that is the compile cost of the whole engine; afterwards, the cost of loading it.
"""

from __future__ import annotations

import time

import numpy as np

from ..intervals import IntervalArray
from ..pairs import Pairs

__all__ = ["warm"]


def _tiny_box(n=4, L=2):
    """Every matrix of ``n`` robots on a circle, as narrow cuts around the truth."""
    pairs = Pairs(n)
    angle = 2 * np.pi * np.arange(n) / n
    x, y, heading = 10 * np.cos(angle), 10 * np.sin(angle), angle + 0.3
    dx, dy = x[pairs.ej] - x[pairs.ei], y[pairs.ej] - y[pairs.ei]
    exact = {"azimuth": np.arctan2(dx, dy), "distance": np.hypot(dx, dy), "matrix": np.hypot(dx, dy),
             "bearing": np.arctan2(dy, dx) - heading[pairs.ei]}
    box = {k: IntervalArray(np.tile(v - 0.01, (L, 1)), np.tile(v + 0.01, (L, 1))) for k, v in exact.items()}
    free = np.full((L, n), np.inf)
    for k in ("x", "y"):
        lo, hi = -free.copy(), free.copy()
        lo[:, 0] = hi[:, 0] = 0.0
        box[k] = IntervalArray(lo, hi)
    lo, hi = np.full((L, n), -np.pi - 1e-9), np.full((L, n), np.pi + 1e-9)
    box["heading"] = IntervalArray(lo, hi)
    return pairs, box


def warm(verbose: bool = True) -> float:
    """Compile (or load) the whole engine; returns the seconds it took. A cold compile is
    shared among the cores first (``parallel_warm``)."""
    t0 = time.perf_counter()
    from . import contract_box
    from .parallel_warm import compile_ahead

    compile_ahead(("engine",))
    from .problem import RELATIONS

    pairs, box = _tiny_box()
    contract_box(tuple(RELATIONS), pairs, box, ("azimuth", "bearing", "distance"), threads=1)
    seconds = time.perf_counter() - t0
    if verbose:
        print(f"fuzzloc engine ready in {seconds:.1f} s (compiled, or loaded from numba's cache)")
    return seconds


if __name__ == "__main__":
    warm()
