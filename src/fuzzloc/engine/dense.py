"""Full ``(L, n, n)`` matrices of pair-form bounds, in one compiled pass.

A matrix held in pair form, ``(L, E)`` over the stored pairs (:class:`~fuzzloc.pairs.Pairs`), is
written out whole: each stored pair's bounds at its entry ``i n + j``, the entries no pair stores
missing, the diagonal as given. Only copies, no arithmetic: the same doubles as numpy's
assignments, in one call instead of a dozen small numpy passes. :func:`nested_dense` makes the
whole result of a dense group at once: the levels nested (:func:`~fuzzloc.engine.nesting.nest`),
then the contracted matrices and the initial ones.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .nesting import nest

__all__ = ["dense_bounds", "nested_dense"]


@njit(cache=True, error_model="numpy")
def _fill(out_lo, out_hi, k, lo, hi, s, flat, n, complete, d_lo, d_hi, m_lo, m_hi, empty):
    """Matrix ``k`` of ``out_lo``, ``out_hi`` ``(K', L, n * n)`` from matrix ``s`` of the pair-form bounds
    ``lo``, ``hi`` ``(S, L, E)``, at every level: nan throughout on the ``empty`` levels ``(L,)``; else the
    pairs, the rest missing ``[m_lo, m_hi]`` unless ``complete``, then the diagonal ``d_lo``, ``d_hi``
    ``(1 or L, 1 or n)``. Indexed element by element (views of rows cost more than the copies)."""
    L, E, nn = lo.shape[1], lo.shape[2], n * n
    for l in range(L):
        if empty[l]:
            for x in range(nn):
                out_lo[k, l, x] = np.nan
                out_hi[k, l, x] = np.nan
            continue
        if not complete:
            for x in range(nn):
                out_lo[k, l, x] = m_lo
                out_hi[k, l, x] = m_hi
        for e in range(E):
            out_lo[k, l, flat[e]] = lo[s, l, e]
            out_hi[k, l, flat[e]] = hi[s, l, e]
        dl = l if d_lo.shape[0] > 1 else 0
        for i in range(n):
            di = i if d_lo.shape[1] > 1 else 0
            out_lo[k, l, i * (n + 1)] = d_lo[dl, di]
            out_hi[k, l, i * (n + 1)] = d_hi[dl, di]


@njit(cache=True, error_model="numpy")
def dense_bounds(lo, hi, flat, n, complete, d_lo, d_hi, m_lo, m_hi, empty):
    """The full matrices ``(K, L, n * n)`` of the pair-form bounds ``lo``, ``hi`` ``(K, L, E)``.

    ``flat`` ``(E,)``: the entry ``i n + j`` of each pair; ``complete``: every off-diagonal entry is a
    pair (none is left missing); ``d_lo``, ``d_hi`` ``(K, 1 or L, 1 or n)``: the diagonal of each
    matrix (broadcast over the levels or the robots where of size 1); ``m_lo``, ``m_hi`` ``(K,)``: the
    bounds of a missing entry of each matrix; ``empty`` ``(K, L)``: the levels of each matrix written
    empty (nan) whole.
    """
    K, L = lo.shape[0], lo.shape[1]
    out_lo, out_hi = np.empty((K, L, n * n)), np.empty((K, L, n * n))
    for k in range(K):
        _fill(out_lo, out_hi, k, lo, hi, k, flat, n, complete, d_lo[k], d_hi[k], m_lo[k], m_hi[k], empty[k])
    return out_lo, out_hi


@njit(cache=True, error_model="numpy")
def nested_dense(lo, hi, ini_lo, ini_hi, flat, n, complete, d_lo, d_hi, m_lo, m_hi):
    """The result of a dense group: ``lo``, ``hi`` ``(L, V)`` (its contracted box side by side, the
    ``K`` matrices first, ``E`` pairs each) nested in place, and the full matrices ``(2K, L, n, n)``:
    the ``K`` contracted ones (every entry empty on an empty level), then the ``K`` initial ones of
    ``ini_lo``, ``ini_hi`` ``(K, L, E)``. ``d_lo``, ``d_hi``, ``m_lo``, ``m_hi`` as for
    :func:`dense_bounds`, for the ``2K`` matrices. Returns ``(out_lo, out_hi, empty)``.
    """
    empty = nest(lo, hi)
    K, L, E = ini_lo.shape
    res_lo, res_hi = np.empty((K, L, E)), np.empty((K, L, E))  # the contracted matrices in pair form
    for k in range(K):
        for l in range(L):
            for e in range(E):
                res_lo[k, l, e] = lo[l, k * E + e]
                res_hi[k, l, e] = hi[l, k * E + e]
    out_lo, out_hi = np.empty((2 * K, L, n * n)), np.empty((2 * K, L, n * n))
    kept = np.zeros(L, dtype=np.bool_)
    for k in range(K):
        _fill(out_lo, out_hi, k, res_lo, res_hi, k, flat, n, complete, d_lo[k], d_hi[k], m_lo[k], m_hi[k], empty)
        _fill(out_lo, out_hi, K + k, ini_lo, ini_hi, k, flat, n, complete, d_lo[K + k], d_hi[K + k], m_lo[K + k],
              m_hi[K + k], kept)
    return out_lo.reshape((2 * K, L, n, n)), out_hi.reshape((2 * K, L, n, n)), empty
