"""The fixed point over measurement matrices: ``contract(scenario, constraints, levels)``."""

from __future__ import annotations

from typing import Iterable

import numpy as np

from .constraints import Azimuth, Bearing, Distance, LawOfSines, Symmetric
from .contractors import Contractor, Sequence, empty_levels, fixpoint
from .fuzzy import FuzzyArray
from .measurements import measurement_matrices
from .result import Result
from .scenario import Scenario, ScenarioError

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


def _check_inputs(scenario: Scenario, constraints, levels):
    """Reject what cannot be contracted, naming the scenario entry and the reason."""
    if levels.size == 0:
        raise ValueError("no level given")
    if levels[0] < 0 or levels[-1] > 1 or np.isnan(levels).any():
        raise ValueError(f"levels must lie in [0, 1], got {levels.tolist()}")
    if len(np.unique(levels)) != len(levels):
        raise ValueError(f"levels must be distinct, got {levels.tolist()}")
    for name in constraints:
        for m in CONSTRAINTS[name][0]:
            if getattr(scenario, m) is None:
                raise ScenarioError(scenario.source, m, f"constraint {name!r} needs the {m!r} matrix, which the scenario lacks")
    if levels[0] <= 0:
        for m, numbers in scenario.matrices().items():
            for (i, j), num in np.ndenumerate(numbers):
                if num is not None and not num.bounded:
                    raise ScenarioError(
                        scenario.source, f"{m}[{i}][{j}]", f"{num!r} has an unbounded support: its levels must be > 0, got r = {levels[0]:g}"
                    )


def contract(
    scenario: Scenario,
    constraints: Iterable[str] = ("az", "dist", "azdist"),
    levels: Iterable[float] = DEFAULT_LEVELS,
    rtol: float = 1e-6,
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
    _check_inputs(scenario, constraints, levels)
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
