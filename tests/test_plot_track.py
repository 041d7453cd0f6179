"""Figures and animations of tracked groups (``fuzzloc.plot_track``), on the Agg backend.

The results are built here: a known true trajectory, boxes around it per level (nested,
narrower at higher levels), some robots unbounded or outside. The truth comes as the
tracker gives it (a ``TrackTruth`` at the step times, in the result's frame) or as the
motion's ``MotionTruth`` (world frame, its own times), which the figures also accept.
"""

from __future__ import annotations

import dataclasses

import matplotlib

matplotlib.use("Agg", force=True)

import numpy as np
import pytest
from matplotlib.collections import PolyCollection
from PIL import Image

from fuzzloc.intervals import IntervalArray
from fuzzloc.plot_track import track_animation, track_figure
from fuzzloc.track_result import TrackResult, TrackTruth


@dataclasses.dataclass(frozen=True)
class _Truth:
    """The ``MotionTruth`` spec: samples, and ``at`` linear in time, nan outside the samples."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray

    def at(self, times):
        times = np.asarray(times, float)
        h = np.unwrap(self.heading, axis=0)
        return {k: np.stack([np.interp(times, self.t, v[:, i], left=np.nan, right=np.nan)
                             for i in range(v.shape[1])], axis=-1)
                for k, v in (("x", self.x), ("y", self.y), ("heading", h))}


def _motion_truth():
    try:
        from fuzzloc.io.motion import MotionTruth
    except ImportError:
        return _Truth
    return MotionTruth


@dataclasses.dataclass
class _WorldTruthResult(TrackResult):
    """A result holding the motion's truth (world frame, finer than the steps)."""

    def truth_inside(self):
        p = self.truth.at(self.times)
        with np.errstate(invalid="ignore"):
            ok = [(self.poses[k].lo <= p[k][None]) & (p[k][None] <= self.poses[k].hi) for k in ("x", "y")]
        return ok[0] & ok[1]


def _group(S=30, n=4, L=3, seed=0, dt=0.5, t0=1000.0, frame="world", landmarks=3, truth="track"):
    """A tracked group: truth sampled twice per step, boxes of half-side (0.1..0.3) (1 - 0.8 r)
    around it, offset by less than their half side (the truth inside every box). ``truth``:
    "track" (at the steps), "motion" (every sample, world frame) or None."""
    rng = np.random.default_rng(seed)
    tt = t0 + 0.5 * dt * np.arange(2 * S - 1)
    heading = np.cumsum(rng.normal(0, 0.1, (len(tt), n)), axis=0) + rng.uniform(-np.pi, np.pi, n)
    x = np.cumsum(0.1 * np.cos(heading), axis=0) + rng.uniform(-5, 5, n)
    y = np.cumsum(0.1 * np.sin(heading), axis=0) + rng.uniform(-5, 5, n)
    times = tt[::2]
    levels = np.linspace(0.0, 1.0, L)
    half = rng.uniform(0.1, 0.3, (1, S, n)) * (1 - 0.8 * levels)[:, None, None]
    poses = {}
    for k, v in (("x", x[::2]), ("y", y[::2]), ("heading", heading[::2])):
        c = v[None] + 0.5 * half * rng.uniform(-1, 1, (1, S, n))
        poses[k] = IntervalArray(c - half, c + half)
    lm = rng.uniform(-6, 6, (landmarks, 2)) if landmarks else None
    cls, tr = TrackResult, None
    if truth == "track":
        tr = TrackTruth(times, x[::2], y[::2], heading[::2])
    elif truth == "motion":
        cls, tr = _WorldTruthResult, _motion_truth()(t=tt, x=x, y=y, heading=heading)
    return cls(times=times, levels=levels, frame=frame, poses=poses, status=np.ones((L, S), bool),
               truth=tr, name="synthetic group", landmarks=lm)


def _make_unbounded(res, robot, steps):
    for k in ("x", "y"):
        res.poses[k].lo[:, steps, robot] = -np.inf
        res.poses[k].hi[:, steps, robot] = np.inf


def _polys(ax):
    return [c for c in ax.collections if isinstance(c, PolyCollection)]


def _legend_text(ax):
    return " ".join(t.get_text() for t in ax.get_legend().get_texts())


def test_figure_written_one_collection_per_level(tmp_path):
    res = _group(S=30, n=4, L=3)
    path = tmp_path / "track.png"
    fig = track_figure(res, path, every=4)
    assert path.stat().st_size > 10_000
    with Image.open(path) as im:
        assert im.size[0] > 500 and im.size[1] > 300
    ax, ax2 = fig.axes[:2]
    polys = _polys(ax)
    assert len(polys) == 3
    steps = len(np.union1d(np.arange(0, 30, 4), [29]))
    assert [len(p.get_paths()) for p in polys] == [steps * 4] * 3
    # lower levels lighter: the face of the lowest level is nearer white than the highest's
    assert polys[0].get_facecolor()[:, :3].mean() > polys[-1].get_facecolor()[:, :3].mean()
    assert "truth inside its box at every step" in ax2.get_title()
    assert len(ax2.get_lines()) == 4  # one side curve per robot
    svg = tmp_path / "track.svg"
    track_figure(res, svg)
    assert svg.read_text().lstrip().startswith("<?xml") and "<svg" in svg.read_text()


def test_boxes_enclose_the_drawn_rectangles(tmp_path):
    res = _group(S=12, n=3, L=2, seed=3)
    fig = track_figure(res, every=1)
    top = _polys(fig.axes[0])[-1]
    corners = np.array([p.vertices[:4] for p in top.get_paths()])  # (S * n, 4, 2), step-major
    X, Y = res.poses["x"], res.poses["y"]
    np.testing.assert_array_equal(corners[:, :, 0].min(1), X.lo[1].ravel())
    np.testing.assert_array_equal(corners[:, :, 1].max(1), Y.hi[1].ravel())


def test_unbounded_robots_do_not_break_limits(tmp_path):
    res = _group(S=40, n=5, L=3, seed=1)
    _make_unbounded(res, 2, slice(0, 15))
    res.poses["y"].hi[:, 20, 4] = np.inf  # one side unbounded is unbounded too
    path = tmp_path / "unbounded.png"
    fig = track_figure(res, path)
    ax = fig.axes[0]
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    assert np.isfinite(xlim).all() and np.isfinite(ylim).all()
    tx, ty = res.truth.x, res.truth.y
    span = max(np.ptp(tx), np.ptp(ty))
    assert xlim[0] > tx.min() - span and xlim[1] < tx.max() + span
    legend = _legend_text(ax)
    assert "R3 (unbounded at 15 steps)" in legend and "R5 (unbounded at 1 steps)" in legend
    assert "R1 (" not in legend
    assert "R3" in fig.get_suptitle() and "R5" in fig.get_suptitle()
    assert path.stat().st_size > 10_000


def test_huge_finite_box_does_not_shrink_the_others():
    res = _group(S=20, n=3, L=2, seed=2)
    res.poses["x"].hi[0, 5, 1] = 1e6
    ax = track_figure(res).axes[0]
    span = np.ptp(np.r_[res.truth.x.ravel(), res.landmarks[:, 0]])
    assert ax.get_xlim()[1] < res.truth.x.max() + 1.2 * span


def test_all_unbounded_and_no_truth():
    res = _group(S=10, n=2, L=2, truth=None, landmarks=0)
    _make_unbounded(res, slice(None), slice(None))
    fig = track_figure(res)
    assert np.isfinite(fig.axes[0].get_xlim()).all()
    assert not _polys(fig.axes[0])
    assert "TRUTH" not in fig.axes[1].get_title() and "truth inside" not in fig.axes[1].get_title()


def test_truth_outside_is_marked():
    res = _group(S=25, n=3, L=3, seed=4)
    # move robot 1's box at step 7 away from the truth, at every level (nested boxes stay nested)
    for k in ("x",):
        res.poses[k].lo[:, 7, 1] += 5.0
        res.poses[k].hi[:, 7, 1] += 5.0
    fig = track_figure(res)
    ax2 = fig.axes[1]
    assert "TRUTH OUTSIDE at 1 robot-steps" in ax2.get_title()
    marks = [c for c in ax2.collections if c.get_label() == "truth outside its box"]
    assert len(marks) == 1 and len(marks[0].get_offsets()) == 1
    t_mark = marks[0].get_offsets()[0, 0]
    assert t_mark == pytest.approx(res.times[7] - res.times[0])


def test_empty_steps_are_skipped():
    res = _group(S=20, n=3, L=3, seed=5)
    res.status[2, 10:] = False
    for k in ("x", "y", "heading"):
        res.poses[k].lo[2, 10:] = np.nan
        res.poses[k].hi[2, 10:] = np.nan
    fig = track_figure(res, every=1)
    assert [len(p.get_paths()) for p in _polys(fig.axes[0])] == [60, 60, 30]
    assert "truth inside its box at every step" in fig.axes[1].get_title()  # drawn at r = 0, never empty
    fig = track_figure(res, levels=[2], every=1)
    title = fig.axes[1].get_title()
    assert "EMPTY at 10 steps" in title and "TRUTH OUTSIDE" not in title and "truth inside" not in title


@pytest.mark.parametrize("truth", ["track", "motion"])
def test_truth_line_drawn_at_its_times(truth):
    res = _group(S=10, n=3, L=2, seed=6, truth=truth)
    lines = track_figure(res).axes[0].get_lines()
    x = res.truth.x
    assert len(lines) == 3
    for i, line in enumerate(lines):
        np.testing.assert_array_equal(line.get_xdata(), x[:, i])  # the motion's truth: all its 19 samples


def test_world_truth_moved_to_the_robot_frame():
    res = _group(S=10, n=3, L=2, seed=6, frame="robot 1 at t=1000.0", landmarks=0, truth="motion")
    line = track_figure(res, robots=[1, 2]).axes[0].get_lines()[0]  # robot 1's true trajectory
    assert line.get_xydata()[0] == pytest.approx([0.0, 0.0], abs=1e-12)
    th = res.truth.heading[0, 1]
    dx, dy = res.truth.x[1, 1] - res.truth.x[0, 1], res.truth.y[1, 1] - res.truth.y[0, 1]
    assert line.get_xydata()[1] == pytest.approx([np.cos(th) * dx + np.sin(th) * dy, -np.sin(th) * dx + np.cos(th) * dy])


def test_track_truth_is_already_in_frame():
    res = _group(S=10, n=3, L=2, seed=6, frame="robot 1 at t=1000.000000", landmarks=0)
    ax = track_figure(res, robots=[1]).axes[0]
    np.testing.assert_array_equal(ax.get_lines()[0].get_xydata(), np.c_[res.truth.x[:, 1], res.truth.y[:, 1]])
    assert "R2 at the origin at t = 1000.000" in ax.get_xlabel()  # robot 1 is R2 in figures


def test_robot_and_level_selection():
    res = _group(S=10, n=4, L=4, seed=7)
    fig = track_figure(res, levels=[3, 1], robots=[0, 2], every=1)
    polys = _polys(fig.axes[0])
    assert [len(p.get_paths()) for p in polys] == [20, 20]
    assert "r = 0.333, 1" in fig.axes[0].get_title()


@pytest.mark.parametrize("every, expected", [(None, 30), (4, 8)])
def test_gif_frames(tmp_path, every, expected):
    res = _group(S=30, n=3, L=3, seed=8)
    _make_unbounded(res, 0, slice(0, 5))
    path = tmp_path / "track.gif"
    frames = track_animation(res, path, every=every, trail=2.0)
    assert frames == expected
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == expected


def test_gif_default_frame_cap(tmp_path, monkeypatch):
    import fuzzloc.plot_track as pt

    monkeypatch.setattr(pt, "MAX_FRAMES", 7)
    res = _group(S=30, n=2, L=2, seed=9, truth=None)
    path = tmp_path / "cap.gif"
    assert track_animation(res, path) == len(range(0, 30, 5))
    with Image.open(path) as im:
        assert im.n_frames == 6
