"""How many of the compiled engine's contractions change anything.

Usage: ``python -m bench.wakeups dense N`` (``simulate(N, seed=N)``, az,dist,azdist, 10 levels) or
``python -m bench.wakeups sparse N`` (the sparse group of ``bench/large_sparse.py`` with its poses,
3 levels in [0.2, 0.5]); prints one JSON line.

Each level is propagated from its initial cuts by the engine's own queue loop
(``propagate._run_level`` with its counters: FIFO queue, the engine's wake-up tolerance, one
thread, no nesting of levels), which counts, per relation, the contractions made and those that moved at least one of
their variables beyond the tolerance (and so woke other instances). The rest are wake-ups that
found nothing to do: what the propagation spends beyond the contractions that matter.
"""

from __future__ import annotations

import json
import sys

import numpy as np
from fuzzloc.engine.kernel_calls import addresses
from fuzzloc.engine.propagate import EMPTY, _run_level

from .common import KIND_NAMES


def _count(lo, hi, p, rtol, made, moved) -> bool:
    """Propagate one level to its fixed point with the engine's own loop, counting per relation."""
    queue, inq, state = p.start(1)
    status = _run_level(lo, hi, lo.copy(), hi.copy(), queue[0], inq[0], state[0], p.block_kind, p.block_start,
                        p.block_arity, p.block_argbase, p.args, addresses(), p.inc_ptr, p.inc_inst, rtol,
                        np.iinfo(np.int64).max, np.zeros(p.instances, np.int32), 0, 0, True, made, moved, p.inc_sides)
    return status != EMPTY


def measure(group: str, n: int) -> dict:
    from fuzzloc.engine.problem import build_problem
    from fuzzloc.solve import COMPILED_WAKE_RTOL, initial_box
    from fuzzloc.simulate import simulate

    constraints = ("az", "dist", "azdist")
    if group == "sparse":
        sc = simulate(n, seed=1, measure=("azimuth", "distance"), sensing_range=14.0, size=100.0 * np.sqrt(n / 200),
                      truth_level=0.5)
        box, pairs = initial_box(sc, constraints, levels=np.linspace(0.2, 0.5, 3), poses=True, max_robots=20000)
        problem = build_problem(constraints, pairs, box, ("azimuth", "distance"))
    else:
        sc = simulate(n, seed=n, measure=["azimuth", "distance"], truth_level=0.5)
        box, pairs = initial_box(sc, constraints, levels=np.linspace(0.1, 1.0, 10))
        problem = build_problem(constraints, pairs, box)
    lo, hi = problem.flatten(box)
    p = problem
    levels = []
    for l in range(lo.shape[0]):  # one diagnostic run per level (not the engine's hot path)
        made, moved = np.zeros(16, np.int64), np.zeros(16, np.int64)
        ok = _count(lo[l].copy(), hi[l].copy(), p, COMPILED_WAKE_RTOL, made, moved)
        levels.append({"consistent": bool(ok), **{KIND_NAMES[k]: [int(made[k]), int(moved[k])]
                                                   for k in np.flatnonzero(made) if k < len(KIND_NAMES)}})
    total = {}
    for lv in levels:
        for k, v in lv.items():
            if k != "consistent":
                total[k] = [total.get(k, [0, 0])[0] + v[0], total.get(k, [0, 0])[1] + v[1]]
    share = {k: round(1 - m / max(c, 1), 3) for k, (c, m) in total.items()}
    return {"group": group, "n": n, "levels": levels, "contractions_and_moved": total, "share_that_moved_nothing": share}


def main(argv):
    if len(argv) != 2 or argv[0] not in ("dense", "sparse"):
        print("usage: python -m bench.wakeups dense|sparse N", file=sys.stderr)
        return 2
    print(json.dumps(measure(argv[0], int(argv[1]))))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
