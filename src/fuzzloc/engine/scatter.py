"""The cuts of measured entries written into pair-form buffers, in one compiled pass.

:func:`fuzzloc.measurements.pair_cuts` holds the initial cuts of several matrices in buffers
``(K, L, E)`` over the stored pairs. :func:`scatter_entries` finds each measured entry's pair
(a binary search of its key ``i n + j`` among the pairs' sorted keys, as
:meth:`fuzzloc.pairs.Pairs.find`), writes its cuts there, marks the pair measured, and
intersects the distances with ``[0, inf)`` as :func:`fuzzloc.intervals.intersect` does (numpy's
``maximum`` and ``minimum``, to the same doubles: ``+0`` where a lower bound is a zero of either
sign or below 0). Only copies and comparisons: exact. :func:`scatter_gauss` computes the cuts of
Gaussian numbers on the way, with the arithmetic of :mod:`fuzzloc.fuzzy.gauss_kernel`.
"""

from __future__ import annotations

import numpy as np

from ..jit_internal import njit_entry, njit_internal
from ..fuzzy.gauss_kernel import entry_cut, in_range, level_splits
from .search import find_sorted

__all__ = ["scatter_entries", "scatter_gauss", "first_wide"]


@njit_entry(error_model="numpy")
def scatter_entries(lo, hi, measured, c_lo, c_hi, starts, rows, ei, ej, n, flat, distance):
    """Write the cuts ``c_lo``, ``c_hi`` ``(L, M)`` of the entries ``(ei[m], ej[m])`` into ``lo``, ``hi``
    ``(K, L, E)`` and mark them in ``measured`` ``(K, E)``, in place.

    The entries come in groups, ``starts[g]:starts[g + 1]`` of matrix ``rows[g]``; an entry no pair
    stores (``flat``: the pairs' sorted keys) is left out. Then matrix ``distance`` (if ``>= 0``) is
    intersected with ``[0, inf)``, every entry of it (a missing one, ``[0, inf)``, is unchanged).
    """
    L = lo.shape[1]
    for g in range(rows.shape[0]):
        k = rows[g]
        for m in range(starts[g], starts[g + 1]):
            e = find_sorted(flat, 0, flat.shape[0], ei[m] * n + ej[m])
            if e < 0:  # not a stored pair (the generic matrix's diagonal)
                continue
            for l in range(L):
                lo[k, l, e] = c_lo[l, m]
                hi[k, l, e] = c_hi[l, m]
            measured[k, e] = True
    _nonnegative(lo, hi, distance)


@njit_entry(error_model="numpy")
def scatter_gauss(lo, hi, measured, family, gfn, params, starts, rows, ei, ej, n, flat, distance, r, t_hi, tight):
    """:func:`scatter_entries` of Gaussian numbers ``gfn(*params[m, :3])``, their cuts at the levels ``r``
    computed on the way (:func:`fuzzloc.fuzzy.gauss_kernel.entry_cut`: the doubles of
    :meth:`~fuzzloc.fuzzy.GaussianFN.family_cut` with the backend whose factor bounds are ``t_hi``,
    ``tight`` for crival). False, with nothing written, unless every entry's ``family`` code is ``gfn``
    and the kernel's range holds."""
    for m in range(family.shape[0]):
        if family[m] != gfn:
            return False
    if not in_range(params[:, 0], params[:, 1], params[:, 2], r, t_hi):
        return False
    th, tl = level_splits(t_hi)
    L = lo.shape[1]
    for g in range(rows.shape[0]):
        k = rows[g]
        for m in range(starts[g], starts[g + 1]):
            e = find_sorted(flat, 0, flat.shape[0], ei[m] * n + ej[m])
            if e < 0:
                continue
            a, s1, s2 = params[m, 0], params[m, 1], params[m, 2]
            for l in range(L):
                lo[k, l, e], hi[k, l, e] = entry_cut(a, s1, s2, r[l], t_hi[l], th[l], tl[l], tight)
            measured[k, e] = True
    _nonnegative(lo, hi, distance)
    return True


@njit_internal(error_model="numpy")
def _nonnegative(lo, hi, k):
    """Matrix ``k`` (none if ``< 0``) of ``lo``, ``hi`` ``(K, L, E)`` intersected with ``[0, inf)``."""
    if k < 0:
        return
    for l in range(lo.shape[1]):
        for e in range(lo.shape[2]):
            a, b = lo[k, l, e], hi[k, l, e]
            if not (a > 0.0 or a != a):  # numpy's maximum(a, 0.0): a when larger or nan, else +0
                a = 0.0
            if not (b < np.inf or b != b):  # numpy's minimum(b, inf)
                b = np.inf
            if a > b:  # disjoint from [0, inf): empty
                a, b = np.nan, np.nan
            lo[k, l, e], hi[k, l, e] = a, b


@njit_entry(error_model="numpy")
def first_wide(lo, hi, measured, rows, limit, far):
    """The first measured entry of the matrices ``rows`` (in their order, then by pair) whose cut at
    the first level is wider than ``limit`` (``hi - lo`` rounded to nearest, as numpy's): its index
    ``k E + e`` in ``measured`` ``(K, E)``, or ``-1``; and whether some measured entry's cut at the
    last level lies beyond ``far`` on both ends (``min(|lo|, |hi|) > far``; NaN: no)."""
    E, top = lo.shape[2], lo.shape[1] - 1
    beyond = False
    for k in rows:
        for e in range(E):
            if measured[k, e]:
                if hi[k, 0, e] - lo[k, 0, e] > limit:
                    return k * E + e, beyond
                beyond = beyond or min(abs(lo[k, top, e]), abs(hi[k, top, e])) > far
    return -1, beyond
