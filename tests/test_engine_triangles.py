"""The compiled engine's triples and pose rows (``fuzzloc.engine.triangles``, ``fuzzloc.engine.problem``).

The compiled enumeration gives the triples of :class:`fuzzloc.constraints.triples.Triples` (the
reference engine's), in the same order, for every symmetry saving, on dense and sparse pair sets;
the pose relations hold one row per unordered pair only where pair relations tie both directions.
"""

import numpy as np
import pytest

import fuzzloc.engine.problem as P
from fuzzloc.constraints.triples import Triples
from fuzzloc.engine import kernels as K
from fuzzloc.engine import triangles as T3
from fuzzloc.intervals import IntervalArray
from fuzzloc.pairs import Pairs, all_pairs
from fuzzloc.jit_internal import python_entries

# the compiled primitives have no Python entry of their own (fuzzloc.jit_internal)
K = python_entries(K)

CANONICAL = {
    T3.ALL: None,
    T3.I_LT_J: lambda i, j, k: i < j,
    T3.I_LT_K: lambda i, j, k: i < k,
    T3.I_LT_J_LT_K: lambda i, j, k: (i < j) & (j < k),
    T3.I_LT_J_AND_K: lambda i, j, k: (i < j) & (i < k),
}


def _pair_sets():
    rng = np.random.default_rng(3)
    sets = [all_pairs(1), all_pairs(2), all_pairs(3), all_pairs(7), Pairs(5, [0], [1]), Pairs(4, [0, 1, 2], [1, 2, 0]),
            Pairs(6, np.zeros(0, int), np.zeros(0, int))]
    for n, p in ((30, 0.3), (60, 0.1), (120, 0.05)):
        sets.append(Pairs(n, *np.nonzero(rng.random((n, n)) < p)))
    return sets


@pytest.mark.parametrize("keep", sorted(CANONICAL))
def test_the_compiled_triples_are_the_reference_s_in_its_order(keep):
    for pairs in _pair_sets():
        t = Triples(pairs, CANONICAL[keep])
        ref = np.stack([t.eid[r] for r in T3.ROLES], axis=1) if len(t) else np.zeros((0, 6), np.int64)
        got = T3.triple_roles(pairs, keep)
        assert got.shape == ref.shape and np.array_equal(got, ref), (pairs, keep)
        if len(got):  # each role names the pair it says (a check independent of Triples)
            i, j = pairs.ei[got[:, 0]], pairs.ej[got[:, 0]]
            k = pairs.ej[got[:, 1]]
            for c, (a, b) in enumerate(T3.ROLES):
                ends = {"i": i, "j": j, "k": k}
                assert np.array_equal(pairs.ei[got[:, c]], ends[a]) and np.array_equal(pairs.ej[got[:, c]], ends[b])


def _box(pairs, names, L=2):
    box = {k: IntervalArray(np.zeros((L, len(pairs))), np.ones((L, len(pairs)))) for k in names}
    return box | {k: IntervalArray(np.zeros((L, pairs.n)), np.ones((L, pairs.n))) for k in ("x", "y", "heading")}


def _pose_rows(constraints, names, pose_matrices, pairs):
    p = P._build_problem(constraints, pairs, _box(pairs, names), pose_matrices)
    assert p.block_kind[-1] == K.POSE
    return int(p.block_start[-1] - p.block_start[-2])


def test_one_pose_row_per_unordered_pair_only_where_pair_relations_tie_both_directions():
    pairs = Pairs(8, [0, 1, 2, 3, 4, 5, 6, 2], [1, 2, 3, 4, 5, 6, 7, 6])
    E = len(pairs)
    az_dist = ("azimuth", "distance")
    assert _pose_rows(("az", "dist", "azdist"), az_dist, az_dist, pairs) == E // 2
    assert _pose_rows(("az", "dist"), az_dist, ("distance",), pairs) == E // 2
    # A direction whose matrix no pair relation ties to the other keeps its own row.
    assert _pose_rows(("dist", "azdist"), az_dist, az_dist, pairs) == E
    assert _pose_rows(("az", "azdist"), az_dist, az_dist, pairs) == E
    # Bearings are measured from each robot's own heading: no pair relation ties β_ij to β_ji.
    br = ("bearing", "distance")
    assert _pose_rows(("br", "dist", "brdist"), br, br, pairs) == E


def _pose_widths(sc, levels, one_way, monkeypatch):
    from fuzzloc.solve import localize

    monkeypatch.setattr(P, "_one_way_poses", P._one_way_poses if one_way else (lambda *a: False))
    P._CACHE.clear()  # the tables are cached by structure, which does not name this choice
    r = localize(sc, levels=levels, rtol=1e-9)
    X, Y = r.poses["x"].cuts, r.poses["y"].cuts
    return r, np.nansum((X.hi - X.lo) + (Y.hi - Y.lo), axis=(1,))


@pytest.mark.parametrize("seed, n, sensing_range, drop", [(1, 8, None, 0.3), (3, 12, None, 0.5), (2, 40, 35.0, 0.3)])
def test_one_way_pose_relations_reach_the_two_way_fixed_point(monkeypatch, seed, n, sensing_range, drop):
    # Groups measured one way only on many pairs (drop): the relation of (j, i) left out, the
    # result still holds the truth and is no wider than with both directions contracted.
    from fuzzloc.simulate import simulate

    sc = simulate(n, seed=seed, measure=("azimuth", "distance"), sensing_range=sensing_range, drop=drop)
    levels = [0.2, 0.5, 0.8]
    one, w1 = _pose_widths(sc, levels, True, monkeypatch)
    two, w2 = _pose_widths(sc, levels, False, monkeypatch)
    P._CACHE.clear()
    assert list(one.status) == list(two.status)
    assert (one.truth_kept() == two.truth_kept()).all() and one.truth_kept()[:2].all()
    ok = np.array(one.status) == "ok"
    assert (w1[ok] <= w2[ok] * (1 + 1e-7) + 1e-12).all(), (w1, w2)
