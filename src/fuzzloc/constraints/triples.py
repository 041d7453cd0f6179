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

from ..intervals import IntervalArray

__all__ = ["chunk_slices", "TripleSweep", "DirtyTracker", "DEFAULT_BUDGET"]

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
