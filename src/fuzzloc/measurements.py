"""Fuzzy measurement matrices (azimuth A, distance D, bearing B; eqs. 34, 36, 38) at given levels.

A missing off-diagonal entry is unknown: any angle (the full turn ``[-π, π]``) or any
distance ``[0, inf)``. Diagonal entries are 0 by convention. Distance cuts
are intersected with ``[0, inf)``, which only removes impossible values.
"""

from __future__ import annotations

import numpy as np

from . import intervals as I
from .fuzzy import FuzzyArray
from ._kernels import PI_HI
from .intervals import IntervalArray

__all__ = ["measurement_matrices", "fuzzy_matrix", "MISSING"]

# Any angle has a representative in [-π, π]: a missing angle is that whole turn (a bounded
# representative lets the periodic backward projections contract it, unlike [-inf, inf]).
_TURN = IntervalArray(-PI_HI, PI_HI)
MISSING = {
    "azimuth": _TURN,
    "bearing": _TURN,
    "distance": IntervalArray(0.0, np.inf),
    "matrix": IntervalArray(-np.inf, np.inf),
}


def fuzzy_matrix(numbers: np.ndarray, levels, kind: str) -> FuzzyArray:
    """The fuzzy array of an ``n x n`` object array of fuzzy numbers (``None`` = missing)."""
    f = FuzzyArray.from_numbers(numbers, levels, missing=MISSING[kind])
    if kind == "matrix":
        return f
    cuts = f.cuts
    n = numbers.shape[0]
    diag = np.eye(n, dtype=bool)
    lo = np.where(diag, 0.0, cuts.lo)
    hi = np.where(diag, 0.0, cuts.hi)
    cuts = IntervalArray._make(lo, hi)
    if kind == "distance":
        cuts = I.intersect(cuts, IntervalArray(0.0, np.inf))
    return FuzzyArray(f.levels, cuts)


def measurement_matrices(scenario, levels, names) -> dict[str, FuzzyArray]:
    """The named matrices of a scenario as fuzzy arrays; absent ones are all missing."""
    out = {}
    n = scenario.n
    for name in names:
        m = getattr(scenario, name)
        if m is None:
            m = np.full((n, n), None, dtype=object)
        out[name] = fuzzy_matrix(m, levels, name)
    return out
