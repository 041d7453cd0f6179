"""Tracking survives misreads: restarts after an empty step, outliers counted by episode, their
CLI flags, results and figures (``docs/tracking.md``, "Restarts" and "Outliers")."""

from __future__ import annotations

import itertools
import json

import matplotlib

matplotlib.use("Agg", force=True)

import numpy as np
import pytest
from click.testing import CliRunner

from fuzzloc.cli import main
from fuzzloc.io.motion import motion_to_dict, save_motion
from fuzzloc.io.motion_read import parse_motion
from fuzzloc.plot_track import _empty_spans, track_figure
from fuzzloc.simulate_motion import simulate_motion
from fuzzloc.track import DEFAULT_EPISODE_GAP, episodes, track
from fuzzloc.track_result import TrackResult

GROUPS = 36


def _shift(number, offset):
    """A fuzzy number of a motion file moved by ``offset`` (every point of a tfn or trap, the
    centre of a gfn)."""
    key = next(iter(number))
    pts = number[key]
    return {key: [pts[0] + offset] + pts[1:] if key == "gfn" else [p + offset for p in pts]}


def _misread(motion, rows):
    """The same motion with the measurements ``rows`` gross misreads: a range 30 m long, a
    bearing or azimuth half a turn off (no cut at any level holds the truth)."""
    d = json.loads(json.dumps(motion_to_dict(motion)))
    for r in rows:
        m = d["measurements"][int(r)]
        for kind, offset in (("distance", 30.0), ("bearing", np.pi), ("azimuth", np.pi)):
            if kind in m:
                m[kind] = _shift(m[kind], offset)
    return parse_motion(d)


def _moving_group(seed):
    """A random moving group with landmarks (so that a restart can localize it again), one
    measurement made a gross misread in the middle of the run, and the step of that misread."""
    rng = np.random.default_rng(seed)
    n, steps, dt = int(rng.integers(2, 6)), int(rng.integers(30, 81)), float(rng.choice([0.25, 0.5]))
    truth_level = float(rng.choice([0.4, 0.8]))
    motion = simulate_motion(
        n, steps, dt, seed=seed, landmarks=int(rng.integers(2, 6)), rate=float(rng.uniform(1.0, 3.0)),
        measure=[("bearing", "distance"), ("azimuth", "distance"), ("bearing",), ("distance",)][int(rng.integers(4))],
        family="tfn", truth_level=truth_level, initial_spread=None if rng.random() < 0.5 else 0.3,
        speed_spread=float(rng.uniform(0.01, 0.1)), turn_spread=float(rng.uniform(0.01, 0.1)),
        odometry_rate=float(rng.choice([1 / dt, 4.0])), drop=float(rng.uniform(0, 0.3)), silent=0.1)
    middle = np.flatnonzero((motion.meas_t > 0.3 * steps * dt) & (motion.meas_t < 0.6 * steps * dt))
    row = int(rng.choice(middle))
    window = [0, 2, 5][int(rng.integers(3))]
    return _misread(motion, [row]), float(motion.meas_t[row]), window, (0.0, truth_level / 2, truth_level)


def _data_steps(status, window):
    """Per level and step j, the first and last steps whose data its box depends on: from the
    start of its run (0, or the step after an empty one) to ``j + window + 1`` (the motion link out
    of step j's node belongs to step j + 1), or the step before the next empty one (whose
    propagation is undone)."""
    L, S = status.shape
    j = np.arange(S)
    last = np.maximum.accumulate(np.where(~status, j, -1), axis=1)
    start = np.concatenate([np.zeros((L, 1), int), last[:, :-1] + 1], axis=1)
    nxt = np.minimum.accumulate(np.where(~status, j, S)[:, ::-1], axis=1)[:, ::-1]
    after = np.concatenate([nxt[:, 1:], np.full((L, 1), S)], axis=1)  # the next empty step after j
    return start, np.minimum(j + window + 1, after - 1)


@pytest.mark.parametrize("chunk", range(3))
def test_restarts_keep_the_truth_after_a_gross_misread(chunk):
    """Random moving groups with one gross misread at step m: no step before m is empty, at most
    one step k >= m is (the restart at k + 1 leaves the misread behind), and the truth lies in
    every box of an ok step j whose data (steps from its run's start to j + window + 1) hold no
    misread (from its run's start to j + window + 1, or to the step before the next empty one);
    in particular at every step after k."""
    restarted = after = 0
    for seed in range(chunk, GROUPS, 3):
        motion, t_bad, window, levels = _moving_group(seed)
        res = track(motion, levels=levels, window=window)
        m = int(np.searchsorted(res.times, t_bad, side="left"))
        empty = ~res.status
        assert not empty[:, :m].any(), (seed, "found empty before its misread")
        assert (empty.sum(axis=1) <= 1).all(), (seed, "empty more than once", np.argwhere(empty).tolist())
        first, last = _data_steps(res.status, window)
        clean = (first > m) | (last < m)  # the misread is not in step j's data
        j = np.arange(len(res.times))
        lost = np.argwhere(res.status[:, :, None] & clean[:, :, None] & ~res.truth_inside())
        assert not len(lost), (seed, f"truth lost at (level, step, robot) {lost[:5].tolist()}")
        assert res.info["restarts"] == [[int(k) + 1 for k in np.flatnonzero(e) if k + 1 < len(j)] for e in empty]
        if empty[0].any():
            restarted += 1
            k = int(np.flatnonzero(empty[0])[0])
            assert res.status[0, k + 1:].all()
            after += int((res.truth_inside()[0, k + 1:]).all(axis=1).sum())
    assert restarted >= 4 and after > 100  # the misreads were found, and the steps after them checked


def test_without_restart_a_level_stays_empty():
    motion, t_bad, window, levels = _moving_group(1)
    res, old = (track(motion, levels=levels, window=window, restart=r) for r in (True, False))
    k = int(np.argmin(res.status[0]))
    assert not res.status[0, k] and res.status[0, k + 1:].all() and len(res.info["restarts"][0]) == 1
    assert old.status[0, :k].all() and not old.status[:, k:].any() and old.info["restarts"] == [[], [], []]
    # headings on one branch (no shaving): the restart puts each robot's last node before it in
    # [-pi, pi], as a first node, and the bearings after it bound the headings again
    one = track(motion, levels=levels[:1], window=window, shave=False)
    H = one.poses["heading"]
    assert np.argmin(one.status[0]) == k and np.isfinite(H.hi - H.lo)[0, k + 1:].all()


def _still_robot(landmarks, ranges, initial=None):
    """One robot standing at (5, 3), heading 0.3, measuring ranges ``(t, landmark, d)`` (each
    ``d`` within 0.1 m); ``initial``: its known pose at 0 (x, y, heading numbers)."""
    still = {"tfn": [-0.01, 0, 0.01]}
    d = {"format": "fuzzloc-motion/1", "n": 1, "meta": {"dt": 0.5}, "landmarks": landmarks,
         "odometry": [{"t": 0.0, "robot": 0, "v": still, "omega": still}],
         "measurements": [{"t": t, "from": 0, "to": lm, "distance": {"tfn": [r - 0.1, r, r + 0.1]}} for t, lm, r in ranges],
         "truth": {"t": [0.0, 8.0], "x": [[5.0], [5.0]], "y": [[3.0], [3.0]], "heading": [[0.3], [0.3]]}}
    if initial is not None:
        d["initial"] = {"t": 0.0, "x": [initial[0]], "y": [initial[1]], "heading": [initial[2]]}
    return parse_motion(d)


TRUE_RANGE = float(np.hypot(5, 3))  # from (5, 3) to (0, 0) and to (10, 0)


def test_a_misread_found_late_is_left_behind():
    """A robot standing at (5, 3) between landmarks (0, 0) and (10, 0) reads its range to the first
    as 1 m at t = 1 s: consistent, and its box misses the truth, until its range to the second at
    t = 3 s contradicts it. The restart frees the robot's last node before it (kept, that node
    would carry the misread on) and the later ranges localize it again, with the truth inside."""
    motion = _still_robot([{"x": 0, "y": 0}, {"x": 10, "y": 0}],
                          [(1.0, "L0", 1.0), (3.0, "L1", TRUE_RANGE), (4.0, "L0", TRUE_RANGE), (5.0, "L1", TRUE_RANGE)])
    res = track(motion, levels=(0.0,), window=2)
    inside = res.truth_inside()[0, :, 0]
    assert np.flatnonzero(~res.status[0]).tolist() == [6] and res.info["restarts"] == [[7]]
    assert not inside[:6].any() and inside[7:].all()  # lost while the misread was in the data, then found
    assert np.all(res.box_sides()[0, 10:] < 9.0)  # the hull of the two rings' crossings, (5, ±3)
    assert not track(motion, levels=(0.0,), window=2, restart=False).status[0, 6:].any()


def test_a_restart_forgets_a_landmark_narrowed_by_a_misread():
    """A robot known at (5, 3) reads its range to a landmark known only within [-3, 3]^2 as 9.5 m
    (true: 5.83 m): the landmark is narrowed to x <= -2.37, consistent until the true range at
    t = 3.5 s. After the restart the landmark is back to its prior (kept, it would contradict the
    ranges after: empty again, or the truth lost), and the robot, unbounded, is localized again."""
    motion = _still_robot([{"x": {"tfn": [-3, 0, 3]}, "y": {"tfn": [-3, 0, 3]}}, {"x": 10, "y": 0}],
                          [(1.0, "L0", 9.5), (3.0, "L1", TRUE_RANGE), (3.5, "L0", TRUE_RANGE), (4.0, "L1", TRUE_RANGE),
                           (5.0, "L0", TRUE_RANGE), (6.0, "L1", TRUE_RANGE)], initial=(5.0, 3.0, 0.3))
    res = track(motion, levels=(0.0,), window=2)
    assert np.flatnonzero(~res.status[0]).tolist() == [7] and res.info["restarts"] == [[8]]
    assert res.truth_inside()[0, 8:].all() and np.isfinite(res.box_sides()[0, 11:]).all()


def test_an_empty_step_is_undone():
    """A robot known within [3, 7] x [1, 5] (truth (5, 3)) reads its range to (0, 0) as 4 m at
    t = 3.1 s, then truly at 3.4 s, in the same step. Before the contradiction is found, the first
    range narrows the robot's node at 3.0 s (step 6) backwards through the motion relation to
    x <= 3.98; the step found empty is undone, so step 6 keeps the fixed point of its own data, with
    restarts or without (without, that box was once left narrowed and missed the truth: a hunt's
    find, the guarantee's range ends before the empty step either way)."""
    motion = _still_robot([{"x": 0, "y": 0}, {"x": 10, "y": 0}],
                          [(3.1, "L0", 4.0), (3.4, "L0", TRUE_RANGE), (4.0, "L1", TRUE_RANGE), (5.0, "L0", TRUE_RANGE)],
                          initial=({"interval": [3, 7]}, {"interval": [1, 5]}, 0.3))
    res = track(motion, levels=(0.0,), window=3)
    assert np.flatnonzero(~res.status[0]).tolist() == [7]
    assert res.truth_inside()[0, :7].all() and res.poses["x"].hi[0, 6, 0] > 7.0
    still = track(motion, levels=(0.0,), window=3, restart=False)
    assert still.status[0, :7].all() and not still.status[0, 7:].any()
    assert still.truth_inside()[0, :7].all() and still.poses["x"].hi[0, 6, 0] > 7.0


@pytest.mark.parametrize("unit", ["measurement", "episode"])
def test_without_restart_the_steps_before_an_empty_one_keep_their_boxes_with_outliers(unit):
    """With outliers and no restart, a step whose every variant is empty (two gross misreads in
    step 7, one outlier allowed) set its whole window's variables to nan: the steps before it,
    whose data hold the truth, were reported empty too (a hunt's find)."""
    ok = [(t, lm, TRUE_RANGE) for t in (0.2, 0.7, 1.2, 1.7, 2.2, 2.7, 3.2) for lm in ("L0", "L1")]
    motion = _still_robot([{"x": 0, "y": 0}, {"x": 10, "y": 0}], ok + [(3.1, "L0", 30.0), (3.15, "L1", 30.0)])
    res = track(motion, levels=(0.0, 0.5), window=2, outliers=1, outlier_unit=unit, restart=False, threads=1)
    assert res.status[:, :7].all() and not res.status[:, 7:].any()
    assert res.truth_inside()[:, :7].all()


def _spanned_still_robot(late_misread, span, second_misread=False):
    """A robot standing at (3, 4) between crisp landmarks (0, 0) and (10, 0), 1 s steps: a right
    range at 0.5 s, a misread at 2.5 s (step 3 empty, a restart at 4), and with ``late_misread`` a
    right and a wrong range at 10.5 s, after the restart; with ``span``, an odometry span from
    t = 1 s (step 1's node) to 10 s (step 10), which crosses the restart."""
    iv = lambda a, b: {"interval": [a, b]}  # noqa: E731
    meas = [{"t": 0.5, "from": 0, "to": "L0", "distance": iv(4.99, 5.01)},
            {"t": 2.5, "from": 0, "to": "L0", "distance": iv(7.5, 7.6)}]
    meas += [{"t": 1.5, "from": 0, "to": "L0", "distance": iv(4.99, 5.01)},  # two right, two wrong: q = 1 is not enough
             {"t": 2.6, "from": 0, "to": "L0", "distance": iv(7.5, 7.6)}] if second_misread else []
    meas += [{"t": 10.5, "from": 0, "to": "L0", "distance": iv(4.99, 5.01)},
             {"t": 10.5, "from": 0, "to": "L1", "distance": iv(4.99, 5.01)}] if late_misread else []  # truth 8.06
    d = {"format": "fuzzloc-motion/1", "n": 1, "meta": {"dt": 1.0}, "landmarks": [{"x": 0.0, "y": 0.0}, {"x": 10.0, "y": 0.0}],
         "odometry": [{"t": 0.0, "robot": 0, "v": iv(0.0, 0.001), "omega": iv(-0.001, 0.001)}], "measurements": meas,
         "truth": {"t": [0.0, 12.0], "x": [[3.0], [3.0]], "y": [[4.0], [4.0]], "heading": [[0.0], [0.0]]}}
    if span:
        d["spans"] = [{"robot": 0, "t0": 1.0, "t1": 10.0, "turn": iv(-0.01, 0.01), "sweep": iv(-0.01, 0.01),
                       "advance": iv(0.0, 0.02)}]
    return parse_motion(d)


@pytest.mark.parametrize("outliers", [0, 1])
def test_a_span_crossing_a_restart_leaves_the_boxes_before_it_alone(outliers):
    """A span from a node before an empty step to one after it belonged to the new run: the restart
    set its start node (step 1's box) free, and the new run narrowed it from its own data, so a
    misread after the restart moved the truth out of step 1's box, whose steps' data held it (a
    guarantee hunt's find, also on MRCLAM Dataset 7 from +300 s). Such a span is now left out of the
    new run: the boxes before the empty step are those of a run without it."""
    late = outliers == 0  # with one outlier tolerated, the late wrong range is left out by the hull itself
    spanned = track(_spanned_still_robot(late, True, outliers > 0), levels=(0.0,), window=10, outliers=outliers, threads=1)
    plain = track(_spanned_still_robot(late, False, outliers > 0), levels=(0.0,), window=10, outliers=outliers, threads=1)
    assert np.flatnonzero(~spanned.status[0]).tolist() == [3] and spanned.info["restarts"] == [[4]]
    assert spanned.truth_inside()[0, :3, 0].all()
    for key in ("x", "y"):
        np.testing.assert_array_equal(spanned.poses[key].lo[0, :3], plain.poses[key].lo[0, :3])
        np.testing.assert_array_equal(spanned.poses[key].hi[0, :3], plain.poses[key].hi[0, :3])
    assert np.isfinite(spanned.box_sides()[0, 1])  # the box of step 1, not set free by the restart


def _still_with_span(misread_at):
    """A robot known within 1 cm at (3, 4), standing still (odometry within 1e-5), a span from t = 1
    to 10 s (steps 1 to 10), and one slightly wrong range to a landmark at ``misread_at`` (4.004 ..
    4.02 m, true 4 m): consistent, it moves the boxes it reaches off the truth."""
    iv = lambda a, b: {"interval": [a, b]}  # noqa: E731
    return parse_motion({
        "format": "fuzzloc-motion/1", "n": 1, "meta": {"dt": 1.0},
        "landmarks": [{"x": 3.0, "y": 0.0}, {"x": 0.0, "y": 4.0}],
        "odometry": [{"t": 0.0, "robot": 0, "v": iv(0.0, 1e-5), "omega": iv(-1e-5, 1e-5)}],
        "measurements": [{"t": misread_at, "from": 0, "to": "L0", "distance": iv(4.004, 4.02)}],
        "initial": {"t": 0.0, "x": [iv(2.99, 3.01)], "y": [iv(3.99, 4.01)], "heading": [iv(-1e-3, 1e-3)]},
        "spans": [{"robot": 0, "t0": 1.0, "t1": 10.0, "turn": iv(-1e-4, 1e-4), "sweep": iv(-1e-4, 1e-4),
                   "advance": iv(0.0, 1e-4)}],
        "truth": {"t": [0.0, 25.0], "x": [[3.0], [3.0]], "y": [[4.0], [4.0]], "heading": [[0.0], [0.0]]}})


def test_a_span_extends_the_steps_a_box_depends_on_to_its_end_plus_the_window():
    """The guarantee's range (docs/tracking.md, "The guarantee after a restart"): with window W = 10
    the box of step 1 depends on the steps up to max(1 + W + 1, s_1 + W) = 20, s_1 = 10 the end of
    the span from t = 1 s: the span wakes while its own step is in the window. A misread at step 20
    reaches step 1's box through it, one at step 21 does not (a review's case: the range said 12)."""
    for t, reached in ((19.5, True), (20.5, False)):
        res = track(_still_with_span(t), levels=(0.0,), window=10, threads=1)
        assert res.status[0].all()
        assert bool(res.truth_inside()[0, 1, 0]) is not reached, t


def test_a_span_from_the_empty_step_s_own_node_serves_the_new_run():
    """A span starting at the empty step's node (t = 3 s, step 3) stays in the run restarted at
    step 4: the restart sets that node free, the new run localizes it again (three ranges at
    3.5 s, as at 0.5 s before the misread at 2.5 s), and the span (an advance within 2 cm) carries
    that to step 8, where the loose odometry (0.5 m/s) alone leaves the box metres wide. Left out,
    the box of step 8 would be the latter."""
    iv = lambda a, b: {"interval": [a, b]}  # noqa: E731
    ring = lambda t, to, d: {"t": t, "from": 0, "to": to, "distance": iv(d - 0.01, d + 0.01)}  # noqa: E731

    def motion(span):
        d = {"format": "fuzzloc-motion/1", "n": 1, "meta": {"dt": 1.0},
             "landmarks": [{"x": 0.0, "y": 0.0}, {"x": 10.0, "y": 0.0}, {"x": 0.0, "y": 10.0}],
             "odometry": [{"t": 0.0, "robot": 0, "v": iv(0.0, 0.5), "omega": iv(-0.1, 0.1)}],
             "measurements": [ring(0.5, "L0", 5.0), ring(0.5, "L1", 65 ** 0.5), ring(0.5, "L2", 45 ** 0.5),
                              {"t": 2.5, "from": 0, "to": "L0", "distance": iv(7.5, 7.6)},
                              ring(3.5, "L0", 5.0), ring(3.5, "L1", 65 ** 0.5), ring(3.5, "L2", 45 ** 0.5)],
             "truth": {"t": [0.0, 12.0], "x": [[3.0], [3.0]], "y": [[4.0], [4.0]], "heading": [[0.0], [0.0]]}}
        if span:
            d["spans"] = [{"robot": 0, "t0": 3.0, "t1": 8.0, "turn": iv(-0.01, 0.01), "sweep": iv(-0.01, 0.01),
                           "advance": iv(0.0, 0.02)}]
        return parse_motion(d)

    spanned, plain = (track(motion(s), levels=(0.0,), window=10, threads=1) for s in (True, False))
    for res in (spanned, plain):
        assert np.flatnonzero(~res.status[0]).tolist() == [3] and res.info["restarts"] == [[4]]
        assert res.truth_inside()[0, 4:, 0].all()
    assert spanned.box_sides()[0, 8, 0] < 1.0 < 4.0 < plain.box_sides()[0, 8, 0]


def test_a_level_is_met_with_the_one_below_only_where_the_data_it_depends_on_are_this_level_s():
    """A robot at (3, 4), two right ranges at 0.5 s and at 2.5 s a range that misses the truth but
    holds the mirror point (3, -4) at r = 0 (not at 0.5). Level 0.5 is found empty at step 3 and
    restarts; level 0 takes the misread in (consistent) and puts the robot at the mirror. Its box of
    step 1 depends on step 3's data, which level 0.5's box of step 1 does not: met with it, level
    0.5 lost the truth at steps 0-2 (a guarantee hunt's find; disjoint boxes made them "empty")."""
    iv = lambda a, b: {"interval": [a, b]}  # noqa: E731
    motion = parse_motion({
        "format": "fuzzloc-motion/1", "n": 1, "meta": {"dt": 1.0},
        "landmarks": [{"x": 0.0, "y": 0.0}, {"x": 10.0, "y": 0.0}, {"x": 3.0, "y": -10.0}],
        "odometry": [{"t": 0.0, "robot": 0, "v": iv(0.0, 0.001), "omega": iv(-0.001, 0.001)}],
        "measurements": [{"t": 0.5, "from": 0, "to": "L0", "distance": iv(4.99, 5.01)},
                         {"t": 0.5, "from": 0, "to": "L1", "distance": iv(8.05, 8.07)},
                         {"t": 2.5, "from": 0, "to": "L2", "distance": {"trap": [5.9, 6.5, 6.6, 7.0]}}],
        "truth": {"t": [0.0, 8.0], "x": [[3.0], [3.0]], "y": [[4.0], [4.0]], "heading": [[0.0], [0.0]]}})
    both = track(motion, levels=(0.0, 0.5), window=10, threads=1)
    alone = track(motion, levels=(0.5,), window=10, threads=1)
    assert both.info["restarts"] == [[], [4]] and not both.truth_inside()[0, :3, 0].any()  # level 0: the mirror
    assert both.status[1, :3].all() and both.truth_inside()[1, :3, 0].all()
    for key in ("x", "y"):
        np.testing.assert_array_equal(both.poses[key].lo[1, :3], alone.poses[key].lo[0, :3])


@pytest.mark.parametrize("shave", [False, True])
def test_motion_links_beside_spans_see_headings_modulo_a_turn(shave):
    """A robot standing still, heading 3.19 rad (beyond pi), its inputs unknown for a second, and a
    span of its turn from 0 to 2 s: the span put a heading on the branch of [-pi, pi], and the plain
    motion link beside it (no node shaved) cut the truth out, [3.10, pi] (a guarantee hunt's find)."""
    iv = lambda a, b: {"interval": [a, b]}  # noqa: E731
    h0 = 3.19
    motion = parse_motion({
        "format": "fuzzloc-motion/1", "n": 1, "meta": {"dt": 1.0},
        "initial": {"t": 0.0, "x": [0.0], "y": [0.0], "heading": [h0]},
        "odometry": [{"t": 1.0, "robot": 0, "v": iv(0.0, 0.01), "omega": iv(0.1, 0.2)}], "measurements": [],
        "truth": {"t": [0.0, 1.0, 2.0, 3.0], "x": [[0.0]] * 4, "y": [[0.0]] * 4, "heading": [[h0], [h0], [h0 + 0.12], [h0 + 0.24]]},
        "spans": [{"robot": 0, "t0": 0.0, "t1": 2.0, "turn": iv(0.11, 0.13)}]})
    res = track(motion, levels=(0.0,), window=10, shave=shave, threads=1)
    assert res.status[0].all() and res.truth_inside()[0, :, 0].all()


def test_a_restart_in_a_robot_frame_leaves_the_robots_unbounded():
    """Without landmarks nothing fixes the frame after a restart: the boxes are unbounded."""
    motion = simulate_motion(3, 30, 0.5, seed=7, rate=3.0, family="tfn", truth_level=1.0)
    bad = _misread(motion, [int(np.argmin(np.abs(motion.meas_t - 6.0)))])
    res = track(bad, levels=(0.0,), window=2)
    k = int(np.argmin(res.status[0]))
    assert 0 < k < 29 and res.status[0, k + 1:].all() and res.frame.startswith("robot")
    assert not np.isfinite(res.box_sides()[0, k + 1:]).any()
    assert res.truth_inside()[0, k + 1:].all()


# ---------------------------------------------------------------- episodes

def test_episodes_against_a_plain_loop():
    rng = np.random.default_rng(3)
    for _ in range(20):
        M = int(rng.integers(1, 40))
        t = np.round(rng.uniform(0, 10, M), 1)
        f, to = rng.integers(0, 3, M), rng.integers(0, 4, M)
        motion = type("M", (), {"meas_t": t, "meas_from": f, "meas_to": to})
        rows = np.sort(rng.choice(M, int(rng.integers(1, M + 1)), replace=False))
        gap = float(rng.choice([0.25, 1.0, 3.0]))
        ids = episodes(motion, rows, gap)
        # the loop: walk each pair's rows in time order, a new episode where the gap is gap or more
        same = {}
        for a, b in itertools.combinations(range(len(rows)), 2):
            ra, rb = rows[a], rows[b]
            if (f[ra], to[ra]) != (f[rb], to[rb]):
                continue
            lo_t, hi_t = sorted((t[ra], t[rb]))
            between = [t[r] for r in rows if (f[r], to[r]) == (f[ra], to[ra]) and lo_t <= t[r] <= hi_t]
            steps = np.diff(sorted(between))
            same[a, b] = bool(np.all(steps < gap))
        for (a, b), together in same.items():
            assert (ids[a] == ids[b]) == together
        assert set(ids.tolist()) == set(range(ids.max() + 1))


def _episode_motion(seed, burst):
    """A small group with landmarks and a burst of ``burst`` misreads of one (robot, landmark)
    pair 0.2 s apart (its other measurements right), and the burst's rows."""
    motion = simulate_motion(2, 16, 0.5, seed=seed, landmarks=2, rate=1.0, family="tfn", truth_level=1.0,
                             initial_spread=0.2, measure=("bearing", "distance"))
    d = json.loads(json.dumps(motion_to_dict(motion)))
    m = next(x for x in d["measurements"] if isinstance(x["to"], str) and 2.5 < x["t"] < 5)
    copies = [dict(m, t=m["t"] + 0.2 * i) for i in range(1, burst)]
    d["measurements"] = sorted(d["measurements"] + copies, key=lambda x: x["t"])
    rows = [i for i, x in enumerate(d["measurements"]) if x["from"] == m["from"] and x["to"] == m["to"]
            and m["t"] - 1e-9 <= x["t"] <= m["t"] + 0.2 * burst]
    return _misread(parse_motion(d), rows), rows


def test_a_burst_is_one_episode():
    """Three misreads of one pair in 0.6 s: one wrong episode, more than one wrong measurement."""
    motion, rows = _episode_motion(11, 3)
    one = track(motion, levels=(0.0,), window=2, outliers=1, outlier_unit="episode")
    assert one.status.all() and one.truth_inside().all() and np.isfinite(one.box_sides()).mean() > 0.5
    assert one.info["outlier_unit"] == "episode" and one.info["episode_gap"] == DEFAULT_EPISODE_GAP
    split = track(motion, levels=(0.0,), window=2, outliers=1, outlier_unit="episode", episode_gap=0.1, restart=False)
    assert not (split.status.all() and split.truth_inside().all())  # 0.2 s apart: three episodes


def test_variants_leave_out_whole_units_against_brute_force():
    """The compiled enumeration (``_units``, ``_next_subset``, ``_leave_out``, as
    ``_hull_of_variants`` calls them) against itertools: every way of choosing q of the window's
    units, each variant leaving out exactly the instances of its units and their companions, and
    everything put back after it."""
    from fuzzloc.engine import tracking
    from fuzzloc.engine.tracking import _leave_out
    from fuzzloc.jit_internal import python_entry

    _next_subset, _units = python_entry(tracking._next_subset), python_entry(tracking._units)

    rng = np.random.default_rng(5)
    for _ in range(60):
        N = int(rng.integers(1, 30))
        group = np.where(rng.random(N) < 0.7, rng.integers(0, 6, N), -1).astype(np.int64)
        companion = np.where(rng.random(N) < 0.3, rng.integers(0, N, N), -1).astype(np.int32)
        inst_step = rng.integers(0, 4, N).astype(np.int32)
        window = np.flatnonzero(rng.random(N) < 0.8).astype(np.int32)  # the engine's types
        meas = window[group[window] >= 0]
        q = int(rng.integers(0, 4))
        order, ptr = _units(meas, group)
        m = len(ptr) - 1
        qq = min(q, m)
        skip, step_of = np.zeros(N, np.uint8), inst_step.copy()
        seen, c, more = [], np.arange(qq), True
        while more:
            _leave_out(skip, step_of, inst_step, meas, order, ptr, c, companion, True)
            out = set(np.flatnonzero(skip).tolist())
            assert all(step_of[w] == -1 for w in out)
            seen.append((frozenset(group[meas[order[ptr[u]]]] for u in c), out))
            _leave_out(skip, step_of, inst_step, meas, order, ptr, c, companion, False)
            assert not skip.any() and (step_of == inst_step).all()
            more = qq > 0 and _next_subset(c, m)
        units = sorted(set(group[meas].tolist()))
        expect = []
        for combo in itertools.combinations(units, qq):
            ws = [int(w) for w in meas if group[w] in combo]
            expect.append((frozenset(combo), set(ws) | {int(companion[w]) for w in ws if companion[w] >= 0}))
        assert sorted(seen, key=lambda x: sorted(x[0])) == sorted(expect, key=lambda x: sorted(x[0]))


@pytest.mark.parametrize("seed", [11, 12, 13, 14])
def test_bursts_left_out_by_episode_keep_the_truth(seed):
    """A burst of 2-4 misreads of one pair 0.2 s apart: with ``outliers=1`` by episode every step
    is consistent with the truth inside, at every window; the same budget by measurement is not
    enough."""
    burst = 2 + seed % 3
    motion, _ = _episode_motion(seed, burst)
    for window in (0, 2, None):
        res = track(motion, levels=(0.0, 0.5), window=window, outliers=1, outlier_unit="episode")
        assert res.status.all() and res.truth_inside().all(), (seed, window)
    each = track(motion, levels=(0.0,), window=2, outliers=1, restart=False)
    assert not (each.status.all() and each.truth_inside().all())


# ---------------------------------------------------------------- result, CLI, figure

def _restarted():
    motion, t_bad, window, levels = _moving_group(1)
    return motion, track(motion, levels=levels[:2], window=window)


def test_result_with_empty_steps_round_trip():
    _, res = _restarted()
    assert (~res.status).any() and res.status[:, -1].all()
    d = json.loads(json.dumps(res.to_dict()))
    assert d["format"] == "fuzzloc-track/1" and "empty" in d["status"][0] and d["info"]["restart"] is True
    back = TrackResult.from_dict(d)
    np.testing.assert_array_equal(back.status, res.status)
    assert back.info["restarts"] == res.info["restarts"]
    for k in ("x", "y", "heading"):
        np.testing.assert_array_equal(back.poses[k].lo, res.poses[k].lo)
        np.testing.assert_array_equal(back.poses[k].hi, res.poses[k].hi)
    np.testing.assert_array_equal(back.truth_inside(), res.truth_inside())


def test_empty_spans_show_one_step():
    t = np.arange(6) * 0.5
    spans = _empty_spans(t, np.array([False, True, False, False, True, True]))
    np.testing.assert_allclose(spans, [[0.25, 0.5], [1.75, 1.0]])
    assert _empty_spans(t, np.zeros(6, bool)).shape == (0, 2)


def test_figure_marks_empty_steps_and_restarts(tmp_path):
    _, res = _restarted()
    fig = track_figure(res)
    ax = fig.axes[1]
    k = int(np.argmin(res.status[0]))
    t = res.times - res.times[0]
    bars = [c for c in ax.collections if type(c).__name__ in ("BrokenBarHCollection", "PolyCollection")
            and c.get_label() == "level empty"]
    assert len(bars) == 1
    x = bars[0].get_paths()[0].vertices[:, 0]
    assert x.min() < t[k] < x.max() and x.max() - x.min() > 0
    lines = [c for c in ax.collections if c.get_label() == "restart"]
    assert len(lines) == 1 and np.isclose(lines[0].get_segments()[0][0, 0], t[k + 1])
    assert "EMPTY at 1 steps, 1 restarts" in ax.get_title()
    track_figure(res, tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 1000


def test_cli_restart_and_episode_flags(tmp_path):
    motion, _ = _restarted()
    path = tmp_path / "m.json"
    save_motion(motion, path)
    out = tmp_path / "t.json"
    def run(*a):
        return CliRunner().invoke(main, ["track", str(path), "--levels", "0", "--window", "2", *a])

    r = run("--out", str(out))
    assert r.exit_code == 1 and "1 restart after an empty step" in r.output, r.output  # some step empty: exit 1
    assert json.loads(out.read_text())["info"]["restarts"] != [[]]
    r = run("--no-restart", "--out", str(out))
    assert r.exit_code == 1 and "restart after" not in r.output
    assert json.loads(out.read_text())["info"]["restart"] is False
    r = run("--outliers", "1", "--outlier-unit", "episode", "--episode-gap", "0.5", "--out", str(out))
    assert "1 episode outlier(s) per window" in r.output, r.output
    assert json.loads(out.read_text())["info"]["episode_gap"] == 0.5
    for bad in (["--outlier-unit", "pair"], ["--episode-gap", "0"], ["--episode-gap", "soon"]):
        r = run(*bad)
        assert r.exit_code == 2 and bad[0] in r.output and "Traceback" not in r.output, r.output


def test_cli_default_episode_gap_is_the_library_one():
    from fuzzloc.cli_track import track_cmd

    opt = next(p for p in track_cmd.params if p.name == "episode_gap")
    assert opt.default == DEFAULT_EPISODE_GAP


def test_bad_outlier_unit_and_gap():
    motion = simulate_motion(2, 5, 0.5, seed=1, family="tfn")
    with pytest.raises(ValueError, match="outlier unit"):
        track(motion, levels=(0.0,), outlier_unit="pair")
    with pytest.raises(ValueError, match="episode gap"):
        track(motion, levels=(0.0,), episode_gap=0.0)
