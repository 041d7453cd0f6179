"""A binary search for compiled code: where a key sits among sorted keys.

numba's own ``np.searchsorted`` compiles seven functions of its own for each caller; this one is
a single small loop, shared by :mod:`.scatter` (an entry's pair among the pairs' sorted keys) and
:mod:`.triangles` (a robot among the sorted neighbours of another).
"""

from __future__ import annotations

from ..jit_internal import njit_internal

__all__ = ["find_sorted"]


@njit_internal(error_model="numpy")
def find_sorted(a, start, end, key):
    """The index of ``key`` among the sorted ``a[start:end]`` (into ``a``), ``-1`` where absent."""
    lo, hi = start, end
    while lo < hi:  # the first index whose key is >= key (searchsorted's side "left")
        mid = (lo + hi) >> 1
        if a[mid] < key:
            lo = mid + 1
        else:
            hi = mid
    return lo if lo < end and a[lo] == key else -1
