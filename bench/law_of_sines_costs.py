"""Where a law-of-sines contraction's time goes at the fixed point (``docs/engine.md``, "The law
of sines at the fixed point").

Usage:
  ``python -m bench.law_of_sines_costs sides [N]``: the sides of the law-of-sines instances at the
  fixed point of level 0.5 of ``simulate(N, seed=N)`` (az, dist, azdist; N = 14 by default), by
  what their back-projection does: not narrowed by the other side, narrowed but not their sine,
  sine narrowed less than the inverse sine can pass on (the skip test), inverse sine needed.
  ``python -m bench.law_of_sines_costs sines``: thread-CPU nanoseconds per interval sine
  (``engine.arith.sin``) and per pair of libm calls, in a compiled loop over 10^6 random
  intervals at most 0.05 wide, best of 3, on three ranges; and per outward step ``up_n(x, 3)``.
  ``python -m bench.law_of_sines_costs levels``: ``contract`` of that group at each level
  r = 0.1 ... 0.6 alone, one thread, best of 15 calls (run it once per tree to compare trees).
  ``python -m bench.law_of_sines_costs threads [N]``: thread-CPU ms per ``contract`` of the group
  (10 levels, one thread each), best and median of 60 calls: alone, then in two Python threads at
  once, each with its own bounds (whether two threads slow each other, or the machine's cores differ).
  ``python -m bench.law_of_sines_costs loop [N]``: 1500 such calls one after the other, for a profiler
  (``perf record -F 1000 .venv/bin/python -m bench.law_of_sines_costs loop``).
  ``python -m bench.law_of_sines_costs repeats [N]``: whether remembering sines would pay. Level 0.5
  of that group propagated by the engine one contraction at a time, counting the law-of-sines
  sides whose angle difference (the interval the sine is evaluated at) is the one the same side
  had at its instance's last contraction, or the one the same angle (the same two azimuths, in
  either order: the difference negated) had at its last evaluation by either of the two instances
  that hold it: the sines a memo could give back. Also counts the wake-up
  tests (``propagate._moved``) whose variable is bit for bit as it was when it last woke its
  instances.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from numba import njit

from fuzzloc.engine import arith as A
from fuzzloc.engine import kernels as K
from fuzzloc.engine import reverse as R
from fuzzloc.engine.rounding import LIBM_ULPS, up_n
from fuzzloc.jit_internal import python_entry


def _group(n):
    from fuzzloc.simulate import simulate

    return simulate(n, seed=n, measure=["azimuth", "distance"], truth_level=0.5)


@njit(cache=False)
def _side(lo, hi, ql, qh, pl, ph, fl, fh, sl, sh, va, vb, vd, out):
    if not K._narrowed(ql, qh, pl, ph):
        out[0] += 1
        return
    tl, th, _, _ = R.bwd_mul(ql, qh, fl, fh, lo[vd], hi[vd])
    if not K._narrowed(tl, th, fl, fh):
        out[1] += 1
    elif K._sin_keeps_difference(tl, th, sl, sh, lo[va], hi[va], lo[vb], hi[vb]):
        out[2] += 1
    else:
        out[3] += 1


@njit(cache=False)
def _count_sides(lo, hi, args, base, count, ar, out):
    """The law of sines' forward pass (as ``kernels.law_of_sines``) on each instance, each side
    sorted by what its back-projection would do; nothing is written."""
    for t in range(count):
        a = args[base + t * ar:base + (t + 1) * ar]
        s1l, s1h = A.sub(lo[a[0]], hi[a[0]], lo[a[1]], hi[a[1]])
        s2l, s2h = A.sub(lo[a[2]], hi[a[2]], lo[a[3]], hi[a[3]])
        f1l, f1h = A.sin(s1l, s1h)
        f2l, f2h = A.sin(s2l, s2h)
        p1l, p1h = A.mul(f1l, f1h, lo[a[4]], hi[a[4]])
        p2l, p2h = A.mul(f2l, f2h, lo[a[5]], hi[a[5]])
        ql, qh = A.meet(p1l, p1h, p2l, p2h)
        _side(lo, hi, ql, qh, p1l, p1h, f1l, f1h, s1l, s1h, a[0], a[1], a[4], out)
        _side(lo, hi, ql, qh, p2l, p2h, f2l, f2h, s2l, s2h, a[2], a[3], a[5], out)


def sides(n: int = 14) -> dict:
    from fuzzloc.engine.problem import build_problem
    from fuzzloc.engine.propagate import Propagation
    from fuzzloc.solve import COMPILED_WAKE_RTOL, _prepare

    plan = _prepare(_group(n), ("az", "dist", "azdist"), np.array([0.5]))
    p = build_problem(plan.constraints, plan.pairs, plan.box, ())
    lo, hi = p.flatten(plan.box)
    run = Propagation(p, lo, hi, COMPILED_WAKE_RTOL, threads=1)
    run.run(10**12)  # the level to its fixed point, by the engine's own queue
    b = list(p.block_kind).index(K.LOS)
    out = np.zeros(4, np.int64)
    _count_sides(lo[0], hi[0], p.args, p.block_argbase[b], p.block_start[b + 1] - p.block_start[b], p.block_arity[b], out)
    names = ("not narrowed by the other side", "sine not narrowed", "skip test passed", "inverse sine needed")
    return {"n": n, "contractions to the fixed point": int(run.contractions[0]), "sides": int(out.sum()),
            **dict(zip(names, out.tolist()))}


@njit(cache=False)
def _interval_sines(L, H):
    s = 0.0
    for i in range(L.shape[0]):
        lo, hi = A.sin(L[i], H[i])
        s += lo + hi
    return s


@njit(cache=False)
def _libm_pairs(L, H):
    s = 0.0
    for i in range(L.shape[0]):
        s += np.sin(L[i]) + np.sin(H[i])
    return s


@njit(cache=False)
def _steps(L):
    s = 0.0
    for i in range(L.shape[0]):
        s += up_n(L[i], LIBM_ULPS)
    return s


def sines() -> dict:
    rng = np.random.default_rng(1)
    out = {}
    for a, b in ((0.2, 1.3), (1.7, 2.9), (-2.9, 2.9)):
        L = rng.uniform(a, b, 1_000_000)
        H = L + rng.uniform(0, 0.05, L.size)
        for name, f in (("interval sine ns", _interval_sines), ("two libm calls ns", _libm_pairs)):
            f(L[:8], H[:8])
            best = min(_timed(f, L, H) for _ in range(3))
            out[f"[{a}, {b}] {name}"] = round(best / L.size * 1e9, 1)
    _steps(L[:8])
    out["up_n(x, LIBM_ULPS) ns"] = round(min(_timed(_steps, L) for _ in range(3)) / L.size * 1e9, 2)
    return out


def _timed(f, *args, **kw):
    t = time.thread_time()
    f(*args, **kw)
    return time.thread_time() - t


def levels(n: int = 14) -> dict:
    import fuzzloc

    sc, out = _group(n), {}
    for r in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6):
        kw = dict(constraints=("az", "dist", "azdist"), levels=[r], threads=1)
        fuzzloc.contract(sc, **kw)
        out[f"r = {r} ms"] = round(min(_timed(fuzzloc.contract, sc, **kw) for _ in range(15)) * 1e3, 2)
    return out


def _ten_levels(n):
    import fuzzloc

    sc = _group(n)
    kw = dict(constraints=("az", "dist", "azdist"), levels=np.linspace(0.1, 1.0, 10), max_sweeps=200, threads=1)
    fuzzloc.contract(sc, **kw)
    return lambda: fuzzloc.contract(sc, **kw)


def threads(n: int = 14) -> dict:
    import threading

    call = _ten_levels(n)

    def calls(out, k):
        out[k] = [_timed(call) * 1e3 for _ in range(60)]

    def summary(ts):
        return f"best {min(ts):.2f}, median {float(np.median(ts)):.2f}"

    alone, both = {}, {}
    calls(alone, 0)
    pair = [threading.Thread(target=calls, args=(both, k)) for k in range(2)]
    for t in pair:
        t.start()
    for t in pair:
        t.join()
    return {"alone ms": summary(alone[0]), "thread 1 of 2 ms": summary(both[0]), "thread 2 of 2 ms": summary(both[1])}


def loop(n: int = 14) -> dict:
    call = _ten_levels(n)
    t0 = time.perf_counter()
    for _ in range(1500):
        call()
    return {"calls": 1500, "ms per call": round((time.perf_counter() - t0) / 1500 * 1e3, 2)}


def repeats(n: int = 14) -> dict:
    from fuzzloc.engine.problem import build_problem
    from fuzzloc.engine.propagate import EMPTY, Propagation
    from fuzzloc.solve import COMPILED_WAKE_RTOL, _prepare

    plan = _prepare(_group(n), ("az", "dist", "azdist"), np.array([0.5]))
    p = build_problem(plan.constraints, plan.pairs, plan.box, ())
    lo, hi = p.flatten(plan.box)
    run = Propagation(p, lo, hi, COMPILED_WAKE_RTOL, threads=1)
    los = list(p.block_kind).index(K.LOS)
    last_of_side, last_of_angle = {}, {}
    sides = same_side = same_angle = tests = untouched = 0
    # The engine's own propagation, one contraction per call (a diagnostic: Python between them):
    # the instance at the head of its queue is looked at before, its variables' wake-up tests after.
    while not run.finished:
        t = int(run.queue[0, run.state[0, 0]])
        b = int(np.searchsorted(p.block_start, t, side="right") - 1)
        ar = int(p.block_arity[b])
        row = p.args[p.block_argbase[b] + (t - p.block_start[b]) * ar:][:ar]
        if b == los:
            for s in range(2):
                x, y = int(row[2 * s]), int(row[2 * s + 1])
                diff = python_entry(A.sub)(run.lo[0, x], run.hi[0, x], run.lo[0, y], run.hi[0, y])
                sides += 1
                # an angle is held by two laws of sines, one of them with its azimuths the other way
                angle, held = ((x, y), diff) if x < y else ((y, x), (-diff[1], -diff[0]))
                same_side += last_of_side.get((t, s)) == diff
                same_angle += last_of_angle.get(angle) == held
                last_of_side[t, s], last_of_angle[angle] = diff, held
        held = row[row >= 0]
        base = run.base_lo[0, held].copy(), run.base_hi[0, held].copy()  # what each test compares with
        run.run(1)
        if run.status[0] != EMPTY:
            tests += len(held)
            untouched += int(((run.lo[0, held] == base[0]) & (run.hi[0, held] == base[1])).sum())
    return {"n": n, "contractions": int(run.contractions[0]), "law-of-sines sides": sides,
            "angles": len(last_of_angle), "same difference as the side's last": round(same_side / max(sides, 1), 3),
            "same difference as the angle's last": round(same_angle / max(sides, 1), 3),
            "wake-up tests": tests, "of a variable untouched since it last woke": untouched}


def main(argv) -> int:
    commands = {"sides": sides, "sines": sines, "levels": levels, "threads": threads, "loop": loop, "repeats": repeats}
    if not argv or argv[0] not in commands:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    what, rest = argv[0], [int(a) for a in argv[1:]]
    print(commands[what](*rest))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
