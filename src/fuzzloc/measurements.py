"""Fuzzy measurement matrices (azimuth A, distance D, bearing B; eqs. 34, 36, 38) at given levels.

A missing off-diagonal entry is unknown: any angle (the full turn ``[-π, π]``) or any
distance ``[0, inf)``. Diagonal entries are 0 by convention. Distance cuts
are intersected with ``[0, inf)``, which only removes impossible values.

The solver's cuts are built in *pair form* (:func:`initial_cuts`): ``(L, E)`` over a
:class:`~fuzzloc.pairs.Pairs` set, straight from the scenario's measured entries
(:class:`~fuzzloc.entries.FuzzyEntries`), never through an ``n x n`` array.
:func:`measurement_matrices` gives the full ``(L, n, n)`` matrices, for small groups.
"""

from __future__ import annotations

import itertools

import numpy as np

from . import intervals as I
from .angles import TURN
from .entries import FuzzyEntries
from .fuzzy import FuzzyArray, check_levels
from .intervals import IntervalArray

__all__ = ["measurement_matrices", "fuzzy_matrix", "initial_cuts", "dense_cuts", "dense_stack", "MISSING"]

#: the cut of a missing entry, by matrix: any angle (the whole turn), any distance >= 0
MISSING = {
    "azimuth": TURN,
    "bearing": TURN,
    "distance": IntervalArray(0.0, np.inf),
    "matrix": IntervalArray(-np.inf, np.inf),
}
_NONNEG = IntervalArray(0.0, np.inf)


def _filled(kind, shape):
    m = MISSING[kind]
    return np.full(shape, float(m.lo)), np.full(shape, float(m.hi))


def _entry_cuts(entries: FuzzyEntries, levels, kind) -> IntervalArray:
    c = entries.cuts(levels)
    return I.intersect(c, _NONNEG) if kind == "distance" else c


def initial_cuts(scenario, levels, names, pairs):
    """The named matrices' cuts in pair form over ``pairs``, and which pairs are measured.

    Returns ``(cuts, measured)``: name -> ``IntervalArray (L, E)`` (missing entries as
    :data:`MISSING`) and name -> ``bool (E,)`` (the pairs measured in that matrix; the
    generic matrix's diagonal is not a pair). A matrix the scenario lacks is all missing.
    The cuts of all the matrices' entries are computed at once (one call per family).
    """
    lv = check_levels(levels, "initial_cuts")
    E = len(pairs)
    given = {name: scenario.entries(name) for name in names if scenario.has(name)}
    given = [(name, e) for name, e in given.items() if len(e)]
    # The cuts of every matrix's entries in one computation, their pairs in one search.
    entry_cuts = FuzzyEntries.cuts_of([e for _, e in given], lv)
    found = pairs.find(*(np.concatenate([getattr(e, a) for _, e in given]) for a in "ij")) if given else None
    ends = itertools.accumulate(len(e) for _, e in given)
    at = {name: (found[end - len(e):end], c) for (name, e), end, c in zip(given, ends, entry_cuts)}
    cuts, measured = {}, {}
    for name in names:
        lo, hi = _filled(name, (lv.size, E))
        mask = np.zeros(E, dtype=bool)
        if name in at:
            pos, c = at[name]
            if name == "distance":
                c = I.intersect(c, _NONNEG)
            if (pos < 0).any():  # the generic matrix's diagonal is not stored
                stored = pos >= 0
                pos, c = pos[stored], IntervalArray.wrap(c.lo[:, stored], c.hi[:, stored], check=False)
            lo[:, pos], hi[:, pos] = c.lo, c.hi
            mask[pos] = True
        cuts[name] = IntervalArray.wrap(lo, hi, check=False)  # assembled from canonical cuts
        measured[name] = mask
    return cuts, measured


def dense_cuts(kind: str, P: IntervalArray, pairs, diagonal: IntervalArray | None = None) -> IntervalArray:
    """The full ``(L, n, n)`` matrix of a pair-form one: unstored entries missing, the
    diagonal 0 (or ``diagonal``, ``(L, n)``, for the generic matrix)."""
    return dense_stack((kind,), [(P.lo, P.hi)], pairs, {kind: diagonal})[0]


def dense_stack(kinds, bounds, pairs, diagonals=None) -> list:
    """The full matrices of several pair-form ones: for each ``kinds[k]``, the ``(L, n, n)`` matrix
    of the bounds ``bounds[k] = (lo, hi)`` (``(L, E)``) as :func:`dense_cuts` makes it
    (``diagonals``: kind -> the generic matrix's diagonal ``(L, n)``, or None), all in one buffer."""
    K, L = len(kinds), bounds[0][0].shape[0] if bounds else 0
    n = pairs.n
    out_lo, out_hi = np.empty((K, L, n * n)), np.empty((K, L, n * n))
    if pairs.complete:  # every off-diagonal entry, in (i, j) order: a view, no gather
        off_lo, off_hi = _off_diagonal(out_lo, n), _off_diagonal(out_hi, n)
        for k, (lo, hi) in enumerate(bounds):
            off_lo[k], off_hi[k] = lo.reshape(L, n - 1, n), hi.reshape(L, n - 1, n)
    else:  # the entries no pair stores are missing
        for k, (kind, (lo, hi)) in enumerate(zip(kinds, bounds)):
            out_lo[k], out_hi[k] = MISSING[kind].lo, MISSING[kind].hi
            out_lo[k][:, pairs.flat], out_hi[k][:, pairs.flat] = lo, hi
    diag_lo, diag_hi = out_lo[:, :, :: n + 1], out_hi[:, :, :: n + 1]  # views of the entries (i, i)
    for k, kind in enumerate(kinds):
        d = (diagonals or {}).get(kind)
        if d is not None:
            diag_lo[k], diag_hi[k] = d.lo, d.hi
        elif kind == "matrix":
            diag_lo[k], diag_hi[k] = MISSING[kind].lo, MISSING[kind].hi
        else:
            diag_lo[k] = diag_hi[k] = 0.0
    shape = (L, n, n)
    return [IntervalArray.wrap(out_lo[k].reshape(shape), out_hi[k].reshape(shape), check=False)  # canonical cuts
            for k in range(K)]


def _off_diagonal(out: np.ndarray, n: int) -> np.ndarray:
    """The off-diagonal entries of ``(K, L, n * n)`` matrices as a ``(K, L, n - 1, n)`` view: after
    entry ``(0, 0)``, rows of ``n + 1`` entries whose last is the next diagonal one."""
    view = out[:, :, 1:].reshape(out.shape[:2] + (n - 1, n + 1))[..., :n]
    assert np.may_share_memory(view, out)  # a view, never a copy (one axis split in two)
    return view


def diagonal_cuts(scenario, levels, kind: str) -> IntervalArray | None:
    """The generic matrix's diagonal ``(L, n)`` (missing where not given); None for a measurement."""
    if kind != "matrix" or not scenario.has(kind):
        return None
    lv = check_levels(levels, "diagonal_cuts")
    n = scenario.n
    lo, hi = _filled(kind, (lv.size, n))
    e = scenario.entries(kind)
    on = np.flatnonzero(e.i == e.j)
    if len(on):
        c = e.select(e.i == e.j).cuts(lv)
        lo[:, e.i[on]], hi[:, e.i[on]] = c.lo, c.hi
    return IntervalArray.wrap(lo, hi, check=False)  # assembled from canonical cuts


def _dense_from_entries(e: FuzzyEntries | None, n, levels, kind) -> FuzzyArray:
    lv = check_levels(levels, "measurement_matrices")
    lo, hi = _filled(kind, (lv.size, n, n))
    if kind != "matrix":
        idx = np.arange(n)
        lo[:, idx, idx] = hi[:, idx, idx] = 0.0
    if e is not None and kind != "matrix" and (e.i == e.j).any():
        e = e.select(e.i != e.j)  # the diagonal is 0 by convention
    if e is not None and len(e):
        c = _entry_cuts(e, lv, kind)
        lo[:, e.i, e.j], hi[:, e.i, e.j] = c.lo, c.hi
    return FuzzyArray.wrap(lv, IntervalArray.wrap(lo, hi, check=False))  # assembled from canonical cuts


def fuzzy_matrix(numbers: np.ndarray, levels, kind: str) -> FuzzyArray:
    """The fuzzy array of an ``n x n`` object array of fuzzy numbers (``None`` = missing)."""
    numbers = np.asarray(numbers, dtype=object)
    return _dense_from_entries(FuzzyEntries.from_dense(numbers), numbers.shape[0], levels, kind)


def measurement_matrices(scenario, levels, names) -> dict[str, FuzzyArray]:
    """The named matrices of a scenario as full ``(L, n, n)`` fuzzy arrays; absent ones are
    all missing. O(L n²) memory: the solver uses :func:`initial_cuts` instead."""
    return {name: _dense_from_entries(scenario.entries(name) if scenario.has(name) else None, scenario.n, levels, name)
            for name in names}
