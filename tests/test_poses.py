"""Poses: the true pose of every robot stays inside its enclosure at every level."""

import json
import math

import numpy as np
import pytest

import fuzzloc
from fuzzloc import intervals as I
from fuzzloc.regions import paving
from fuzzloc.simulate import simulate, truth_contained
from fuzzloc.solve import localize

LEVELS = (0.2, 0.5)


def _pose_inside(res, l):
    t = res.truth_in_frame()
    X, Y = res.poses["x"].cuts[l], res.poses["y"].cuts[l]
    ok = I.contains(X, t["x"]) & I.contains(Y, t["y"])
    if "heading" in res.poses and t["heading"] is not None:
        H = res.poses["heading"].cuts[l]
        k = np.round((I.midpoint(H) - t["heading"]) / (2 * np.pi))
        k = np.where(np.isfinite(k), k, 0)
        h = t["heading"] + 2 * np.pi * k
        ok &= (H.lo <= h + 1e-12) & (h - 1e-12 <= H.hi)
    return ok


CASES = [
    (("az", "dist", "azdist"), ("azimuth", "distance")),
    (("br", "dist", "brdist"), ("bearing", "distance")),
    (("dist",), ("distance",)),
    (("az", "br", "dist"), ("azimuth", "bearing", "distance")),
]


@pytest.mark.parametrize("case", range(len(CASES)))
def test_true_poses_inside_enclosures(case):
    constraints, measure = CASES[case]
    for seed in range(60):
        rng = np.random.default_rng(500 + seed)
        n = int(rng.integers(3, 13))
        sc = simulate(n, seed=seed, measure=measure, truth_level=0.5, drop=float(rng.choice([0.0, 0.2])),
                      angle_spread=float(rng.choice([0.02, 0.08])), distance_spread=float(rng.choice([0.02, 0.08])))
        ref = int(rng.integers(0, n))
        res = localize(sc, constraints, levels=LEVELS, reference=ref, max_sweeps=200)
        assert res.status == ["ok", "ok"], (seed, res.status)
        for l in range(len(LEVELS)):
            ok = _pose_inside(res, l)
            assert ok.all(), f"seed {seed}, n={n}, ref={ref}, {constraints}: robots {np.flatnonzero(~ok)} lost at r={LEVELS[l]}"
        # The matrices contracted jointly with the poses still hold the truth.
        assert truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()}).all()


def test_poses_bounded_and_shrink_with_level():
    sc = fuzzloc.load_scenario("examples/paper-example-4.json")
    res = localize(sc, ("az", "dist", "azdist"), levels=(0.2, 0.4, 0.6, 0.8))
    w = res.poses["x"].cuts.hi - res.poses["x"].cuts.lo
    assert np.isfinite(w).all()
    means = w.mean(axis=1)
    assert (np.diff(means) < 0).all()
    # Reference at the origin, exactly.
    assert res.poses["x"].cuts.lo[:, 0].tolist() == [0.0] * 4 == res.poses["x"].cuts.hi[:, 0].tolist()


def test_joint_fixed_point_tightens_positions():
    """Matrix contractors and poses together give boxes no wider than the poses alone."""
    sc = fuzzloc.load_scenario("examples/paper-example-4.json")
    alone = localize(sc, ("az",), levels=(0.3,), pose_matrices=("azimuth", "distance"))
    joint = localize(sc, ("az", "dist", "azdist"), levels=(0.3,))
    wa = (alone.poses["x"].cuts.hi - alone.poses["x"].cuts.lo).sum()
    wj = (joint.poses["x"].cuts.hi - joint.poses["x"].cuts.lo).sum()
    assert wj <= wa


def test_paving_encloses_truth_and_is_finer_than_the_box():
    sc = simulate(6, seed=11, measure=("azimuth", "distance"), truth_level=0.5)
    res = localize(sc, levels=(0.3,))
    t = res.truth_in_frame()
    for robot in range(1, 6):
        bx, by = paving(res, robot, 0, depth=6)
        inside = (bx.lo <= t["x"][robot]) & (t["x"][robot] <= bx.hi) & (by.lo <= t["y"][robot]) & (t["y"][robot] <= by.hi)
        assert inside.any(), robot
        X, Y = res.poses["x"].cuts[0, robot], res.poses["y"].cuts[0, robot]
        area = float(np.sum((bx.hi - bx.lo) * (by.hi - by.lo)))
        assert area <= float((X.hi - X.lo) * (Y.hi - Y.lo)) * (1 + 1e-9)


def test_membership_of_points():
    sc = simulate(5, seed=2, measure=("azimuth", "distance"), truth_level=0.5)
    res = localize(sc, levels=(0.2, 0.4, 0.5))
    t = res.truth_in_frame()
    # The truth has membership >= 0.5 (every cut up to 0.5 holds it); a far point has 0.
    assert res.membership(3, t["x"][3], t["y"][3]) >= 0.5
    assert res.membership(3, t["x"][3] + 1e4, t["y"][3]) == 0.0
    grid = res.membership(3, np.linspace(-100, 100, 7)[:, None], np.linspace(-100, 100, 5)[None, :])
    assert grid.shape == (7, 5) and ((grid >= 0) & (grid <= 0.5)).all()


def test_result_json_roundtrip_with_poses(tmp_path):
    sc = simulate(4, seed=1, measure=("bearing", "distance"))
    res = localize(sc, ("br", "dist", "brdist"), levels=(0.2, 0.4))
    d = res.to_dict()
    assert d["poses"]["frame"] == "reference" and d["poses"]["reference"] == 0
    assert np.array(d["poses"]["x"]["lo"], dtype=float).shape == (2, 4)
    back = fuzzloc.Result.from_dict(json.loads(json.dumps(d)))
    assert np.array_equal(back.poses["heading"].cuts.lo, res.poses["heading"].cuts.lo)
    assert np.array_equal(back.matrices["distance"].cuts.hi, res.matrices["distance"].cuts.hi)


def test_direction_cone_narrows_an_arc_across_the_cut():
    """The reference engine's direction relation, as the compiled one's: a box across atan2's cut
    (dx < 0, dy of both signs) narrows an arc around ±π as its mirror box narrows the arc around 0,
    and keeps the direction of every point of the box (exact: the box's corners and samples)."""
    from fuzzloc.poses import _cone

    dx, dy = I.interval([-10.0], [-9.0]), I.interval([-0.1], [0.1])  # one pair
    spread = np.arctan(0.1 / 9.0)
    rnd = np.random.default_rng(5)
    xs = np.concatenate([rnd.uniform(-10, -9, 200), [-10, -10, -9, -9]])
    ys = np.concatenate([rnd.uniform(-0.1, 0.1, 200), [-0.1, 0.1, -0.1, 0.1]])
    # Arcs up to 4π and beyond (an arc beyond three turns is kept whole).
    for lo, hi in ((-3.3, -2.9), (2.9, 3.5), (-3.3 + 2 * np.pi, -2.9 + 2 * np.pi), (-0.2 - np.pi, 0.3 + np.pi), (-9.0, 9.3), (-20.0, 3.0)):
        _, _, out = _cone(dx, dy, I.interval([lo], [hi]), east_first=False, origin=np.array([False]))
        if hi - lo < np.pi:  # an arc holding one representative of the box's directions: narrowed to it
            centre = np.pi * np.round((lo + hi) / 2 / np.pi)
            assert centre - spread - 1e-9 <= out.lo and out.hi <= centre + spread + 1e-9, (lo, hi, out)
        for turns in range(-2, 3):  # every representative of every point's direction within the arc stays
            a = np.arctan2(ys, xs) + 2 * np.pi * turns
            a = a[(lo <= a) & (a <= hi)]
            assert ((out.lo <= a) & (a <= out.hi)).all(), (lo, hi, out, turns)
    # The mirror box, around 0, narrows alike.
    _, _, out = _cone(-dx, dy, I.interval([-0.2], [0.3]), east_first=False, origin=np.array([False]))
    assert -spread - 1e-9 <= out.lo and out.hi <= spread + 1e-9, out


@pytest.mark.parametrize("pose_matrices", [("distance",), ("bearing",), ("azimuth",), ("bearing", "distance"),
                                           ("azimuth", "distance"), ("azimuth", "bearing")])
def test_poses_from_some_of_the_matrices_keep_the_truth(pose_matrices):
    """``pose_matrices`` fixes the frame; the other matrices' pair relations do not hold in it. The
    reference engine applied them all (the level emptied: a bearing relation in the mirrorable
    "distances" frame, an azimuth one in a turned frame), and so did the regions of a result."""
    for seed in range(3):
        sc = simulate(4, seed=seed, angle_spread=0.05, distance_spread=0.05, truth_level=0.5)  # every matrix
        for constraints in (("az", "dist"), ("br", "dist", "brdist"), ("az", "br", "dist", "azdist")):
            widths = []
            for engine in ("reference", "compiled"):
                res = localize(sc, constraints, levels=LEVELS, pose_matrices=pose_matrices, engine=engine, rtol=1e-9)
                label = (seed, constraints, pose_matrices, engine)
                assert res.ok_levels.all() and res.truth_kept().all(), label
                t = res.truth_in_frame()
                for i in range(sc.n):  # the truth's membership: at least the level it is kept at
                    assert res.membership(i, t["x"][i], t["y"][i]) >= LEVELS[-1], (label, i)
                widths.append(sum(float(np.nansum(np.minimum(f.cuts.hi - f.cuts.lo, 1e6))) for f in res.poses.values()))
            assert abs(widths[1] - widths[0]) <= 1e-6 * widths[0] + 1e-9, (seed, constraints, widths)


def test_the_distances_frame_takes_the_exact_side_of_its_gauge_robot():
    """Regression (guarantee audit, seed 9278): in the frame of distances alone the truth is mirrored
    when the gauge robot ``b`` lies below the axis through ``a``; that was read from its rounded y,
    -2.6e-18, where the exact one is +1e-20 / |d_a|: the mirror image of the truth (robot 2 at
    y = -0.0224), a false loss wherever the boxes hold one image only. Now decided in rationals."""
    from fractions import Fraction

    from fuzzloc.scenario_read import parse_scenario

    x = [0.006462894446950362, 0.019388683340851087, 0.038777366681702174, 0.012925788893900725]
    y = [0.011194061546072788, 0.03358218463821836, 0.022388123092145575, 0.022388123092145575]
    pairs = [(0, 2), (0, 3), (1, 0), (2, 1), (3, 0), (3, 2)]
    d = {"format": "fuzzloc-scenario/1", "n": 4, "truth": {"x": x, "y": y},
         "measurements": [{"from": i, "to": j, "distance": {"interval": [math.hypot(x[j] - x[i], y[j] - y[i]) * (1 - 1e-9),
                                                                         math.hypot(x[j] - x[i], y[j] - y[i]) * (1 + 1e-9)]}}
                          for i, j in pairs]}
    res = localize(parse_scenario(d), constraints=("dist",), levels=(0.0,), reference=3)
    assert res.frame == "distances"
    r, a, b = 3, 0, 1  # the reference and the gauge robots
    cross = ((Fraction(x[a]) - Fraction(x[r])) * (Fraction(y[b]) - Fraction(y[r]))
             - (Fraction(y[a]) - Fraction(y[r])) * (Fraction(x[b]) - Fraction(x[r])))
    assert cross > 0 and res.truth_in_frame()["y"][b] < 0  # the rounded y of b on the other side
    assert res.truth_in_frame()["y"][2] > 0.02  # not mirrored


def test_the_distances_frame_with_its_axis_robot_at_the_reference_keeps_b_above_the_axis():
    """Regression (regions audit): with robot ``a`` at the reference's place the frame's rotation is
    free and no rotation was made, so robot ``b`` below the axis was the truth read as lost
    (``robots_outside``, ``truth_kept``, "TRUTH LOST" on the command line) where every box held its
    mirror image. ``b``'s own offset now decides the mirror."""
    from fuzzloc.scenario_read import parse_scenario

    x, y = [0.0, 0.0, 10.0, 5.0], [0.0, 0.0, -3.0, 9.0]
    pairs = [(i, j) for i in range(4) for j in range(4) if i != j]
    d = {"format": "fuzzloc-scenario/1", "n": 4, "truth": {"x": x, "y": y},
         "measurements": [{"from": i, "to": j, "distance": {"tfn": [max(h - 0.25, 0.0), h, h + 0.25]}}
                          for i, j in pairs for h in [math.hypot(x[j] - x[i], y[j] - y[i])]]}
    res = localize(parse_scenario(d), constraints=("dist",), levels=(0.0, 0.5), reference=0)
    assert res.frame == "distances" and list(res.status) == ["ok", "ok"]
    t = res.truth_in_frame()
    assert t["y"][2] == 3.0 and t["y"][3] == -9.0  # b = 2 mirrored above the axis, and robot 3 with it
    assert res.truth_kept().all() and all(len(res.robots_outside(level)) == 0 for level in range(2))
    assert all(res.membership(i, t["x"][i], t["y"][i]) >= 0.5 for i in range(4))
