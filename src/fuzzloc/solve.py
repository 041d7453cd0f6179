"""The fixed point over measurement matrices: ``contract(scenario, constraints, levels)``."""

from __future__ import annotations

from typing import Iterable

import numpy as np

from .constraints import Azimuth, AzimuthLoop, Bearing, BearingCosines, Distance, LawOfSines, Symmetric
from .contractors import Contractor, Sequence, empty_levels, empty_out_levels, fixpoint
from .fuzzy import FuzzyArray
from .measurements import measurement_matrices
from .constraints.matrix import all_pairs
from .pairs import Pairs
from .poses import PoseContractor, initial_poses, pose_frame
from .result import Result
from .scenario import Scenario, ScenarioError

__all__ = ["contract", "localize", "ResourceLimitError", "estimated_memory_mb", "CONSTRAINTS", "build_contractor", "DEFAULT_LEVELS"]

DEFAULT_LEVELS = (0.2, 0.4, 0.6, 0.8, 1.0)


#: constraint name -> (matrices it needs, factory taking the Pairs set, or None for full matrices)
CONSTRAINTS: dict[str, tuple[tuple[str, ...], object]] = {
    "sym": (("matrix",), lambda pairs: Symmetric("matrix", pairs)),
    "az": (("azimuth",), Azimuth),
    "dist": (("distance",), Distance),
    "azdist": (("azimuth", "distance"), lambda pairs: LawOfSines("azimuth", pairs)),
    "br": (("bearing",), Bearing),
    "brdist": (("bearing", "distance"), lambda pairs: LawOfSines("bearing", pairs)),
    # Not in the paper: stronger relations the planar geometry implies (docs/paper-notes.md).
    "azloop": (("azimuth", "distance"), AzimuthLoop),
    "brcos": (("bearing", "distance"), BearingCosines),
}


def build_contractor(constraints: Iterable[str], pairs: Pairs | None = None) -> Contractor:
    """The joint contractor ``C_1 & C_2 & ...`` of the named constraints.

    Without ``pairs`` it contracts full ``(L, n, n)`` matrices; with a
    :class:`~fuzzloc.pairs.Pairs` set, their pair form (as :func:`contract` holds them).
    """
    constraints = tuple(constraints)
    _check_names(constraints)
    return Sequence(*(CONSTRAINTS[name][1](pairs) for name in constraints))


def _check_names(constraints):
    for name in constraints:
        if name not in CONSTRAINTS:
            raise ValueError(f"unknown constraint {name!r} (known: {', '.join(CONSTRAINTS)})")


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


class ResourceLimitError(ValueError):
    """The problem exceeds a resource limit (robots, memory); the message says which and how to lift it."""


def estimated_memory_mb(n: int, L: int, variables: int) -> float:
    """A generous estimate of the peak memory of the fixed point, in MB.

    Matrices and their copies across a sweep (about 24 arrays of L n² doubles per variable
    matrix), plus the triple chunks (about 60 temporaries of the chunk budget).
    """
    from .constraints.triples import DEFAULT_BUDGET

    matrices = 24 * variables * L * n * n * 8
    chunks = 60 * min(DEFAULT_BUDGET, L * n**3) * 8
    return (matrices + chunks) / 2**20


def _physical_memory_mb() -> float | None:
    import os

    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20
    except (ValueError, OSError, AttributeError):
        return None


def _check_resources(n, L, variables, max_robots, max_memory_mb):
    if n > max_robots:
        raise ResourceLimitError(f"{n} robots exceed the limit of {max_robots} (raise max_robots / --max-robots)")
    if max_memory_mb is None:
        phys = _physical_memory_mb()
        max_memory_mb = 0.8 * phys if phys else None
    if max_memory_mb is not None:
        need = estimated_memory_mb(n, L, max(variables, 1))
        if need > max_memory_mb:
            raise ResourceLimitError(
                f"{n} robots at {L} levels need about {need:,.0f} MB, above the limit of {max_memory_mb:,.0f} MB "
                "(use fewer levels, or raise max_memory_mb / --max-memory)"
            )


def storage_pairs(scenario, matrices) -> Pairs:
    """The pairs the fixed point stores: all of them for a dense group; for a sparse one
    (at least 30 robots, under half the pairs measured), the measured pairs (both ways).

    An entry measured in neither direction is then left as it is (no triple holds it),
    which removes no solution.
    """
    n = scenario.n
    if "matrix" in matrices:  # the generic matrix of ``sym`` is stored whole
        return all_pairs(n)
    masks = []
    for m in matrices:
        numbers = getattr(scenario, m)
        if numbers is not None and m != "matrix":
            masks.append(np.array([[x is not None for x in row] for row in numbers], dtype=bool))
    if n >= 30 and masks:
        measured = Pairs.measured(n, masks)
        if len(measured) < 0.5 * n * (n - 1):
            return measured
    return all_pairs(n)


def _check_arcs(scenario, initial):
    """Angle cuts must be arcs of at most π at every level (the paper's Moore-family condition)."""
    from ._kernels import PI_LO

    for name in ("azimuth", "bearing"):
        if name not in initial or getattr(scenario, name) is None:
            continue
        numbers = getattr(scenario, name)
        measured = np.array([[x is not None for x in row] for row in numbers], dtype=bool)
        np.fill_diagonal(measured, False)
        cuts = initial[name].cuts
        wide = measured & ((cuts.hi[0] - cuts.lo[0]) > PI_LO)  # the lowest level has the widest cuts
        if wide.any():
            i, j = map(int, np.argwhere(wide)[0])
            w = float(cuts.hi[0, i, j] - cuts.lo[0, i, j])
            raise ScenarioError(
                scenario.source, f"{name}[{i}][{j}]",
                f"an angle entry wider than pi: its cut at r = {initial[name].levels[0]:g} spans {w:.3g} rad "
                "(use a higher level, or narrower spreads)",
            )


def contract(
    scenario: Scenario,
    constraints: Iterable[str] = ("az", "dist", "azdist"),
    levels: Iterable[float] = DEFAULT_LEVELS,
    rtol: float = 1e-4,
    max_sweeps: int = 1000,
    progress=None,
    poses: bool = False,
    reference: int = 0,
    pose_matrices: Iterable[str] | None = None,
    max_robots: int = 5000,
    max_memory_mb: float | None = None,
    outliers: int = 0,
    max_variants: int = 5000,
) -> Result:
    """Contract the scenario's fuzzy matrices to the common fixed point of ``constraints``.

    Parameters
    ----------
    scenario : Scenario
    constraints : iterable of str
        Names from :data:`CONSTRAINTS` (``sym``, ``az``, ``dist``, ``azdist``, ``br``, ``brdist``).
    levels : iterable of float
        The r-levels, all contracted at once (in one array operation per contractor).
    rtol : float
        A level is at its fixed point when two sweeps in a row move none of its bounds by
        more than ``rtol`` times the interval's width; it is then no longer contracted (nor
        is a level found empty), and the iteration ends when every level is.
    max_sweeps : int
    progress : callable, optional
        ``progress(sweep, box)`` after each sweep; ``box`` holds the levels still
        contracted, the matrices in pair form (see :mod:`fuzzloc.pairs`).
    poses : bool
        Also localize the robots (see :func:`localize`), jointly with the matrices.
    reference : int
        The robot at the origin of the relative frame.
    pose_matrices : iterable of str, optional
        The measurement matrices the pose relations use (default: those of the
        constraints). A matrix named here but in no constraint is contracted by the pose
        relations only.
    outliers : int
        Tolerate up to this many wrong measurements (cuts that miss the truth): the
        result is the hull over every way of discarding that many measured entries
        (:mod:`fuzzloc.outliers`), at most ``max_variants`` of them.
    max_robots, max_memory_mb : int, float, optional
        Resource limits: a larger group, or an estimated peak memory above
        ``max_memory_mb`` (default: 80 % of the machine's memory), raises
        :class:`ResourceLimitError` before any work.

    Returns
    -------
    Result
        Inconsistent levels are reported ``"empty"`` in ``result.status``.
    """
    constraints = tuple(constraints)
    levels = np.asarray(sorted(float(r) for r in levels), dtype=float)
    needed = {m for c in constraints for m in CONSTRAINTS.get(c, ((), None))[0]}
    if poses and pose_matrices is not None:
        pose_matrices = tuple(pose_matrices)
        for m in pose_matrices:
            if m not in ("azimuth", "bearing", "distance"):
                raise ValueError(f"pose_matrices: {m!r} is not one of azimuth, bearing, distance")
            if getattr(scenario, m) is None:
                raise ScenarioError(scenario.source, m, "the pose relations need this matrix, which the scenario lacks")
        needed |= set(pose_matrices)
    needed = sorted(needed)
    _check_names(constraints)
    _check_inputs(scenario, constraints, levels)
    _check_resources(scenario.n, len(levels), len(needed) + (3 if poses else 0), max_robots, max_memory_mb)
    initial = measurement_matrices(scenario, levels, needed)
    _check_arcs(scenario, initial)
    box = {k: f.cuts for k, f in initial.items()}
    pairs = storage_pairs(scenario, needed)
    ctc = build_contractor(constraints, pairs)
    frame = None
    if poses:
        if not 0 <= reference < scenario.n:
            raise ValueError(f"reference robot {reference} is not in 0..{scenario.n - 1}")
        use = pose_matrices if pose_matrices is not None else tuple(box)
        measured = [m for m in ("azimuth", "bearing", "distance") if m in box and m in use]
        if not measured:
            raise ValueError(f"constraints {constraints} use no azimuth, bearing or distance matrix: nothing to localize")
        frame = pose_frame(measured)
        box.update(initial_poses(scenario.n, len(levels), reference, "bearing" in box, frame))
        ctc = Sequence(ctc, PoseContractor(measured, pairs))
    if outliers:
        from . import outliers as relax
        from .measurements import MISSING

        measured = {}
        for k in initial:
            numbers = getattr(scenario, k)
            if numbers is not None and k != "matrix":
                mask = np.array([[x is not None for x in row] for row in numbers], dtype=bool)
                np.fill_diagonal(mask, False)
                measured[k] = mask
        discards = relax.variants(measured, outliers, max_variants)
        _check_resources(scenario.n, len(levels) * len(discards), len(needed) + (3 if poses else 0), max_robots, max_memory_mb)
        box = relax.expand(box, discards, {k: MISSING[k] for k in measured})
    full = {k: box[k] for k in initial}
    box.update({k: pairs.gather(v) for k, v in full.items()})  # the matrices in pair form
    box, info = fixpoint(ctc, box, rtol=rtol, max_sweeps=max_sweeps, progress=progress, freeze_levels=True)
    box.update({k: pairs.scatter(full[k], box[k]) for k in full})
    box = empty_out_levels(box, empty_levels(box))  # the entries not stored (diagonal, unmeasured) too
    if outliers:
        box = relax.join(box, len(discards))
    fuzzy = {k: FuzzyArray(levels, v).repair_nested() for k, v in box.items()}
    empty = empty_levels({k: f.cuts for k, f in fuzzy.items()})
    pose_names = ("x", "y", "heading")
    return Result(
        levels=levels,
        constraints=constraints + ((f"outliers={outliers}",) if outliers else ()),
        matrices={k: f for k, f in fuzzy.items() if k not in pose_names},
        initial=initial,
        status=["empty" if e else "ok" for e in empty],
        sweeps=info.sweeps,
        seconds=info.seconds,
        converged=info.converged,
        poses={k: f for k, f in fuzzy.items() if k in pose_names},
        reference=reference if poses else None,
        frame=frame,
        truth=scenario.truth,
    )


def localize(scenario: Scenario, constraints: Iterable[str] = ("az", "dist", "azdist"), levels=DEFAULT_LEVELS, reference=0, **kw) -> Result:
    """Contract the matrices and every robot's pose jointly, in the frame of ``reference``.

    With azimuths the frame's axes are the world's (east, north); with bearings only the
    x axis is the reference robot's heading. ``result.poses`` holds fuzzy arrays ``x``,
    ``y`` (and ``heading`` with bearings) of shape ``(n,)`` per level.
    """
    return contract(scenario, constraints, levels, poses=True, reference=reference, **kw)
