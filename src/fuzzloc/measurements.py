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

import numpy as np

from . import intervals as I
from .angles import TURN
from .entries import FuzzyEntries
from .fuzzy import FuzzyArray, check_levels
from .intervals import IntervalArray

__all__ = ["measurement_matrices", "fuzzy_matrix", "initial_cuts", "dense_cuts", "MISSING"]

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
    """
    lv = check_levels(levels, "initial_cuts")
    E = len(pairs)
    cuts, measured = {}, {}
    for name in names:
        lo, hi = _filled(name, (lv.size, E))
        mask = np.zeros(E, dtype=bool)
        e = scenario.entries(name) if scenario.has(name) else None
        if e is not None and len(e):
            pos = pairs.find(e.i, e.j)
            stored = pos >= 0  # the generic matrix's diagonal is not stored
            c = _entry_cuts(e, lv, name)
            lo[:, pos[stored]], hi[:, pos[stored]] = c.lo[:, stored], c.hi[:, stored]
            mask[pos[stored]] = True
        cuts[name] = IntervalArray.wrap(lo, hi, check=False)  # assembled from canonical cuts
        measured[name] = mask
    return cuts, measured


def dense_cuts(kind: str, P: IntervalArray, pairs, diagonal: IntervalArray | None = None) -> IntervalArray:
    """The full ``(L, n, n)`` matrix of a pair-form one: unstored entries missing, the
    diagonal 0 (or ``diagonal``, ``(L, n)``, for the generic matrix)."""
    n, L = pairs.n, P.shape[0]
    lo, hi = _filled(kind, (L, n, n))
    idx = np.arange(n)
    if diagonal is not None:
        lo[:, idx, idx], hi[:, idx, idx] = diagonal.lo, diagonal.hi
    elif kind != "matrix":
        lo[:, idx, idx] = hi[:, idx, idx] = 0.0
    lo[:, pairs.ei, pairs.ej], hi[:, pairs.ei, pairs.ej] = P.lo, P.hi
    return IntervalArray.wrap(lo, hi, check=False)  # assembled from canonical cuts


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
