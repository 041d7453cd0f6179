"""Full ``(L, n, n)`` matrices of pair-form bounds, in one compiled pass.

A matrix held in pair form, ``(L, E)`` over the stored pairs (:class:`~fuzzloc.pairs.Pairs`), is
written out whole: each stored pair's bounds at its entry ``i n + j``, the entries no pair stores
missing, the diagonal as given. Only copies, no arithmetic: the same doubles as numpy's
assignments, in one call instead of a dozen small numpy passes.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["dense_bounds"]


@njit(cache=True, error_model="numpy")
def dense_bounds(lo, hi, flat, n, complete, d_lo, d_hi, m_lo, m_hi, empty):
    """The full matrices ``(K, L, n * n)`` of the pair-form bounds ``lo``, ``hi`` ``(K, L, E)``.

    ``flat`` ``(E,)``: the entry ``i n + j`` of each pair; ``complete``: every off-diagonal entry is a
    pair (none is left missing); ``d_lo``, ``d_hi`` ``(K, 1 or L, 1 or n)``: the diagonal of each
    matrix (broadcast over the levels or the robots where of size 1); ``m_lo``, ``m_hi`` ``(K,)``: the
    bounds of a missing entry of each matrix; ``empty`` ``(K, L)``: the levels of each matrix written
    empty (nan) whole.
    """
    K, L, E = lo.shape
    out_lo, out_hi = np.empty((K, L, n * n)), np.empty((K, L, n * n))
    for k in range(K):
        for l in range(L):
            if empty[k, l]:
                out_lo[k, l, :] = np.nan
                out_hi[k, l, :] = np.nan
                continue
            if not complete:
                out_lo[k, l, :] = m_lo[k]
                out_hi[k, l, :] = m_hi[k]
            for e in range(E):
                out_lo[k, l, flat[e]] = lo[k, l, e]
                out_hi[k, l, flat[e]] = hi[k, l, e]
            dl = l if d_lo.shape[1] > 1 else 0
            for i in range(n):
                di = i if d_lo.shape[2] > 1 else 0
                out_lo[k, l, i * (n + 1)] = d_lo[k, dl, di]
                out_hi[k, l, i * (n + 1)] = d_hi[k, dl, di]
    return out_lo, out_hi
