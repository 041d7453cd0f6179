"""The canonical, nested form of the levels of a box, in one compiled pass over its flat bounds.

A box's bounds side by side, ``lo``, ``hi`` ``(L, V)`` (levels on the leading axis, in ascending
order), are made, in place:

* canonical (:func:`settle`): an entry with crossed bounds, a nan, a lower bound ``+inf`` or an
  upper bound ``-inf`` is empty (``nan, nan``), as :class:`~fuzzloc.intervals.IntervalArray` makes it;
* nested (:func:`nest`): the cut at a level becomes its intersection with the cuts at every level
  below it, as :meth:`~fuzzloc.fuzzy.FuzzyArray.repair_nested` makes it (numpy's ``maximum`` and
  ``minimum`` accumulated up the levels, to the same doubles: a nan spreads upward, and on a tie the
  level's own bound is kept, as numpy keeps its second operand); a level with one empty entry is then
  empty in every entry (the constraints have no solution there).

Both are exact (no arithmetic, only comparisons): they replace a dozen numpy passes over small
arrays, each costing more in the interpreter than in memory.
"""

from __future__ import annotations

import numpy as np
from ..jit_internal import njit_entry, njit_internal

__all__ = ["settle", "settle_run", "nest"]


@njit_entry(error_model="numpy")
def settle(lo, hi, empty):
    """Every entry of the ``empty`` levels ``(L,)`` emptied, and every other entry made canonical."""
    L, V = lo.shape
    for l in range(L):
        if empty[l]:
            lo[l, :] = np.nan
            hi[l, :] = np.nan
            continue
        for v in range(V):
            a, b = lo[l, v], hi[l, v]
            if not (a <= b and a != np.inf and b != -np.inf):
                lo[l, v] = np.nan
                hi[l, v] = np.nan


@njit_entry(error_model="numpy")
def settle_run(lo, hi, state, empty_code, running_code):
    """:func:`settle` at the end of a propagation, whose state ``(L, 4)`` (contractions in column 2,
    status in column 3) tells the empty levels; returns ``(busiest, total, running)``: the contractions
    of the busiest level and of all, and how many levels are still running."""
    L = state.shape[0]
    busiest, total, running = 0, 0, 0
    empty = np.empty(L, dtype=np.bool_)
    for l in range(L):
        total += state[l, 2]
        busiest = max(busiest, state[l, 2])
        running += state[l, 3] == running_code
        empty[l] = state[l, 3] == empty_code
    settle(lo, hi, empty)
    return busiest, total, running


@njit_entry(error_model="numpy")
def nest(lo, hi):
    """The levels nested and every level with an empty entry emptied; returns which are empty ``(L,)``."""
    L, V = lo.shape
    empty = np.empty(L, dtype=np.bool_)  # every level set below (not np.zeros: it compiles numba's own code per type)
    for l in range(L):
        bad = False
        for v in range(V):
            a, b = lo[l, v], hi[l, v]
            if l > 0:
                p, q = lo[l - 1, v], hi[l - 1, v]  # the level below, nested already
                if p > a or p != p:  # numpy's maximum(p, a): p when larger or nan, else a
                    a = p
                if q < b or q != q:  # numpy's minimum(q, b)
                    b = q
                lo[l, v], hi[l, v] = a, b
            if not (a <= b and a != np.inf and b != -np.inf):
                bad = True
        empty[l] = bad
    for l in range(L):  # after the nesting, which reads each level as nested, not emptied
        if empty[l]:
            lo[l, :] = np.nan
            hi[l, :] = np.nan
    return empty
