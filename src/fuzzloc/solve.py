"""The fixed point over measurement matrices: ``contract(scenario, constraints, levels)``."""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from . import outliers as relax
from .angles import TWO_TURNS, angle_too_large, beyond_two_turns, too_large_text, turn_around, wrap_once
from .arguments import (check_callback, check_count, check_flag, check_positive, check_robot, check_tolerance, level_values,
                        refuse_string)
from .constraints import Azimuth, AzimuthLoop, Bearing, BearingCosines, Distance, LawOfSines, Symmetric
from .contractors import DEFAULT_RTOL, Composition, Contractor, FixpointInfo, empty_levels, empty_out_levels, fixpoint
from .errors import ScenarioError, warn_degrees
from .fuzzy import FuzzyArray
from .headings import recentred_headings
from .intervals import PI_LO, IntervalArray
from .limits import ResourceLimitError, check_resources, estimated_memory_mb
from .measurements import MISSING, dense_result, diagonal_cuts, pair_cuts
from .names import ANGLE_KEYS, MEASUREMENT_KEYS, POSE_KEYS, STATUS_EMPTY, STATUS_OK
from .pairs import SPARSE_MIN_ROBOTS, Pairs, all_pairs, sparse_pairs
from .poses import PoseContractor, initial_poses, pose_frame
from .result import Result

__all__ = ["contract", "localize", "initial_box", "ResourceLimitError", "estimated_memory_mb", "CONSTRAINTS", "build_contractor", "DEFAULT_LEVELS", "default_constraints", "best_connected",
           "outlier_variants"]

DEFAULT_LEVELS = (0.2, 0.4, 0.6, 0.8, 1.0)

#: the fixed-point engines: the compiled one (default) and the numpy reference
ENGINES = ("compiled", "reference")
#: the compiled engine wakes a relation when one of its variables moved by more than this
#: fraction of its width (or ``rtol``, if smaller): propagation is cheap, so it goes further
#: than the reference engine's sweeps at the same ``rtol`` (equal or tighter results)
COMPILED_WAKE_RTOL = 1e-6
#: the matrices the pose relations can use, in the order they are given to them
POSE_MATRICES = ("azimuth", "bearing", "distance")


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
    return _joint_contractor(constraints, pairs)


def _joint_contractor(constraints, pairs):
    return Composition(*(CONSTRAINTS[name][1](pairs) for name in constraints))


def best_connected(scenario: Scenario) -> int:
    """The robot with the most measured entries (from it or to it, every kind), the smallest on a tie:
    the default reference, as the frame's origin far from the measured robots makes every box grow."""
    counts = np.zeros(scenario.n, dtype=np.int64)
    for kind in MEASUREMENT_KEYS:
        e = scenario.entries(kind) if scenario.has(kind) else None
        if e is not None:
            counts += np.bincount(e.i, minlength=scenario.n) + np.bincount(e.j, minlength=scenario.n)
    return int(np.argmax(counts))


def default_constraints(scenario: Scenario) -> tuple:
    """The paper's constraints for the matrices the scenario has.

    Azimuths and distances: ``az, dist, azdist``; bearings and distances: ``br, dist, brdist``
    (both, with all three); one kind alone: its own (``az``, ``br`` or ``dist``); only the
    generic ``matrix``: ``sym``.
    """
    has = set(scenario.kinds)
    chosen = [name for name, needs in (("az", {"azimuth"}), ("br", {"bearing"}), ("dist", {"distance"}),
                                       ("azdist", {"azimuth", "distance"}), ("brdist", {"bearing", "distance"}))
              if needs <= has]
    if not chosen and "matrix" in has:
        chosen = ["sym"]
    if not chosen:
        raise ScenarioError(scenario.source, "measurements", "the scenario has no matrix to contract")
    return tuple(chosen)


def _checked_request(scenario, constraints, levels, poses, reference, pose_matrices, engine):
    """Every argument of :func:`contract` checked once, here: ``(constraints, levels, reference,
    pose_matrices)`` as the rest of the solver takes them (levels sorted, read-only)."""
    if not all(hasattr(scenario, a) for a in ("n", "kinds", "entries", "source")):  # a path, a dict, ...
        raise TypeError(f"expected a fuzzloc.Scenario, got {type(scenario).__name__} "
                        "(read a file with fuzzloc.load_scenario, or build one with fuzzloc.simulate)")
    refuse_string(constraints, "constraints")
    if constraints is not None and not isinstance(constraints, (list, tuple)):
        raise ValueError(f"constraints must be a sequence of names, e.g. ('az', 'dist'), got {constraints!r}")
    constraints = default_constraints(scenario) if constraints is None else tuple(constraints)
    if not constraints and not (poses and pose_matrices):  # the pose relations alone are a request
        raise ValueError(f"no constraint given (known: {', '.join(CONSTRAINTS)})")
    _check_names(constraints)
    twice = next((c for k, c in enumerate(constraints) if c in constraints[:k]), None)
    if twice is not None:  # as the command line's --constraints: a repeat is a slip, not a request
        raise ValueError(f"constraint {twice!r} is given twice")
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r} (known: {', '.join(ENGINES)})")
    # A few floats: checked in Python, faster than numpy passes (a real array read at once).
    values = sorted(level_values(levels))
    if not values:
        raise ValueError("no level given")
    if values[0] < 0 or values[-1] > 1 or any(map(math.isnan, values)):
        raise ValueError(f"levels must lie in [0, 1], got {values}")
    if len(set(values)) < len(values):  # no nan here: a repeat is a level equal to another
        raise ValueError(f"levels must be distinct, got {values}")
    lv = np.array(values, dtype=float)
    lv.setflags(write=False)
    if poses and pose_matrices is not None:
        refuse_string(pose_matrices, "pose_matrices")
        pose_matrices = tuple(pose_matrices)
        if not pose_matrices:  # else "nothing to localize" blamed the constraints
            raise ValueError(f"pose_matrices: none given (name some of {', '.join(POSE_MATRICES)}, or leave it out: "
                             "those of the constraints)")
        for m in pose_matrices:
            if m not in POSE_MATRICES:
                raise ValueError(f"pose_matrices: {m!r} is not one of {', '.join(POSE_MATRICES)}")
            if not scenario.has(m):
                raise ScenarioError(scenario.source, m, "the pose relations need this matrix, which the scenario lacks")
    if poses:
        reference = best_connected(scenario) if reference is None else reference
        check_robot(reference, scenario.n)
        reference = int(reference)  # a numpy integer would reach the result's JSON
    return constraints, lv, (reference if poses else None), (pose_matrices if poses else None)


def _check_names(constraints):
    unknown = [name for name in constraints if name not in CONSTRAINTS]
    if unknown:
        raise ValueError(f"unknown constraint {unknown[0]!r} (known: {', '.join(CONSTRAINTS)})")


def _check_measurements(scenario, constraints, levels):
    """Reject measurements the constraints cannot contract at ``levels``, naming the entry and the reason
    (entries edited in memory were checked by :meth:`Scenario.snapshot`)."""
    for name in constraints:
        for m in CONSTRAINTS[name][0]:
            if not scenario.has(m):
                raise ScenarioError(scenario.source, m, f"constraint {name!r} needs the {m!r} matrix, which the scenario lacks")
    if levels[0] <= 0:
        for m in scenario.kinds:
            e = scenario.entries(m)
            unbounded = np.flatnonzero(~e.bounded())  # in (i, j) order
            if len(unbounded):
                k = int(unbounded[0])
                raise ScenarioError(
                    scenario.source, f"{m}[{e.i[k]}][{e.j[k]}]",
                    f"{e.number(k)!r} has an unbounded support: its levels must be > 0, got r = {levels[0]:g}"
                )


def storage_pairs(scenario, matrices) -> Pairs:
    """The pairs the fixed point stores: all of them for a dense group; for a sparse one
    (at least 30 robots, under half the pairs measured), the measured pairs (both ways).

    An entry measured in neither direction is then left as it is (no triple holds it),
    which removes no solution; the triangles through it are not contracted, so the answer may be
    looser than a dense solve's (``docs/conventions.md``).
    """
    n = scenario.n
    if "matrix" in matrices:  # the generic matrix of ``sym`` is stored whole
        return all_pairs(n)
    kinds = [m for m in matrices if scenario.has(m)]
    if n < SPARSE_MIN_ROBOTS or not kinds:
        return all_pairs(n)
    measured = sparse_pairs(n, *scenario.measured_pairs(kinds))  # from the entries: no n x n array
    return all_pairs(n) if measured is None else measured


def _check_arcs(scenario, names, lo, hi, mask, pairs, levels):
    """Angle cuts must be arcs of at most π at every level (the paper's Moore-family condition).

    ``names``, ``lo``, ``hi`` ``(K, L, E)``, ``mask`` ``(K, E)``: the matrices, cuts and measured pairs
    of :func:`~fuzzloc.measurements.pair_cuts`. The first wide entry (by matrix, then in (i, j) order)
    is named; the lowest level has the widest cuts.
    """
    rows = np.array([names.index(k) for k in ANGLE_KEYS if k in names], dtype=np.int64)
    if not len(rows):
        return
    at, far = _engine().scatter.first_wide(lo, hi, mask, rows, PI_LO, TWO_TURNS)
    if at >= 0:
        k, e = divmod(at, len(pairs))
        i, j = int(pairs.ei[e]), int(pairs.ej[e])
        w = float(hi[k, 0, e]) - float(lo[k, 0, e])  # Python floats: an overflow is inf, without a warning
        raise ScenarioError(
            scenario.source, f"{names[k]}[{i}][{j}]",
            f"an angle entry wider than pi: its cut at r = {levels[0]:g} spans {w:.3g} rad "
            "(use a higher level, or narrower spreads)",
        )
    if not far:  # no top-level cut beyond two turns, so none beyond ANGLE_MAX: nothing to refuse or warn of
        return
    top_lo, top_hi = lo[rows, -1], hi[rows, -1]
    kinds = [names[k] for k in rows]
    _refuse_huge_angles(scenario, kinds, top_lo, top_hi, mask[rows], pairs)
    _warn_degrees(scenario, kinds, top_lo, top_hi, mask[rows], pairs, levels[-1])


def _refuse_huge_angles(scenario, kinds, lo, hi, mask, pairs):
    """Refuse an angle entry whose cut at the top level lies wholly beyond :data:`~fuzzloc.angles.ANGLE_MAX`:
    its sines would be [-1, 1] (the entry would count for nothing, silently)."""
    huge = mask & angle_too_large(lo, hi)
    if huge.any():
        k, e = divmod(int(np.flatnonzero(huge)[0]), huge.shape[1])
        raise ScenarioError(scenario.source, f"{kinds[k]}[{int(pairs.ei[e])}][{int(pairs.ej[e])}]",
                            too_large_text(float(lo[k, e])))


def _warn_degrees(scenario, kinds, lo, hi, mask, pairs, level):
    """Warn (:class:`~fuzzloc.errors.AngleUnitWarning`) when an angle's cut at the top level lies
    beyond two turns on both ends: angles are in radians, and an angle given in degrees (90 for a
    quarter turn) would be read, silently, as 90 radians. Unwrapped angles (a bearing ``atan2 -
    heading`` spans ``(-2π, 2π)``) stay within two turns."""
    beyond = mask & beyond_two_turns(lo, hi)
    if beyond.any():
        k, e = divmod(int(np.flatnonzero(beyond)[0]), beyond.shape[1])
        i, j = int(pairs.ei[e]), int(pairs.ej[e])
        warn_degrees(f"{scenario.source}: {kinds[k]}[{i}][{j}]", level, int(beyond.sum()), "angle entries")


@dataclass
class _Plan:
    """A checked request and the box its fixed point starts from (see :func:`_prepare`)."""

    scenario: object
    constraints: tuple
    levels: np.ndarray  # (L,), sorted, read-only
    pairs: Pairs
    box: dict  # the start: matrices (V L, E) in pair form, poses (V L, n); V variants of the levels
    initial: dict  # the measured cuts (L, E), for the result
    reference: int | None
    frame: str | None
    pose_matrices: tuple  # the matrices the pose relations use; () without poses
    engine: str = "compiled"
    threads: int | None = None
    outliers: int = 0
    variants: int = 0  # V with outliers (the levels are repeated per variant); 0 without
    initial_stack: tuple | None = None  # the measured cuts (lo, hi) stacked, (K, L, E), in the order of ``initial``


def _prepare(scenario, constraints, levels, poses=False, reference=None, pose_matrices=None, max_robots=5000,
             max_memory_mb=None, outliers=0, max_variants=relax.MAX_VARIANTS, engine="compiled", threads=None) -> _Plan:
    """Check the request once, choose the stored pairs, refuse a run too large, and build the start:
    the measured cuts in pair form, the poses' domains, and the outlier variants."""
    scenario = scenario.snapshot() if hasattr(scenario, "snapshot") else scenario  # arrays read once, checked
    constraints, levels, reference, pose_matrices = _checked_request(
        scenario, constraints, levels, poses, reference, pose_matrices, engine)
    check_count(outliers, "outliers")
    check_positive(max_robots, "max_robots")
    check_positive(max_variants, "max_variants")
    check_positive(threads, "threads", allow_none=True)
    needed = _needed(constraints, pose_matrices)
    _check_measurements(scenario, constraints, levels)
    pairs = storage_pairs(scenario, needed)
    discardable, variants = _variants(scenario, needed, outliers, max_variants)
    check_resources(scenario.n, len(levels) * max(variants, 1), len(needed) + (3 if poses else 0), max_robots,
                    max_memory_mb, len(pairs))
    # The matrices in pair form (L, E) over the stored pairs, straight from the measured entries.
    box, measured, (lo, hi, mask) = pair_cuts(scenario, levels, needed, pairs)  # the levels are checked already
    _check_arcs(scenario, needed, lo, hi, mask, pairs, levels)
    if "az" in constraints:
        _center_missing_azimuths(needed, lo, hi, mask, pairs)
    plan = _Plan(scenario, constraints, levels, pairs, box, dict(box), reference, None, (), engine, threads, outliers, variants,
                 (lo, hi))
    if poses:
        _add_poses(plan, pose_matrices)
    if outliers:
        discards = relax.variants({k: measured[k] for k in discardable}, outliers, max_variants)
        plan.box = relax.expand(plan.box, discards, {k: MISSING[k] for k in discardable})
    return plan


def _variants(scenario, needed, outliers, max_variants):
    """The measured matrices of ``needed`` whose entries ``outliers`` counts, and the number of
    variants that tolerate them (0 without outliers); refused beyond ``max_variants``."""
    discardable = [k for k in needed if k != "matrix" and scenario.has(k)]
    if not outliers:
        return discardable, 0
    if not discardable:  # else silently no variant at all
        raise ValueError("outliers: count wrong azimuths, bearings or distances; the constraints use none "
                         "(the generic matrix of sym is no measurement)")
    measured_entries = sum(int(np.count_nonzero(e.i != e.j)) for e in map(scenario.entries, discardable))
    if outliers > measured_entries:  # a typo rather than a request: the result would say nothing
        raise ValueError(f"outliers: {outliers} wrong measurements asked for, but the {', '.join(discardable)} "
                         f"{'matrices hold' if len(discardable) > 1 else 'matrix holds'} {measured_entries} measured "
                         f"entries (at most {measured_entries})")
    return discardable, relax.variant_count(measured_entries, outliers, max_variants)


def outlier_variants(scenario, constraints=None, outliers: int = 1, max_variants: int = relax.MAX_VARIANTS,
                     pose_matrices=None) -> int:
    """How many variants :func:`contract` and :func:`localize` contract to tolerate ``outliers``
    wrong measurements (every way of discarding that many measured entries of the matrices the
    constraints, and ``pose_matrices``, use), refused beyond ``max_variants`` as they refuse it.
    Each variant is a fixed point of every level: a run's work grows with it."""
    check_count(outliers, "outliers")
    constraints = default_constraints(scenario) if constraints is None else tuple(constraints)
    _check_names(constraints)
    return _variants(scenario, _needed(constraints, pose_matrices), outliers, max_variants)[1]


def _needed(constraints, pose_matrices) -> list:
    """The matrices that ``constraints`` and the pose relations of ``pose_matrices`` use, sorted."""
    return sorted({m for c in constraints for m in CONSTRAINTS[c][0]} | set(pose_matrices or ()))


def _center_missing_azimuths(names, lo, hi, mask, pairs):
    """A missing azimuth whose reverse is measured starts as the whole turn centred on the reverse's
    direction plus π (at the top level), not on 0, in the buffers ``lo``, ``hi`` of :func:`pair_cuts`.
    The turn ``[-π, π]`` holds every angle too, but it splits an arc that crosses ±π, and the
    antipodal relation (the hull in the entry's own branch) then cannot narrow it: an ``α_ji``
    measured near north left ``α_ij`` the whole turn. Every angle still: nothing is lost."""
    k = names.index("azimuth") if "azimuth" in names else -1
    if k < 0 or not len(pairs):
        return
    target = ~mask[k] & mask[k][pairs.rev]
    if not target.any():  # every azimuth measured, or neither of a pair's
        return
    rev = pairs.rev[target]
    with np.errstate(invalid="ignore", over="ignore"):
        centre = wrap_once(0.5 * lo[k, -1, rev] + 0.5 * hi[k, -1, rev] + np.pi)
    lo[k][:, target], hi[k][:, target] = turn_around(np.where(np.isfinite(centre), centre, 0.0))


def _add_poses(plan, pose_matrices):
    """The pose relations' matrices and frame, and the poses' domains, into ``plan``."""
    box = plan.box
    use = pose_matrices if pose_matrices is not None else tuple(box)
    plan.pose_matrices = tuple(m for m in POSE_MATRICES if m in box and m in use)
    if not plan.pose_matrices:
        raise ValueError(f"constraints {plan.constraints} use no azimuth, bearing or distance matrix: nothing to localize")
    plan.frame = pose_frame(plan.pose_matrices)
    box.update(initial_poses(plan.scenario.n, len(plan.levels), plan.reference, "bearing" in box, plan.frame))


def _solve(plan: _Plan, rtol, max_sweeps, progress):
    """The fixed point of the constraints (and pose relations) on the plan's box, by its engine."""
    if plan.engine == "reference":
        ctc = _joint_contractor(plan.constraints, plan.pairs)  # the names are checked already
        if plan.pose_matrices:
            ctc = Composition(ctc, PoseContractor(plan.pose_matrices, plan.pairs))
        return fixpoint(ctc, plan.box, rtol=rtol, max_sweeps=max_sweeps, progress=progress, freeze_levels=True)
    # The levels: ascending, in groups of L per outlier variant.
    return _engine().contract_box(plan.constraints, plan.pairs, plan.box, plan.pose_matrices,
                                  rtol=min(rtol, COMPILED_WAKE_RTOL), max_sweeps=max_sweeps, progress=progress,
                                  threads=plan.threads, group=len(plan.levels))


_ENGINE = None


def _engine():
    """:mod:`fuzzloc.engine` (numba), imported on first use: compiled then, or loaded from numba's
    cache; kept (an import statement costs microseconds on every call)."""
    global _ENGINE
    if _ENGINE is None:
        from . import engine
        from .engine import nesting, scatter  # noqa: F401  (the package's attributes from now on)
        from .engine.parallel_warm import before_first_call

        before_first_call(("solve",), scatter.scatter_gauss)  # a cold compile shared among the cores

        _ENGINE = engine
    return _ENGINE


def _assemble(plan: _Plan, box, info) -> Result:
    """The Result of a fixed point: nested cuts per level, the matrices in pair form for a sparse
    group and full for a dense one, every entry empty on an empty level."""
    if plan.variants:  # an empty level of a variant is empty in all its entries before the hull
        box = relax.join(empty_out_levels(box, empty_levels(box)), plan.variants)
    lv = plan.levels
    values = list(box.values())
    lo = np.concatenate([v.lo for v in values], axis=-1, dtype=np.float64)  # every component side by side
    hi = np.concatenate([v.hi for v in values], axis=-1, dtype=np.float64)
    kinds = [k for k in box if k not in POSE_KEYS]
    assert list(box)[:len(kinds)] == kinds, "the box holds the matrices first, then the poses"
    if plan.pairs.complete and kinds:  # a dense group: full (L, n, n) matrices, the diagonal as measured (0, or sym's)
        matrices, initial, empty = _dense(plan, kinds, lo, hi)
    else:
        empty = _nested(lo, hi)
        matrices, initial = None, dict(plan.initial)
    parts, start = {}, 0
    for k, v in box.items():
        parts[k] = (lo[:, start:start + v.shape[-1]], hi[:, start:start + v.shape[-1]])
        start += v.shape[-1]
    if matrices is None:
        matrices = {k: _copied(*parts[k]) for k in kinds}
    poses = {k: _copied(*parts[k]) for k in box if k in POSE_KEYS} if plan.pose_matrices else {}
    wrap = FuzzyArray.wrap
    return Result(
        levels=lv,
        constraints=plan.constraints + ((f"outliers={plan.outliers}",) if plan.outliers else ()),
        matrices={k: wrap(lv, v) for k, v in matrices.items()},
        initial={k: wrap(lv, v) for k, v in initial.items()},
        status=[STATUS_EMPTY if e else STATUS_OK for e in empty.tolist()],
        sweeps=info.sweeps,
        seconds=info.seconds,
        converged=info.converged,
        poses={k: wrap(lv, v) for k, v in poses.items()},
        reference=plan.reference,
        frame=plan.frame,
        truth=plan.scenario.truth,
        pairs=None if plan.pairs.complete else plan.pairs,
    )


def _nested(lo, hi):
    """The bounds ``(L, total)`` of every component side by side nested in place, level by level (the
    cut at a level intersected with the cuts below it, as :meth:`~fuzzloc.fuzzy.FuzzyArray.repair_nested`:
    nan spreads upward), every entry of a level with an empty one emptied; returns the empty levels."""
    return _engine().nesting.nest(lo, hi)


def _copied(lo, hi) -> IntervalArray:
    """The bounds ``(L, ...)``, contiguous copies."""
    return IntervalArray.wrap(np.ascontiguousarray(lo), np.ascontiguousarray(hi), check=False)


def _dense(plan, kinds, lo, hi):
    """The result's bounds ``lo``, ``hi`` (``(L, total)``, the matrices of ``kinds`` first) nested as
    :func:`_nested` does, and the full matrices of the contracted matrices and of the initial cuts,
    all at once (:func:`fuzzloc.engine.dense.nested_dense`): ``(matrices, initial, empty)``."""
    assert tuple(kinds) == tuple(plan.initial), "the matrices in the order of the initial cuts"
    diagonal = {k: diagonal_cuts(plan.scenario, plan.levels, k) for k in kinds}
    full, full_initial, empty = dense_result(kinds, lo, hi, plan.initial_stack, plan.pairs, diagonal)
    return dict(zip(kinds, full)), dict(zip(kinds, full_initial)), empty


def initial_box(scenario: Scenario, constraints: Iterable[str] | None = None, levels=DEFAULT_LEVELS,
                poses: bool = False, reference: int | None = None, max_robots: int = 5000, max_memory_mb: float | None = None):
    """The box the fixed point of :func:`contract` starts from, and its stored pairs.

    Returns ``(box, pairs)``: name -> ``IntervalArray``, the matrices in pair form
    ``(L, E)`` over ``pairs`` (only the measured pairs of a sparse group), the poses
    ``(L, n)`` with ``poses``. The same checks as :func:`contract` are made.
    """
    plan = _prepare(scenario, constraints, levels, poses, reference, None, max_robots, max_memory_mb)
    return plan.box, plan.pairs


def contract(
    scenario: Scenario,
    constraints: Iterable[str] | None = None,
    levels: Iterable[float] = DEFAULT_LEVELS,
    rtol: float = DEFAULT_RTOL,
    max_sweeps: int = 1000,
    progress=None,
    poses: bool = False,
    reference: int | None = None,
    pose_matrices: Iterable[str] | None = None,
    max_robots: int = 5000,
    max_memory_mb: float | None = None,
    outliers: int = 0,
    max_variants: int = relax.MAX_VARIANTS,
    engine: str = "compiled",
    threads: int | None = None,
) -> Result:
    """Contract the scenario's fuzzy matrices to the common fixed point of ``constraints``.

    Parameters
    ----------
    scenario : Scenario
    constraints : iterable of str
        Names from :data:`CONSTRAINTS` (``sym``, ``az``, ``dist``, ``azdist``, ``br``, ``brdist``, ...);
        by default those of the matrices the scenario has (:func:`default_constraints`). Empty
        with the poses and ``pose_matrices``: the pose relations alone.
    levels : iterable of float
        The r-levels, all contracted at once (in one array operation per contractor):
        distinct, in [0, 1], in any order. They are sorted: the result's ``levels``
        (ascending) index its cuts. An angle entry whose cut at the lowest level is
        wider than pi raises :class:`~fuzzloc.scenario.ScenarioError` naming it (the
        matrix contractors hold for arcs of at most pi).
    rtol : float
        A level is at its fixed point when two sweeps in a row move none of its bounds by
        more than ``rtol`` times the interval's width; it is then no longer contracted (nor
        is a level found empty), and the iteration ends when every level is.
    max_sweeps : int
    progress : callable, optional
        ``progress(sweep, box)`` as the fixed point goes: the reference engine calls it
        after each sweep, the compiled engine after every round of about four passes'
        worth of contractions per level (``sweep`` then counts the busiest level's passes);
        ``box`` holds the levels still contracted, the matrices in pair form (see
        :mod:`fuzzloc.pairs`).
    poses : bool
        Also localize the robots (see :func:`localize`), jointly with the matrices.
    reference : int, optional
        The robot at the origin of the relative frame (default: :func:`best_connected`).
    pose_matrices : iterable of str, optional
        The measurement matrices the pose relations use (default: those of the
        constraints). A matrix named here but in no constraint is contracted by the pose
        relations only.
    outliers : int
        Tolerate up to this many wrong measurements (cuts that miss the truth): the
        result is the hull over every way of discarding that many measured entries
        (:mod:`fuzzloc.outliers`), at most ``max_variants`` of them. More than the
        group's measured entries raises ``ValueError``.
    max_robots, max_memory_mb : int, float, optional
        Resource limits: a larger group, or an estimated peak memory above
        ``max_memory_mb`` (default: 80 % of the machine's memory), raises
        :class:`ResourceLimitError` before any work.

    engine : {"compiled", "reference"}
        ``"compiled"`` (default): the numba engine of :mod:`fuzzloc.engine`, propagation
        with a queue, levels in parallel. ``"reference"``: the numpy engine (sweeps of the
        vectorized contractors of :mod:`fuzzloc.constraints`), kept to test the other.
    threads : int, optional
        Levels the compiled engine contracts at once (default: the machine's cores); 1 when
        the caller already runs one group per core (a campaign's workers).

    Returns
    -------
    Result
        Inconsistent levels are reported ``"empty"`` in ``result.status``.
    """
    check_tolerance(rtol, "rtol")
    check_positive(max_sweeps, "max_sweeps")
    check_flag(poses, "poses")
    check_callback(progress, "progress", "progress(sweep, box)")
    if not poses and (reference is not None or pose_matrices is not None):  # else silently unused
        raise ValueError(f"{'reference' if reference is not None else 'pose_matrices'}: only with the poses "
                         "(fuzzloc.localize, or poses=True)")
    plan = _prepare(scenario, constraints, levels, poses, reference, pose_matrices, max_robots, max_memory_mb,
                    outliers, max_variants, engine, threads)
    box, info = _solve(plan, rtol, max_sweeps, progress)
    again = recentred_headings(box, plan.pairs, plan.reference, plan.frame) if plan.pose_matrices and not plan.variants \
        else None
    if again is not None:  # headings near π, split by their start turn's ends: once more from the result
        plan.box = again
        box, more = _solve(plan, rtol, max_sweeps, progress)
        info = _both(info, more)
    return _assemble(plan, box, info)


def _both(first, second):
    """The information of two fixed points run one after the other."""
    info = FixpointInfo(sweeps=first.sweeps + second.sweeps, converged=second.converged,
                        seconds=first.seconds + second.seconds)
    if hasattr(first, "contractions"):
        info.contractions = first.contractions + second.contractions
    return info


def localize(scenario: Scenario, constraints: Iterable[str] | None = None, levels=DEFAULT_LEVELS, reference=None, **kw) -> Result:
    """Contract the matrices and every robot's pose jointly, in the frame of ``reference``.

    With azimuths the frame's axes are the world's (east, north); with bearings only the
    x axis is the reference robot's heading. ``result.poses`` holds fuzzy arrays ``x``,
    ``y`` (and ``heading`` with bearings) of shape ``(n,)`` per level.
    """
    unknown = sorted(set(kw) - _LOCALIZE_OPTIONS)
    if unknown:  # else contract() would be named
        raise TypeError(f"localize() got an unexpected keyword argument {unknown[0]!r}")
    return contract(scenario, constraints, levels, poses=True, reference=reference, **kw)


#: what :func:`localize` passes on to :func:`contract`
_LOCALIZE_OPTIONS = frozenset(inspect.signature(contract).parameters) - {"scenario", "constraints", "levels", "poses",
                                                                         "reference"}
