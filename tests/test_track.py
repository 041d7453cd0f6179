"""Tracking keeps the truth: random moving groups, prediction alone, outliers, results and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from fuzzloc.cli import main
from fuzzloc.io.motion import motion_to_dict, save_motion
from fuzzloc.io.motion_read import parse_motion
from fuzzloc.simulate_motion import simulate_motion
from fuzzloc.track import track
from fuzzloc.track_result import TrackResult

GROUPS = 300


def _group(seed):
    """A random moving group and the tracking options to try on it."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 11))
    steps = int(rng.integers(20, 201))
    family = str(rng.choice(["gfn", "tfn"]))
    truth_level = float(rng.choice([0.3, 0.6, 0.9]))  # at 1 a tfn core is one float, the truth rounded
    kinds = [("bearing", "distance"), ("azimuth", "distance"), ("bearing",), ("distance",),
             ("azimuth", "bearing", "distance")][int(rng.integers(5))]
    motion = simulate_motion(
        n, steps, float(rng.choice([0.2, 0.5, 1.0])), seed=seed, landmarks=int(rng.choice([0, 0, 2, 5])),
        measure=kinds, rate=float(rng.uniform(0.05, 1.5)) * 10 / (n * steps) ** 0.5,
        odometry_rate=float(rng.choice([0.5, 2.0, 5.0])), async_odometry=bool(rng.random() < 0.5),
        speed_spread=float(rng.uniform(0.0, 0.1)), turn_spread=float(rng.uniform(0.0, 0.1)),
        angle_spread=float(rng.uniform(0.01, 0.1)), distance_spread=float(rng.uniform(0.01, 0.1)),
        landmark_spread=float(rng.choice([0.0, 0.2])), initial_spread=None if rng.random() < 0.6 else 0.3,
        family=family, truth_level=truth_level, drop=float(rng.uniform(0, 0.5)), silent=float(rng.uniform(0, 0.5)))
    low = 0.0 if family == "tfn" else 0.02
    levels = sorted({low, round(truth_level / 2, 3), truth_level})
    window = [0, 3, 10, None][int(rng.integers(4))]
    return motion, levels, window, truth_level


@pytest.mark.parametrize("chunk", range(10))
def test_random_moving_groups_keep_the_truth(chunk):
    """300 groups (2-10 robots, 20-200 steps, steps without measurements, landmarks or not, every
    measurement kind, filter to smoother): every true pose in its box at every step and level up
    to the truth level."""
    finite = []
    for seed in range(chunk, GROUPS, 10):
        motion, levels, window, truth_level = _group(seed)
        res = track(motion, levels=levels, window=window)
        finite.append(np.isfinite(res.box_sides()[0]).mean())
        inside = res.truth_inside()
        upto = np.asarray(levels) <= truth_level
        assert res.status[upto].all(), (seed, "a level holding the truth was found empty")
        lost = np.argwhere(~inside[upto])
        assert not len(lost), (seed, f"truth lost at (level, step, robot) {lost[:5].tolist()}")
    assert np.mean(finite) > 0.5  # most boxes are bounded: the test is not won by unbounded boxes


def test_prediction_alone_keeps_the_truth_over_1000_steps():
    motion = simulate_motion(3, 1000, 0.1, seed=5, rate=0.0, initial_spread=0.05, silent=1.0, family="tfn",
                             speed_spread=0.05, turn_spread=0.02, truth_level=1.0)
    assert len(motion.meas_t) == 0
    res = track(motion, levels=(0.0, 0.5, 1.0), window=0)
    assert res.frame == "world" and res.truth_inside().all()
    sides = res.box_sides()
    assert np.all(np.isfinite(sides)) and np.all(np.diff(sides[0].max(axis=1)) >= -1e-9)  # uncertainty only grows
    assert np.all(sides[2] <= sides[0] + 1e-12)  # nested levels


def test_the_smoother_is_at_least_as_tight_as_the_filter():
    motion = simulate_motion(4, 60, 0.5, seed=3, landmarks=3, rate=1.0, family="tfn", truth_level=1.0)
    sides = {w: track(motion, levels=(0.0,), window=w, rtol=1e-9).box_sides()[0] for w in (0, 5, None)}
    for a, b in ((5, 0), (None, 5)):
        fin = np.isfinite(sides[b])
        assert np.all(sides[a][fin] <= sides[b][fin] * (1 + 1e-6) + 1e-9)
    assert np.sum(sides[None][np.isfinite(sides[None])]) < 0.99 * np.sum(sides[0][np.isfinite(sides[0])])


def _with_outliers(motion, rows, offset):
    """The same motion with the bearings of ``rows`` moved by ``offset`` (gross misreads)."""
    d = json.loads(json.dumps(motion_to_dict(motion)))
    for r in rows:
        b = d["measurements"][r]["bearing"]
        key = next(iter(b))
        b[key] = [p + offset for p in b[key]] if key != "gfn" else [b[key][0] + offset] + b[key][1:]
    return parse_motion(d)


def test_outliers_are_tolerated():
    motion = simulate_motion(3, 40, 0.5, seed=8, landmarks=3, rate=3.0, family="tfn", truth_level=1.0)
    rows = np.flatnonzero(np.isin(np.arange(len(motion.meas_t)), [len(motion.meas_t) // 4, 3 * len(motion.meas_t) // 4]))
    bad = _with_outliers(motion, rows, 2.5)
    plain = track(bad, levels=(0.0,), window=3)
    assert not (plain.status.all() and plain.truth_inside().all())  # the misreads do harm without a budget
    relaxed = track(bad, levels=(0.0,), window=3, outliers=1)
    assert relaxed.status.all() and relaxed.truth_inside().all()
    assert np.isfinite(relaxed.box_sides()).mean() > 0.5


def test_a_run_of_too_many_variants_is_refused_before_it_starts(tmp_path):
    """Hunt I: --outliers 50 on a window of a real recording ran silently for ever (C(m, 50) variants
    a step); the busiest window is counted ahead, as localize counts its variants."""
    import re
    from math import comb

    motion = simulate_motion(3, 12, 0.5, seed=8, landmarks=2, rate=2.0, family="tfn")
    with pytest.raises(ValueError, match=r"outliers: leaving 2 of the \d+ measurements of the window of step \d+ \(t = [\d.]+\) out "
                                         r"takes [\d,]+ variants, above the limit of 1 "):
        track(motion, levels=(0.5,), window=3, outliers=2, max_variants=1)
    m = int(re.search(r"of the (\d+) measurements", _refusal(motion, window=3)).group(1))
    wider = re.search(r"of the (\d+) measurements", _refusal(motion, window=6))
    assert int(wider.group(1)) >= m  # a longer window holds more
    track(motion, levels=(0.5,), window=3, outliers=2, max_variants=comb(m, 2))  # the limit itself is allowed
    with pytest.raises(ValueError, match="above the limit of"):
        track(motion, levels=(0.5,), window=3, outliers=2, max_variants=comb(m, 2) - 1)
    path = tmp_path / "m.json"
    save_motion(motion, path)
    r = CliRunner().invoke(main, ["track", str(path), "--outliers", "50", "--max-variants", "3", "-q"])
    assert r.exit_code == 2 and "m.json: outliers: leaving 50 of the" in r.output and "--max-variants" in r.output
    r = CliRunner().invoke(main, ["track", str(path), "--max-variants", "3", "-q"])
    assert r.exit_code == 2 and "--max-variants" in r.output


def _refusal(motion, window):
    with pytest.raises(ValueError) as info:
        track(motion, levels=(0.5,), window=window, outliers=2, max_variants=1)
    return str(info.value)


def test_frame_of_a_group_without_landmarks():
    motion = simulate_motion(3, 20, 0.5, seed=2, measure=("bearing", "distance"), rate=2.0, family="tfn")
    res = track(motion, levels=(0.0,), window=2, reference=1)
    assert res.frame.startswith("robot 1 at t=")
    for k in ("x", "y", "heading"):
        assert res.poses[k].lo[0, 0, 1] == 0.0 == res.poses[k].hi[0, 0, 1]
    assert res.truth_inside().all()


def test_result_round_trip(tmp_path):
    motion = simulate_motion(3, 15, 0.5, seed=4, landmarks=2, rate=1.0, family="tfn")
    res = track(motion, levels=(0.0, 0.5), window=2)
    d = json.loads(json.dumps(res.to_dict()))
    assert d["format"] == "fuzzloc-track/1" and len(d["status"]) == 2 and len(d["times"]) == len(res.times)
    back = TrackResult.from_dict(d)
    for k in ("x", "y", "heading"):
        np.testing.assert_array_equal(back.poses[k].lo, res.poses[k].lo)
        np.testing.assert_array_equal(back.poses[k].hi, res.poses[k].hi)
    np.testing.assert_array_equal(back.truth_inside(), res.truth_inside())


def test_an_inconsistent_run_is_reported_empty_per_level():
    """Robot 0 measured 50 m from robot 1 while odometry keeps them 1 m apart: empty, not a crash."""
    motion = parse_motion({
        "format": "fuzzloc-motion/1", "n": 2, "meta": {"dt": 0.5},
        "initial": {"t": 0.0, "x": [0.0, 1.0], "y": [0.0, 0.0], "heading": [0.0, 0.0]},
        "odometry": [{"t": 0.0, "robot": r, "v": 0.0, "omega": 0.0} for r in (0, 1)],
        "measurements": [{"t": 1.0, "from": 0, "to": 1, "distance": {"tfn": [49, 50, 51]}}]})
    res = track(motion, levels=(0.0, 0.5), window=2)
    assert not res.status[:, -1].any() and res.status[:, 0].all()


def test_cli_track(tmp_path):
    motion = simulate_motion(3, 20, 0.5, seed=6, landmarks=2, rate=1.0, family="tfn")
    path = tmp_path / "m.json"
    save_motion(motion, path)
    out = tmp_path / "t.json"
    r = CliRunner().invoke(main, ["track", str(path), "--levels", "0,0.5", "--window", "3", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "truth inside" in r.output and json.loads(out.read_text())["format"] == "fuzzloc-track/1"
    r = CliRunner().invoke(main, ["track", str(path), "--levels", "0", "--no-shave"])
    assert r.exit_code == 0 and "truth inside" in r.output, r.output
    r = CliRunner().invoke(main, ["track", str(path), "--window", "soon"])
    assert r.exit_code == 2 and "--window" in r.output
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "fuzzloc-motion/1", "n": 2, "odometry": [{"t": 0, "robot": 5, "v": 1, "omega": 0}]}))
    r = CliRunner().invoke(main, ["track", str(bad)])
    assert r.exit_code == 2 and "bad.json" in r.output and "Traceback" not in r.output


def test_the_public_api_tracks_as_the_docs_write_it():
    """``fuzzloc.track(motion, ...)`` (docs/tracking.md) is the tracker, returning a TrackResult."""
    import fuzzloc

    m = fuzzloc.simulate_motion(2, 3, 0.5, landmarks=2, seed=3)
    res = fuzzloc.track(m, levels=(0.2, 0.5), window=2)
    assert fuzzloc.track is track and isinstance(res, fuzzloc.TrackResult)
    again = track(m, levels=(0.2, 0.5), window=2).to_dict()
    assert {k: v for k, v in res.to_dict().items() if k != "info"} == {k: v for k, v in again.items() if k != "info"}


def test_truth_inside_allows_the_rounding_of_large_headings():
    """A heading arc 1e5 rad along (a robot that spun for hours) and a true heading on the branch
    near 0, inside the arc by less than an ulp of 1e5 (1.5e-11 rad): the difference and the
    reduction modulo 2π round by ulps of 1e5, which a fixed 1e-12 rad did not cover (it read
    outside); a truth 1e-8 rad outside still reads outside."""
    import mpmath

    from fuzzloc.intervals import IntervalArray
    from fuzzloc.track_result import TrackResult, TrackTruth

    mpmath.mp.prec = 300
    times, z = np.array([0.0]), np.zeros((1, 1))
    for c in (1e5, 3.3e5):
        lo, hi = c - 1e-10, c + 1e-10
        k = int(c / (2 * np.pi))
        poses = {"x": IntervalArray(z[None] - 1, z[None] + 1), "y": IntervalArray(z[None] - 1, z[None] + 1),
                 "heading": IntervalArray(np.full((1, 1, 1), lo), np.full((1, 1, 1), hi))}
        for off, inside in ((0.0, True), (-1e-8, False)):
            target = mpmath.mpf(lo) + off - 2 * mpmath.pi * k  # the arc's low end (or below it), k turns back
            t0 = float(target)
            if (mpmath.mpf(t0) < target) == inside:  # inside: the double at or above it; outside: at or below
                t0 = float(np.nextafter(t0, np.inf if inside else -np.inf))
            truth = TrackTruth(times, z, z, np.full((1, 1), t0))
            res = TrackResult(times, np.array([0.0]), "world", poses, np.ones((1, 1), bool), truth)
            assert bool(res.truth_inside()[0, 0, 0]) is inside, (c, off, t0)
