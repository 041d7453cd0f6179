"""The ordered pairs ``(i, j)`` a group's matrix entries are stored and contracted on.

A measurement matrix ``(..., n, n)`` has ``n (n - 1)`` off-diagonal entries; a sparse
group (a sensing range) measures only a few of them. Inside the fixed point each matrix
is held in *pair form*, ``(..., E)`` over a :class:`Pairs` set: every pair of a dense
group, or only the measured pairs (both ways) of a sparse one, so that a sweep costs
O(pairs) and O(triangles), not O(n²) and O(n³). The diagonal is never stored: no
constraint contracts it.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .intervals import IntervalArray

__all__ = ["Pairs", "PairSelection", "all_pairs", "sparse_pairs", "SPARSE_MIN_ROBOTS", "SPARSE_MAX_FRACTION"]

#: a group is *sparse* (stored on its measured pairs, written in list form) from this many robots ...
SPARSE_MIN_ROBOTS = 30
#: ... when fewer than this fraction of its ordered pairs are measured (in either direction)
SPARSE_MAX_FRACTION = 0.5


class _PairOps:
    """What the pose relations need of a set of pairs ``ei``, ``ej`` of ``n`` robots."""

    def _group(self, end: str):
        if end not in self._groups:
            idx = self.ei if end == "i" else self.ej
            order = np.argsort(idx, kind="stable")
            robots, starts = np.unique(idx[order], return_index=True)
            self._groups[end] = (order, starts, robots)
        return self._groups[end]

    def ends(self, v: IntervalArray):
        """A per-robot variable ``(L, n)`` at the ``i`` and ``j`` ends of every pair: two ``(L, E)``."""
        return (IntervalArray.wrap(_take(v.lo, self.ei), _take(v.hi, self.ei), check=False),
                IntervalArray.wrap(_take(v.lo, self.ej), _take(v.hi, self.ej), check=False))

    def reduce(self, t: IntervalArray, end: str, current: IntervalArray) -> IntervalArray:
        """Intersect ``current`` (L, n) with every pair's contraction ``t`` (L, E) of its ``end`` robot."""
        order, starts, robots = self._group(end)
        if len(order) == 0:
            return current
        lo = np.maximum.reduceat(_take(t.lo, order), starts, axis=1)  # nan (empty) propagates
        hi = np.minimum.reduceat(_take(t.hi, order), starts, axis=1)
        new_lo, new_hi = current.lo.copy(), current.hi.copy()
        new_lo[:, robots] = np.maximum(new_lo[:, robots], lo)
        new_hi[:, robots] = np.minimum(new_hi[:, robots], hi)
        return IntervalArray.wrap(new_lo, new_hi)


class Pairs(_PairOps):
    """A set of ordered pairs ``(i, j)``, ``i != j``, sorted by ``(i, j)``, closed under ``(j, i)``.

    Parameters
    ----------
    n : int
        Number of robots.
    ei, ej : array of int, optional
        The pairs; by default every off-diagonal pair. Each pair's reverse is added.
    """

    def __init__(self, n: int, ei=None, ej=None):
        self.n = n
        if ei is None:
            mask = ~np.eye(n, dtype=bool)
            self.ei, self.ej = (a.astype(np.intp) for a in np.nonzero(mask))
            self._adjacency = mask
        else:
            # From the pairs alone (no n x n array): the keys i * n + j of both directions.
            ei, ej = np.asarray(ei, dtype=np.intp).reshape(-1), np.asarray(ej, dtype=np.intp).reshape(-1)
            off = ei != ej
            ei, ej = ei[off], ej[off]
            key = np.unique(np.concatenate([ei * n + ej, ej * n + ei]))
            self.ei, self.ej = key // n, key % n
            self._adjacency = None
        self.flat = self.ei * n + self.ej  # sorted by (i, j)
        self.rev = self.find(self.ej, self.ei)
        self._groups = {}

    @property
    def adjacency(self) -> np.ndarray:
        """The boolean ``(n, n)`` matrix of the stored pairs (built on first use)."""
        if self._adjacency is None:
            mask = np.zeros((self.n, self.n), dtype=bool)
            mask[self.ei, self.ej] = True
            self._adjacency = mask
        return self._adjacency

    @classmethod
    def measured(cls, n: int, masks) -> "Pairs":
        """The pairs measured in any of the boolean ``(n, n)`` masks, in both directions."""
        m = np.zeros((n, n), dtype=bool)
        for mask in masks:
            m |= np.asarray(mask, dtype=bool)
        return cls(n, *np.nonzero(m))

    def __len__(self):
        return len(self.ei)

    @property
    def complete(self) -> bool:
        """Whether every off-diagonal pair is in the set."""
        return len(self) == self.n * (self.n - 1)

    def find(self, a, b) -> np.ndarray:
        """The index of each pair ``(a, b)`` in the set (``-1`` where absent)."""
        key = np.asarray(a, dtype=np.intp) * self.n + np.asarray(b, dtype=np.intp)
        if not len(self.flat):
            return np.full(key.shape, -1, dtype=np.intp)
        pos = np.searchsorted(self.flat, key)
        return np.where(self.flat.take(pos, mode="clip") == key, pos, -1)  # a key past the last is no hit

    def gather(self, M: IntervalArray) -> IntervalArray:
        """Full ``(..., n, n)`` to pair form ``(..., E)``."""
        flat = M.shape[:-2] + (-1,)
        return IntervalArray.wrap(_take(M.lo.reshape(flat), self.flat), _take(M.hi.reshape(flat), self.flat), check=False)

    def scatter(self, full: IntervalArray, P: IntervalArray) -> IntervalArray:
        """``full`` with its stored entries replaced by the pair-form ``P`` (a new array)."""
        lo, hi = full.lo.copy(), full.hi.copy()
        lo[..., self.ei, self.ej] = P.lo
        hi[..., self.ei, self.ej] = P.hi
        return IntervalArray.wrap(lo, hi, check=False)

    def transpose(self, P: IntervalArray) -> IntervalArray:
        """The pair form of the transposed matrix: entry ``(i, j)`` holds ``M[j, i]``."""
        return IntervalArray.wrap(_take(P.lo, self.rev), _take(P.hi, self.rev), check=False)

    def select(self, sel) -> "PairSelection":
        """The pairs of index ``sel`` (sorted), as a set the pose relations can work on."""
        return PairSelection(self, sel)

    def __repr__(self):
        return f"Pairs(n={self.n}, {len(self)} pairs)"


class PairSelection(_PairOps):
    """Some pairs ``sel`` of a :class:`Pairs` set: pair-form arrays restricted to them and back."""

    def __init__(self, pairs: Pairs, sel):
        self.n, self.sel = pairs.n, np.asarray(sel, dtype=np.intp)
        self.ei, self.ej = pairs.ei[self.sel], pairs.ej[self.sel]
        self._groups = {}

    def take(self, P: IntervalArray) -> IntervalArray:
        """The selected entries of a pair-form array ``(..., E)``: ``(..., S)``."""
        return IntervalArray.wrap(_take(P.lo, self.sel), _take(P.hi, self.sel), check=False)

    def meet(self, P: IntervalArray, S: IntervalArray) -> IntervalArray:
        """``P`` with its selected entries intersected with ``S`` (a new array)."""
        lo, hi = P.lo.copy(), P.hi.copy()
        lo[..., self.sel] = np.maximum(lo[..., self.sel], S.lo)
        hi[..., self.sel] = np.minimum(hi[..., self.sel], S.hi)
        return IntervalArray.wrap(lo, hi)


@lru_cache(maxsize=8)
def all_pairs(n: int) -> Pairs:
    """Every off-diagonal pair of ``n`` robots (cached: a dense group reuses it each call)."""
    return Pairs(n)


def sparse_pairs(n: int, i, j) -> Pairs | None:
    """The measured pairs ``(i[k], j[k])``, both ways, if they make the group sparse; else None.

    A group is sparse when it has at least :data:`SPARSE_MIN_ROBOTS` robots and fewer than
    :data:`SPARSE_MAX_FRACTION` of its ordered pairs are measured in either direction: it is
    then stored on those pairs only (the diagonal is never a pair).
    """
    if n < SPARSE_MIN_ROBOTS:
        return None
    measured = Pairs(n, i, j)
    return measured if len(measured) < SPARSE_MAX_FRACTION * n * (n - 1) else None


def _take(a, idx):
    """``a[..., idx]``, C-contiguous (fancy indexing of the last axis is not, and the
    interval kernels would copy it again)."""
    return np.take(a, idx, axis=-1)
