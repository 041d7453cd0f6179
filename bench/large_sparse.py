"""A large sparse scenario (sensing range 14 at constant density, about 12 neighbours each): write, load, localize.

Usage: ``python -m bench.large_sparse [N] [LEVELS] [ENGINE] [--progress]``; prints one JSON
line (run in its own process so that the peak memory is its own). The compiled engine is
loaded from numba's cache before the timing (a tiny dense box, then a small sparse group for
what only a sparse group uses). With ``--progress`` every round of the
fixed point (4 passes' worth of contractions per level) prints a JSON line on stderr:
seconds since the fixed point started and the passes of the busiest level so far, so that
a case stopped before its end still tells its time per pass. On a machine shared with other jobs
the wall times drift with the load: the line also gives the process's CPU seconds for the
localization (both threads' work) and the load average before and after it.
"""

from __future__ import annotations

import json
import pathlib
import sys
import tempfile
import time

import numpy as np


def main(argv):
    flags = [a for a in argv if a.startswith("--")]
    argv = [a for a in argv if not a.startswith("--")]
    n = int(argv[0]) if argv else 1000
    L = int(argv[1]) if len(argv) > 1 else 2
    engine = argv[2] if len(argv) > 2 else "compiled"
    import fuzzloc

    from .common import EngineStats, peak_rss_mb
    from fuzzloc import intervals as I
    from fuzzloc.simulate import simulate, truth_contained

    if engine == "compiled":
        from fuzzloc.engine.warm import warm

        warm(verbose=False)
        _warm_sparse()
    size = 100.0 * np.sqrt(n / 200)  # constant density: about 12 neighbours within the range
    t0 = time.perf_counter()
    sc = simulate(n, seed=1, measure=("azimuth", "distance"), sensing_range=14.0, size=size, truth_level=0.5)
    t_sim = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "large.json"
        fuzzloc.save_scenario(sc, path)
        mb = path.stat().st_size / 2**20
        t1 = time.perf_counter()
        sc = fuzzloc.load_scenario(path)
        t_load = time.perf_counter() - t1
    # From the measured entries: ``sc.distance`` would make the matrix a dense object array, which
    # the solver then reads back entry by entry (about 1 s of the localization at n = 1000).
    e = sc.entries("distance")
    deg = np.count_nonzero(e.i != e.j) / n
    levels = tuple(np.linspace(0.2, 0.5, L))
    progress = None
    if "--progress" in flags:
        t_fp = [None]

        def progress(sweep, box):
            if t_fp[0] is None:
                t_fp[0] = time.perf_counter()
            print(json.dumps({"seconds": time.perf_counter() - t2, "passes": sweep}), file=sys.stderr, flush=True)

    load_before = _load()
    t2, c2 = time.perf_counter(), time.process_time()
    with EngineStats() as es:
        res = fuzzloc.localize(sc, ("az", "dist", "azdist"), levels=levels, max_sweeps=200, engine=engine, progress=progress,
                               max_robots=max(5000, n))
    t_solve, c_solve = time.perf_counter() - t2, time.process_time() - c2
    t = res.truth_in_frame()
    kept = bool((I.contains(res.poses["x"].cuts, t["x"]) & I.contains(res.poses["y"].cuts, t["y"])).all())
    kept &= bool(truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()}, pairs=res.pairs).all())
    bounded = int(np.isfinite(res.poses["x"].cuts.hi[0]).sum())
    stats = es.summary()
    stats.pop("instances_by_kind", None)
    print(json.dumps({"n": n, "levels": L, "engine": engine, "mean_degree": deg, "file_mb": mb, "simulate_s": t_sim,
                      "load_s": t_load, "localize_s": t_solve, "localize_cpu_s": c_solve, "fixed_point_s": res.seconds, "sweeps": res.sweeps,
                      "converged": res.converged, "peak_rss_mb": peak_rss_mb(), "truth_kept": kept, "robots_bounded": bounded,
                      "total_s": time.perf_counter() - t0, "load": [load_before, _load()], **stats}))


def _warm_sparse() -> None:
    """Load what a large sparse group uses beyond :func:`~fuzzloc.engine.warm.warm`'s tiny dense box
    (the cuts' scatter, the locality layout, the nesting of pair-form results: 0.15 s from numba's
    cache): a sparse group of 200 robots (above the locality threshold), 2 levels."""
    import fuzzloc
    from fuzzloc.simulate import simulate

    sc = simulate(200, seed=2, measure=("azimuth", "distance"), sensing_range=14.0, size=100.0, truth_level=0.5)
    fuzzloc.localize(sc, ("az", "dist", "azdist"), levels=(0.2, 0.5))


def _load() -> float:
    """The 1-minute load average (NaN where /proc/loadavg is absent)."""
    try:
        return float(pathlib.Path("/proc/loadavg").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return float("nan")


if __name__ == "__main__":
    main(sys.argv[1:])
