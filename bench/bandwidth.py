"""How far a sweep is from the memory-bandwidth bound of the machine.

Usage: ``python -m bench.bandwidth N`` prints one JSON line (its own process).

* **Bandwidth**: the best of 5 copies of a 512 MB float64 array (``numpy.copyto``), counted
  as bytes read plus bytes written, i.e. what a streaming kernel can move per second here.
* **Bytes moved in one sweep**: the first sweep of ``az, dist, azdist`` on a dense group
  with 10 levels (every triple and level contracted), counting the operands and results of
  every interval kernel call (``+ - * / sin asin ...``), every intersection and hull, and
  every gather (``take``) of the pair and triple engines: the array traffic of
  the sweep, not counting the temporaries inside numpy functions (so a lower bound).
* **Compulsory bytes**: what any implementation must move per sweep: each triple reads its
  six entries and writes six contracted ones, 16 bytes each, for every level.

The ratios say how many times slower than the bandwidth bound the sweep runs.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np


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


def _nbytes(*arrays):
    return sum(np.asarray(a).nbytes for a in arrays if isinstance(a, np.ndarray))


def counted_sweep(n: int, levels: int = 10):
    """Seconds and array bytes of the first sweep on a dense group of ``n`` robots."""
    import fuzzloc
    import fuzzloc.intervals as I
    from fuzzloc.constraints import triples
    from fuzzloc.simulate import simulate

    moved = [0]

    def counting(fn):
        def wrapped(*args):
            out = fn(*args)
            moved[0] += _nbytes(*args) + _nbytes(*(out if isinstance(out, tuple) else (out,)))
            return out

        return wrapped

    for name in ("add", "sub", "mul", "div", "sqr", "sqrt", "sin", "cos", "asin", "acos", "atan2"):
        if hasattr(I._K, name):
            setattr(I._K, name, counting(getattr(I._K, name)))
    for name in ("intersect", "hull"):
        fn = getattr(I, name)

        def wrapped(a, b, _fn=fn):
            out = _fn(a, b)
            moved[0] += sum(_nbytes(v.lo, v.hi) for v in (I.as_interval(a), I.as_interval(b), out))
            return out

        setattr(I, name, wrapped)
    take = np.take

    def counted_take(a, idx, axis=None):
        out = take(a, idx, axis=axis)
        moved[0] += 2 * out.nbytes + np.asarray(idx).nbytes
        return out

    triples.np = _NumpyWithTake(counted_take)
    import fuzzloc.pairs as pairs_mod

    pairs_mod.np = triples.np
    sc = simulate(n, seed=n, measure=["azimuth", "distance"], truth_level=0.5)
    lv = np.linspace(0.1, 1.0, levels)
    res = fuzzloc.contract(sc, constraints=("az", "dist", "azdist"), levels=lv, max_sweeps=1)
    seconds = res.seconds  # the sweep alone (with the triples' set-up), not reading the scenario
    T_dist = n * (n - 1) * (n - 2) // 2  # both triple contractors enumerate half the ordered triples
    compulsory = 2 * T_dist * levels * (3 + 6) * 2 * 16  # dist reads 3 entries, azdist 6; read + write
    return seconds, moved[0], compulsory, res.sweeps


class _NumpyWithTake:
    """numpy, with ``take`` replaced (to count the bytes the triple engine gathers)."""

    def __init__(self, take):
        self._take = take

    def __getattr__(self, name):
        return self._take if name == "take" else getattr(np, name)


def main(argv):
    n = int(argv[0]) if argv else 50
    bw = bandwidth()
    seconds, moved, compulsory, _ = counted_sweep(n)
    print(json.dumps({
        "n": n, "bandwidth_gb_s": bw / 1e9, "sweep_s": seconds, "moved_gb": moved / 1e9, "compulsory_gb": compulsory / 1e9,
        "bound_moved_s": moved / bw, "bound_compulsory_s": compulsory / bw,
        "x_moved": seconds / (moved / bw), "x_compulsory": seconds / (compulsory / bw),
    }))


if __name__ == "__main__":
    main(sys.argv[1:])
