"""The compiled initial cuts of a small group: ``engine.scatter.scatter_gauss`` alone.

Usage: ``python -m bench.initial_cuts [N]`` (default 14) prints one JSON line: the best and median
wall time of 2000 calls of the kernel on the arguments that ``fuzzloc.contract`` gives it for
``simulate(N, seed=N)`` (azimuths and distances, Gaussian numbers, levels r = 0.1, ..., 1): every
measured entry cut at every level with the interval backend's directed roundings, in one call.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np


def measure(n: int = 14, calls: int = 2000) -> dict:
    import fuzzloc
    from fuzzloc.engine import scatter
    from fuzzloc.simulate import simulate

    sc = simulate(n, seed=n, measure=["azimuth", "distance"], truth_level=0.5)
    kernel, seen = scatter.scatter_gauss, []
    scatter.scatter_gauss = lambda *a: seen.append(a) or kernel(*a)  # the arguments of one real call
    try:
        fuzzloc.contract(sc, ("az", "dist", "azdist"), levels=np.linspace(0.1, 1.0, 10))
    finally:
        scatter.scatter_gauss = kernel
    args = seen[0]
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        kernel(*args)
        times.append(time.perf_counter() - t0)
    entries, levels = args[3].shape[0], args[0].shape[1]
    return {"n": n, "entries": entries, "levels": levels, "best_us": round(min(times) * 1e6, 1),
            "median_us": round(float(np.median(times)) * 1e6, 1),
            "best_ns_per_cut": round(min(times) / (entries * levels) * 1e9, 1)}


if __name__ == "__main__":
    print(json.dumps(measure(*(int(a) for a in sys.argv[1:]))))
