"""One dense group localized in its own process, as a user would run it (the whole process is timed by the caller).

Usage: ``python -m bench.dense_localize SCENARIO LEVELS OUT.npz [ENGINE]``; prints one JSON line.

The process imports fuzzloc, loads the scenario file, runs ``localize`` (az, dist, azdist,
matrices and poses to the fixed point, ``LEVELS`` levels r = 0.1, ..., 1, at most 400
sweeps; the compiled engine is loaded from numba's cache on first use), and writes the
position boxes to ``OUT.npz``. The line has the in-process times of each step and the
engine's counters (``bench.common.EngineStats``).
"""

from __future__ import annotations

import json
import sys
import time

t_start = time.perf_counter()

import numpy as np  # noqa: E402


def main(argv):
    path, L, out = argv[0], int(argv[1]), argv[2]
    engine = argv[3] if len(argv) > 3 else "compiled"
    t0 = time.perf_counter()
    import fuzzloc

    from .common import EngineStats, peak_rss_mb

    t1 = time.perf_counter()
    sc = fuzzloc.load_scenario(path)
    t2 = time.perf_counter()
    levels = np.linspace(0.1, 1.0, L)
    with EngineStats() as es:
        res = fuzzloc.localize(sc, ("az", "dist", "azdist"), levels=levels, max_sweeps=400, engine=engine)
    t3 = time.perf_counter()
    X, Y = res.poses["x"].cuts, res.poses["y"].cuts
    t = res.truth_in_frame()
    np.savez(out, xlo=X.lo, xhi=X.hi, ylo=Y.lo, yhi=Y.hi, tx=t["x"], ty=t["y"], levels=levels, reference=res.reference)
    print(json.dumps({"n": sc.n, "levels": L, "engine": engine, "import_s": t1 - t0, "load_s": t2 - t1,
                      "localize_s": t3 - t2, "fixed_point_s": res.seconds, "sweeps": res.sweeps, "converged": res.converged,
                      "in_process_s": time.perf_counter() - t_start, "peak_rss_mb": peak_rss_mb(), **es.summary()}))


if __name__ == "__main__":
    main(sys.argv[1:])
