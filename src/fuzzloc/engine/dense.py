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
def _write(out_lo, out_hi, lo, hi, flat, n, complete, d_lo, d_hi, m_lo, m_hi, empty):
    """One matrix at one level: ``out_lo``, ``out_hi`` ``(n * n,)`` from its pair-form bounds ``(E,)``,
    the diagonal ``d_lo``, ``d_hi`` (``(n,)``, or ``(1,)`` for all), a missing entry ``[m_lo, m_hi]``;
    nan throughout if ``empty``."""
    if empty:
        out_lo[:] = np.nan
        out_hi[:] = np.nan
        return
    if not complete:
        out_lo[:] = m_lo
        out_hi[:] = m_hi
    for e in range(lo.shape[0]):
        out_lo[flat[e]] = lo[e]
        out_hi[flat[e]] = hi[e]
    for i in range(n):
        di = i if d_lo.shape[0] > 1 else 0
        out_lo[i * (n + 1)] = d_lo[di]
        out_hi[i * (n + 1)] = d_hi[di]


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
            dl = l if d_lo.shape[1] > 1 else 0
            _write(out_lo[k, l], out_hi[k, l], lo[k, l], hi[k, l], flat, n, complete, d_lo[k, dl], d_hi[k, dl], m_lo[k],
                   m_hi[k], empty[k, l])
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
    out_lo, out_hi = np.empty((2 * K, L, n * n)), np.empty((2 * K, L, n * n))
    for k in range(2 * K):
        for l in range(L):
            dl = l if d_lo.shape[1] > 1 else 0
            if k < K:
                src_lo, src_hi, gone = lo[l, k * E:(k + 1) * E], hi[l, k * E:(k + 1) * E], empty[l]
            else:
                src_lo, src_hi, gone = ini_lo[k - K, l], ini_hi[k - K, l], False
            _write(out_lo[k, l], out_hi[k, l], src_lo, src_hi, flat, n, complete, d_lo[k, dl], d_hi[k, dl], m_lo[k], m_hi[k],
                   gone)
    return out_lo.reshape((2 * K, L, n, n)), out_hi.reshape((2 * K, L, n, n)), empty
