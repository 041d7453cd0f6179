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

from functools import lru_cache

import numpy as np

from . import intervals as I
from .angles import TURN
from .entries import GFN, FuzzyEntries
from .fuzzy import FuzzyArray, check_levels
from .fuzzy.numbers import gauss_factor_bounds
from .intervals import IntervalArray

__all__ = ["measurement_matrices", "fuzzy_matrix", "initial_cuts", "pair_cuts", "dense_cuts", "dense_stack",
           "dense_of_stack", "dense_result", "MISSING"]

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
    return pair_cuts(scenario, check_levels(levels, "initial_cuts"), names, pairs)[:2]


def pair_cuts(scenario, lv, names, pairs):
    """:func:`initial_cuts` at levels checked already (as :func:`~fuzzloc.fuzzy.check_levels`
    returns them): the matrices side by side in one ``(K, L, E)`` buffer (each one's cuts a
    contiguous view of it), every measured entry written in one scatter.

    Returns ``(cuts, measured, (lo, hi, mask))``: those of :func:`initial_cuts`, and the buffers
    they are views of: the bounds ``(K, L, E)`` and the measured pairs ``(K, E)`` (the matrices in
    the order of ``names``).
    """
    names = tuple(names)
    K, L, E = len(names), lv.size, len(pairs)
    fill_lo, fill_hi = _missing_bounds(names)
    lo, hi = np.empty((K, L, E)), np.empty((K, L, E))
    lo[...], hi[...] = fill_lo, fill_hi
    measured = np.zeros((K, E), dtype=bool)
    given = [(k, e) for k, e in ((k, scenario.entries(m)) for k, m in enumerate(names) if scenario.has(m)) if len(e)]
    if given:
        _scatter(given, lv, lo, hi, measured, pairs, names.index("distance") if "distance" in names else -1)
    cuts = {m: IntervalArray.wrap(lo[k], hi[k], check=False) for k, m in enumerate(names)}  # canonical cuts
    return cuts, dict(zip(names, measured)), (lo, hi, measured)


def _scatter(given, lv, lo, hi, measured, pairs, distance):
    """The cuts of the ``given`` entries ``[(k, FuzzyEntries)]`` written into matrix ``k`` of the buffers,
    in one compiled pass: Gaussian numbers cut on the way (most groups), any other family cut first
    (one computation per family for all the matrices); the distances intersected with ``[0, inf)``."""
    scatter = _engine().scatter
    parts = [e for _, e in given]
    starts = np.array([0] + [len(e) for e in parts]).cumsum()
    rows = np.array([k for k, _ in given])
    ei, ej = np.concatenate([e.i for e in parts]), np.concatenate([e.j for e in parts])
    backend = I.backend_name()
    if lv[0] > 0 and backend in ("crival", "numpy") and not any(e.others for e in parts):  # no unbounded support at 0
        if scatter.scatter_gauss(lo, hi, measured, np.concatenate([e.family for e in parts]), GFN,
                         np.concatenate([e.params for e in parts]), starts, rows, ei, ej, pairs.n, pairs.flat, distance, lv,
                         gauss_factor_bounds(lv), backend == "crival"):
            return
    c = FuzzyEntries.joint_cuts(parts, lv)
    scatter.scatter_entries(lo, hi, measured, c.lo, c.hi, starts, rows, ei, ej, pairs.n, pairs.flat, distance)


_ENGINE = None


def _engine():
    """:mod:`fuzzloc.engine` with its kernels of the cuts and of the full matrices (numba), imported on
    first use (``import fuzzloc`` stays light) and kept (an import statement costs microseconds)."""
    global _ENGINE
    if _ENGINE is None:
        from . import engine
        from .engine import dense, scatter  # noqa: F401  (the package's attributes from now on)
        from .engine.parallel_warm import before_first_call

        before_first_call(("solve",), scatter.scatter_gauss)  # a cold compile shared among the cores

        _ENGINE = engine
    return _ENGINE


@lru_cache(maxsize=16)
def _missing_bounds(names: tuple):
    """The cuts of a missing entry of each named matrix, ``(K, 1, 1)`` (to fill a ``(K, L, E)`` buffer)."""
    lo = np.array([float(MISSING[m].lo) for m in names]).reshape(-1, 1, 1)
    hi = np.array([float(MISSING[m].hi) for m in names]).reshape(-1, 1, 1)
    lo.setflags(write=False)
    hi.setflags(write=False)
    return lo, hi


def dense_cuts(kind: str, P: IntervalArray, pairs, diagonal: IntervalArray | None = None) -> IntervalArray:
    """The full ``(L, n, n)`` matrix of a pair-form one: unstored entries missing, the
    diagonal 0 (or ``diagonal``, ``(L, n)``, for the generic matrix)."""
    return dense_stack((kind,), [(P.lo, P.hi)], pairs, {kind: diagonal})[0]


def dense_stack(kinds, bounds, pairs, diagonals=None) -> list:
    """The full matrices of several pair-form ones: for each ``kinds[k]``, the ``(L, n, n)`` matrix
    of the bounds ``bounds[k] = (lo, hi)`` (``(L, E)``) as :func:`dense_cuts` makes it
    (``diagonals``: kind -> the generic matrix's diagonal ``(L, n)``, or None), all in one buffer."""
    if not bounds:
        return []
    return dense_of_stack(kinds, np.stack([b[0] for b in bounds]), np.stack([b[1] for b in bounds]), pairs, diagonals)


def dense_of_stack(kinds, lo, hi, pairs, diagonals=None, empty=None) -> list:
    """:func:`dense_stack` of bounds stacked already, ``lo``, ``hi`` ``(K, L, E)`` (any strides): every
    matrix written at once, a few numpy assignments over all of them (:mod:`fuzzloc.engine.dense`), every entry of the ``empty``
    levels (none by default; ``(L,)`` for every matrix, or ``(K, L)``) empty."""
    kinds = tuple(kinds)
    K, L = lo.shape[:2]
    n = pairs.n
    d_lo, d_hi = _diagonals(kinds, L, n, diagonals)
    m_lo, m_hi = _missing_bounds(kinds)
    emptied = np.zeros((K, L), dtype=bool)
    if empty is not None:
        emptied[...] = empty
    out_lo, out_hi = _engine().dense.dense_bounds(lo, hi, pairs.flat, n, pairs.complete, d_lo, d_hi, m_lo.reshape(-1),
                                                  m_hi.reshape(-1), emptied)
    shape = (L, n, n)
    return [IntervalArray.wrap(out_lo[k].reshape(shape), out_hi[k].reshape(shape), check=False)  # canonical cuts
            for k in range(K)]


def dense_result(kinds, lo, hi, initial, pairs, diagonals=None):
    """The result of a dense group at once (:func:`fuzzloc.engine.dense.nested_dense`):
    its bounds ``lo``, ``hi`` ``(L, V)`` (the matrices of ``kinds`` first, ``E`` pairs each) nested in
    place, and the full ``(L, n, n)`` matrices of the contracted matrices (empty on the empty levels)
    and of the initial cuts ``initial = (lo, hi)``, ``(K, L, E)``. Returns ``(matrices, initial, empty)``:
    two lists of ``K`` interval arrays and the empty levels ``(L,)``."""
    both = tuple(kinds) * 2
    d_lo, d_hi = _diagonals(both, lo.shape[0], pairs.n, diagonals)
    m_lo, m_hi = _missing_bounds(both)
    out_lo, out_hi, empty = _engine().dense.nested_dense(lo, hi, initial[0], initial[1], pairs.flat, pairs.n, pairs.complete,
                                                         d_lo, d_hi, m_lo.reshape(-1), m_hi.reshape(-1))
    full = [IntervalArray.wrap(out_lo[k], out_hi[k], check=False) for k in range(len(both))]  # canonical cuts
    return full[:len(kinds)], full[len(kinds):], empty


def _diagonals(kinds, L, n, diagonals):
    """The diagonal of each matrix, ``(K, 1, 1)`` or, with a given one (``diagonals``: kind -> ``(L, n)``
    or None), ``(K, L, n)``: as given, else 0 for a measurement and missing for the generic matrix."""
    given = {k: d for k, d in (diagonals or {}).items() if d is not None}
    plain_lo, plain_hi = _diagonal_bounds(kinds)
    if not given:
        return plain_lo, plain_hi
    d_lo, d_hi = np.empty((len(kinds), L, n)), np.empty((len(kinds), L, n))
    d_lo[...], d_hi[...] = plain_lo, plain_hi
    for k, kind in enumerate(kinds):
        if kind in given:
            d_lo[k], d_hi[k] = given[kind].lo, given[kind].hi
    return d_lo, d_hi


@lru_cache(maxsize=16)
def _diagonal_bounds(kinds: tuple):
    """The diagonal of each matrix without a given one, ``(K, 1, 1)``: 0 for a measurement, missing
    for the generic matrix."""
    lo = np.array([float(MISSING[k].lo) if k == "matrix" else 0.0 for k in kinds]).reshape(-1, 1, 1)
    hi = np.array([float(MISSING[k].hi) if k == "matrix" else 0.0 for k in kinds]).reshape(-1, 1, 1)
    lo.setflags(write=False)
    hi.setflags(write=False)
    return lo, hi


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
