"""Tolerating up to q wrong measurements: the hull over every way of discarding q of them.

If at most ``q`` measurements are wrong (their cuts miss the truth), then among the
variants of the problem that each discard ``q`` measured entries (make them missing), one
discards every wrong one and keeps only right ones: its contraction keeps the truth. The
hull over all variants therefore keeps the truth whenever at most ``q`` are wrong. This is
the q-relaxed intersection of the measurements, computed exactly at the level of whole
measurements (the relaxation counts wrong measurements, not wrong constraint instances,
so an outlier cannot corrupt a guarantee by spreading through the fixed point).

The variants are stacked on the leading (level) axis, so every contractor handles them in
the same array operations as the levels: no loop over variants in the fixed point. Their
number is ``sum_{k <= q} C(M, k)`` for ``M`` measured entries; :func:`variants` refuses
more than ``max_variants``.
"""

from __future__ import annotations

from itertools import combinations
from math import comb

import numpy as np

from .intervals import IntervalArray

__all__ = ["variants", "variant_count", "expand", "join", "OutlierBudgetError", "MAX_VARIANTS",
           "discard_sets"]

#: the most variants a tolerance of outliers makes by default (``max_variants``)
MAX_VARIANTS = 5000


class OutlierBudgetError(ValueError):
    """Too many variants for the outlier tolerance asked."""


def variants(measured: dict, q: int, max_variants: int = MAX_VARIANTS):
    """The discard sets: every subset of ``q`` measured entries, as tuples of ``(matrix, *index)``.

    Subsets of exactly ``q`` suffice: if ``w <= q`` measurements are wrong, some size-q
    subset contains those ``w`` (completed by right ones), and discarding right ones too
    only enlarges the solution set. ``measured`` maps a matrix name to its bool mask of
    measured entries: ``(n, n)`` for full matrices (entries ``(matrix, i, j)``), ``(E,)``
    for the pair form (entries ``(matrix, e)``, ``e`` a pair's index).
    """
    entries = [(k, *map(int, idx)) for k in sorted(measured) for idx in np.argwhere(measured[k])]
    variant_count(len(entries), q, max_variants)
    return list(combinations(entries, min(q, len(entries))))


def discard_sets(measured: int, q: int) -> int:
    """How many ways there are of discarding ``q`` of ``measured`` units (all of them if fewer):
    ``C(measured, min(q, measured))``, the variants of :func:`variants` (and of a track's window)."""
    return comb(measured, min(q, measured))


def variant_count(measured: int, q: int, max_variants: int = MAX_VARIANTS) -> int:
    """The number of discard sets of :func:`variants` among ``measured`` entries, known before
    any is built; an :class:`OutlierBudgetError` above ``max_variants``."""
    q = min(q, measured)
    count = discard_sets(measured, q)
    if count > max_variants:
        raise OutlierBudgetError(
            f"tolerating {q} wrong measurement(s) among {measured} takes {count:,} variants, above the limit of "
            f"{max_variants:,} (lower outliers / --outliers, or raise max_variants / --max-variants)"
        )
    return count


def expand(box: dict, discards, missing: dict) -> dict:
    """Stack one copy of ``box`` per discard set on the leading axis: shape (V * L, ...).

    In copy ``v`` the entries of ``discards[v]`` are replaced by ``missing[matrix]`` (the
    entries index the matrices after their level axis: ``(i, j)`` or a pair's index).
    """
    V = len(discards)
    out = {}
    for k, v in box.items():
        lo = np.repeat(v.lo[None], V, axis=0)
        hi = np.repeat(v.hi[None], V, axis=0)
        if k in missing:
            idx = [(vi, *rest) for vi, d in enumerate(discards) for (name, *rest) in d if name == k]
            if idx:
                vv, *rest = (np.array(a) for a in zip(*idx))
                where = (vv, slice(None), *rest)
                lo[where] = missing[k].lo
                hi[where] = missing[k].hi
        out[k] = IntervalArray.wrap(lo.reshape((-1,) + v.shape[1:]), hi.reshape((-1,) + v.shape[1:]), check=False)
    return out


def join(box: dict, V: int) -> dict:
    """Undo :func:`expand`: each level's hull over the variants (empty ones ignored).

    Each variant's cuts are first made nested across levels (a cut inside the cuts below
    it), which keeps, for every variant, what it keeps.
    """
    out = {}
    for k, v in box.items():
        shape = (V, -1) + v.shape[1:]
        lo3, hi3 = v.lo.reshape(shape), v.hi.reshape(shape)
        emptied = np.logical_or.accumulate(np.isnan(lo3), axis=1)  # empty at a level: empty above it
        lo = np.fmax.accumulate(lo3, axis=1)
        hi = np.fmin.accumulate(hi3, axis=1)
        with np.errstate(invalid="ignore"):
            bad = emptied | ~(lo <= hi)
        lo, hi = np.where(bad, np.nan, lo), np.where(bad, np.nan, hi)
        out[k] = IntervalArray.wrap(np.fmin.reduce(lo, axis=0), np.fmax.reduce(hi, axis=0), check=False)
    return out
