"""Full ``(L, n, n)`` matrices of pair-form bounds.

A matrix held in pair form, ``(L, E)`` over the stored pairs (:class:`~fuzzloc.pairs.Pairs`), is
written out whole: each stored pair's bounds at its entry ``i n + j``, the entries no pair stores
missing, the diagonal as given. Only copies, no arithmetic: a few numpy assignments over all the
matrices and levels at once (a compiled pass was 16 µs faster at n = 4 and twice as slow at
n = 100, for a second of every cold compile). :func:`nested_dense` makes the whole result of a
dense group at once: the levels nested (:func:`~fuzzloc.engine.nesting.nest`), then the
contracted matrices and the initial ones.
"""

from __future__ import annotations

import numpy as np

from .nesting import nest

__all__ = ["dense_bounds", "nested_dense"]


def _write(out, pairs_first, flat, n, complete, diagonal, missing):
    """Into ``out`` ``(K', L, n * n)``: every entry ``missing`` ``(K',)`` unless ``complete``, the
    pairs' bounds ``pairs_first`` ``(K'', L, E)`` into the first ``K''`` matrices at ``flat``, the
    ``diagonal`` ``(K', 1 or L, 1 or n)``."""
    if not complete:
        out[...] = missing[:, None, None]
    out[:len(pairs_first), :, flat] = pairs_first
    out[:, :, ::n + 1] = diagonal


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
    for out, bounds, d, m in ((out_lo, lo, d_lo, m_lo), (out_hi, hi, d_hi, m_hi)):
        _write(out, bounds, flat, n, complete, d, m)
        out[empty] = np.nan
    return out_lo, out_hi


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
    for out, box, ini, d, m in ((out_lo, lo, ini_lo, d_lo, m_lo), (out_hi, hi, ini_hi, d_hi, m_hi)):
        _write(out, box[:, :K * E].reshape(L, K, E).transpose(1, 0, 2), flat, n, complete, d, m)
        out[K:, :, flat] = ini
        out[:K, empty] = np.nan
    return out_lo.reshape((2 * K, L, n, n)), out_hi.reshape((2 * K, L, n, n)), empty
