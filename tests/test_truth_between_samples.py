"""The truth between its own sample times (MotionTruth.judged_at): a robot driving an arc is
within the sagitta of the chord, and a tracked step between two truth samples is judged with it."""

import numpy as np
import pytest

import fuzzloc
from fuzzloc.io.motion import MotionTruth
from fuzzloc.track import track


def _arc(t, v, w, x0=3.0, y0=-2.0, th0=0.4):
    """Exact poses of a robot with constant speed v and turn rate w (the paper's model, eq. 1)."""
    th = th0 + w * t
    if w == 0:
        return x0 + v * t * np.cos(th0), y0 + v * t * np.sin(th0), th
    return x0 + v / w * (np.sin(th) - np.sin(th0)), y0 - v / w * (np.cos(th) - np.cos(th0)), th


@pytest.mark.parametrize("v, w", [(1.0, 0.0), (1.0, 0.3), (2.0, -1.5), (0.5, 3.0), (1.0, -6.0)])
def test_an_arc_lies_within_the_sagitta_of_its_chord(v, w):
    t = np.array([0.0, 0.5, 1.0])  # |w| 0.5 <= pi: each step's turn is told apart
    x, y, th = _arc(t, v, w)
    truth = MotionTruth(t, x[:, None], y[:, None], th[:, None])
    q = np.linspace(0.0, 1.0, 401)
    got = truth.judged_at(q)
    ex, ey, eth = _arc(q, v, w)
    off = np.hypot(got["x"][:, 0] - ex, got["y"][:, 0] - ey)
    assert np.all(off <= got["slack"][:, 0])
    assert np.allclose(got["heading"][:, 0], eth, rtol=0, atol=1e-12)
    at_samples = np.isin(q, t)
    assert np.all(got["slack"][at_samples, 0] == 0) and np.all(off[at_samples] == 0)
    if w != 0:  # the bound is the arc's own sagitta: tight at the middle of each step
        mid = np.isin(q, [0.25, 0.75])
        assert np.all(got["slack"][mid, 0] <= 1.0001 * off[mid] + 1e-12)


def test_a_turn_beyond_half_a_turn_between_samples_is_not_judged():
    t = np.array([0.0, 1.0, 2.0])
    x, y, th = _arc(t, 1.0, 4.0)  # 4 rad a step: a turn or headings modulo 2 pi, no telling which
    truth = MotionTruth(t, x[:, None], y[:, None], th[:, None])
    got = truth.judged_at([0.0, 0.5, 1.0, 1.5, 2.0])
    assert np.isnan(got["x"][[1, 3], 0]).all() and np.isfinite(got["x"][[0, 2, 4], 0]).all()


def test_a_step_between_the_truths_samples_keeps_a_truth_the_boxes_hold():
    """Tracked at a quarter of the recording's step: 177 of 324 robot-steps read as lost before
    (the chord's point, 4 mm off a box the exact arc lies in); none now, and a box moved off the
    truth by more than the slack still reads as lost."""
    m = fuzzloc.simulate_motion(2, 20, 1.0, seed=3, landmarks=2, measure=("bearing", "distance"), omega_range=(-2.0, 2.0),
                                truth_level=0.5, speed_spread=1e-4, turn_spread=1e-4, angle_spread=1e-4,
                                distance_spread=1e-4, distance_floor=1e-4)
    res = track(m, levels=(0.0, 0.5), window=2, dt=0.25)
    known = res.truth_known()
    assert known.all() and res.status.all()
    assert res.truth_inside().all()
    between = ~np.isin(res.times, m.truth.t)
    assert between.sum() >= 50 and (res.truth.slack[between] > 0).all()
    X = res.poses["x"]
    shift = 2 * (X.hi - X.lo) + 2 * res.truth.slack[None] + 1e-6
    res.poses["x"] = fuzzloc.intervals.IntervalArray(X.lo + shift, X.hi + shift)
    assert not res.truth_inside()[:, between].any()
