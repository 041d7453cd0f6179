"""The cuts of measured entries written into pair-form buffers, in one compiled pass.

:func:`fuzzloc.measurements.pair_cuts` holds the initial cuts of several matrices in buffers
``(K, L, E)`` over the stored pairs. :func:`scatter_entries` finds each measured entry's pair
(a binary search of its key ``i n + j`` among the pairs' sorted keys, as
:meth:`fuzzloc.pairs.Pairs.find`), writes its cuts there, marks the pair measured, and
intersects the distances with ``[0, inf)`` as :func:`fuzzloc.intervals.intersect` does (numpy's
``maximum`` and ``minimum``, to the same doubles: ``+0`` where a lower bound is a zero of either
sign or below 0). Only copies and comparisons: exact.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["scatter_entries"]


@njit(cache=True, error_model="numpy")
def scatter_entries(lo, hi, measured, c_lo, c_hi, starts, rows, ei, ej, n, flat, distance):
    """Write the cuts ``c_lo``, ``c_hi`` ``(L, M)`` of the entries ``(ei[m], ej[m])`` into ``lo``, ``hi``
    ``(K, L, E)`` and mark them in ``measured`` ``(K, E)``, in place.

    The entries come in groups, ``starts[g]:starts[g + 1]`` of matrix ``rows[g]``; an entry no pair
    stores (``flat``: the pairs' sorted keys) is left out. Then matrix ``distance`` (if ``>= 0``) is
    intersected with ``[0, inf)``, every entry of it (a missing one, ``[0, inf)``, is unchanged).
    """
    K, L, E = lo.shape
    for g in range(rows.shape[0]):
        k = rows[g]
        for m in range(starts[g], starts[g + 1]):
            key = ei[m] * n + ej[m]
            e = np.searchsorted(flat, key)
            if e >= E or flat[e] != key:  # not a stored pair (the generic matrix's diagonal)
                continue
            for l in range(L):
                lo[k, l, e] = c_lo[l, m]
                hi[k, l, e] = c_hi[l, m]
            measured[k, e] = True
    if distance < 0:
        return
    for l in range(L):
        for e in range(E):
            a, b = lo[distance, l, e], hi[distance, l, e]
            if not (a > 0.0 or a != a):  # numpy's maximum(a, 0.0): a when larger or nan, else +0
                a = 0.0
            if not (b < np.inf or b != b):  # numpy's minimum(b, inf)
                b = np.inf
            if a > b:  # disjoint from [0, inf): empty
                a, b = np.nan, np.nan
            lo[distance, l, e], hi[distance, l, e] = a, b
