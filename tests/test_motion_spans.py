"""Spans of a motion file (turn, sweep, advance over a span of time): validation, round trip, and the
tracker keeping the truth with them on random moving groups."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from fuzzloc.cli import main
from fuzzloc.io.motion import MotionError, motion_to_dict
from fuzzloc.io.motion_read import parse_motion
from fuzzloc.simulate_motion import simulate_motion
from fuzzloc.track import track

GROUPS = 60


def _base(spans):
    return {"format": "fuzzloc-motion/1", "n": 2, "meta": {"dt": 0.5},
            "odometry": [{"t": 0.0, "robot": r, "v": {"tfn": [0.9, 1.0, 1.1]}, "omega": 0.0} for r in (0, 1)],
            "measurements": [{"t": 1.0, "from": 0, "to": 1, "distance": 2.0}], "spans": spans}


GOOD = {"robot": 1, "t0": 0.0, "t1": 2.0, "turn": {"tfn": [-0.1, 0.0, 0.1]}, "sweep": {"interval": [-0.1, 0.1]},
        "advance": {"trap": [1.8, 1.9, 2.1, 2.2]}}


def test_spans_round_trip():
    m = parse_motion(_base([GOOD, {"robot": 0, "t0": 0.5, "t1": 1.5, "turn": 0.0}]))
    assert len(m.spans) == 2 and m.spans.robot.tolist() == [1, 0]
    back = parse_motion(json.loads(json.dumps(motion_to_dict(m))))
    for key in ("robot", "t0", "t1"):
        np.testing.assert_array_equal(getattr(back.spans, key), getattr(m.spans, key))
    for kind in ("turn", "sweep", "advance"):
        (ra, ca), (rb, cb) = m.span_cuts(kind, (0.0, 0.5)), back.span_cuts(kind, (0.0, 0.5))
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(ca.lo, cb.lo)
        np.testing.assert_array_equal(ca.hi, cb.hi)
    assert "spans" not in motion_to_dict(parse_motion({k: v for k, v in _base([]).items() if k != "spans"}))


@pytest.mark.parametrize("span, entry, needle", [
    ({**GOOD, "t1": 0.0}, "spans[0].t1", "is not after t0"),
    ({"robot": 0, "t0": 0.0, "t1": 1.0}, "spans[0]", "has no bound"),
    ({"robot": 0, "t0": 0.0, "t1": 1.0, "advance": 1.0}, "spans[0].sweep", "is required with advance"),
    ({**GOOD, "robot": 2}, "spans[0].robot", "robot index in 0..1"),
    ({**GOOD, "speed": 1.0}, "spans[0].speed", "unknown key"),
    ({**GOOD, "t0": "soon"}, "spans[0].t0", "finite number"),
    ({**GOOD, "turn": {"tfn": [0.1, 0.0, 0.2]}}, "spans[0].turn", "tfn"),
])
def test_bad_spans_name_the_entry(span, entry, needle):
    with pytest.raises(MotionError) as err:
        parse_motion(_base([span]), "run.json")
    assert str(err.value).startswith(f"run.json: {entry}: ") and needle in str(err.value), str(err.value)


def test_cli_bad_spans_exit_2(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_base([{**GOOD, "t1": -1.0}])))
    r = CliRunner().invoke(main, ["track", str(bad)])
    assert r.exit_code == 2 and "bad.json: spans[0].t1" in r.output and "Traceback" not in r.output


def _sums(h, lo, hi):
    """Bounds of the integral of inputs in ``[lo_j, hi_j]`` over segments of durations ``h_j``, of its
    prefix and suffix extremes, each widened outward by far more than their rounding."""
    pre_lo, pre_hi = np.r_[0.0, np.cumsum(h * lo)], np.r_[0.0, np.cumsum(h * hi)]
    tot_lo, tot_hi = pre_lo[-1], pre_hi[-1]
    sweep_lo = min(0.0, pre_lo.min(), (tot_lo - pre_lo).min())
    sweep_hi = max(0.0, pre_hi.max(), (tot_hi - pre_hi).max())
    eps = 1e-9 * (1 + np.abs(h).sum() * (np.abs(lo).max() + np.abs(hi).max()))
    return (tot_lo - eps, tot_hi + eps), (sweep_lo - eps, sweep_hi + eps)


def _trap(outer, inner, shift=0.0):
    """The trapezoid of the cut ``outer`` at level 0 and ``inner`` at level 1 (ends ordered outward:
    the two were widened by different epsilons)."""
    a, b, c, d = outer[0], inner[0], inner[1], outer[1]
    return {"trap": [min(a, b) + shift, b + shift, c + shift, max(c, d) + shift]}


def implied_spans(motion, rng, count, shift=0.0):
    """``count`` random spans whose turn, sweep and advance the odometry's cuts imply (tfn odometry:
    cuts linear in the level, so the trapezoid of the sums at levels 0 and 1 holds the sums at every
    level; the extremes of the sweep are concave in it, above their chord). ``shift`` moves every
    turn (a wrong span)."""
    end = max(motion.t_end, float(motion.truth.t[-1]))
    (v0, w0), (v1, w1) = motion.odometry_cuts((0.0,)), motion.odometry_cuts((1.0,))
    items = []
    for _ in range(count):
        r = int(rng.integers(motion.n))
        own = np.flatnonzero(motion.odo_robot == r)
        ts = motion.odo_t[own]
        ta = float(rng.uniform(ts[0], end))
        tb = float(min(end, ta + rng.uniform(0.2, 6.0)))
        if not tb > ta:
            continue
        cuts = np.r_[ta, ts[(ts > ta) & (ts < tb)], tb]
        h = np.diff(cuts)
        k = own[np.searchsorted(ts, cuts[:-1], side="right") - 1]
        (t0, s0), (t1, s1) = _sums(h, w0.lo[0, k], w0.hi[0, k]), _sums(h, w1.lo[0, k], w1.hi[0, k])
        item = {"robot": r, "t0": ta, "t1": tb, "turn": _trap(t0, t1, shift), "sweep": _trap(s0, s1)}
        if np.all(v0.lo[0, k] >= 0):  # the advance holds the path length of a speed never below 0
            (a0, _), (a1, _) = _sums(h, v0.lo[0, k], v0.hi[0, k]), _sums(h, v1.lo[0, k], v1.hi[0, k])
            item["advance"] = _trap(a0, a1)
        items.append(item)
    return items


def _group(seed):
    rng = np.random.default_rng(1000 + seed)
    n, steps = int(rng.integers(2, 7)), int(rng.integers(20, 121))
    truth_level = float(rng.choice([0.5, 1.0]))
    motion = simulate_motion(
        n, steps, float(rng.choice([0.2, 0.5])), seed=seed, landmarks=int(rng.choice([0, 2, 5])),
        measure=[("bearing", "distance"), ("bearing",), ("distance",)][int(rng.integers(3))],
        rate=float(rng.uniform(0.05, 1.0)) * 10 / (n * steps) ** 0.5, odometry_rate=float(rng.choice([1.0, 4.0])),
        async_odometry=bool(rng.random() < 0.5), v_range=(0.0, 0.8), speed_spread=float(rng.uniform(0.0, 0.1)),
        turn_spread=float(rng.uniform(0.0, 0.1)), family="tfn", truth_level=truth_level, silent=float(rng.uniform(0, 0.5)))
    levels = sorted({0.0, round(truth_level / 2, 3), truth_level})
    return motion, levels, [0, 3, None][int(rng.integers(3))], truth_level, rng


def _with_spans(motion, spans):
    d = motion_to_dict(motion)
    d["spans"] = spans
    return parse_motion(json.loads(json.dumps(d)))


@pytest.mark.parametrize("chunk", range(4))
def test_random_moving_groups_with_spans_keep_the_truth(chunk):
    """60 groups (2-6 robots, 20-120 steps) with 5-40 spans each that their odometry implies: every
    true pose in its box at every step and level up to the truth level. The same spans with their
    turns moved by 0.4 rad lose the truth (or empty a level) in some of them: the spans are used."""
    hurt = 0
    for seed in range(chunk, GROUPS, 4):
        motion, levels, window, truth_level, rng = _group(seed)
        count = int(rng.integers(5, 41))
        state = rng.bit_generator.state
        res = track(_with_spans(motion, implied_spans(motion, rng, count)), levels=levels, window=window)
        upto = np.asarray(levels) <= truth_level
        assert res.status[upto].all(), (seed, "a level holding the truth was found empty")
        lost = np.argwhere(~res.truth_inside()[upto])
        assert not len(lost), (seed, f"truth lost at (level, step, robot) {lost[:5].tolist()}")
        rng.bit_generator.state = state
        wrong = track(_with_spans(motion, implied_spans(motion, rng, count, shift=0.4)), levels=levels[:1], window=window)
        hurt += not (wrong.status.all() and wrong.truth_inside().all())
    assert hurt >= 3


def test_spans_tighten_a_long_dead_reckoning():
    """One robot with loose odometry, no measurements after a known start: spans that bound its turn
    and advance over 2 s narrow its boxes, and keep its truth."""
    motion = simulate_motion(1, 80, 0.5, seed=11, rate=0.0, initial_spread=0.01, silent=1.0, family="tfn",
                             speed_spread=0.3, turn_spread=0.3, truth_level=1.0, v_range=(0.2, 0.5), omega_range=(-0.2, 0.2))
    d = motion_to_dict(motion)
    t, th, x, y = (np.asarray(motion.truth.t), motion.truth.heading[:, 0], motion.truth.x[:, 0], motion.truth.y[:, 0])
    spans = []
    for k in range(0, len(t) - 4, 2):  # tight spans around the truth's own turn and chord over 2 s
        turn = float(th[k + 4] - th[k])
        chord = float(np.hypot(x[k + 4] - x[k], y[k + 4] - y[k]))
        steps = np.diff(th[k:k + 5])
        lo = min(0.0, float(np.min(np.r_[0, np.cumsum(steps)])), float(np.min(turn - np.r_[0, np.cumsum(steps)])))
        hi = max(0.0, float(np.max(np.r_[0, np.cumsum(steps)])), float(np.max(turn - np.r_[0, np.cumsum(steps)])))
        spans.append({"robot": 0, "t0": float(t[k]), "t1": float(t[k + 4]), "turn": {"interval": [turn - 0.02, turn + 0.02]},
                      "sweep": {"interval": [lo - 0.3, hi + 0.3]}, "advance": {"interval": [chord - 0.02, chord * 1.05 + 0.02]}})
    d["spans"] = spans
    plain = track(motion, levels=(0.0,), window=4)
    tight = track(parse_motion(d), levels=(0.0,), window=4)
    assert plain.truth_inside().all() and tight.truth_inside().all()
    a, b = plain.box_sides()[0, 20:, 0], tight.box_sides()[0, 20:, 0]
    assert np.median(b) < 0.7 * np.median(a), (np.median(a), np.median(b))


def _spinning_robot(t1, turn, landmark, odometry_from=20.0, measurements=()):
    """One robot at (1, 2) turning at 0.5 rad/s until t = 20 (v = 0), its odometry from
    ``odometry_from``; one span from t = 2 to ``t1`` with its true turn (every number exact)."""
    T = [k * 0.5 for k in range(49)]
    d = {"format": "fuzzloc-motion/1", "n": 1, "meta": {"dt": 0.5},
         "odometry": [{"t": t, "robot": 0, "v": 0.0, "omega": 0.5 if t < 20.0 else 0.0}
                      for t in (T if odometry_from == 0.0 else [odometry_from])],
         "measurements": list(measurements),
         "spans": [{"robot": 0, "t0": 2.0, "t1": t1, "turn": {"tfn": [turn - 0.1, turn, turn + 0.1]}}],
         "truth": {"t": T, "x": [[1.0]] * len(T), "y": [[2.0]] * len(T), "heading": [[0.5 * min(t, 20.0)] for t in T]}}
    if landmark:  # a landmark and a known initial pose: the world's frame
        d["landmarks"] = [{"x": 0.0, "y": 0.0}, {"x": 3.0, "y": 2.0}]
        d["initial"] = {"t": 0.0, "x": [1.0], "y": [2.0], "heading": [0.0]}
    return parse_motion(d)


@pytest.mark.parametrize("t1, turn", [(8.0, 3.0), (16.0, 7.0)])
@pytest.mark.parametrize("landmark", [False, True])
def test_a_span_across_headings_on_branches_of_their_own_keeps_the_truth(t1, turn, landmark):
    """A tracking hunt: before a robot's first odometry sample each node's heading is set free on a
    branch of its own, and a span compared two such nodes by a plain difference: the truth lost
    (a turn of 3 rad) or both levels found empty (7 rad, beyond a turn). Spans see headings modulo 2π."""
    res = track(_spinning_robot(t1, turn, landmark), levels=(0.0, 0.5), window=None)
    assert res.status.all() and res.truth_inside().all(), (res.status.all(axis=1), res.truth_inside().all(axis=(1, 2)))


@pytest.mark.parametrize("window", [0, 2, None])
def test_a_span_across_a_restart_keeps_the_truth_after_it(window):
    """The same hunt: a misread at t = 10 empties step 20, and the level restarts at 21; the restart
    sets the span's start node free, and the span's plain difference lost the truth from then on.
    One robot at (1, 2), v = 0, ω = 0.5 (crisp), distances to two landmarks."""
    T = [k * 0.5 for k in range(49)]
    marks = [(0.0, 0.0), (4.0, 6.0)]
    meas = [{"t": t, "from": 0, "to": f"L{j}", "distance": {"tfn": [d - 0.1, d, d + 0.1]}}
            for t in (4.0, 12.0, 18.0, 22.0) for j, d in enumerate(np.hypot(x - 1.0, y - 2.0) for x, y in marks)]
    meas.append({"t": 10.0, "from": 0, "to": "L0", "distance": {"tfn": [10.0, 10.5, 11.0]}})  # truth: sqrt(5)
    m = parse_motion({"format": "fuzzloc-motion/1", "n": 1, "meta": {"dt": 0.5},
                      "landmarks": [{"x": x, "y": y} for x, y in marks],
                      "initial": {"t": 0.0, "x": [1.0], "y": [2.0], "heading": [0.0]},
                      "odometry": [{"t": 0.0, "robot": 0, "v": 0.0, "omega": 0.5}], "measurements": meas,
                      "spans": [{"robot": 0, "t0": 2.0, "t1": 16.0, "turn": {"tfn": [6.9, 7.0, 7.1]}}],
                      "truth": {"t": T, "x": [[1.0]] * len(T), "y": [[2.0]] * len(T), "heading": [[0.5 * t] for t in T]}})
    res = track(m, levels=(0.0, 0.5), window=window, shave=False)
    assert res.info["restarts"] == [[21], [21]], res.info["restarts"]  # both levels
    after = np.arange(21, len(res.times))
    assert res.status[:, after].all() and res.truth_inside()[:, after, 0].all(), window


@pytest.mark.parametrize("modular", [False, True])
def test_a_meet_of_levels_found_empty_is_an_empty_step(modular):
    """Disjoint boxes at two levels (inconsistent levels: only another defect makes them) were met
    into nan (modular) or crossed bounds at an ok step; that step is now empty at the upper level."""
    from fuzzloc.track_assemble import _meet_upwards

    L, S, n = 2, 3, 2
    poses = {k: (np.zeros((L, S, n)), np.ones((L, S, n))) for k in ("x", "y", "heading")}
    poses["heading"][0][1, 1, 0], poses["heading"][1][1, 1, 0] = 2.0, 3.0  # level 1, step 1, robot 0: [2, 3] vs [0, 1]
    status, seg = np.ones((L, S), bool), np.zeros((L, S), np.int64)
    _meet_upwards(poses, status, seg, modular, np.arange(S) + 2)  # every step's box depends on two more
    assert status.tolist() == [[True, True, True], [True, False, True]]
    assert np.isnan(poses["x"][0][1, 1]).all() and (poses["x"][0][1, [0, 2]] == 0).all()
