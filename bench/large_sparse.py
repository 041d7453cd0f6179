"""A 1000-robot sparse scenario (sensing range, about 10 neighbours each): write, load, localize.

Usage: python -m bench.large_sparse [N] [LEVELS]; prints one JSON line (run in its own process
so that the peak memory is its own).
"""

from __future__ import annotations

import json
import pathlib
import sys
import tempfile
import time

import numpy as np


def main(argv):
    n = int(argv[0]) if argv else 1000
    L = int(argv[1]) if len(argv) > 1 else 2
    import fuzzloc

    from .common import peak_rss_mb
    from fuzzloc import intervals as I
    from fuzzloc.simulate import simulate, truth_contained

    size = 100.0 * np.sqrt(n / 200)  # constant density: about 10 neighbours within the range
    t0 = time.perf_counter()
    sc = simulate(n, seed=1, measure=("azimuth", "distance"), sensing_range=14.0, size=size, truth_level=0.5)
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "large.json"
        fuzzloc.save_scenario(sc, path)
        mb = path.stat().st_size / 2**20
        t1 = time.perf_counter()
        sc = fuzzloc.load_scenario(path)
        t_load = time.perf_counter() - t1
    deg = float(np.mean([sum(x is not None for x in row) for row in sc.distance]))
    levels = tuple(np.linspace(0.2, 0.5, L))
    t2 = time.perf_counter()
    res = fuzzloc.localize(sc, ("az", "dist", "azdist"), levels=levels, max_sweeps=200)
    t_solve = time.perf_counter() - t2
    t = res.truth_in_frame()
    kept = bool((I.contains(res.poses["x"].cuts, t["x"]) & I.contains(res.poses["y"].cuts, t["y"])).all())
    kept &= bool(truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()}).all())
    bounded = int(np.isfinite(res.poses["x"].cuts.hi[0]).sum())
    print(json.dumps({"n": n, "levels": L, "mean_degree": deg, "file_mb": mb, "load_s": t_load, "localize_s": t_solve,
                      "sweeps": res.sweeps, "peak_rss_mb": peak_rss_mb(),
                      "truth_kept": kept, "robots_bounded": bounded, "total_s": time.perf_counter() - t0}))


if __name__ == "__main__":
    main(sys.argv[1:])
