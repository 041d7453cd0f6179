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
