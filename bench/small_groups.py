"""Small groups in-process: one fixed point of az, dist, azdist (matrices only), 10 levels.

Usage: ``python -m bench.small_groups ENGINE [N ...]`` prints one JSON line (its own process).

After one warm-up call (which loads the compiled engine from numba's cache), the best of
15 calls (``REPEAT``) of ``fuzzloc.contract`` on ``simulate(n, seed=n)``, levels r = 0.1, ..., 1,
``rtol = 1e-4`` (the default). The phases of the best call are timed by wrapping
functions of ``fuzzloc.solve`` and ``fuzzloc.engine``: the initial cuts and checks
(``solve._prepare``), the fixed point (``solve._solve``; for the compiled engine its
tables, ``engine.build_problem``, and the propagation alone, ``Propagation.run``) and the
result (``solve._assemble``: nested cuts, dense matrices).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from .common import EngineStats, PhaseTimer

REPEAT = 15
LEVELS = 10


def case(n, engine, repeat=REPEAT):
    import fuzzloc
    import fuzzloc.engine as E
    import fuzzloc.solve as S
    from fuzzloc.engine import propagate
    from fuzzloc.simulate import simulate

    sc = simulate(n, seed=n, measure=["azimuth", "distance"], truth_level=0.5)
    levels = np.linspace(0.1, 1.0, LEVELS)
    call = lambda: fuzzloc.contract(sc, ("az", "dist", "azdist"), levels=levels, max_sweeps=200, engine=engine)  # noqa: E731
    t0 = time.perf_counter()
    call()
    first = time.perf_counter() - t0
    best, phases, stats, res = float("inf"), None, {}, None
    for _ in range(repeat):
        targets = {"start": (S, "_prepare"), "fixed_point": (S, "_solve"), "result": (S, "_assemble")}
        if engine == "compiled":
            targets |= {"tables": (E, "build_problem"), "propagation": (propagate.Propagation, "run")}
        with EngineStats() as es, PhaseTimer(targets) as pt:
            t0 = time.perf_counter()
            res = call()
            t = time.perf_counter() - t0
        if t < best:
            best, phases, stats = t, dict(pt.seconds), es.summary()
    # the best of the calls without the timing wrappers
    plain = min(_timed(call) for _ in range(repeat))
    return {"n": n, "engine": engine, "first_call_s": first, "best_s": plain, "best_wrapped_s": best,
            "phases_s": phases, "sweeps": res.sweeps, "converged": res.converged, **stats}


def _timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main(argv):
    engine = argv[0] if argv else "compiled"
    ns = [int(a) for a in argv[1:]] or [4, 14]
    print(json.dumps({"engine": engine, "cases": [case(n, engine) for n in ns]}))


if __name__ == "__main__":
    main(sys.argv[1:])
