"""Pavings: outer approximations of the robots' regions (the truth is never dropped), batched
over every robot and level, never looser than the one-robot-at-a-time pavings they replace."""

import dataclasses
import json

import numpy as np
import pytest

from fuzzloc.contractors import empty_levels
from fuzzloc.fuzzy import FuzzyArray
from fuzzloc.intervals import IntervalArray
from fuzzloc.poses import PoseContractor
from fuzzloc.regions import Paving, feasible, paving, pavings, point_membership
from fuzzloc.simulate import simulate
from fuzzloc.solve import localize

LEVELS = (0.2, 0.5)  # both at or below the truth level: every cut holds the truth

CASES = [
    (("az", "dist", "azdist"), ("azimuth", "distance")),
    (("br", "dist", "brdist"), ("bearing", "distance")),
    (("dist",), ("distance",)),
    (("az", "br", "dist"), ("azimuth", "bearing", "distance")),
    (("az",), ("azimuth",)),
    (("br", "dist"), ("bearing", "distance")),
]


def _group(seed, case, n=None, reference=None):
    constraints, measure = CASES[case]
    rng = np.random.default_rng(700 + seed)
    n = int(rng.integers(3, 8)) if n is None else n
    sc = simulate(n, seed=seed, measure=measure, truth_level=0.5, drop=float(rng.choice([0.0, 0.2])),
                  angle_spread=float(rng.choice([0.02, 0.08])), distance_spread=float(rng.choice([0.02, 0.08])))
    ref = int(rng.integers(0, n)) if reference is None else reference
    return localize(sc, constraints, levels=LEVELS, reference=ref, max_sweeps=200)


def _inside(bx, by, x, y):
    """Whether the point lies in some box (closed)."""
    return bool(np.any((bx.lo <= x) & (x <= bx.hi) & (by.lo <= y) & (y <= by.hi)))


# ---------------------------------------------------------------- the one-robot-at-a-time reference


def _old_feasible(result, level, robot, bx, by, passes=2):
    """The test before batching: the pose contractor on the whole box of every candidate."""
    m = bx.shape[0]
    idx = np.full(m, level)
    box = {}
    for k, f in result.matrices.items():
        if k in ("azimuth", "bearing", "distance"):
            box[k] = IntervalArray.wrap(f.cuts.lo[idx], f.cuts.hi[idx], check=False)
    for k, f in result.poses.items():
        lo, hi = f.cuts.lo[idx], f.cuts.hi[idx]
        if k == "x":
            lo[:, robot], hi[:, robot] = bx.lo, bx.hi
        elif k == "y":
            lo[:, robot], hi[:, robot] = by.lo, by.hi
        box[k] = IntervalArray.wrap(lo, hi, check=False)
    ctc = PoseContractor([k for k in ("azimuth", "bearing", "distance") if k in box])
    for _ in range(passes):
        box = ctc.contract(box)
    return ~empty_levels(box)


def _old_paving(result, robot, level, depth):
    X, Y = result.poses["x"].cuts[level, robot], result.poses["y"].cuts[level, robot]
    bx = IntervalArray(np.atleast_1d(X.lo), np.atleast_1d(X.hi))
    by = IntervalArray(np.atleast_1d(Y.lo), np.atleast_1d(Y.hi))
    for _ in range(depth):
        wide_x = (bx.hi - bx.lo) >= (by.hi - by.lo)
        mx, my = 0.5 * (bx.lo + bx.hi), 0.5 * (by.lo + by.hi)
        lo_x = np.concatenate([bx.lo, np.where(wide_x, mx, bx.lo)])
        hi_x = np.concatenate([np.where(wide_x, mx, bx.hi), bx.hi])
        lo_y = np.concatenate([by.lo, np.where(wide_x, by.lo, my)])
        hi_y = np.concatenate([np.where(wide_x, by.hi, my), by.hi])
        bx, by = IntervalArray.wrap(lo_x, hi_x, check=False), IntervalArray.wrap(lo_y, hi_y, check=False)
        keep = _old_feasible(result, level, robot, bx, by)
        bx, by = bx[keep], by[keep]
    return bx, by


def _box_set(bx, by):
    return set(zip(bx.lo.tolist(), bx.hi.tolist(), by.lo.tolist(), by.hi.tolist()))


# ---------------------------------------------------------------- the guarantee


@pytest.mark.parametrize("passes", [1, 2])  # 1: the figure's (plot._PAVING_PASSES)
@pytest.mark.parametrize("case", range(len(CASES)))
def test_pavings_keep_the_true_positions(case, passes):
    """On random simulated groups, every robot's true position lies in a kept box of its
    paving at every level (both levels are at most the truth level)."""
    checked = 0
    for seed in range(6):
        res = _group(seed, case)
        if res.status != ["ok", "ok"]:
            continue
        t = res.truth_in_frame()
        pv = pavings(res, depth=5, passes=passes)
        n = len(t["x"])
        for level in range(len(LEVELS)):
            for robot in range(n):
                bx, by = pv.boxes(robot, level)
                assert _inside(bx, by, t["x"][robot], t["y"][robot]), (seed, CASES[case][0], robot, level)
                checked += 1
    assert checked > 0


@pytest.mark.parametrize("case", [0, 1])
def test_pavings_deep_keep_the_truth_and_shrink(case):
    """Deeper pavings of a larger group: the truth kept, and the kept area well below the box's."""
    res = _group(3, case, n=9, reference=0)
    assert res.status == ["ok", "ok"]
    t = res.truth_in_frame()
    pv = pavings(res, depth=9)
    X, Y = res.poses["x"].cuts, res.poses["y"].cuts
    shrunk = 0
    for level in range(len(LEVELS)):
        for robot in range(1, 9):
            bx, by = pv.boxes(robot, level)
            assert _inside(bx, by, t["x"][robot], t["y"][robot]), (robot, level)
            area = float(np.sum((bx.hi - bx.lo) * (by.hi - by.lo)))
            box_area = float((X.hi[level, robot] - X.lo[level, robot]) * (Y.hi[level, robot] - Y.lo[level, robot]))
            assert area <= box_area * (1 + 1e-9)
            shrunk += area < 0.9 * box_area
    assert shrunk > 0


def test_membership_of_the_truth():
    res = _group(1, 0, n=6, reference=0)
    t = res.truth_in_frame()
    for robot in range(6):
        assert point_membership(res, robot, t["x"][robot], t["y"][robot]) >= 0.5
    far = point_membership(res, 2, t["x"][2] + 1e4, t["y"][2])
    assert far == 0.0


# ---------------------------------------------------------------- never looser than before


@pytest.mark.parametrize("case", range(4))
def test_batched_pavings_inside_the_one_robot_pavings(case):
    """Every box of a batched paving is a box of the one-robot-at-a-time paving (the same
    bisections, tested at least as strictly): the batched union lies inside the old one."""
    compared = 0
    for seed in range(2):
        res = _group(40 + seed, case, n=5)
        if res.status != ["ok", "ok"]:
            continue
        pv = pavings(res, depth=4)
        for level in range(len(LEVELS)):
            for robot in range(5):
                new = _box_set(*pv.boxes(robot, level))
                old = _box_set(*_old_paving(res, robot, level, 4))
                assert new <= old, (seed, robot, level, len(new - old))
                compared += 1
    assert compared > 0


def test_batched_feasible_equals_one_robot_calls():
    res = _group(2, 0, n=5, reference=0)
    rng = np.random.default_rng(5)
    X, Y = res.poses["x"].cuts, res.poses["y"].cuts
    robots = rng.integers(1, 5, 40)
    levels = rng.integers(0, 2, 40)
    u, v = rng.random(40), rng.random(40)
    xl = X.lo[levels, robots] + u * (X.hi[levels, robots] - X.lo[levels, robots])
    yl = Y.lo[levels, robots] + v * (Y.hi[levels, robots] - Y.lo[levels, robots])
    bx, by = IntervalArray(xl, xl + 1.0), IntervalArray(yl, yl + 1.0)
    together = feasible(res, levels, robots, bx, by)
    for k in range(40):
        alone = feasible(res, levels[k], robots[k], bx[k:k + 1], by[k:k + 1])
        assert alone[0] == together[k]


# ---------------------------------------------------------------- the API


def test_paving_matches_pavings_and_keeps_the_api():
    res = _group(4, 0, n=5, reference=0)
    pv = pavings(res, depth=5)
    assert isinstance(pv, Paving) and len(pv) == len(pv.level) == pv.x.shape[0] == pv.y.shape[0]
    assert np.all(np.diff(pv.level * 10 + pv.robot) >= 0)  # sorted by level, then robot
    for robot, level in ((1, 0), (3, 1)):
        bx, by = paving(res, robot, level, depth=5)
        cx, cy = pv.boxes(robot, level)
        assert _box_set(bx, by) == _box_set(cx, cy)
    # The reference robot is a point: not split, one box.
    bx, by = paving(res, 0, 0, depth=5)
    assert bx.shape == (1,) and bx.lo[0] == bx.hi[0] == 0.0 and by.lo[0] == by.hi[0] == 0.0
    # depth 0: the position box itself.
    bx, by = paving(res, 2, 1, depth=0)
    X, Y = res.poses["x"].cuts, res.poses["y"].cuts
    assert (bx.lo[0], bx.hi[0], by.lo[0], by.hi[0]) == (X.lo[1, 2], X.hi[1, 2], Y.lo[1, 2], Y.hi[1, 2])
    # max_boxes: a region stops before it would exceed it.
    bx, _ = paving(res, 2, 0, depth=12, max_boxes=50)
    assert 0 < bx.shape[0] <= 50
    # Subsets of robots and levels.
    sub = pavings(res, robots=[2, 4], levels=[1], depth=3)
    assert set(sub.robot.tolist()) == {2, 4} and set(sub.level.tolist()) == {1}


def test_unbounded_and_inconsistent_regions_are_returned_as_they_are():
    res = _group(4, 0, n=5, reference=0)
    X = res.poses["x"].cuts
    lo = X.lo.copy()
    lo[:, 3] = -np.inf  # robot 3 unbounded
    poses = dict(res.poses, x=FuzzyArray(res.levels, IntervalArray(lo, X.hi)))
    odd = dataclasses.replace(res, poses=poses, status=["ok", "empty"])
    pv = pavings(odd, depth=4)
    bx, _ = pv.boxes(3, 0)
    assert bx.shape == (1,) and bx.lo[0] == -np.inf and bx.hi[0] == X.hi[0, 3]
    bx, _ = pv.boxes(2, 1)  # a level reported empty: not paved
    assert bx.shape == (1,) and (bx.lo[0], bx.hi[0]) == (X.lo[1, 2], X.hi[1, 2])
    t = res.truth_in_frame()
    bx, by = pv.boxes(2, 0)
    assert bx.shape[0] > 1 and _inside(bx, by, t["x"][2], t["y"][2])


def test_sparse_result_paves_like_its_dense_view():
    sc = simulate(32, seed=3, measure=("azimuth", "distance"), truth_level=0.5, sensing_range=40.0)
    res = localize(sc, ("az", "dist", "azdist"), levels=(0.3,))
    if getattr(res, "pairs", None) is None or not hasattr(res, "dense_view"):
        pytest.skip("results hold full matrices here")
    a = pavings(res, robots=[1, 2, 3], depth=4)
    b = pavings(res.dense_view(), robots=[1, 2, 3], depth=4)
    assert np.array_equal(a.x.lo, b.x.lo) and np.array_equal(a.x.hi, b.x.hi)
    assert np.array_equal(a.y.lo, b.y.lo) and np.array_equal(a.y.hi, b.y.hi)
    t = res.truth_in_frame()
    for robot in (1, 2, 3):
        assert _inside(*a.boxes(robot, 0), t["x"][robot], t["y"][robot])


@pytest.mark.parametrize("passes", [1, 2, 3])
@pytest.mark.parametrize("measure", [("bearing", "distance"), ("azimuth", "distance")])
def test_tests_on_the_robots_they_reach_give_the_same_bounds(monkeypatch, measure, passes):
    """A test of `passes` passes reads and writes only the robots within `passes` pairs of its
    robot (region_batches): the copies restricted to them, in batches of nearby robots, pave to
    the last bit as the copies of the whole group, one batch of everything (hunt J: a figure of
    1000 robots took minutes, its copies and heading sines over every robot of every box)."""
    from fuzzloc import regions
    from fuzzloc.region_relations import Relations

    sc = simulate(60, seed=5, measure=measure, truth_level=0.5, sensing_range=5.0, size=20.0)
    res = localize(sc, levels=(0.2, 0.5))
    rel = Relations(res)
    assert len(rel.reach([0], passes)) < rel.n  # the restriction is at work here
    X, Y = res.poses["x"].cuts, res.poses["y"].cuts  # points over robot 7's box at the lower level
    points = np.meshgrid(np.linspace(X.lo[0, 7], X.hi[0, 7], 15), np.linspace(Y.lo[0, 7], Y.hi[0, 7], 15))
    monkeypatch.setattr(regions, "_BATCH_ENTRIES", 1 << 12)  # batches of a few robots each
    batches = list(regions._batches(rel, np.arange(2 * rel.n), np.tile(np.arange(rel.n), 2), 8, passes))
    assert len(batches) > 4 and min(len(r) for _, r in batches) < rel.n
    batched, membership = pavings(res, depth=3, passes=passes), point_membership(res, 7, *points)
    monkeypatch.setattr(Relations, "restricted", lambda self, robots: (self, np.arange(self.n)))
    monkeypatch.setattr(regions, "_batches", lambda rel, sel, gr, boxes, passes: [(sel, np.arange(rel.n))])
    whole = pavings(res, depth=3, passes=passes)
    assert len(whole) < 8 * 2 * rel.n  # the tests dropped boxes
    for k in ("level", "robot"):
        assert np.array_equal(getattr(batched, k), getattr(whole, k))
    for k in ("x", "y"):
        assert np.array_equal(getattr(batched, k).lo, getattr(whole, k).lo)
        assert np.array_equal(getattr(batched, k).hi, getattr(whole, k).hi)
    assert np.array_equal(membership, point_membership(res, 7, *points))


def test_a_region_proven_empty_has_no_box_and_is_no_error():
    """Review K: a consistent level whose paving proves a region empty (the contractors' fixed
    point did not see it) raised 'not in this paving'; it has no box."""
    res = localize(simulate(5, seed=28, truth_level=0.3, measure=("bearing", "distance")),
                   levels=tuple(np.round(np.linspace(0.3, 1.0, 15), 3)))
    pv = pavings(res, depth=10)
    counts = {(r, l): len(pv.boxes(r, l)[0]) for r in range(5) for l in range(len(res.levels))}
    assert sum(counts.values()) == len(pv) and 0 in counts.values()
    assert len(paving(res, 4, 3)[0]) == counts[(4, 3)]


def test_a_level_with_an_empty_robot_paves_alike_in_any_batches(monkeypatch):
    """Review K: with a robot's box empty at a level marked ok (a result file edited by hand), a
    region's boxes depended on whether its batch's copies held that robot."""
    from fuzzloc import regions
    from fuzzloc.result_file import parse_result

    d = localize(simulate(60, seed=6, measure=("bearing", "distance"), sensing_range=22, size=100),
                 levels=(0.2, 0.5)).to_dict()
    d["poses"]["x"]["lo"][0][5], d["poses"]["x"]["hi"][0][5] = 1e4, 1e4 + 1  # robot 5 far from its pairs' reach
    d["poses"]["x"]["lo"][1][5], d["poses"]["x"]["hi"][1][5] = 1e4 + 0.25, 1e4 + 0.75  # (the cuts still nested)
    bad = parse_result(json.loads(json.dumps(d)))
    whole = pavings(bad, depth=3, passes=1)
    monkeypatch.setattr(regions, "_BATCH_ENTRIES", 1 << 12)
    small = pavings(bad, depth=3, passes=1)
    assert not (whole.level == 0).any()  # the level holds no solution: no region has a box there
    for k in ("level", "robot"):
        assert np.array_equal(getattr(whole, k), getattr(small, k))
    assert np.array_equal(whole.x.lo, small.x.lo) and np.array_equal(whole.y.hi, small.y.hi)


def test_the_balls_of_the_measurement_graph():
    from fuzzloc.region_batches import ball, spatial_order

    # a path 0 - 1 - 2 - 3 - 4 and a lone robot 5; each robot's pairs, as region_relations.Relations has them
    ei, ej = np.array([0, 1, 2, 3]), np.array([1, 2, 3, 4])
    ends = np.concatenate([ei, ej])
    order = np.argsort(ends, kind="stable")
    star_pairs = np.concatenate([np.arange(4), np.arange(4)])[order]
    star_ptr = np.concatenate([[0], np.cumsum(np.bincount(ends, minlength=6))])
    assert ball(star_ptr, star_pairs, ei, ej, np.array([0]), 0).tolist() == [0]
    assert ball(star_ptr, star_pairs, ei, ej, np.array([0]), 2).tolist() == [0, 1, 2]
    assert ball(star_ptr, star_pairs, ei, ej, np.array([4, 0]), 1).tolist() == [0, 1, 3, 4]
    assert ball(star_ptr, star_pairs, ei, ej, np.array([5]), 3).tolist() == [5]
    assert ball(star_ptr, star_pairs, ei, ej, np.array([2]), 9).tolist() == [0, 1, 2, 3, 4]
    # nearby points close in the order; points with no finite centre last
    x = np.array([0.0, 10.0, 0.1, np.nan, 10.1, 5.0])
    y = np.array([0.0, 10.0, 0.1, 1.0, 10.1, np.inf])
    o = spatial_order(x, y).tolist()
    assert abs(o.index(0) - o.index(2)) == 1 and abs(o.index(1) - o.index(4)) == 1 and o[-2:] == [3, 5]


# ---------------------------------------------------------------- the figure


def test_a_figure_names_the_robots_of_a_group_that_is_not_too_large(monkeypatch):
    from fuzzloc import plot

    res = localize(simulate(4, seed=2, measure=("azimuth", "distance"), truth_level=0.5), levels=(0.2,))
    names = lambda: sorted(t.get_text() for t in plot.localization_frame(res).ax.texts)  # noqa: E731
    assert names() == ["R1", "R2", "R3", "R4"]
    monkeypatch.setattr(plot, "LABELS_MAX", 3)  # hunt J: 1000 names took 2.7 s to draw, a blot
    assert names() == []


@pytest.mark.parametrize("depth", [0, 3])
def test_localization_figure_writes_a_png(tmp_path, depth):
    from matplotlib.collections import PolyCollection

    from fuzzloc.plot import localization_figure

    res = _group(5, 1, n=5, reference=0)
    fig = localization_figure(res, paving_depth=depth)
    boxes = [c for c in fig.axes[0].collections if isinstance(c, PolyCollection)]
    assert len(boxes) == sum(s == "ok" for s in res.status)  # one collection per level
    path = tmp_path / "group.png"
    fig.savefig(path, dpi=60)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_a_figure_says_which_regions_it_cannot_draw():
    """Regions audit: azimuths alone leave every region unbounded (a quadrant), and the figure drew
    the true positions with no region and no word; it names those robots now."""
    from fuzzloc import plot

    res = localize(simulate(6, seed=0, measure=("azimuth",)), levels=(0.2, 0.5))
    texts = [t.get_text() for t in plot.localization_frame(res).ax.texts]
    assert "unbounded regions, not drawn: R2, R3, R4, R5, R6" in texts
    bounded = localize(simulate(4, seed=2, measure=("azimuth", "distance"), truth_level=0.5), levels=(0.2,))
    assert not any("unbounded" in t.get_text() for t in plot.localization_frame(bounded).ax.texts)


def test_a_heading_of_a_robot_with_no_bound_draws_no_wedge_and_no_warning():
    """Regions audit: ``0.5 * (-inf + inf)``, the centre of a box unbounded on every side, warned
    (an error under the suite's filters)."""
    from fuzzloc.plot import localization_frame

    sc = simulate(16, seed=25, measure=("bearing", "distance"), truth_level=0.9, family="gfn",
                  sensing_range=43.43163957922194, drop=0.2)
    res = localize(sc, constraints=("br", "dist", "brdist", "brcos"), levels=(0.05, 0.45, 0.9))
    X = res.poses["x"].cuts
    assert (np.isinf(X.lo[0]) & np.isinf(X.hi[0])).any()  # the case: a robot bound nowhere
    localization_frame(res)


@pytest.mark.parametrize("case", ["paper-example-4", "bearings", "azimuths"])
def test_localization_figure_keeps_its_texts_inside_and_the_colour_bar_beside(case):
    """The fixed layout: every label, tick label and the title lie inside the figure, and the
    colour bar stands right of the (equal-aspect) axes, as tall."""
    import pathlib

    from fuzzloc.plot import localization_figure
    from fuzzloc.scenario_read import load_scenario

    if case == "paper-example-4":
        sc = load_scenario(pathlib.Path(__file__).resolve().parents[1] / "examples" / "paper-example-4.json")
        res = localize(sc, levels=(0.2, 0.6))
    elif case == "bearings":
        res = _group(5, 1, n=6, reference=0)
    else:  # unbounded regions: the note under the title
        res = localize(simulate(6, seed=0, measure=("azimuth",)), levels=(0.2, 0.5))
    fig = localization_figure(res, paving_depth=2)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax, cax = fig.axes[0], fig.axes[1]
    page = fig.bbox
    for a in (ax, cax):  # the drawn tick labels, axis labels and title of each
        e = a.get_tightbbox(renderer)
        assert page.x0 - 1 <= e.x0 and e.x1 <= page.x1 + 1 and page.y0 - 1 <= e.y0 and e.y1 <= page.y1 + 1, (a, e)
    a, c = ax.get_position(), cax.get_position()
    assert c.x0 > a.x1 and c.x1 < 1 and np.isclose(c.y0, a.y0) and np.isclose(c.height, a.height)
