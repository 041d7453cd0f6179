"""One fixed-point benchmark case, run in its own process so that its peak memory is its own.

Usage: python -m bench.fixpoint_case N CONSTRAINTS LEVELS [MAX_SWEEPS [ENGINE]]; prints one JSON line.
ENGINE: ``compiled`` (the default), ``reference``, or ``compiled-queue``: the compiled engine with
its queue alone, no sweeps first (``propagate.SWEEP_MIN_INCIDENCE`` out of reach), to compare.
The compiled engine is loaded from numba's cache first (not timed); the time is that of
``fuzzloc.contract`` alone. For the compiled engine the line has its counters too
(``bench.common.EngineStats``: contractions per level, passes, ns per contraction).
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
    engine = label = argv[4] if len(argv) > 4 else "compiled"
    if engine == "compiled-queue":
        from fuzzloc.engine import propagate

        propagate.SWEEP_MIN_INCIDENCE = 2**62
        engine = "compiled"
    import fuzzloc
    from fuzzloc.simulate import simulate, truth_contained

    from .common import EngineStats, peak_rss_mb, total_width

    if engine == "compiled":
        from fuzzloc.engine.warm import warm

        warm(verbose=False)
    measure = sorted({m for c in constraints for m in fuzzloc.CONSTRAINTS[c][0]})
    sc = simulate(n, seed=n, measure=measure, truth_level=0.5)
    levels = np.linspace(0.1, 1.0, L)
    base = peak_rss_mb()
    with EngineStats() as es:
        t0 = time.perf_counter()
        res = fuzzloc.contract(sc, constraints=constraints, levels=levels, max_sweeps=max_sweeps, engine=engine)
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
                "engine": label,
                "sweeps": res.sweeps,
                "converged": res.converged,
                "seconds": seconds,
                "fixed_point_s": res.seconds,
                "seconds_per_sweep": seconds / max(res.sweeps, 1),
                "peak_rss_mb": peak,
                "rss_growth_mb": peak - base,
                "width_ratio": w1 / w0,
                "width": w1,
                "truth_kept": bool(inside[held].all()),
                **es.summary(),
            }
        )
    )


if __name__ == "__main__":
    main(sys.argv[1:])
