"""A finished tracking run as a :class:`~fuzzloc.track_result.TrackResult`: each level's status at
each step, the levels met upwards (nested cuts), the boxes of the step nodes and the truth in the
result's frame."""

from __future__ import annotations

import numpy as np

from .angles import same_angle
from .intervals import IntervalArray
from .track_result import TrackResult, TrackTruth

__all__ = ["assemble"]


def assemble(motion, plan, run) -> TrackResult:
    """The :class:`TrackResult` of a finished run."""
    lv = plan.levels
    status, seg = _status(run, len(plan.times))
    poses = {}
    for key in ("x", "y", "heading"):
        s = plan.layout.offsets[key][0]
        poses[key] = (run.lo[:, s + plan.step_node].copy(), run.hi[:, s + plan.step_node].copy())  # (L, S, n)
    _meet_upwards(poses, status, seg, plan.modular, plan.reach)
    # a box left empty by a level found inconsistent later: that step is not ok either
    for lo, hi in poses.values():
        status &= ~np.isnan(lo).any(axis=2)
    for key, (lo, hi) in poses.items():
        lo[~status], hi[~status] = np.nan, np.nan
        poses[key] = IntervalArray(lo, hi)
    frame = "world" if plan.world else f"robot {plan.reference} at t={plan.times[0]:.6f}"
    truth = _truth_in_frame(motion, plan)
    landmarks = None
    if motion.landmarks:
        lx, ly = motion.landmark_cuts(lv[-1:])
        landmarks = np.stack([0.5 * lx.lo[0] + 0.5 * lx.hi[0], 0.5 * ly.lo[0] + 0.5 * ly.hi[0]], axis=1)  # no overflow
    info = {"dt": plan.dt, "outliers": run.outliers, "window": "all" if plan.window is None else int(plan.window), "nodes": int(plan.nodes),
            "instances": int(run.problem.instances), "contractions": int(run.contractions.sum()),
            "seconds": round(run.seconds, 6), "level_seconds": [round(float(t), 6) for t in run.level_seconds],
            "level_contractions": [int(c) for c in run.contractions],
            "reference": None if plan.world else int(plan.reference),
            "shaved_nodes": int(plan.shaved_nodes), "restart": plan.restart, "restarts": run.restarts}
    if run.outliers:
        info["outlier_unit"] = plan.outlier_unit
        if plan.outlier_unit == "episode":
            info["episode_gap"] = plan.episode_gap
    return TrackResult(plan.times, lv, frame, poses, status, truth, motion.name, landmarks, info)


def _status(run, S):
    """``(status, seg)``, both ``(L, S)``: whether each level is consistent at each step, and the
    step its run started from (0, or the step after the last one found empty before it).
    Without restarts a level is empty from the first step found empty on."""
    L = run.empty.shape[0]
    empty = run.empty[:, :S].astype(bool)
    if not run.restart:
        first = np.where(run.empty_at < 0, S, run.empty_at)
        return np.arange(S)[None, :] < first[:, None], np.zeros((L, S), np.int64)
    last = np.maximum.accumulate(np.where(empty, np.arange(S), -1), axis=1)  # the last empty step up to each
    seg = np.concatenate([np.zeros((L, 1), np.int64), last[:, :-1] + 1], axis=1)
    return ~empty, seg


def _meet_upwards(poses, status, seg, modular, reach):
    """Each level's boxes met with those of the level below it (nested cuts: every solution at a
    level is one at the levels below), in place, where the data the level below's box depends on
    are a part of this level's, and so hold the truth when this level's do: its run started at the
    same step or later, and it ends no later within the steps the box may depend on (``reach``:
    see :func:`fuzzloc.track._reach`; a level below running on past this level's next empty step may take in a
    misread there, consistent with its wider cuts). There a level below found empty makes this one
    empty too."""
    S = status.shape[1]
    steps = np.arange(S)
    # per level and step j, the last step before the next one found empty after j (tracking's own)
    nxt = np.minimum.accumulate(np.where(~status, steps, S)[:, ::-1], axis=1)[:, ::-1]
    upto = np.minimum(reach[None, :], np.concatenate([nxt[:, 1:], np.full((status.shape[0], 1), S)], axis=1) - 1)
    for l in range(1, status.shape[0]):  # a few levels, each over every step and robot at once
        below = (seg[l - 1] >= seg[l]) & (upto[l - 1] <= upto[l])
        status[l] &= status[l - 1] | ~below
        for key, (lo, hi) in poses.items():
            if key == "heading" and modular:  # the levels may hold a heading on different branches
                h = same_angle(IntervalArray.wrap(lo[l], hi[l], check=False),
                               IntervalArray.wrap(lo[l - 1], hi[l - 1], check=False))
                a, b = h.lo, h.hi
            else:
                a, b = np.maximum(lo[l], lo[l - 1]), np.minimum(hi[l], hi[l - 1])
            lo[l], hi[l] = np.where(below[:, None], a, lo[l]), np.where(below[:, None], b, hi[l])
        # A meet found empty (disjoint boxes: inconsistent levels) is an empty step, not an ok one
        # with nan or crossed boxes.
        with np.errstate(invalid="ignore"):
            void = below & np.any([~(poses[k][0][l] <= poses[k][1][l]) & status[l][:, None] for k in poses], axis=(0, 2))
        if void.any():
            status[l] &= ~void
            for lo, hi in poses.values():
                lo[l][void], hi[l][void] = np.nan, np.nan


def _truth_in_frame(motion, plan):
    """The truth at the step times, moved to the result's frame.

    In a robot's frame, with the ``slack`` of :class:`TrackTruth`: the file's world coordinates
    are the true ones rounded (half an ulp each), so their offsets from the reference are off by
    up to an ulp of the coordinates themselves, not of the offsets, and the rotation adds a few
    ulps of those. A box contracted onto the exact truth (crisp data) would read as lost."""
    if motion.truth is None:
        return None
    at = motion.truth.judged_at(plan.times)
    x, y, th = np.asarray(at["x"]), np.asarray(at["y"]), np.asarray(at["heading"])
    # between the truth's times: how far its position may lie from the chord's (None: nowhere)
    slack = at["slack"] if np.any(at["slack"]) else None
    if not plan.world:
        r = plan.reference
        x0, y0 = x[0, r], y[0, r]
        slack = 16.0 * np.finfo(float).eps * (np.abs(x) + np.abs(y) + abs(x0) + abs(y0))
        if at["slack"].any():  # the frame is set by the reference's true pose at the first step: its slack moves all
            slack = slack + at["slack"] + at["slack"][0, r]
        x, y = x - x0, y - y0
        if not plan.north:
            a = th[0, r]
            c, s = np.cos(a), np.sin(a)
            x, y = c * x + s * y, -s * x + c * y
            th = th - a
            x[0, r] = y[0, r] = th[0, r] = 0.0
    return TrackTruth(plan.times, x, y, th, slack)
