"""The guarantee: on random planar groups, the truth stays inside every contracted cut.

Random positions and distinct headings; fuzzy measurements whose cuts contain the exact
values up to ``truth_level``; some entries missing. Every constraint set of the paper (and
their joint fixed points) must keep the exact azimuths, distances and bearings at every
level at which the measurements held them.
"""

import numpy as np
import pytest

import fuzzloc
from fuzzloc.simulate import simulate, truth_contained

CONSTRAINT_SETS = [
    ("az",),
    ("dist",),
    ("azdist",),
    ("az", "dist", "azdist"),
    ("br",),
    ("brdist",),
    ("br", "dist", "brdist"),
    ("az", "dist", "azdist", "azloop"),  # not in the paper: stronger relations
    ("br", "dist", "brdist", "brcos"),
]
SCENARIOS = 1008  # 112 per constraint set
LEVELS = (0.2, 0.5)  # the measurements hold the truth up to r = 0.5


def _scenario(seed):
    rng = np.random.default_rng(10_000 + seed)
    n = int(rng.integers(3, 21))
    drop = float(rng.choice([0.0, 0.1, 0.3]))
    family = "gfn" if seed % 3 else "tfn"
    spread = float(rng.choice([0.01, 0.05, 0.15]))
    return simulate(n, seed=seed, family=family, angle_spread=spread, distance_spread=spread, truth_level=0.5, drop=drop)


@pytest.mark.parametrize("block", range(len(CONSTRAINT_SETS)))
def test_truth_stays_inside_every_contracted_cut(block):
    constraints = CONSTRAINT_SETS[block]
    per_set = SCENARIOS // len(CONSTRAINT_SETS)
    shrunk = 0
    for s in range(per_set):
        seed = block * per_set + s
        sc = _scenario(seed)
        res = fuzzloc.contract(sc, constraints=constraints, levels=LEVELS, max_sweeps=200)
        inside = truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()}, by_name=True)
        for name, ok in inside.items():
            assert ok.all(), f"seed {seed}, n={sc.n}, {constraints}: truth lost in {name} at levels {np.array(LEVELS)[~ok]}"
        assert res.status == ["ok", "ok"], f"seed {seed}: consistent data reported empty"
        before = sum(np.nansum(np.minimum(f.cuts.hi - f.cuts.lo, 1e6)) for f in res.initial.values())
        after = sum(np.nansum(np.minimum(f.cuts.hi - f.cuts.lo, 1e6)) for f in res.matrices.values())
        shrunk += after < before
    # The test must be able to fail the other way too: the contractors do contract.
    assert shrunk > per_set // 2, f"{constraints}: only {shrunk}/{per_set} scenarios contracted at all"


@pytest.mark.parametrize("engine", ["compiled", "reference"])
def test_localize_with_headings_recentred_keeps_the_truth(engine, monkeypatch):
    """The second fixed point of :mod:`fuzzloc.headings` (headings near π moved to a turn that
    holds their arc): positions, headings (modulo 2π) and every matrix entry keep the truth at
    every level, and the groups where it ran are counted, so that the test cannot pass unused."""
    import fuzzloc.solve as solve

    moved = []
    real = solve.recentred_headings
    monkeypatch.setattr(solve, "recentred_headings", lambda *a: moved.append(real(*a)) or moved[-1])
    levels = (0.1, 0.3, 0.5)
    for seed in range(30):
        measure = ("bearing", "distance") if seed % 2 else ("azimuth", "bearing", "distance")
        sc = simulate(3 + seed % 8, seed=seed, measure=measure, drop=0.3 if seed % 4 == 0 else 0.0,
                      angle_spread=0.2 if seed % 3 == 0 else 0.05, truth_level=0.5)
        constraints = ("br", "dist", "brdist") if len(measure) == 2 else ("az", "br", "dist", "azdist", "brdist")
        res = fuzzloc.localize(sc, constraints=constraints, levels=levels, engine=engine)
        assert res.status == ["ok"] * 3 and res.truth_kept().all(), f"seed {seed}: {res.status}, {res.truth_kept()}"
        inside = truth_contained(sc.truth, {k: res.dense(k).cuts for k in res.matrices}, by_name=True)
        assert all(ok.all() for ok in inside.values()), f"seed {seed}: an entry lost the truth"
        H = res.poses["heading"].cuts
        assert np.all(H.lo[1:] >= H.lo[:-1]) and np.all(H.hi[1:] <= H.hi[:-1]), f"seed {seed}: levels not nested"
    assert sum(m is not None for m in moved) >= 5, f"the second fixed point ran for {sum(m is not None for m in moved)} groups"
