"""Dense ordered triples ``(i, j, k)`` of robots, in chunks of ``i`` to bound memory.

A triple contractor sees, for a chunk of ``i`` values, every matrix entry it needs as an
``IntervalArray`` broadcast over the tensor axes ``(L, i, j, k)``:

====== ======================= ============================================
role   entry                   view of the ``(L, n, n)`` matrix ``M``
====== ======================= ============================================
``ij`` ``M[i, j]``             ``M[:, i, :, None]``
``ik`` ``M[i, k]``             ``M[:, i, None, :]``
``jk`` ``M[j, k]``             ``M[:, None, :, :]``
``ji`` ``M[j, i]``             ``M^T[:, i, :, None]``
``ki`` ``M[k, i]``             ``M^T[:, i, None, :]``
``kj`` ``M[k, j]``             ``M^T[:, None, :, :]``
====== ======================= ============================================

It returns contracted tensors by (matrix, role); :class:`TripleSweep` intersects, for
every entry, the contractions of all the triples it appears in (a max of lower bounds and
a min of upper bounds along the free axis), ignoring the triples with repeated robots.
"""

from __future__ import annotations

import numpy as np

from ..contractors import Contractor
from ..intervals import IntervalArray

__all__ = ["chunk_slices", "TripleSweep", "DirtyTracker", "TripleContractor", "SparseTriples", "informative", "run_sparse", "DEFAULT_BUDGET"]

#: tensor elements per chunk (L * chunk * n * n); about 32 MB per float64 temporary
DEFAULT_BUDGET = 2**22


def chunk_slices(n: int, levels: int, budget: int = DEFAULT_BUDGET):
    """Slices of the ``i`` axis such that ``levels * len(slice) * n * n <= budget`` (at least 1)."""
    per_i = max(1, levels * n * n)
    size = max(1, min(n, budget // per_i))
    return [slice(s, min(n, s + size)) for s in range(0, n, size)]


_AXES = {"ij": 3, "ik": 2, "jk": 1, "ji": 3, "ki": 2, "kj": 1}  # the axis each role is free along


def _view(M: IntervalArray, MT: IntervalArray, role: str, sl: slice) -> IntervalArray:
    if role == "ij":
        return M[:, sl, :, None]
    if role == "ik":
        return M[:, sl, None, :]
    if role == "jk":
        return M[:, None, :, :]
    if role == "ji":
        return MT[:, sl, :, None]
    if role == "ki":
        return MT[:, sl, None, :]
    if role == "kj":
        return MT[:, None, :, :]
    raise ValueError(role)


def _view_mask(d, dT, role, sl):
    return _view(IntervalArray._make(d, d), IntervalArray._make(dT, dT), role, sl).lo


class DirtyTracker:
    """Remembers a contractor's last input, to tell which entries changed since."""

    def __init__(self):
        self._last = None

    def dirty(self, mats: dict):
        """name -> bool (L, n, n) of the entries changed since the last call (None: all)."""
        last, self._last = self._last, {k: (m.lo, m.hi) for k, m in mats.items()}
        if last is None or set(last) != set(mats) or any(last[k][0].shape != m.shape for k, m in mats.items()):
            return None
        out = {}
        for k, m in mats.items():
            lo0, hi0 = last[k]
            with np.errstate(invalid="ignore"):
                # A move below 1e-9 of the width (or a few ulps) is not worth a pass: skipping
                # a contraction never loses a solution, it can only leave a domain wider.
                w = np.where(np.isfinite(hi0 - lo0), hi0 - lo0, 0.0)
                mag = np.fmax(np.abs(np.where(np.isfinite(lo0), lo0, 0.0)), np.abs(np.where(np.isfinite(hi0), hi0, 0.0)))
                tol = 1e-9 * w + 4 * np.spacing(mag)
                moved = ((m.lo - lo0) > tol) | ((hi0 - m.hi) > tol)
                emptied = np.isnan(m.lo) & ~np.isnan(lo0)
                widened_inf = np.isfinite(m.lo) != np.isfinite(lo0)
            out[k] = moved | emptied | widened_inf
        return out


class TripleSweep:
    """One pass of a triple contractor over all ordered triples, chunk by chunk.

    Parameters
    ----------
    matrices : dict of name -> IntervalArray (L, n, n)
    budget : int
        Tensor elements per chunk.
    """

    def __init__(self, matrices: dict, budget: int = DEFAULT_BUDGET):
        self.matrices = matrices
        any_m = next(iter(matrices.values()))
        self.L, self.n = any_m.shape[0], any_m.shape[1]
        self.budget = budget
        self._T = {k: m.swapaxes(1, 2) for k, m in matrices.items()}
        # Running intersections of every entry with all its triples' contractions.
        self._lo = {k: m.lo.copy() for k, m in matrices.items()}
        self._hi = {k: m.hi.copy() for k, m in matrices.items()}

    def run(self, contract_chunk, dirty=None):
        """Call ``contract_chunk(get, sl)`` for each chunk; ``get(name, role)`` gives a view.

        ``contract_chunk`` works elementwise and returns ``{(name, role): IntervalArray}``
        of the triples it was given. With ``dirty`` (name -> bool (L, n, n): the entries
        changed since the last pass), only the triples with a changed entry are given, as
        flat arrays: the others would return what they returned last time, which is
        already part of every entry's domain. Returns the dict of contracted matrices.
        """
        n = self.n
        ar = np.arange(n)
        for sl in chunk_slices(n, self.L, self.budget):
            ii = ar[sl][:, None, None]
            valid = (ii != ar[None, :, None]) & (ii != ar[None, None, :]) & (ar[None, :, None] != ar[None, None, :])
            shape = (self.L,) + valid.shape
            active = None
            if dirty is not None:
                touched = np.zeros(shape, dtype=bool)
                for name, d in dirty.items():
                    dT = d.swapaxes(1, 2)
                    for role in _AXES:
                        touched |= _view_mask(d, dT, role, sl)
                active = touched & valid
                count = int(active.sum())
                if count == 0:
                    continue
                if count > 0.5 * active.size:
                    active = None  # mostly dirty: the dense pass is cheaper than gathering

            def get(name, role, _sl=sl, _active=active, _shape=shape):
                v = _view(self.matrices[name], self._T[name], role, _sl)
                if _active is None:
                    return v
                return IntervalArray._make(np.broadcast_to(v.lo, _shape)[_active], np.broadcast_to(v.hi, _shape)[_active])

            for (name, role), t in contract_chunk(get, sl).items():
                if active is not None:
                    lo = np.full(shape, -np.inf)
                    hi = np.full(shape, np.inf)
                    lo[active] = t.lo
                    hi[active] = t.hi
                    t = IntervalArray._make(lo, hi)
                self._meet(name, role, t, sl, valid)
        out = {}
        for k in self.matrices:
            lo, hi = self._lo[k], self._hi[k]
            with np.errstate(invalid="ignore"):
                bad = ~(lo <= hi)
            out[k] = IntervalArray._make(np.where(bad, np.nan, lo), np.where(bad, np.nan, hi))
        return out

    def _meet(self, name, role, t: IntervalArray, sl, valid):
        shape = (self.L, valid.shape[0], self.n, self.n)
        lo = np.where(valid, np.broadcast_to(t.lo, shape), -np.inf)
        hi = np.where(valid, np.broadcast_to(t.hi, shape), np.inf)
        axis = _AXES[role]
        lo, hi = lo.max(axis=axis), hi.min(axis=axis)  # nan (empty) propagates
        L_lo, L_hi = self._lo[name], self._hi[name]
        # Write into the matrix entries the role refers to.
        if role in ("ij", "ik"):  # (L, c, n) indexed [i, j] or [i, k]
            L_lo[:, sl, :] = np.maximum(L_lo[:, sl, :], lo)
            L_hi[:, sl, :] = np.minimum(L_hi[:, sl, :], hi)
        elif role in ("ji", "ki"):  # (L, c, n) indexed [i, j] of M[j, i]: columns sl of M
            L_lo[:, :, sl] = np.maximum(L_lo[:, :, sl], lo.swapaxes(1, 2))
            L_hi[:, :, sl] = np.minimum(L_hi[:, :, sl], hi.swapaxes(1, 2))
        elif role == "jk":  # (L, n, n) indexed [j, k]
            L_lo[...] = np.maximum(L_lo, lo)
            L_hi[...] = np.minimum(L_hi, hi)
        else:  # "kj": (L, n, n) indexed [j, k] of M[k, j]
            L_lo[...] = np.maximum(L_lo, lo.swapaxes(1, 2))
            L_hi[...] = np.minimum(L_hi, hi.swapaxes(1, 2))


def informative(mats: dict) -> np.ndarray:
    """The unordered pairs that carry information in some matrix: bool (n, n), symmetric.

    A distance with a finite upper bound, an angle narrower than a turn, at any level.
    """
    any_m = next(iter(mats.values()))
    n = any_m.shape[-1]
    m = np.zeros((n, n), dtype=bool)
    for name, M in mats.items():
        with np.errstate(invalid="ignore"):
            if name == "distance":
                m |= np.isfinite(M.hi).any(axis=0)
            else:
                m |= ((M.hi - M.lo) < 6.28).any(axis=0)
    m |= m.T
    np.fill_diagonal(m, False)
    return m


class SparseTriples:
    """The ordered triples ``(i, j, k)`` whose three pairs all carry information.

    For a sparse measurement graph (a sensing range) these are far fewer than ``n³``;
    a triple with an unmeasured pair is skipped (skipping a contraction never loses a
    solution; the unmeasured entry is then inferred through the pose relations only).
    """

    def __init__(self, adjacency: np.ndarray):
        n = adjacency.shape[0]
        ei, ej = np.nonzero(adjacency)
        # For each ordered edge (i, j), every k adjacent to both: one (E, n) boolean mask.
        common = adjacency[ei] & adjacency[ej]
        e, k = np.nonzero(common)
        self.n = n
        self.I, self.J, self.K = ei[e], ej[e], k
        self._groups = {}

    def __len__(self):
        return len(self.I)

    def index(self, role):
        a = {"i": self.I, "j": self.J, "k": self.K}
        return a[role[0]], a[role[1]]

    def group(self, role):
        """Sort order, group starts and target (a, b) entries of a role's triples."""
        if role not in self._groups:
            a, b = self.index(role)
            flat = a * self.n + b
            order = np.argsort(flat, kind="stable")
            uniq, starts = np.unique(flat[order], return_index=True)
            self._groups[role] = (order, starts, uniq // self.n, uniq % self.n)
        return self._groups[role]


def sparse_triples_worthwhile(adjacency: np.ndarray) -> SparseTriples | None:
    """The sparse triple set when it is under a quarter of the dense one (else None)."""
    n = adjacency.shape[0]
    if n < 30:
        return None
    deg = adjacency.sum(axis=1).astype(float)
    if float((deg * deg).sum()) >= 0.25 * n * (n - 1) * (n - 2):
        return None
    return SparseTriples(adjacency)


def run_sparse(triples: SparseTriples, matrices: dict, contract_chunk, dirty=None, budget: int = DEFAULT_BUDGET):
    """One pass of a triple contractor over the given triples only (flat (L, T) arrays)."""
    any_m = next(iter(matrices.values()))
    L = any_m.shape[0]
    lo_acc = {k: m.lo.copy() for k, m in matrices.items()}
    hi_acc = {k: m.hi.copy() for k, m in matrices.items()}
    sel = np.arange(len(triples))
    if dirty is not None:
        touched = np.zeros(len(triples), dtype=bool)
        for name, d in dirty.items():
            flat = d.any(axis=0)
            for role in _AXES:
                a, b = triples.index(role)
                touched |= flat[a, b]
        sel = np.flatnonzero(touched)
    if len(sel) == 0:
        return {k: IntervalArray._make(lo_acc[k], hi_acc[k]) for k in matrices}
    step = max(1, budget // max(L, 1))
    for start in range(0, len(sel), step):  # chunks of triples: bounded memory
        part = sel[start:start + step]

        def get(name, role, _part=part):
            a, b = triples.index(role)
            M = matrices[name]
            return IntervalArray._make(M.lo[:, a[_part], b[_part]], M.hi[:, a[_part], b[_part]])

        for (name, role), t in contract_chunk(get, None).items():
            a, b = triples.index(role)
            a, b = a[part], b[part]
            flat = a * triples.n + b
            order = np.argsort(flat, kind="stable")
            uniq, starts = np.unique(flat[order], return_index=True)
            lo = np.maximum.reduceat(np.broadcast_to(t.lo, (L, len(part)))[:, order], starts, axis=1)
            hi = np.minimum.reduceat(np.broadcast_to(t.hi, (L, len(part)))[:, order], starts, axis=1)
            ua, ub = uniq // triples.n, uniq % triples.n
            lo_acc[name][:, ua, ub] = np.maximum(lo_acc[name][:, ua, ub], lo)
            hi_acc[name][:, ua, ub] = np.minimum(hi_acc[name][:, ua, ub], hi)
    out = {}
    for k in matrices:
        lo, hi = lo_acc[k], hi_acc[k]
        with np.errstate(invalid="ignore"):
            bad = ~(lo <= hi)
        out[k] = IntervalArray._make(np.where(bad, np.nan, lo), np.where(bad, np.nan, hi))
    return out


class TripleContractor(Contractor):
    """A contractor over every ordered triple of robots: ``chunk`` contracts a batch of them.

    On the first call it chooses the dense triples (in chunks) or, for a sparse measurement
    graph, the triangles of that graph; later calls re-contract only the triples with an
    entry changed since. Subclasses may override :meth:`prepare`.
    """

    def __init__(self, variables, chunk, budget: int = DEFAULT_BUDGET):
        self.variables = tuple(variables)
        self.chunk = chunk
        self.budget = budget
        self._tracker = DirtyTracker()
        self._sparse = None
        self._decided = False

    def prepare(self, box) -> dict:
        """The matrices the triples read (by default the box's entries, unchanged)."""
        return {v: box[v] for v in self.variables}

    def contract(self, box):
        mats = self.prepare(box)
        if not self._decided:
            self._sparse = sparse_triples_worthwhile(informative(mats))
            self._decided = True
        dirty = self._tracker.dirty(mats)
        if self._sparse is not None and self._sparse.n == next(iter(mats.values())).shape[-1]:
            contracted = run_sparse(self._sparse, mats, self.chunk, dirty, self.budget)
        else:
            contracted = TripleSweep(mats, self.budget).run(self.chunk, dirty)
        out = dict(box)
        out.update(contracted)
        return out

    def __repr__(self):
        return f"{type(self).__name__}()"
