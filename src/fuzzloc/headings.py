"""Headings split by the ends of their start turn, moved to a turn that holds their arc whole.

A robot's heading starts as the turn ``[-π, π]`` (:func:`fuzzloc.poses.initial_poses`), and the
pose relations narrow it within that turn: where its arc crosses ±π (a heading near π), the hull
of the two pieces is the whole turn again, and the heading comes out unknown although the data
fix it. :func:`recentred_headings` gives such a heading another whole turn, centred where its arc
lies (when that is nearer ±π than 0), for a second fixed point to narrow. Every angle is still in
it: nothing is lost.

The levels of a heading must stay in one branch, for the result nests them by plain intersection
(``fuzzloc.engine.nesting``): the new turn is centred on the heading's narrowed arc at its lowest
level that has one (every narrowed arc then lies in the turn, as the levels above lie in the
ones below), else on the direction of one of its bearings between the position boxes' middles.
"""

from __future__ import annotations

import numpy as np

from .angles import turn_around, wrap_once
from .intervals import TWO_PI_LO, IntervalArray

__all__ = ["recentred_headings"]


def recentred_headings(box: dict, pairs, reference: int | None, frame: str | None) -> dict | None:
    """``box`` with every whole-turn heading of a consistent level moved to the whole turn centred
    on where its arc lies (see the module's doc), or None when none can be."""
    if "heading" not in box:
        return None
    lo, hi = box["heading"].lo, box["heading"].hi
    with np.errstate(invalid="ignore"):
        whole = (hi - lo) >= TWO_PI_LO  # False on an empty level (nan)
    ok = ~np.isnan(lo).any(axis=1)  # an empty level is empty in every variable
    whole &= ok[:, None]
    if frame == "reference" and reference is not None:
        whole[:, reference] = False  # the frame's axis: 0 exactly
    if not whole.any():
        return None
    narrowed = ok[:, None] & ~whole
    robots = np.arange(lo.shape[1])
    first = np.argmax(narrowed, axis=0)  # the levels ascend: the lowest narrowed one
    centre = np.where(narrowed.any(axis=0), 0.5 * lo[first, robots] + 0.5 * hi[first, robots],
                      _from_bearings(box, pairs, int(np.flatnonzero(ok)[-1])))
    # Only where the arc may cross ±π: one within π/2 of 0 crosses it only if wider than π, and is
    # then split by no turn's ends alone (the data leave it that wide); a second fixed point costs.
    move = whole & (np.abs(centre) >= 0.5 * np.pi)[None, :]
    if not move.any():
        return None
    turn_lo, turn_hi = turn_around(centre)
    out = dict(box)
    out["heading"] = IntervalArray.wrap(np.where(move, turn_lo, lo), np.where(move, turn_hi, hi), check=False)
    return out


def _from_bearings(box, pairs, level) -> np.ndarray:
    """Per robot, the direction of one of its bearings between the middles of the position boxes
    at ``level``, less the bearing's middle (nan for a robot without such a bearing)."""
    n = box["x"].shape[1]
    centre = np.full(n, np.nan)
    if "bearing" not in box or not len(pairs):
        return centre
    x, y = box["x"][level], box["y"][level]
    b = box["bearing"][level]
    with np.errstate(invalid="ignore", over="ignore"):  # an unbounded box's middle: nan, left out
        mx, my = 0.5 * x.lo + 0.5 * x.hi, 0.5 * y.lo + 0.5 * y.hi
        est = wrap_once(np.arctan2(my[pairs.ej] - my[pairs.ei], mx[pairs.ej] - mx[pairs.ei]) - (0.5 * b.lo + 0.5 * b.hi))
        usable = np.isfinite(est) & ((b.hi - b.lo) < np.pi)
    centre[pairs.ei[usable][::-1]] = est[usable][::-1]  # the first usable pair of each robot
    return centre
