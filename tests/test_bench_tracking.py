"""The helpers of the MRCLAM tracking benchmarks (bench/tracking.py, bench/gtsam_tracking.py,
bench/mrclam_stretches.py): odometry integration, bounds-only motion, the truth report, GTSAM's
coverage arithmetic; and, where the recordings are at hand, the gross misreads they list."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bench.gtsam_tracking import fuzzloc_arrays, gtsam_arrays, metrics, odometry_between
from bench.mrclam_stretches import data_dir, gross_misreads, pooled, truth_report
from bench.tracking import bounds_only
from fuzzloc.intervals import IntervalArray
from fuzzloc.io.motion import motion_to_dict
from fuzzloc.simulate_motion import simulate_motion
from fuzzloc.track_result import TrackResult, TrackTruth


def _integrate(samples, t0, t1, steps=200_000):
    """The pose reached from (0, 0, 0) at ``t0`` at ``t1`` by fine midpoint steps (independent)."""
    t = np.linspace(t0, t1, steps + 1)
    mid = 0.5 * (t[1:] + t[:-1])
    st = np.array([s[0] for s in samples])
    k = np.searchsorted(st, mid, side="right") - 1
    v = np.array([s[1] for s in samples])[k]
    w = np.array([s[2] for s in samples])[k]
    h = np.diff(t)
    th = np.concatenate([[0.0], np.cumsum(w * h)])
    thm = 0.5 * (th[1:] + th[:-1])
    return np.sum(v * h * np.cos(thm)), np.sum(v * h * np.sin(thm)), th[-1]


def test_odometry_between_integrates_arcs_across_samples():
    samples = [(0.0, 0.1, 0.5), (1.0, 0.2, -0.3), (1.7, 0.05, 1.2)]
    node_t = np.array([0.0, 0.3, 1.5, 2.4])
    ot = np.array([s[0] for s in samples])
    v, w = np.array([s[1] for s in samples]), np.array([s[2] for s in samples])
    rel, cov = odometry_between((ot, (v, np.full(3, 0.02)), (w, np.full(3, 0.1))), node_t)
    for k in range(len(node_t) - 1):
        # the relative pose from node k, in its own frame (a sample switch inside a fine step: 1e-6 off)
        np.testing.assert_allclose(rel[k], _integrate(samples, node_t[k], node_t[k + 1]), atol=1e-5)
    assert np.allclose(cov, np.swapaxes(cov, 1, 2))
    assert (np.linalg.eigvalsh(cov) > 0).all()
    # the longer interval, the wider
    assert cov[2, 0, 0] > cov[0, 0, 0] and cov[2, 2, 2] > cov[0, 2, 2]


def test_bounds_only_keeps_times_and_measurements():
    m = simulate_motion(3, 20, 0.5, seed=4, landmarks=2, family="tfn")
    d = motion_to_dict(m)
    b = bounds_only(d, 0.3, 0.8)
    np.testing.assert_array_equal(b.odo_t, m.odo_t)
    np.testing.assert_array_equal(b.odo_robot, m.odo_robot)
    np.testing.assert_array_equal(b.meas_t, m.meas_t)
    v, w = b.odometry_cuts((0.0, 1.0))
    assert np.all(v.lo == -0.3) and np.all(v.hi == 0.3) and np.all(w.lo == -0.8) and np.all(w.hi == 0.8)
    for kind in m.kinds:
        np.testing.assert_array_equal(b.measurement_cuts(kind, (0.0,))[1].lo, m.measurement_cuts(kind, (0.0,))[1].lo)


def _result():
    """2 levels, 4 steps, 2 robots; level 1 empty from step 2; robot 1 unbounded at step 0."""
    S, n = 4, 2
    times = np.arange(S) * 0.5 + 100.0
    tx, ty, th = np.zeros((S, n)), np.zeros((S, n)), np.zeros((S, n))
    tx[3, 1] = np.nan  # truth unknown there
    half = np.array([[0.5, 1.0], [0.2, 2.0], [0.3, 0.4], [1.0, 1.0]])
    lo, hi = -np.stack([half, half]), np.stack([half, half])
    lo[:, 0, 1], hi[:, 0, 1] = -np.inf, np.inf
    lo[0, 1, 0] = 0.1  # truth outside at level 0, step 1, robot 0
    status = np.array([[True] * 4, [True, True, False, False]])
    lo[1, 2:], hi[1, 2:] = np.nan, np.nan
    poses = {"x": IntervalArray(lo, hi), "y": IntervalArray(lo.copy(), hi.copy()),
             "heading": IntervalArray(np.full((2, S, n), -1.0), np.full((2, S, n), 1.0))}
    return TrackResult(times, np.array([0.0, 0.5]), "world", poses, status, TrackTruth(times, tx, ty, th))


def test_truth_report_counts_known_truth_and_empty_levels():
    rep = truth_report(_result(), origin=90.0)
    assert rep["robot_steps"] == 7
    assert rep["inside"][0] == pytest.approx(6 / 7)
    assert rep["inside"][1] == pytest.approx(4 / 7)  # empty steps hold nothing
    assert rep["all_inside_steps"][0] == pytest.approx(2 / 3)  # steps 0, 2 (step 3 has an unknown truth)
    assert rep["ok"] == [4, 2]
    assert rep["first_empty"] == [None, pytest.approx(11.0)]
    assert rep["unbounded"] == pytest.approx(1 / 8)
    # larger sides at level 0: 1, inf; 0.1 (robot 0 at step 1 is 0.1..0.2 both ways), 4; 0.6, 0.8; 2, 2
    assert rep["side_median"] == pytest.approx(1.0)
    assert rep["side_p90"] == math.inf
    rows = [dict(rep, seconds=1.0), dict(rep, seconds=2.0)]
    p = pooled(rows, [np.array([1.0, 2.0]), np.array([3.0, np.inf])])
    assert p["robot_steps"] == 14 and p["seconds"] == 3.0 and p["stretches_empty"] == [0, 2]
    assert p["side_p90"] == math.inf and p["unbounded"] == 0.25


def test_fuzzloc_rows_of_the_side_by_side():
    res = _result()
    m0, m1 = metrics(fuzzloc_arrays(res, 0)), metrics(fuzzloc_arrays(res, 1))
    assert m0["inside"] == pytest.approx(6 / 7) and m0["reported"] == 1.0
    assert m1["inside"] == pytest.approx(4 / 7) and m1["inside_reported"] == 1.0 and m1["reported"] == 0.5
    assert "inflate_98" not in m0
    # box centres: 0 but at level 0 step 1 robot 0 (0.15, 0.15); the unbounded box left out
    assert m0["rmse"] == pytest.approx(math.sqrt(2 * 0.15 ** 2 / 6))


def test_gtsam_coverage_arithmetic():
    S, n = 3, 2
    mu = np.zeros((S, n, 2))
    cov = np.tile(np.diag([1.0, 4.0]), (S, n, 1, 1))
    tx = np.array([[2.9, 0.0], [3.1, 0.0], [0.0, np.nan]])
    ty = np.array([[0.0, 5.9], [0.0, 6.1], [0.0, 0.0]])
    m = metrics(gtsam_arrays(mu, cov, tx, ty))
    assert m["robot_steps"] == 5
    assert m["inside"] == pytest.approx(3 / 5)  # 2.9 sigma, 2.95 sigma, 0 in; 3.1, 3.05 out
    assert m["inside_reported"] == m["inside"]  # GTSAM reports every step
    assert m["all_inside_steps"] == pytest.approx(1 / 2)
    assert m["side_median"] == pytest.approx(12.0)  # 2 x 3 x 2
    assert m["inflate_98"] > 3.05 / 3 and m["inflate_98"] <= 3.1 / 3
    assert m["rmse"] == pytest.approx(math.sqrt((2.9 ** 2 + 5.9 ** 2 + 3.1 ** 2 + 6.1 ** 2) / 5))


@pytest.mark.skipif(data_dir() is None, reason="the MRCLAM recordings are not at hand ($FUZZLOC_MRCLAM or ../shared/data/real/mrclam)")
def test_gross_misreads_of_the_stretches():
    from fuzzloc.io.mrclam_files import read_dataset

    d6 = read_dataset(data_dir() / "MRCLAM_Dataset6")
    assert gross_misreads(d6, 250.0, 60.0) == (0, 4)
    assert gross_misreads(d6, 150.0, 60.0) == (1, 0)
    assert gross_misreads(d6, 100.0, 60.0) == (0, 0)
