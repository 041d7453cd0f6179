"""The locality layout of a sparse group's tables (``fuzzloc.engine.locality``).

The layout renumbers the variables and sorts each relation's instances; it must hold the same
instances over the same variables, give every box back as it came, and reach the reference
engine's fixed point like the plain layout. Groups above ``LOCALITY_MIN_INSTANCES`` are slow
to test, so the threshold is lowered here to put small sparse groups through the layout.
"""

import numpy as np
import pytest

import fuzzloc.engine.problem as P
from fuzzloc.engine.locality import robot_order
from fuzzloc.pairs import Pairs
from fuzzloc.simulate import simulate
from fuzzloc.solve import initial_box
from test_engine_differential import CONSTRAINT_SETS, _compare, _scenario  # tests/ is on sys.path

CONSTRAINTS = ("az", "dist", "azdist")


@pytest.fixture
def layout(monkeypatch):
    """Every sparse group laid out for locality, the tables built afresh."""
    monkeypatch.setattr(P, "LOCALITY_MIN_INSTANCES", 0)
    P._CACHE.clear()
    yield
    P._CACHE.clear()


def _sparse(n=40, seed=3):
    return simulate(n, seed=seed, measure=("azimuth", "distance"), sensing_range=35.0, truth_level=0.5)


def _instances(p):
    """Each block's instances as a sorted list of rows of variables in the layout of ``offsets``."""
    back = p.order if p.order is not None else np.arange(p.size)
    rows = []
    for b in range(len(p.block_kind)):
        count, ar = p.block_start[b + 1] - p.block_start[b], p.block_arity[b]
        r = p.args[p.block_argbase[b]:p.block_argbase[b] + count * ar].reshape(count, ar)
        r = np.where(r >= 0, back[np.maximum(r, 0)], -1)
        rows.append((int(p.block_kind[b]), sorted(map(tuple, r.tolist()))))
    return rows


def test_robots_are_numbered_breadth_first():
    pairs = Pairs(7, [0, 4, 4, 2, 5], [4, 2, 6, 1, 3])  # two components: 0-4-{2,6}, 2-1; 5-3
    rank = robot_order(pairs)
    assert sorted(rank.tolist()) == list(range(7))
    assert rank.tolist() == [0, 4, 2, 5, 1, 6, 3]  # 0, then 4, then 4's 2 and 6, then 2's 1; 5, then 3
    for r in range(1, 5):  # every robot of the first component after a neighbour
        i = int(np.flatnonzero(rank == r)[0])
        assert (rank[pairs.ej[pairs.ei == i]] < r).any()


def test_the_layout_holds_the_same_instances_and_gives_the_box_back(layout, monkeypatch):
    sc = _sparse()
    box, pairs = initial_box(sc, CONSTRAINTS, levels=(0.2, 0.5), poses=True)
    laid = P._build_problem(CONSTRAINTS, pairs, box, ("azimuth", "distance"))
    monkeypatch.setattr(P, "LOCALITY_MIN_INSTANCES", 1 << 62)
    plain = P._build_problem(CONSTRAINTS, pairs, box, ("azimuth", "distance"))
    assert laid.order is not None and plain.order is None
    assert sorted(laid.order.tolist()) == list(range(laid.size)) and not np.array_equal(laid.order, np.arange(laid.size))
    assert _instances(laid) == _instances(plain)
    lo, hi = laid.flatten(box)
    assert not np.array_equal(lo, plain.flatten(box)[0])  # the variables did move
    for name, (l, h) in laid.unflatten(lo, hi).items():
        assert np.array_equal(l, box[name].lo, equal_nan=True) and np.array_equal(h, box[name].hi, equal_nan=True), name


def test_a_dense_group_keeps_its_layout(layout):
    sc = simulate(6, seed=1, measure=("azimuth", "distance"))
    box, pairs = initial_box(sc, CONSTRAINTS, levels=(0.2,))
    assert P._build_problem(CONSTRAINTS, pairs, box).order is None


def test_sparse_groups_in_the_layout_reach_the_reference_fixed_point(layout):
    for seed, constraints in ((5, CONSTRAINT_SETS[0]), (11, CONSTRAINT_SETS[-1]), (17, CONSTRAINTS)):
        sc = _scenario(seed, "sparse")
        for poses in (False, True):
            _compare(sc, constraints, poses, f"seed {seed}, sparse n={sc.n}, {constraints}, poses={poses}, locality layout")


def test_the_layout_is_used_and_the_results_name_their_variables(layout):
    import fuzzloc

    sc = _sparse(seed=8)
    res = fuzzloc.localize(sc, CONSTRAINTS, levels=(0.3,), rtol=1e-9)
    box, pairs = initial_box(sc, CONSTRAINTS, levels=(0.3,), poses=True)
    assert P.build_problem(CONSTRAINTS, pairs, box, ("azimuth", "distance")).order is not None
    t = res.truth_in_frame()
    for k in ("x", "y"):
        cuts = res.poses[k].cuts
        assert ((cuts.lo <= t[k]) & (t[k] <= cuts.hi)).all(), k
        assert cuts.shape == (1, sc.n)
