"""Pair form, canonical triples, change tracking and sparse storage: same answers, less work."""

import numpy as np
import pytest

import fuzzloc
from fuzzloc import intervals as I
from fuzzloc.constraints import AzimuthLoop, Bearing, BearingCosines, Distance, LawOfSines
from fuzzloc.constraints.matrix import all_pairs
from fuzzloc.constraints.triples import Triples
from fuzzloc.contractors import fixpoint
from fuzzloc.intervals import IntervalArray
from fuzzloc.measurements import measurement_matrices
from fuzzloc.pairs import Pairs
from fuzzloc.poses import PoseContractor, initial_poses
from fuzzloc.simulate import simulate, truth_contained
from fuzzloc.solve import storage_pairs


def _random_full(rng, L, n):
    lo = rng.uniform(-3, 3, (L, n, n))
    return IntervalArray(lo, lo + rng.uniform(0, 1, (L, n, n)))


def test_gather_scatter_transpose_find():
    rng = np.random.default_rng(0)
    n = 6
    M = _random_full(rng, 2, n)
    pairs = Pairs(n)
    assert len(pairs) == n * (n - 1) and pairs.complete
    P = pairs.gather(M)
    back = pairs.scatter(M, P)
    assert np.array_equal(back.lo, M.lo) and np.array_equal(back.hi, M.hi)
    T = pairs.transpose(P)
    e = int(pairs.find(2, 4))
    assert T.lo[1, e] == M.lo[1, 4, 2] and T.hi[1, e] == M.hi[1, 4, 2]
    assert pairs.find(3, 3) == -1  # the diagonal is never stored


def test_measured_pairs_are_symmetric_and_only_those():
    n = 5
    mask = np.zeros((n, n), dtype=bool)
    mask[0, 3] = mask[4, 1] = True
    pairs = Pairs.measured(n, [mask])
    assert sorted(zip(pairs.ei.tolist(), pairs.ej.tolist())) == [(0, 3), (1, 4), (3, 0), (4, 1)]
    assert not pairs.complete
    assert (pairs.find(pairs.ej, pairs.ei) == pairs.rev).all()


def _box(seed, n, matrices):
    """Initial cuts of a simulated group, two entries widened so that every relation has work."""
    sc = simulate(n, seed=seed, measure=matrices, truth_level=0.5)
    init = measurement_matrices(sc, (0.2, 0.5), list(matrices))
    box = {}
    for k, f in init.items():
        lo, hi = f.cuts.lo.copy(), f.cuts.hi.copy()
        lo[:, 0, 1] -= 0.5
        hi[:, 2, 0] += 0.5
        box[k] = IntervalArray(lo, hi)
    return sc, box


@pytest.mark.parametrize(
    "make, matrices",
    [
        (lambda p: Distance(p), ("distance",)),
        (lambda p: LawOfSines("azimuth", p), ("azimuth", "distance")),
        (lambda p: LawOfSines("bearing", p), ("bearing", "distance")),
        (lambda p: Bearing(p), ("bearing",)),
        (lambda p: AzimuthLoop(p), ("azimuth", "distance")),
    ],
)
def test_canonical_triples_contract_as_much_as_all_triples(make, matrices):
    """A relation stated once per class of equivalent triples removes what all of them remove."""
    for seed in range(3):
        sc, full = _box(seed, 7, matrices)
        pairs = all_pairs(7)
        box = {k: pairs.gather(v) for k, v in full.items()}
        canonical, every = make(pairs), make(pairs)
        every.canonical = None
        assert len(Triples(pairs, canonical.canonical)) < len(Triples(pairs, None))
        a, b = canonical.contract(box), every.contract(box)
        for k in matrices:
            # A contractor that removed nothing would pass the comparison: make sure it works.
            assert (b[k].hi - b[k].lo).sum() < (box[k].hi - box[k].lo).sum()
            scale = 1e-9 * np.maximum(1.0, np.abs(b[k].lo) + np.abs(b[k].hi))
            assert np.all(np.abs(a[k].lo - b[k].lo) <= scale), (seed, k)
            assert np.all(np.abs(a[k].hi - b[k].hi) <= scale), (seed, k)


def test_full_matrix_api_matches_pair_form():
    sc, full = _box(4, 6, ("bearing", "distance"))
    pairs = all_pairs(6)
    out_full = BearingCosines().contract(full)
    out_pairs = BearingCosines(pairs).contract({k: pairs.gather(v) for k, v in full.items()})
    for k in full:
        np.testing.assert_array_equal(pairs.gather(out_full[k]).lo, out_pairs[k].lo)
        np.testing.assert_array_equal(np.diagonal(out_full[k].lo, axis1=1, axis2=2), np.diagonal(full[k].lo, axis1=1, axis2=2))


def test_pose_change_tracking_reaches_the_same_fixed_point():
    """Re-contracting only the pairs that changed ends where re-contracting all of them does."""
    sc, full = _box(5, 9, ("azimuth", "distance"))
    pairs = all_pairs(9)
    box = {k: pairs.gather(v) for k, v in full.items()}
    box.update(initial_poses(9, 2, 0, False, "world"))
    tracked, _ = fixpoint(PoseContractor(("azimuth", "distance"), pairs), box, rtol=1e-6)

    class Fresh(PoseContractor):
        def contract_pairs(self, b, p):
            return self._relations(b, p, None)

    everything, _ = fixpoint(Fresh(("azimuth", "distance"), pairs), box, rtol=1e-6)
    for k in ("x", "y", "distance"):
        w = everything[k].hi - everything[k].lo
        assert np.isfinite(w).all()
        assert np.all(np.abs(tracked[k].lo - everything[k].lo) <= 1e-3 * w + 1e-9), k
        assert np.all(np.abs(tracked[k].hi - everything[k].hi) <= 1e-3 * w + 1e-9), k


def test_sparse_group_is_stored_on_its_measured_pairs_and_keeps_the_truth():
    sc = simulate(60, seed=3, measure=("azimuth", "distance"), sensing_range=25.0, size=80.0, truth_level=0.5)
    pairs = storage_pairs(sc, ["azimuth", "distance"])
    assert not pairs.complete and len(pairs) < 0.5 * 60 * 59
    res = fuzzloc.localize(sc, ("az", "dist", "azdist"), levels=(0.2, 0.5))
    # The result keeps the pair form: (L, E) over the stored pairs.
    assert res.pairs is not None and np.array_equal(res.pairs.flat, pairs.flat)
    assert res.matrices["distance"].cuts.shape == (2, len(pairs))
    assert truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()}, pairs=res.pairs).all()
    assert truth_contained(sc.truth, {k: res.dense(k).cuts for k in res.matrices}).all()
    t = res.truth_in_frame()
    assert (I.contains(res.poses["x"].cuts, t["x"]) & I.contains(res.poses["y"].cuts, t["y"])).all()
    assert np.isfinite(res.poses["x"].cuts.hi).sum() > 30  # most robots located
    # An unmeasured pair keeps its initial (missing) cut: no triple holds it.
    i, j = next((i, j) for i in range(60) for j in range(60) if i != j and sc.distance[i][j] is None and sc.distance[j][i] is None)
    assert res.pairs.find(i, j) == -1
    assert res.entry("distance", i, j).hi[0] == np.inf and res.dense("distance").cuts.hi[0, i, j] == np.inf


def test_fixed_point_drops_empty_levels_and_keeps_the_others():
    calls = []

    def contract(box):
        x = box["x"]
        calls.append(x.shape[0])
        lo, hi = x.lo.copy(), x.hi.copy()
        hi = np.maximum(0.5 * hi, 0.25)  # converges to [0, 0.25]
        if x.shape[0] == 2:
            lo[1], hi[1] = np.nan, np.nan  # level 1 has no solution
        return {"x": IntervalArray(lo, hi)}

    from fuzzloc.contractors import FunctionContractor

    out, info = fixpoint(FunctionContractor(contract), {"x": IntervalArray(np.zeros((2, 3)), np.ones((2, 3)))}, rtol=1e-3,
                         freeze_levels=True)
    assert out["x"].shape == (2, 3)
    assert np.isnan(out["x"].lo[1]).all()
    assert (out["x"].hi[0] == 0.25).all() and info.converged
    assert calls[0] == 2 and set(calls[1:]) == {1}  # the empty level is not contracted again


def test_fixpoint_by_default_does_not_treat_the_leading_axis_as_levels():
    """A contractor coupling the entries of the leading axis must not see some of them set aside."""
    from fuzzloc.contractors import FunctionContractor

    def chain(box):  # x pulled towards y, and x[i+1] - x[i] in [0.5, 1.5]
        x = I.intersect(box["x"], (box["x"] + box["y"]) * 0.5)
        lo, hi = x.lo.copy(), x.hi.copy()
        a, b = IntervalArray(lo[:-1], hi[:-1]), IntervalArray(lo[1:], hi[1:])
        b = I.intersect(b, a + IntervalArray(0.5, 1.5))
        a = I.intersect(a, b - IntervalArray(0.5, 1.5))
        lo[:-1], hi[:-1] = a.lo, a.hi
        lo[1:], hi[1:] = np.maximum(lo[1:], b.lo), np.minimum(hi[1:], b.hi)
        return {"x": IntervalArray(lo, hi)}

    truth = np.array([0.0, 1.0, 2.0])
    box = {"x": IntervalArray([-8.0, 1.0, -6.0], [8.0, 1.0, 10.0]), "y": IntervalArray(truth, truth)}
    out, _ = fixpoint(FunctionContractor(chain, ("x", "y")), box, rtol=1e-6)
    assert I.contains(out["x"], truth).all()


def test_an_empty_level_is_empty_in_every_entry_of_the_result():
    sc = simulate(6, seed=0, truth_level=0.3, measure=("azimuth", "distance"))
    res = fuzzloc.contract(sc, levels=(0.2, 0.6, 0.9, 1.0))
    empty = [s == "empty" for s in res.status]
    assert empty[0] is False and any(empty)
    for f in res.matrices.values():
        assert np.isnan(f.cuts.lo[np.array(empty)]).all()  # the diagonal too


def test_the_generic_matrix_is_stored_whole():
    sc = simulate(36, seed=2, measure=("distance",), sensing_range=30.0, size=100.0)
    assert not storage_pairs(sc, ["distance"]).complete
    assert storage_pairs(sc, ["distance", "matrix"]).complete


def test_a_contractor_used_twice_in_a_sequence_and_levels_set_aside():
    from fuzzloc.constraints import Azimuth
    from fuzzloc.contractors import Composition

    sc, full = _box(6, 6, ("azimuth", "distance"))
    full = {k: IntervalArray(np.repeat(v.lo, 3, axis=0), np.repeat(v.hi, 3, axis=0)) for k, v in full.items()}
    d = Distance()
    twice, _ = fixpoint(Composition(d, Azimuth(), LawOfSines("azimuth"), d), full, rtol=1e-6, freeze_levels=True)
    once, _ = fixpoint(Composition(Distance(), Azimuth(), LawOfSines("azimuth")), full, rtol=1e-6, freeze_levels=True)
    for k in full:
        assert np.all(twice[k].hi - twice[k].lo <= once[k].hi - once[k].lo + 1e-6)


@pytest.mark.parametrize("make", [lambda: PoseContractor(("azimuth", "distance")), Distance, lambda: LawOfSines("azimuth")])
def test_a_contractor_called_again_on_the_same_box_contracts_it_again(make):
    """Change tracking only skips work inside one fixed point: another (or the same) box is contracted afresh."""
    sc, box = _box(3, 6, ("azimuth", "distance"))
    box.update(initial_poses(6, 2, 0, False, "world"))
    c = make()
    first, second = c(box), c(box)
    for k in box:
        np.testing.assert_array_equal(first[k].lo, second[k].lo)
        np.testing.assert_array_equal(first[k].hi, second[k].hi)


@pytest.mark.parametrize("pairs", [Pairs(5), Pairs(5, [0, 1, 3], [2, 4, 1])], ids=["all pairs", "some pairs"])
def test_full_matrices_of_several_kinds_in_one_buffer_entry_by_entry(pairs):
    from fuzzloc.measurements import MISSING, dense_cuts, dense_stack

    rng = np.random.default_rng(3)
    kinds = ("azimuth", "distance", "matrix", "matrix")
    L, n, E = 3, pairs.n, len(pairs)
    lo = rng.uniform(-3, 3, (len(kinds), L, E))
    hi = lo + rng.uniform(0, 1, lo.shape)
    diag = IntervalArray(np.full((L, n), -0.5), np.full((L, n), 0.5))
    full = dense_stack(kinds[:3], list(zip(lo[:3], hi[:3])), pairs, {"matrix": diag})
    for k, kind in enumerate(kinds[:3]):
        f = full[k]
        assert f.shape == (L, n, n) and f.lo.flags.c_contiguous
        for i in range(n):
            for j in range(n):
                e = pairs.find(i, j)
                if e >= 0:
                    want = lo[k, :, e], hi[k, :, e]
                elif i == j:
                    want = (diag.lo[:, i], diag.hi[:, i]) if kind == "matrix" else (0.0, 0.0)
                else:
                    want = float(MISSING[kind].lo), float(MISSING[kind].hi)
                assert np.array_equal(f.lo[:, i, j], np.broadcast_to(want[0], L)), (kind, i, j)
                assert np.array_equal(f.hi[:, i, j], np.broadcast_to(want[1], L)), (kind, i, j)
    # the generic matrix without a diagonal keeps it missing, as one kind alone
    alone = dense_cuts("matrix", IntervalArray(lo[3], hi[3]), pairs)
    assert np.array_equal(np.diagonal(alone.lo, axis1=1, axis2=2), np.full((L, n), -np.inf))
    # stacked bounds read through a strided view (levels first), some levels written empty whole
    from fuzzloc.measurements import dense_of_stack

    empty = np.array([False, True, False])
    strided = [np.ascontiguousarray(b[:3].transpose(1, 0, 2)).transpose(1, 0, 2) for b in (lo, hi)]
    assert not strided[0].flags.c_contiguous
    again = dense_of_stack(kinds[:3], *strided, pairs, {"matrix": diag}, empty)
    for f, g in zip(full, again):
        want_lo, want_hi = f.lo.copy(), f.hi.copy()
        want_lo[empty], want_hi[empty] = np.nan, np.nan
        assert np.array_equal(g.lo, want_lo, equal_nan=True) and np.array_equal(g.hi, want_hi, equal_nan=True)


def test_sparse_triples_are_the_dense_enumeration_in_the_same_order():
    """Triples from the neighbour lists (sparse groups) are exactly those of the common-neighbour
    masks, pair by pair and k ascending, with and without a canonical filter and any block size."""
    from fuzzloc.constraints import triples as T

    rng = np.random.default_rng(7)
    for trial in range(120):
        n = int(rng.integers(2, 30))
        mask = rng.random((n, n)) < rng.uniform(0.0, 0.9)
        pairs = Pairs(n, *np.nonzero(mask))
        for canonical in (None, lambda i, j, k: i < k, lambda i, j, k: (i < j) & (j < k)):
            dense = T._dense_triples(pairs, canonical, 2**24 if trial % 2 else 64)
            sparse = T._sparse_triples(pairs, canonical, 2**24 if trial % 3 else 16)
            assert all(np.array_equal(a, b) for a, b in zip(dense, sparse)), (trial, n)
            e, k = sparse
            assert (pairs.find(pairs.ei[e], k) >= 0).all() and (pairs.find(pairs.ej[e], k) >= 0).all()


@pytest.mark.parametrize("pairs", [Pairs(5), Pairs(5, [0, 1, 3], [2, 4, 1])], ids=["all pairs", "some pairs"])
def test_initial_cuts_in_pair_form_are_the_full_matrices_at_the_pairs_bit_for_bit(pairs):
    """The compiled scatter of the measured entries (and the distances' [0, inf)) gives the doubles
    of the full matrices built by numpy, gathered at the stored pairs; the measured masks are the
    stored pairs with an entry."""
    from fuzzloc.fuzzy import crisp, gfn, interval_fn, tfn
    from fuzzloc.measurements import initial_cuts
    from fuzzloc.scenario import Scenario

    n = pairs.n
    rng = np.random.default_rng(11)
    mats = {k: np.full((n, n), None, dtype=object) for k in ("azimuth", "distance", "matrix")}
    for (i, j), u in zip(np.ndindex(n, n), rng.random(n * n)):
        if i != j and u < 0.7:
            mats["azimuth"][i, j] = gfn(float(rng.uniform(-3, 3)), 0.1, 0.2)
        if i != j and u < 0.8:  # lower bounds below 0, at -0.0, and a cut below 0 (empty once intersected)
            mats["distance"][i, j] = [tfn(-1.0, 0.5, 2.0), interval_fn(-0.0, 1.0), crisp(-0.5), gfn(3.0, 1.0, 0.5)][(i + j) % 4]
        if u < 0.5:  # the generic matrix, its diagonal too
            mats["matrix"][i, j] = tfn(-1.0, float(i), 5.0)
    sc = Scenario(n, **mats)
    levels = np.array([0.1, 0.5, 1.0])
    cuts, measured = initial_cuts(sc, levels, list(mats), pairs)
    for kind, full in measurement_matrices(sc, levels, list(mats)).items():
        want = pairs.gather(full.cuts)
        assert np.array_equal(cuts[kind].lo.view(np.int64), want.lo.view(np.int64)), kind
        assert np.array_equal(cuts[kind].hi.view(np.int64), want.hi.view(np.int64)), kind
        has = np.array([mats[kind][i, j] is not None for i, j in zip(pairs.ei, pairs.ej)])
        assert np.array_equal(measured[kind], has), kind
    assert np.isnan(cuts["distance"].lo).any() and (np.signbit(cuts["distance"].lo) & (cuts["distance"].lo == 0)).sum() == 0


@pytest.mark.parametrize("backend", I.BACKENDS)
@pytest.mark.parametrize("pairs", [Pairs(6), Pairs(6, [0, 1, 3, 5], [2, 4, 1, 0])], ids=["all pairs", "some pairs"])
def test_gaussian_entries_cut_on_the_way_are_the_full_matrices_at_the_pairs_bit_for_bit(pairs, backend, monkeypatch):
    """Gaussian numbers only: their cuts are computed inside the compiled scatter (no table of cuts
    first), the doubles of the numpy matrices gathered at the pairs, with either interval backend."""
    from fuzzloc.entries import FuzzyEntries
    from fuzzloc.fuzzy import gfn
    from fuzzloc.measurements import initial_cuts
    from fuzzloc.scenario import Scenario

    n = pairs.n
    rng = np.random.default_rng(5)
    mats = {k: np.full((n, n), None, dtype=object) for k in ("azimuth", "distance")}
    for i, j in np.ndindex(n, n):
        if i != j and rng.random() < 0.8:
            mats["azimuth"][i, j] = gfn(float(rng.uniform(-3, 3)), float(rng.choice([0.0, 0.1])), 0.2)
            # lower bounds below 0 (cut to +0), a zero spread, an exact peak 0
            mats["distance"][i, j] = gfn(float(rng.choice([0.0, 0.5, 20.0])), float(rng.choice([0.0, 0.7, 2.0])), 1.0)
    sc = Scenario(n, **mats)
    levels = np.array([0.05, 0.5, 0.9, 1.0])
    with I.backend(backend):
        want = {k: pairs.gather(f.cuts) for k, f in measurement_matrices(sc, levels, list(mats)).items()}
        monkeypatch.setattr(FuzzyEntries, "joint_cuts", staticmethod(lambda *a: pytest.fail("cut before the scatter")))
        cuts, measured = initial_cuts(sc, levels, list(mats), pairs)
    for kind in mats:
        assert np.array_equal(cuts[kind].lo.view(np.int64), want[kind].lo.view(np.int64)), kind
        assert np.array_equal(cuts[kind].hi.view(np.int64), want[kind].hi.view(np.int64)), kind
        assert np.array_equal(measured[kind], [mats[kind][i, j] is not None for i, j in zip(pairs.ei, pairs.ej)])
