"""How far one pass of the compiled engine is from the memory-bandwidth bound of the machine.

Usage: ``python -m bench.bandwidth [sparse] N`` prints one JSON line (its own process);
``sparse``: the group of ``bench/large_sparse.py``, with the poses, at level r = 0.2.

* **Bandwidth**: the best of 5 copies of a 512 MB float64 array (``numpy.copyto``, one
  thread), counted as bytes read plus bytes written, i.e. what a streaming kernel can move
  per second here.
* **One pass**: every instance of ``az, dist, azdist`` on a dense group of ``N`` robots,
  contracted once, at one level (r = 0.5, from the initial cuts), in one thread: the
  engine's own propagation loop (``Propagation.run`` with a budget of one pass), as the engine
  runs that group: by its queue, wake-ups included, or where it sweeps first (``sweep_first``:
  dense n = 100) by its first sweep, the stamp tests included. Best of 3, from fresh bounds
  each time. The same pass restricted to the instances of one relation gives its nanoseconds
  per contraction; the same pass with an infinite wake-up tolerance (no variable counted as
  moved) the time of the kernels alone (and of the queue's pops or the sweep's tests), and
  the difference the time of the wake-ups (the scans of the incidence lists of the variables
  that moved, or the stamps a sweep writes).
* **Bytes the pass must move**: each instance of arity ``a`` reads its ``a`` indices
  (4 bytes each) and its ``a`` entries (lo and hi, 16 bytes) and writes the ``a`` contracted
  entries back (16 bytes), and the queue hands it out (4-byte index, 1-byte flag):
  ``36 a + 5`` bytes per instance, as if none of it stayed in a cache.
* **Compulsory bytes**: what must come from memory at least once: the index table and the
  queue once, and the level's bounds read once and written once (a level's bounds fit in
  the caches here: 16 bytes per variable).

The ratios say how many times slower than the bandwidth bound the pass runs.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from .common import KIND_NAMES

LEVEL = 4  # r = 0.5 of 0.1, ..., 1.0


def bandwidth(mb: int = 512, repeat: int = 5) -> float:
    """Bytes per second of a large array copy (read + write)."""
    a = np.ones(mb * 2**20 // 8)
    b = np.empty_like(a)
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        np.copyto(b, a)
        best = min(best, time.perf_counter() - t0)
    return 2 * a.nbytes / best


def _problem(n, levels=10, sparse=False):
    """The engine's tables and one level's bounds: a dense group (matrices only), or with
    ``sparse`` the group of ``bench/large_sparse.py`` with the poses (level r = 0.2)."""
    from fuzzloc.engine.problem import build_problem
    from fuzzloc.solve import initial_box
    from fuzzloc.simulate import simulate

    constraints = ("az", "dist", "azdist")
    if sparse:
        sc = simulate(n, seed=1, measure=("azimuth", "distance"), sensing_range=14.0, size=100.0 * np.sqrt(n / 200),
                      truth_level=0.5)
        box, pairs = initial_box(sc, constraints, levels=np.linspace(0.2, 0.5, levels), poses=True)
        problem = build_problem(constraints, pairs, box, ("azimuth", "distance"))
        level = 0
    else:
        sc = simulate(n, seed=n, measure=["azimuth", "distance"], truth_level=0.5)
        box, pairs = initial_box(sc, constraints, levels=np.linspace(0.1, 1.0, levels))
        problem = build_problem(constraints, pairs, box)
        level = LEVEL
    lo, hi = problem.flatten(box)
    return problem, lo[level:level + 1].copy(), hi[level:level + 1].copy()


def one_pass(problem, lo, hi, first=0, last=None, repeat=3, wake=True):
    """Best seconds of contracting instances ``first..last-1`` once (one level, one thread).

    ``wake=False`` runs with an infinite wake-up tolerance: no contraction puts any instance
    back in the queue, so the time is that of the kernels (and the queue's pops) alone.
    """
    from fuzzloc.engine.propagate import _CLOCK_MAX, Propagation
    from fuzzloc.solve import COMPILED_WAKE_RTOL

    last = problem.instances if last is None else last
    ids = np.arange(first, last, dtype=np.int32)
    best = float("inf")
    for _ in range(repeat):
        run = Propagation(problem, lo.copy(), hi.copy(), COMPILED_WAKE_RTOL if wake else np.inf, threads=1)
        if run.sweep_first:  # until the hand-over the queue holds stamps: the others contracted "after" any move
            run.queue[0] = _CLOCK_MAX
            run.queue[0, ids] = -1
        else:
            run.queue[0, :len(ids)] = ids
            run.inq[0] = 0
            run.inq[0, ids] = 1
            run.state[0, 0], run.state[0, 1] = 0, len(ids)
        run.run(len(ids))
        assert run.contractions[0] == len(ids)
        best = min(best, run.seconds)
    return best


def measure(n, sparse=False):
    problem, lo, hi = _problem(n, sparse=sparse)
    one_pass(problem, lo, hi, 0, min(problem.instances, 1000), repeat=1)  # load the engine
    seconds = one_pass(problem, lo, hi)
    kernels = one_pass(problem, lo, hi, wake=False)
    N = problem.instances
    per_kind = {}
    must = 0
    for b, kind in enumerate(problem.block_kind):
        s, e = int(problem.block_start[b]), int(problem.block_start[b + 1])
        a = int(problem.block_arity[b])
        if kind == 8:  # a pose pair of azimuths and distances uses 6 of its 8 slots (no heading, no bearing)
            a = int((problem.args[problem.block_argbase[b]:problem.block_argbase[b] + a] >= 0).sum())
        must += (e - s) * (36 * a + 5)
        t = one_pass(problem, lo, hi, s, e)
        k = one_pass(problem, lo, hi, s, e, wake=False)
        per_kind[KIND_NAMES[int(kind)]] = {"instances": e - s, "arity": a, "seconds": t, "ns_per_contraction": 1e9 * t / (e - s),
                                           "kernel_ns": 1e9 * k / (e - s), "wake_ns": 1e9 * (t - k) / (e - s)}
    compulsory = problem.args.nbytes + 5 * N + 2 * 16 * problem.size
    from fuzzloc.engine.propagate import Propagation
    from fuzzloc.solve import COMPILED_WAKE_RTOL

    sweep_first = Propagation(problem, lo[:1].copy(), hi[:1].copy(), COMPILED_WAKE_RTOL, threads=1).sweep_first
    return {"n": n, "group": "sparse, with poses" if sparse else "dense", "sweep_first": sweep_first, "instances": N, "variables": problem.size, "pass_s": seconds, "ns_per_contraction": 1e9 * seconds / N,
            "kernels_s": kernels, "wake_s": seconds - kernels,
            "must_bytes": must, "compulsory_bytes": int(compulsory), "per_kind": per_kind}


def main(argv):
    sparse = bool(argv) and argv[0] == "sparse"
    argv = argv[1:] if sparse else argv
    n = int(argv[0]) if argv else 50
    bw = bandwidth()
    m = measure(n, sparse)
    m.update({
        "bandwidth_gb_s": bw / 1e9, "must_gb": m["must_bytes"] / 1e9, "compulsory_gb": m["compulsory_bytes"] / 1e9,
        "bound_must_s": m["must_bytes"] / bw, "bound_compulsory_s": m["compulsory_bytes"] / bw,
        "x_must": m["pass_s"] / (m["must_bytes"] / bw), "x_compulsory": m["pass_s"] / (m["compulsory_bytes"] / bw),
    })
    print(json.dumps(m))


if __name__ == "__main__":
    main(sys.argv[1:])
