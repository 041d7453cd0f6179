"""Triples ``(i, j, k)`` of distinct robots, as flat index arrays over a :class:`~fuzzloc.pairs.Pairs` set.

A triple contractor contracts one relation per triple, for a batch of triples and all
levels at once. It reads each entry it needs by *role* through ``get(matrix, role)``, an
``(L, T)`` interval array (role ``"kj"`` is ``M[k, j]`` of each triple), and returns the
contracted ``(L, T)`` arrays by ``(matrix, role)``. Each entry is then intersected with
the contractions of all the triples it appears in (a max of lower bounds, a min of upper
bounds): an entry keeps the values that every one of its triples keeps.

Two savings make a sweep cheap, neither of which can lose a solution:

* **Symmetry.** A relation invariant under a permutation of its triple gives the same
  contraction for both orders: the contractor names the ``canonical`` triples it needs
  (``i < k`` for the law of sines halves the work; one order per triangle for eq. 39).
* **Change.** Only the triples with an entry changed since its triples were last
  contracted are contracted again; the others would return what they returned then,
  which every entry already lies in (up to :data:`~fuzzloc.contractors.DIRTY_RTOL`).

A triple exists when its three pairs are stored: every triple of a dense group, the
triangles of the measurement graph of a sparse one.
"""

from __future__ import annotations

import numpy as np

from ..contractors import DirtyTracker
from ..intervals import IntervalArray
from ..pairs import Pairs, _take
from .matrix import MatrixContractor

__all__ = ["ROLES", "Triples", "TripleContractor", "sweep", "DEFAULT_BUDGET"]

#: elements per batch (L * triples): 2 MB per float64 temporary, small enough to stay in cache
DEFAULT_BUDGET = 2**18

ROLES = ("ij", "ik", "jk", "ji", "ki", "kj")


class Triples:
    """The ordered triples ``(i, j, k)`` whose three pairs are in ``pairs``.

    Parameters
    ----------
    pairs : Pairs
    canonical : callable, optional
        ``canonical(i, j, k) -> bool`` (broadcasting arrays): the triples to keep, one per
        class of triples whose relation is the same.
    """

    def __init__(self, pairs: Pairs, canonical=None, block: int = 2**24):
        e, k = (_dense_triples if pairs.complete else _sparse_triples)(pairs, canonical, block)
        index = np.int32 if len(pairs) < 2**31 else np.intp
        robot = {"i": pairs.ei[e], "j": pairs.ej[e], "k": k}
        self.pairs = pairs
        self.eid = {}
        for role in ROLES:
            self.eid[role] = (e if role == "ij" else pairs.find(robot[role[0]], robot[role[1]])).astype(index)

    def __len__(self):
        return len(self.eid["ij"])

    def touched(self, dirty: dict) -> np.ndarray:
        """The triples with an entry marked in ``dirty`` (name -> bool (E,)), as sorted indices."""
        hit = np.zeros(len(self), dtype=bool)
        for d in dirty.values():
            if d.any():
                for role in ROLES:
                    hit |= d[self.eid[role]]
        return np.flatnonzero(hit)


def _dense_triples(pairs: Pairs, canonical, block: int):
    """``(pair index of ij, k)`` of every triple, by pair then ``k``: masks of the common
    neighbours of blocks of pairs (set-up only; the blocks bound the ``(E, n)`` mask)."""
    n, adj = pairs.n, pairs.adjacency
    ks = np.arange(n)
    parts = []
    step = max(1, block // max(n, 1))
    for s in range(0, len(pairs), step):
        ei, ej = pairs.ei[s:s + step], pairs.ej[s:s + step]
        common = adj[ei] & adj[ej]  # k linked to both i and j
        if canonical is not None:
            common &= canonical(ei[:, None], ej[:, None], ks[None, :])
        e, k = np.nonzero(common)
        parts.append((e + s, k))
    return _joined(parts)


def _sparse_triples(pairs: Pairs, canonical, block: int):
    """As :func:`_dense_triples` (same order), from the neighbour lists: for each pair ``(i, j)``,
    the neighbours ``k`` of ``i`` that ``j`` is linked to. Work and memory follow the pairs times
    the degree, never ``n²``."""
    E = len(pairs)
    row = np.searchsorted(pairs.ei, np.arange(pairs.n + 1))  # pairs sorted by (i, j): row i is row[i]:row[i+1]
    parts = []
    step = max(1, block // max(int(np.diff(row).max(initial=1)), 1))
    for s in range(0, E, step):
        ids = np.arange(s, min(s + step, E))
        start, count = row[pairs.ei[ids]], row[pairs.ei[ids] + 1] - row[pairs.ei[ids]]
        e = np.repeat(ids, count)
        first = np.repeat(np.cumsum(count) - count, count)
        k = pairs.ej[np.repeat(start, count) + np.arange(len(e)) - first]  # ascending within each pair
        keep = (k != pairs.ej[e]) & (pairs.find(pairs.ej[e], k) >= 0)
        if canonical is not None:
            keep &= canonical(pairs.ei[e], pairs.ej[e], k)
        parts.append((e[keep], k[keep]))
    return _joined(parts)


def _joined(parts):
    """The ``(e, k)`` blocks of an enumeration, end to end."""
    if not parts:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _meet(acc, idx, t: IntervalArray, L: int):
    """Intersect the accumulated bounds ``acc`` (L, E) with contractions ``t`` of entries ``idx``."""
    order = np.argsort(idx, kind="stable")
    sidx = idx[order]
    starts = np.flatnonzero(np.concatenate(([True], sidx[1:] != sidx[:-1])))
    uniq = sidx[starts]
    shape = (L, len(idx))
    lo = np.maximum.reduceat(_take(np.broadcast_to(t.lo, shape), order), starts, axis=1)  # nan (empty) propagates
    hi = np.minimum.reduceat(_take(np.broadcast_to(t.hi, shape), order), starts, axis=1)
    acc[0][:, uniq] = np.maximum(acc[0][:, uniq], lo)
    acc[1][:, uniq] = np.minimum(acc[1][:, uniq], hi)


def sweep(triples: Triples, mats: dict, chunk, selected=None, budget: int = DEFAULT_BUDGET) -> dict:
    """One pass of ``chunk`` over the ``selected`` triples (all by default), in batches.

    ``mats``: name -> pair-form ``(L, E)`` IntervalArray. Returns the contracted matrices.
    """
    L = next(iter(mats.values())).shape[0]
    acc = {k: (m.lo.copy(), m.hi.copy()) for k, m in mats.items()}
    sel = np.arange(len(triples)) if selected is None else selected
    step = max(1, budget // max(L, 1))
    for start in range(0, len(sel), step):  # batches bound the memory, not a loop over triples
        part = sel[start:start + step]

        def get(name, role, _part=part):
            idx = triples.eid[role][_part]
            M = mats[name]
            return IntervalArray.wrap(_take(M.lo, idx), _take(M.hi, idx), check=False)

        for (name, role), t in chunk(get).items():
            _meet(acc[name], triples.eid[role][part], t, L)
    return {k: IntervalArray.wrap(lo, hi) for k, (lo, hi) in acc.items()}


class TripleContractor(MatrixContractor):
    """A contractor of one relation over the triples of robots: ``chunk`` contracts a batch.

    Parameters
    ----------
    variables : tuple of str
        The matrices the relation reads.
    chunk : callable
        ``chunk(get) -> {(matrix, role): IntervalArray}`` (see the module docstring).
    canonical : callable, optional
        The triples to enumerate (see :class:`Triples`).
    pairs : Pairs, optional
        Pair form (see :class:`~fuzzloc.constraints.matrix.MatrixContractor`).
    """

    def __init__(self, variables, chunk, canonical=None, pairs=None, budget: int = DEFAULT_BUDGET):
        super().__init__(pairs)
        self.variables = tuple(variables)
        self.chunk = chunk
        self.canonical = canonical
        self.budget = budget
        self._tracker = DirtyTracker()
        self._triples = None

    def prepare(self, box, pairs: Pairs) -> dict:
        """The pair-form matrices the triples read (by default the box's entries, unchanged)."""
        return {v: box[v] for v in self.variables}

    def finish(self, mats: dict, pairs: Pairs) -> dict:
        """The contracted matrices, after the triples (by default as they are)."""
        return mats

    def contract_pairs(self, box, pairs):
        mats = self.prepare(box, pairs)
        if self._triples is None or self._triples.pairs is not pairs:
            self._triples = Triples(pairs, self.canonical)
            self._tracker = DirtyTracker()
        dirty = self._tracker.dirty(mats)
        selected = None if dirty is None else self._triples.touched(dirty)
        out = dict(box)
        out.update(self.finish(sweep(self._triples, mats, self.chunk, selected, self.budget), pairs))
        self._tracker.contracted({k: out[k] for k in mats})
        return out

    def restrict_levels(self, keep):
        self._tracker.restrict_levels(keep)
