"""One fixed-point benchmark case, run in its own process so that its peak memory is its own.

Usage: python -m bench.fixpoint_case N CONSTRAINTS LEVELS [MAX_SWEEPS]; prints one JSON line.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np


def main(argv):
    n = int(argv[0])
    constraints = tuple(argv[1].split(","))
    L = int(argv[2])
    max_sweeps = int(argv[3]) if len(argv) > 3 else 200
    import fuzzloc
    from fuzzloc.simulate import simulate, truth_contained

    measure = sorted({m for c in constraints for m in fuzzloc.CONSTRAINTS[c][0]})
    sc = simulate(n, seed=n, measure=measure, truth_level=0.5)
    levels = np.linspace(0.1, 1.0, L)
    from .common import peak_rss_mb, total_width

    base = peak_rss_mb()
    t0 = time.perf_counter()
    res = fuzzloc.contract(sc, constraints=constraints, levels=levels, max_sweeps=max_sweeps)
    seconds = time.perf_counter() - t0
    peak = peak_rss_mb()
    inside = truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()})
    held = levels <= 0.5
    w0 = sum(total_width(f.cuts.lo, f.cuts.hi) for f in res.initial.values())
    w1 = sum(total_width(f.cuts.lo, f.cuts.hi) for f in res.matrices.values())
    print(
        json.dumps(
            {
                "n": n,
                "constraints": ",".join(constraints),
                "levels": L,
                "sweeps": res.sweeps,
                "converged": res.converged,
                "seconds": seconds,
                "seconds_per_sweep": seconds / max(res.sweeps, 1),
                "peak_rss_mb": peak,
                "rss_growth_mb": peak - base,
                "width_ratio": w1 / w0,
                "truth_kept": bool(inside[held].all()),
            }
        )
    )


if __name__ == "__main__":
    main(sys.argv[1:])
