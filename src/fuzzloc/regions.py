"""Finer guaranteed outer approximations of each robot's region: pavings by bisection.

The position box of a robot at a level encloses its region; a paving refines it: the box
is bisected, and every sub-box for which the pair relations with all the other robots
(their boxes, the contracted matrices) have no solution is dropped. What remains is a
union of boxes that still contains every position consistent with the measurements.
Tests of all sub-boxes, and of all robots, are one vectorized pass of the pose contractor.
"""

from __future__ import annotations

import numpy as np

from .contractors import empty_levels
from .intervals import IntervalArray
from .poses import PoseContractor

__all__ = ["paving", "feasible", "point_membership"]


def _batch_box(result, level, robot: int, bx: IntervalArray, by: IntervalArray) -> dict:
    """A box whose leading axis is a batch of candidate boxes for ``robot``.

    ``level`` is one level index or an array of them, one per candidate.
    """
    m = bx.shape[0]
    idx = np.broadcast_to(np.asarray(level), (m,))
    box = {}
    for k, f in result.matrices.items():
        if k in ("azimuth", "bearing", "distance"):
            c = f.cuts
            box[k] = IntervalArray._make(c.lo[idx], c.hi[idx])
    for k, f in result.poses.items():
        c = f.cuts
        lo, hi = c.lo[idx], c.hi[idx]
        if k == "x":
            lo[:, robot], hi[:, robot] = bx.lo, bx.hi
        elif k == "y":
            lo[:, robot], hi[:, robot] = by.lo, by.hi
        box[k] = IntervalArray._make(lo, hi)
    return box


def feasible(result, level, robot: int, bx: IntervalArray, by: IntervalArray, passes: int = 2) -> np.ndarray:
    """For each candidate box ``bx × by`` of ``robot`` (at ``level``, one index or one per
    candidate): False if it provably holds no solution."""
    box = _batch_box(result, level, robot, bx, by)
    ctc = PoseContractor([k for k in ("azimuth", "bearing", "distance") if k in box])
    for _ in range(passes):
        box = ctc.contract(box)
    return ~empty_levels(box)


def paving(result, robot: int, level: int, depth: int = 10, max_boxes: int = 20000):
    """Bisect the robot's position box at ``level`` ``depth`` times, keeping feasible sub-boxes.

    Returns ``(bx, by)``: IntervalArrays of shape ``(m,)`` whose union encloses the region.
    """
    X = result.poses["x"].cuts[level, robot]
    Y = result.poses["y"].cuts[level, robot]
    bx = IntervalArray(np.atleast_1d(X.lo), np.atleast_1d(X.hi))
    by = IntervalArray(np.atleast_1d(Y.lo), np.atleast_1d(Y.hi))
    if not (np.isfinite(bx.lo).all() and np.isfinite(bx.hi).all() and np.isfinite(by.lo).all() and np.isfinite(by.hi).all()):
        return bx, by  # an unbounded region cannot be paved; the box is the approximation
    for _ in range(depth):
        if bx.shape[0] * 2 > max_boxes:
            break
        wide_x = (bx.hi - bx.lo) >= (by.hi - by.lo)
        mx, my = 0.5 * (bx.lo + bx.hi), 0.5 * (by.lo + by.hi)
        # Split along the wider side; the two halves share the cut line (a closed cover).
        lo_x = np.concatenate([bx.lo, np.where(wide_x, mx, bx.lo)])
        hi_x = np.concatenate([np.where(wide_x, mx, bx.hi), bx.hi])
        lo_y = np.concatenate([by.lo, np.where(wide_x, by.lo, my)])
        hi_y = np.concatenate([np.where(wide_x, by.hi, my), by.hi])
        bx, by = IntervalArray._make(lo_x, hi_x), IntervalArray._make(lo_y, hi_y)
        keep = feasible(result, level, robot, bx, by)
        bx, by = bx[keep], by[keep]
        if bx.shape[0] == 0:
            break
    return bx, by


def point_membership(result, robot: int, x, y) -> np.ndarray:
    """Membership of points in the robot's fuzzy region: the highest level at which the
    point passes the pair relations with every other robot (0 if none). An upper bound of
    the exact membership (the tests only ever keep solutions). Points and levels are
    tested in one batch."""
    x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
    P, L = x.size, len(result.levels)
    levels = np.repeat(np.arange(L), P)
    px, py = np.tile(x.ravel(), L), np.tile(y.ravel(), L)
    ok = feasible(result, levels, robot, IntervalArray(px), IntervalArray(py)).reshape(L, P)
    ok &= np.array([s == "ok" for s in result.status])[:, None]
    best = np.max(np.where(ok, np.asarray(result.levels)[:, None], 0.0), axis=0)
    return best.reshape(x.shape)
