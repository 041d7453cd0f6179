"""Finer guaranteed outer approximations of each robot's region: pavings by bisection.

The position box of a robot at a level encloses its region; a paving refines it: the box
is bisected, and every sub-box for which the pair relations with the other robots have no
solution is dropped. What remains is a union of boxes that still contains every position
consistent with the measurements: an *outer* approximation, at every level.

Batched
-------
A bisection round tests every candidate box of every robot at every level at once
(:func:`pavings`). Each candidate carries its own copy of the group's pose box (positions
and headings), started from the result's contracted once more by the pose relations
(:class:`~fuzzloc.poses.PoseContractor`), its robot's position met with the candidate box.
The test contracts that copy with the pair relations, the measurement cuts held fixed:
first over the pairs of the candidate's robot (the only relations whose inputs changed),
then over the pairs with an end that this moved (the triangles through the robot). A copy
that becomes empty proves the candidate holds no solution. The relations of all candidates
are flat arrays of *items* (candidate, pair) contracted by whole-array interval operations,
in chunks of bounded size; the contributions of the items are met per (candidate, robot).
A kept box hands its contracted copy to its two halves: they start from what it proved.
A copy holds only the robots its test can reach (within ``passes`` pairs of its robot), and a
batch gathers the regions of nearby robots (:mod:`fuzzloc.region_batches`): in a sparse group
a box's work does not grow with the group.

The pair relations and the tests' interval arithmetic are in :mod:`fuzzloc.region_relations`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import intervals as I
from .arguments import check_count, check_indices
from .contractors import bounds_moved
from .intervals import IntervalArray
from .region_batches import spatial_order
from .region_relations import Relations

__all__ = ["Paving", "pavings", "paving", "feasible", "point_membership", "MOVED_RTOL"]


#: after the first pass, a pair is contracted again when one of its robots moved by more
#: than this fraction of its width in the pass before
MOVED_RTOL = 0.05
#: (candidate, robot) entries of one batch of regions: bounds the memory of a round
_BATCH_ENTRIES = 1 << 22


def _empty_rows(state):
    bad = np.zeros(len(state["x"][0]), dtype=bool)
    for lo, hi in state.values():
        bad |= np.isnan(lo).any(axis=1) | np.isnan(hi).any(axis=1)
    return bad


def _test(rel, state, cl, cr, passes):
    """Contract the candidates' copies ``passes`` times: over the pairs of their robot, then
    over the pairs with an end that moved in the pass before (by more than :data:`MOVED_RTOL`
    of its width). Returns (kept, contracted state); an empty copy is not contracted again."""
    keep = np.ones(len(cl), dtype=bool)
    moved = None
    for p in range(passes):
        live = np.flatnonzero(keep)
        if len(live) == 0 or (moved is not None and not moved[live].any()):
            break
        sub = {k: [v[0][live], v[1][live]] for k, v in state.items()}
        new = rel.contract(sub, cl[live], cr[live], None if moved is None else moved[live])
        moved = np.zeros(state["x"][0].shape, dtype=bool)
        for k, (lo, hi) in new.items():
            moved[live] |= bounds_moved(sub[k][0], sub[k][1], lo, hi, MOVED_RTOL)
            state[k][0][live], state[k][1][live] = lo, hi
        keep[live] = ~_empty_rows(new)
    return keep, state


def _split(xlo, xhi, ylo, yhi):
    """Bisect boxes along their wider side into two closed halves (sharing the cut line); a
    box of zero width there (a point, a segment) stays whole. Returns the new bounds and,
    for each new box, the index of the box it came from."""
    # In halves: sums and widths of bounds near the largest double would overflow (any cut
    # strictly inside the box is a valid bisection).
    wide_x = (0.5 * xhi - 0.5 * xlo) >= (0.5 * yhi - 0.5 * ylo)
    mx, my = 0.5 * xlo + 0.5 * xhi, 0.5 * ylo + 0.5 * yhi
    split = np.where(wide_x, (xlo < mx) & (mx < xhi), (ylo < my) & (my < yhi))
    s = np.flatnonzero(split)
    first_x, first_y = np.where(split & wide_x, mx, xhi), np.where(split & ~wide_x, my, yhi)
    second_x, second_y = np.where(wide_x[s], mx[s], xlo[s]), np.where(wide_x[s], ylo[s], my[s])
    parent = np.concatenate([np.arange(len(xlo)), s])
    return (np.concatenate([xlo, second_x]), np.concatenate([first_x, xhi[s]]),
            np.concatenate([ylo, second_y]), np.concatenate([first_y, yhi[s]]), parent)


def _pave(rel, cl, cr, boxes, depth, max_boxes, passes):
    """The bisection rounds for regions (level ``cl``, robot ``cr``, box ``boxes``), all at
    once. Returns the lists of the kept boxes ``(level, robot, xlo, xhi, ylo, yhi)``."""
    xlo, xhi, ylo, yhi = boxes
    region = np.arange(len(cl))
    state, done = None, []
    for _ in range(depth):
        if len(cl) == 0:
            break
        live = (np.bincount(region)[region] * 2) <= max_boxes  # a region stops before it exceeds max_boxes
        if not live.all():
            done.append((cl[~live], cr[~live], xlo[~live], xhi[~live], ylo[~live], yhi[~live]))
            cl, cr, region, xlo, xhi, ylo, yhi = (v[live] for v in (cl, cr, region, xlo, xhi, ylo, yhi))
            state = None if state is None else {k: [v[0][live], v[1][live]] for k, v in state.items()}
            if len(cl) == 0:
                break
        xlo, xhi, ylo, yhi, parent = _split(xlo, xhi, ylo, yhi)
        cl, cr, region = cl[parent], cr[parent], region[parent]
        # Each half starts from its parent's contracted copy (it holds the half's solutions).
        state = None if state is None else {k: [v[0][parent], v[1][parent]] for k, v in state.items()}
        bx, by = IntervalArray.wrap(xlo, xhi, check=False), IntervalArray.wrap(ylo, yhi, check=False)
        state = rel.start(cl, cr, bx, by, state)
        keep, state = _test(rel, state, cl, cr, passes)
        cl, cr, region, xlo, xhi, ylo, yhi = (v[keep] for v in (cl, cr, region, xlo, xhi, ylo, yhi))
        state = {k: [v[0][keep], v[1][keep]] for k, v in state.items()}
    done.append((cl, cr, xlo, xhi, ylo, yhi))
    return done


# ---------------------------------------------------------------------- public API


@dataclass(frozen=True)
class Paving:
    """The boxes of several pavings, flat: box ``k`` belongs to robot ``robot[k]`` at the
    level index ``level[k]``; sorted by level, then robot.

    Attributes
    ----------
    level, robot : ndarray of int, shape (m,)
    x, y : IntervalArray, shape (m,)
    robots, levels : ndarray of int, optional
        The robots and level indices paved (their regions, none of them boxes where a region
        was proven empty); None: those of the boxes.
    """

    level: np.ndarray
    robot: np.ndarray
    x: IntervalArray
    y: IntervalArray
    robots: np.ndarray | None = None
    levels: np.ndarray | None = None

    def __len__(self):
        return len(self.level)

    def boxes(self, robot: int, level: int):
        """``(bx, by)``: the boxes of ``robot`` at the level index ``level``: none where the
        region was proven empty; a ``ValueError`` for a robot or level that was not paved."""
        robots = np.unique(self.robot) if self.robots is None else self.robots
        levels = np.unique(self.level) if self.levels is None else self.levels
        if robot not in robots or level not in levels:
            raise ValueError(f"robot {robot!r} at level index {level!r} is not in this paving (robots "
                             f"{_listed(robots)}; level indices {_listed(levels)})")
        sel = (self.robot == robot) & (self.level == level)
        return self.x[sel], self.y[sel]


def _listed(v) -> str:
    u = np.unique(v)
    return (", ".join(map(str, u[:8])) + (", ..." if len(u) > 8 else "")) if len(u) else "none"


def pavings(result, robots=None, levels=None, depth: int = 10, max_boxes: int = 20000, passes: int = 2) -> Paving:
    """The pavings of the regions of ``robots`` (default: all) at the level indices
    ``levels`` (default: all), computed together: each bisection round tests every
    candidate box of every region in one batch.

    Each region's position box is bisected ``depth`` times (a box along its wider side; a
    box of zero width there is not split), keeping the boxes that may hold a solution;
    a region stops before it would exceed ``max_boxes`` boxes. ``passes``: passes of the
    pair relations per test (see :func:`feasible`). A region that is not bounded, or at a
    level that is not consistent, is not paved: its box is returned as it is.

    Returns a :class:`Paving`: for each (robot, level), boxes whose union encloses every
    position of the robot consistent with the measurements at that level.
    """
    X, Y = _positions(result)
    check_count(depth, "depth")
    L, n = X.shape
    robots = np.arange(n) if robots is None else np.asarray(check_indices(robots, n, "robot"), dtype=np.intp)
    levels = np.arange(L) if levels is None else np.asarray(check_indices(levels, L, "level index"), dtype=np.intp)
    gl, gr = (g.ravel() for g in np.meshgrid(levels, robots, indexing="ij"))
    b = X.lo[gl, gr], X.hi[gl, gr], Y.lo[gl, gr], Y.hi[gl, gr]
    pave = result.ok_levels[gl] & np.isfinite(b[0]) & np.isfinite(b[1]) & np.isfinite(b[2]) & np.isfinite(b[3])
    done = [(gl[~pave], gr[~pave]) + tuple(v[~pave] for v in b)]
    sel = np.flatnonzero(pave)
    if depth > 0 and len(sel):
        rel = Relations(result)
        for s, reached in _batches(rel, sel, gr, min(2 ** min(depth, 30), max(int(max_boxes), 1)), passes):
            local, col = rel.restricted(reached)
            for kept in _pave(local, gl[s], col[gr[s]], tuple(v[s] for v in b), depth, max_boxes, passes):
                done.append((kept[0], reached[kept[1]]) + kept[2:])
    else:
        done.append((gl[sel], gr[sel]) + tuple(v[sel] for v in b))
    l, r, xlo, xhi, ylo, yhi = (np.concatenate(v) for v in zip(*done))
    order = np.lexsort((r, l))
    bx = IntervalArray.wrap(xlo[order], xhi[order], check=False)
    by = IntervalArray.wrap(ylo[order], yhi[order], check=False)
    return Paving(l[order].astype(np.intp), r[order].astype(np.intp), bx, by,
                  robots=np.unique(robots), levels=np.unique(levels))


def _batches(rel, sel, gr, boxes_per_region: int, passes: int):
    """The regions ``sel`` (of robots ``gr[sel]``) in batches ``(regions, robots)``: regions of
    nearby robots together (:func:`~fuzzloc.region_batches.spatial_order` of their boxes'
    centres), with the robots their tests reach, so that a round's copies (a region's boxes
    times those robots) stay within about :data:`_BATCH_ENTRIES`. The batch size starts as if
    the tests reached every robot, halves above that, and doubles below half of it while the
    batch reaches at most twice the robots that one of its robots does (every copy holds all
    the robots its batch reaches: nearby robots share most of them, far ones few)."""
    x, y = rel.base["x"], rel.base["y"]
    first = int(np.flatnonzero(rel.ok)[0]) if rel.ok.any() else 0
    rank = np.empty(rel.n, dtype=np.intp)
    with np.errstate(invalid="ignore"):  # an unbounded box has no centre (nan: ordered last)
        cx, cy = 0.5 * x[0][first] + 0.5 * x[1][first], 0.5 * y[0][first] + 0.5 * y[1][first]
    rank[spatial_order(cx, cy)] = np.arange(rel.n)
    order = sel[np.argsort(rank[gr[sel]], kind="stable")]
    a, per = 0, max(1, _BATCH_ENTRIES // (rel.n * boxes_per_region))
    while a < len(order):  # batches of bounded size: few for a group of any size
        s = order[a:a + per]
        robots = rel.reach(np.unique(gr[s]), passes)
        size = len(s) * boxes_per_region * len(robots)
        if size > _BATCH_ENTRIES and len(s) > 1:
            per = max(1, len(s) // 2)
            continue
        yield s, robots
        a += len(s)
        if 2 * size <= _BATCH_ENTRIES and len(robots) <= 2 * len(rel.reach(gr[s[:1]], passes)):
            per = 2 * len(s)


def _positions(result):
    """The position cuts ``(x, y)`` of a result, refused clearly without poses."""
    if "x" not in result.poses:
        raise ValueError("this result has no poses: use fuzzloc.localize")
    return result.poses["x"].cuts, result.poses["y"].cuts


def paving(result, robot: int, level: int, depth: int = 10, max_boxes: int = 20000):
    """Bisect the robot's position box at ``level`` ``depth`` times, keeping feasible sub-boxes.

    Returns ``(bx, by)``: IntervalArrays of shape ``(m,)`` whose union encloses the region.
    Many regions at once (much faster than one by one): :func:`pavings`.
    """
    return pavings(result, [robot], [level], depth=depth, max_boxes=max_boxes).boxes(robot, level)


def feasible(result, level, robot, bx: IntervalArray, by: IntervalArray, passes: int = 2) -> np.ndarray:
    """For each candidate box ``bx × by`` of ``robot`` at ``level`` (each one index, or one
    per candidate): False if it provably holds no solution.

    ``passes`` passes of the pair relations, all candidates at once: the first over the
    pairs of the robot, each next one over the pairs with an end that the pass before moved.
    """
    L, n = _positions(result)[0].shape
    bx, by = (I.as_interval(b) for b in (bx, by))
    bx, by = (IntervalArray.wrap(np.atleast_1d(b.lo), np.atleast_1d(b.hi), check=False) for b in (bx, by))
    if bx.shape != by.shape or bx.ndim != 1:
        raise ValueError(f"feasible: bx and by must be one box each, or as many (1-D), got shapes {bx.shape} and {by.shape}")
    m = bx.shape[0]
    cl = np.broadcast_to(np.asarray(check_indices(level, L, "level index"), dtype=np.intp), (m,)).copy()
    cr = np.broadcast_to(np.asarray(check_indices(robot, n, "robot"), dtype=np.intp), (m,)).copy()
    rel = Relations(result)
    passes = max(int(passes), 1)
    local, col = rel.restricted(rel.reach(np.unique(cr), passes))
    keep, _ = _test(local, local.start(cl, col[cr], bx, by), cl, col[cr], passes)
    return keep


def point_membership(result, robot: int, x, y) -> np.ndarray:
    """Membership of points in the robot's fuzzy region: the highest computed level at which
    the point passes the pair relations with every other robot (0 if none). Never below the
    exact membership read at the same levels (the tests only ever keep solutions); the exact
    membership is at most the next computed level above it. Points and levels are tested in
    one batch."""
    x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
    P, L = x.size, len(result.levels)
    levels = np.repeat(np.arange(L), P)
    px, py = np.tile(x.ravel(), L), np.tile(y.ravel(), L)
    ok = feasible(result, levels, robot, IntervalArray(px), IntervalArray(py)).reshape(L, P)
    ok &= result.ok_levels[:, None]
    best = np.max(np.where(ok, np.asarray(result.levels)[:, None], 0.0), axis=0)
    return best.reshape(x.shape)
