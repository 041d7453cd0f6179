"""The triples of robots of a problem's triple relations, enumerated in compiled code.

The same triples, in the same order, as :class:`fuzzloc.constraints.triples.Triples` (by pair
``(i, j)``, then ``k`` ascending; a triple exists when its three pairs are stored), without
its numpy passes: two walks over the neighbour lists of the pairs (one to count, one to
fill), each pair ``(j, k)`` found by bisection in the sorted row of ``j``. Work follows the
pairs times the degree. The reference engine keeps its own enumeration.
"""

from __future__ import annotations

import numpy as np

from ..jit_internal import njit_entry, njit_internal
from .search import find_sorted

__all__ = ["ROLES", "ALL", "I_LT_J", "I_LT_K", "I_LT_J_LT_K", "I_LT_J_AND_K", "triple_roles"]

#: the roles of a triple's entries, the columns of :func:`triple_roles`
ROLES = ("ij", "ik", "jk", "ji", "ki", "kj")
#: the triples kept, one per class of triples whose relation is the same (codes of :func:`triple_roles`)
ALL, I_LT_J, I_LT_K, I_LT_J_LT_K, I_LT_J_AND_K = range(5)


def triple_roles(pairs, keep: int) -> np.ndarray:
    """The pair index of every role (:data:`ROLES`, columns) of each triple ``(i, j, k)`` of
    ``pairs`` that ``keep`` (one of the codes above) keeps: int64 ``(T, 6)``."""
    ei, ej, rev = (np.ascontiguousarray(a, dtype=np.int64) for a in (pairs.ei, pairs.ej, pairs.rev))
    row = _rows(ei, int(pairs.n))
    count = _walk(ei, ej, rev, row, keep, np.zeros((0, 6), np.int64))
    out = np.empty((count, 6), np.int64)
    _walk(ei, ej, rev, row, keep, out)
    return out


@njit_entry(error_model="numpy")
def _rows(ei, n):
    """Where each robot's pairs start in the pairs sorted by ``(i, j)`` (``n + 1`` entries)."""
    row = np.empty(n + 1, np.int64)
    for i in range(n + 1):  # (np.empty and a loop: np.zeros compiles numba's own code per type)
        row[i] = 0
    for e in range(ei.shape[0]):
        row[ei[e] + 1] += 1
    for i in range(n):
        row[i + 1] += row[i]
    return row


@njit_internal(error_model="numpy")
def _kept(keep, i, j, k):
    if keep == I_LT_J:
        return i < j
    if keep == I_LT_K:
        return i < k
    if keep == I_LT_J_LT_K:
        return i < j and j < k
    if keep == I_LT_J_AND_K:
        return i < j and i < k
    return True


@njit_entry(error_model="numpy")
def _walk(ei, ej, rev, row, keep, out):
    """Count the kept triples, and with room in ``out`` write their roles' pair indices."""
    t = 0
    fill = out.shape[0] > 0
    for e in range(ei.shape[0]):
        i, j = ei[e], ej[e]
        for ik in range(row[i], row[i + 1]):
            k = ej[ik]
            if k == j or not _kept(keep, i, j, k):
                continue
            jk = find_sorted(ej, row[j], row[j + 1], k)
            if jk < 0:
                continue
            if fill:
                out[t, 0], out[t, 1], out[t, 2] = e, ik, jk
                out[t, 3], out[t, 4], out[t, 5] = rev[e], rev[ik], rev[jk]
            t += 1
    return t
