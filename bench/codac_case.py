"""The fixed point of az, dist, azdist with Codac 2, one benchmark case in its own process.

Usage: ``python -m bench.codac_case N [MAX_SWEEPS] [--centered] [--save PATH]``; prints one
JSON line (see :func:`main`). ``import codac`` switches this process to upward rounding for
good, so everything that fuzzloc computes (scenario, initial cuts, exact values) is computed
before it, and this module is only ever run as a subprocess (``bench/codac_compare.py``).

The encoding is the fastest one in Codac 2.1.2, not the textbook one. Codac has no fuzzy
levels, so each level is a separate problem whose variables are the matrix entries
``a_ij``, ``d_ij`` (their initial cuts at that level). For each constraint type there is
one ``CtcInverse`` on a small ``VectorVar``, and all the instances of the type are stacked
in one ``CtcCartProd`` over local copies of the entries they use. A sweep gathers the
copies (numpy fancy indexing), contracts each product once, and intersects all the copies
of every entry (sort + ``reduceat``); one ``CtcInverse`` per instance on the whole vector
would cost O(N²) per call. The types, in fuzzloc's order (``solve.CONSTRAINTS``):

==========  ==========================================  =====================================
type        variables                                   constraint
==========  ==========================================  =====================================
az          ``(a_ij, a_ji, k_ij)``, pairs ``i < j``     ``a_ji - a_ij - 2π k_ij ∈ [π, π]``
dist pair   ``(d_ij, d_ji)``, pairs ``i < j``           ``d_ij - d_ji ∈ [0, 0]``
triangle    ``(d_ij, d_ik, d_kj)``, triples             ``d_ik + d_kj - d_ij ∈ [0, +∞]``
azdist      ``(a_ik, a_ij, d_ij, a_kj, a_ki, d_kj)``    ``sin(a_ik - a_ij) d_ij - sin(a_kj - a_ki) d_kj ∈ [0, 0]``
==========  ==========================================  =====================================

over the triples ``(i, j, k)`` of distinct robots fuzzloc contracts (``i < j`` for the
triangle inequality, ``i < k`` for the law of sines: the other orders repeat them); ``d >= 0`` is
already in the initial distance cuts. The antipodal relation holds modulo 2π:
``k_ij`` is an integer constant, carried as a degenerate component (a CtcInverse has one
right-hand side for all its instances), chosen per pair and level from the initial cut
midpoints, ``k = round((mid a_ji - mid a_ij - π) / 2π)``. This is equivalent to the
relation modulo 2π for arcs narrower than π: two arcs of widths below π meet at most one
translate ``a_ij + π + 2πm``, the one whose midpoint is within π of ``mid a_ji``, and that
``m`` stays the only candidate as the arcs contract. The law of sines needs no branch
(``sin`` is periodic). The iteration stops when no bound moved by more than
``rtol = 1e-4`` times its width in a sweep (plus 4 ulps), the rule of
``fuzzloc.contract(rtol=1e-4)``; ``CtcFixpoint`` is not used (it stops on volume, which a
single degenerate entry makes 0).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import types

import numpy as np

from .common import peak_rss_mb, total_width

RTOL = 1e-4
CAP = 1e6  # widths capped as in bench/fixpoint_case.py (an unbounded cut counts 1e6)


def setup(n, L=10):
    """Scenario, levels, initial cuts and exact values, computed by fuzzloc (round to nearest).

    Returns
    -------
    dict
        ``sc``, ``levels`` (L,), ``lo``, ``hi`` (L, 2, n, n) (azimuth then distance) and
        ``exact`` (the exact matrices of the truth).
    """
    from fuzzloc.measurements import measurement_matrices
    from fuzzloc.simulate import exact_measurements, simulate

    sc = simulate(n, seed=n, measure=["azimuth", "distance"], truth_level=0.5)
    levels = np.linspace(0.1, 1.0, L)
    init = measurement_matrices(sc, levels, ["azimuth", "distance"])  # the cuts fuzzloc.contract starts from
    lo = np.stack([init["azimuth"].cuts.lo, init["distance"].cuts.lo], axis=1)
    hi = np.stack([init["azimuth"].cuts.hi, init["distance"].cuts.hi], axis=1)
    return {"sc": sc, "levels": levels, "lo": lo, "hi": hi, "exact": exact_measurements(sc.truth)}


def instances(n):
    """Index arrays, per constraint type, into the flat entry vector of one level.

    The flat vector is ``[A (n²) | D (n²) | k (P)]``: ``A[i, j]`` at ``i n + j``, ``D[i, j]``
    at ``n² + i n + j``, and the branch constant of the ``p``-th pair ``i < j`` at
    ``2 n² + p``. Returns ``(name, index (instances, components))`` in sweep order.
    """
    A = np.arange(n * n).reshape(n, n)
    D = A + n * n
    pi, pj = np.triu_indices(n, 1)
    ii, jj, kk = (g.ravel() for g in np.meshgrid(*(np.arange(n),) * 3, indexing="ij"))
    distinct = (ii != jj) & (ii != kk) & (jj != kk)
    # The instances fuzzloc contracts: with D symmetric, (j, i, k) repeats the triangle
    # inequality of (i, j, k); (k, j, i) repeats the law of sines of (i, j, k), negated.
    t = distinct & (ii < jj)
    s = distinct & (ii < kk)
    return [
        ("az", np.stack([A[pi, pj], A[pj, pi], 2 * n * n + np.arange(len(pi))], axis=1)),
        ("dist", np.stack([D[pi, pj], D[pj, pi]], axis=1)),
        ("triangle", np.stack([D[ii[t], jj[t]], D[ii[t], kk[t]], D[kk[t], jj[t]]], axis=1)),
        ("azdist", np.stack([A[ii[s], kk[s]], A[ii[s], jj[s]], D[ii[s], jj[s]], A[kk[s], jj[s]], A[kk[s], ii[s]], D[kk[s], jj[s]]], axis=1)),
    ]


def contractors(codac, centered=False):
    """The four ``CtcInverse`` of :func:`instances`, by name.

    ``centered=False`` is plain forward-backward propagation (HC4Revise), the contractor
    fuzzloc applies; ``True`` adds Codac's centered-form contraction (slower).
    """
    C = codac

    def inverse(m, expr, y):
        x = C.VectorVar(m)
        return C.CtcInverse(C.AnalyticFunction([x], expr(x)), y, centered)

    return {
        "az": inverse(3, lambda x: x[1] - x[0] - C.Interval.two_pi() * x[2], C.Interval.pi()),
        "dist": inverse(2, lambda x: x[0] - x[1], C.Interval(0.0)),
        "triangle": inverse(3, lambda x: x[1] + x[2] - x[0], C.Interval(0.0, C.oo)),
        "azdist": inverse(6, lambda x: C.sin(x[0] - x[1]) * x[2] - C.sin(x[3] - x[4]) * x[5], C.Interval(0.0)),
    }


class Stacked:
    """All instances of one constraint type: one ``CtcCartProd`` over local copies.

    Parameters
    ----------
    codac : module
    ctc : codac contractor on ``m`` components
    index : int array (instances, m)
        Entry of the flat vector behind each component of each instance.
    scatter : int array
        Flat entries the copies are intersected back into (the variables; not the constants).
    """

    def __init__(self, codac, ctc, index, scatter):
        self.C = codac
        self.prod = codac.cart_prod_ctc([ctc] * len(index))  # Codac copies ctc per instance
        self.flat = index.ravel()
        write = np.isin(self.flat, scatter)
        # Group the copies of each entry once: sort + reduceat is much faster than ufunc.at.
        self.order = np.flatnonzero(write)[np.argsort(self.flat[write], kind="stable")]
        self.targets, self.starts = np.unique(self.flat[self.order], return_index=True)

    def contract(self, lo, hi):
        """Contract the copies once and intersect them into ``lo``, ``hi`` (in place)."""
        C = self.C
        x = C.IntervalVector(C.Vector(lo[self.flat]), C.Vector(hi[self.flat]))
        self.prod.contract(x)
        size = len(self.flat)
        # An empty box reads as nan bounds: np.maximum/minimum propagate it to the entry.
        xlo = np.fromiter(x.lb(), float, size)[self.order]
        xhi = np.fromiter(x.ub(), float, size)[self.order]
        t = self.targets
        lo[t] = np.maximum(lo[t], np.maximum.reduceat(xlo, self.starts))
        hi[t] = np.minimum(hi[t], np.minimum.reduceat(xhi, self.starts))


def changed(lo0, hi0, lo, hi, rtol=RTOL):
    """Whether a bound moved by more than ``rtol`` times its old width plus 4 ulps, or emptied.

    The rule of ``fuzzloc.contractors.widths_changed`` (unbounded widths count 0; inf - inf
    is nan, no change).
    """
    with np.errstate(invalid="ignore"):
        w = hi0 - lo0
        scale = np.where(np.isfinite(w), w, 0.0)
        mag = np.fmax(np.abs(np.where(np.isfinite(lo0), lo0, 0.0)), np.abs(np.where(np.isfinite(hi0), hi0, 0.0)))
        tol = rtol * scale + 4 * np.spacing(mag)
        moved = ((lo - lo0) > tol) | ((hi0 - hi) > tol) | (np.isnan(lo) & ~np.isnan(lo0))
    return bool(moved.any())


def _level(stacked, lo, hi, nn, max_sweeps):
    """Sweep the stacked types over one level's flat vector (in place) to the fixed point.

    Returns ``(sweeps, empty, converged)``.
    """
    for sweep in range(1, max_sweeps + 1):
        lo0, hi0 = lo[:nn].copy(), hi[:nn].copy()
        for st in stacked:
            st.contract(lo, hi)
        if np.isnan(lo[:nn]).any() or np.isnan(hi[:nn]).any():
            lo[:nn] = hi[:nn] = np.nan  # one empty entry: the level has no solution
            return sweep, True, True
        if not changed(lo0, hi0, lo[:nn], hi[:nn]):
            return sweep, False, True
    return max_sweeps, False, False


def solve(case, max_sweeps=200, centered=False):
    """Contract every level of ``case`` (from :func:`setup`) to its fixed point with Codac.

    Returns
    -------
    dict
        ``lo``, ``hi`` (L, 2, n, n) contracted; per level ``sweeps``, ``empty``,
        ``converged``; ``seconds`` (build + all levels) and ``build_seconds``.
    """
    import codac  # from here on the process rounds upward

    t0 = time.perf_counter()
    L, _, n, _ = case["lo"].shape
    nn = 2 * n * n
    ctcs = contractors(codac, centered)
    stacked = [Stacked(codac, ctcs[name], idx, np.arange(nn)) for name, idx in instances(n)]
    build = time.perf_counter() - t0
    pi, pj = np.triu_indices(n, 1)
    out = {"lo": case["lo"].copy(), "hi": case["hi"].copy(), "sweeps": [], "empty": [], "converged": []}
    for l in range(L):
        mid = 0.5 * (case["lo"][l, 0] + case["hi"][l, 0])
        k = np.round((mid[pj, pi] - mid[pi, pj] - np.pi) / (2 * np.pi))  # each pair's branch (an integer)
        lo = np.concatenate([case["lo"][l].ravel(), k])
        hi = np.concatenate([case["hi"][l].ravel(), k])
        for key, v in zip(("sweeps", "empty", "converged"), _level(stacked, lo, hi, nn, max_sweeps)):
            out[key].append(v)
        out["lo"][l], out["hi"][l] = lo[:nn].reshape(2, n, n), hi[:nn].reshape(2, n, n)
    out["seconds"], out["build_seconds"] = time.perf_counter() - t0, build
    return out


def truth_kept(case, lo, hi):
    """Per level, whether every exact value lies in its contracted cut (fuzzloc's test)."""
    from fuzzloc.simulate import truth_contained

    cut = lambda m: types.SimpleNamespace(lo=lo[:, m], hi=hi[:, m])  # noqa: E731
    return truth_contained(case["exact"], {"azimuth": cut(0), "distance": cut(1)})


def main(argv):
    """Print one JSON line: ``n, levels, seconds, build_seconds, sweeps`` (per level), ``width``, ...

    ``width`` is the total width of the contracted cuts (:func:`total_width`),
    ``truth_kept`` is over the levels <= 0.5 (the simulated cuts hold the truth up to 0.5),
    ``any_empty`` whether some level came out empty.
    """
    ap = argparse.ArgumentParser(prog="python -m bench.codac_case")
    ap.add_argument("n", type=int)
    ap.add_argument("max_sweeps", type=int, nargs="?", default=200, help="per level")
    ap.add_argument("--centered", action="store_true", help="CtcInverse with Codac's centered form")
    ap.add_argument("--save", help="write the contracted cuts lo, hi (L, 2, n, n) to this .npz")
    ap.add_argument("--repeat", type=int, default=1, help="solve this many times, each from the same cuts; the best time is kept")
    a = ap.parse_args(argv)
    case = setup(a.n)  # before import codac: fuzzloc's own rounding
    runs = [solve(case, a.max_sweeps, a.centered) for _ in range(max(a.repeat, 1))]
    res = min(runs, key=lambda r: r["seconds"])
    inside = truth_kept(case, res["lo"], res["hi"])
    if a.save:
        np.savez(a.save, lo=res["lo"], hi=res["hi"], levels=case["levels"])
    print(json.dumps({
        "n": a.n,
        "levels": len(case["levels"]),
        "centered_form": a.centered,
        "seconds": res["seconds"],
        "repeat": len(runs),
        "build_seconds": res["build_seconds"],
        "sweeps": res["sweeps"],
        "converged": all(res["converged"]),
        "width": total_width(res["lo"], res["hi"]),
        "initial_width": total_width(case["lo"], case["hi"]),
        "truth_kept": bool(inside[case["levels"] <= 0.5].all()),
        "any_empty": bool(any(res["empty"])),
        "peak_rss_mb": peak_rss_mb(),
    }))


if __name__ == "__main__":
    main(sys.argv[1:])
