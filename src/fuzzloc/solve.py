"""The fixed point over measurement matrices: ``contract(scenario, constraints, levels)``."""

from __future__ import annotations

from typing import Iterable

import numpy as np

from .constraints import Azimuth, Bearing, Distance, LawOfSines, Symmetric
from .contractors import Contractor, Sequence, empty_levels, fixpoint
from .fuzzy import FuzzyArray
from .measurements import measurement_matrices
from .result import Result
from .scenario import Scenario

__all__ = ["contract", "CONSTRAINTS", "build_contractor", "DEFAULT_LEVELS"]

DEFAULT_LEVELS = (0.2, 0.4, 0.6, 0.8, 1.0)


#: constraint name -> (matrices it needs, factory taking n)
CONSTRAINTS: dict[str, tuple[tuple[str, ...], object]] = {
    "sym": (("matrix",), lambda n: Symmetric("matrix")),
    "az": (("azimuth",), lambda n: Azimuth()),
    "dist": (("distance",), lambda n: Distance()),
    "azdist": (("azimuth", "distance"), lambda n: LawOfSines("azimuth")),
    "br": (("bearing",), lambda n: Bearing()),
    "brdist": (("bearing", "distance"), lambda n: LawOfSines("bearing")),
}


def build_contractor(constraints: Iterable[str], n: int) -> Contractor:
    """The joint contractor ``C_1 & C_2 & ...`` of the named constraints for ``n`` robots."""
    parts = []
    for name in constraints:
        if name not in CONSTRAINTS:
            raise ValueError(f"unknown constraint {name!r} (known: {', '.join(CONSTRAINTS)})")
        parts.append(CONSTRAINTS[name][1](n))
    return Sequence(*parts)


def contract(
    scenario: Scenario,
    constraints: Iterable[str] = ("az", "dist", "azdist"),
    levels: Iterable[float] = DEFAULT_LEVELS,
    rtol: float = 1e-9,
    max_sweeps: int = 1000,
    progress=None,
) -> Result:
    """Contract the scenario's fuzzy matrices to the common fixed point of ``constraints``.

    Every level is contracted at once; inconsistent levels are reported ``"empty"``.
    """
    constraints = tuple(constraints)
    levels = np.asarray(sorted(float(r) for r in levels), dtype=float)
    needed = sorted({m for c in constraints for m in CONSTRAINTS.get(c, ((), None))[0]})
    ctc = build_contractor(constraints, scenario.n)
    initial = measurement_matrices(scenario, levels, needed)
    box, info = fixpoint(ctc, {k: f.cuts for k, f in initial.items()}, rtol=rtol, max_sweeps=max_sweeps, progress=progress)
    matrices = {k: FuzzyArray(levels, v).repair_nested() for k, v in box.items()}
    empty = empty_levels({k: f.cuts for k, f in matrices.items()})
    return Result(
        levels=levels,
        constraints=constraints,
        matrices=matrices,
        initial=initial,
        status=["empty" if e else "ok" for e in empty],
        sweeps=info.sweeps,
        seconds=info.seconds,
        converged=info.converged,
    )
