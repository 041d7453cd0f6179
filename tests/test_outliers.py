"""Outliers: with --outliers q the truth is kept whenever at most q measurements are wrong."""

import numpy as np
import pytest

import fuzzloc
from fuzzloc import intervals as I
from fuzzloc.outliers import OutlierBudgetError
from fuzzloc.simulate import exact_measurements, simulate, truth_contained

SCENARIOS = 40


def _inject(sc, rng, count):
    """Replace ``count`` measured entries by gross errors (cuts far from the truth)."""
    ex = exact_measurements(sc.truth)
    names = [k for k in ("azimuth", "distance", "bearing") if getattr(sc, k) is not None]
    wrong = []
    while len(wrong) < count:
        k = names[rng.integers(len(names))]
        i, j = rng.choice(sc.n, 2, replace=False)
        if getattr(sc, k)[i, j] is None or (k, i, j) in wrong:
            continue
        v = float(ex[k][i, j])
        bad = v + (rng.uniform(1.0, 2.5) * rng.choice([-1, 1]) if k != "distance" else rng.uniform(0.5, 1.5) * v + 5)
        getattr(sc, k)[i, j] = fuzzloc.gfn(bad, 0.01, 0.01) if k != "distance" else fuzzloc.gfn(bad, 0.02 * bad, 0.02 * bad)
        wrong.append((k, i, j))
    return wrong


@pytest.mark.parametrize("measure, constraints", [
    (("azimuth", "distance"), ("az", "dist", "azdist")),
    (("bearing", "distance"), ("br", "dist", "brdist")),
])
def test_one_gross_error_is_tolerated(measure, constraints):
    kept = 0
    for seed in range(SCENARIOS):
        rng = np.random.default_rng(900 + seed)
        n = int(rng.integers(3, 6))
        sc = simulate(n, seed=seed, measure=measure, truth_level=0.5)
        wrong = _inject(sc, rng, int(rng.integers(0, 2)))  # 0 or 1 wrong measurement
        res = fuzzloc.localize(sc, constraints, levels=(0.2, 0.5), outliers=1, max_sweeps=100)
        assert res.status == ["ok", "ok"], (seed, wrong)
        exact = exact_measurements(sc.truth)
        inside = truth_contained(exact, {k: f.cuts for k, f in res.matrices.items()})
        t = res.truth_in_frame()
        poses_ok = (I.contains(res.poses["x"].cuts, t["x"]) & I.contains(res.poses["y"].cuts, t["y"])).all()
        assert inside.all() and poses_ok, f"seed {seed}: truth lost with wrong {wrong}"
        kept += 1
    assert kept == SCENARIOS


def test_without_tolerance_a_gross_error_can_empty_the_result():
    sc = simulate(5, seed=3, measure=("azimuth", "distance"), truth_level=0.5)
    ex = exact_measurements(sc.truth)
    sc.distance[1, 3] = fuzzloc.gfn(float(ex["distance"][1, 3]) * 2 + 10, 0.5, 0.5)
    assert fuzzloc.contract(sc, levels=(0.2,)).status == ["empty"]
    assert fuzzloc.contract(sc, levels=(0.2,), outliers=1).status == ["ok"]


def test_outlier_budget_is_checked():
    sc = simulate(12, seed=1, measure=("azimuth", "distance"))
    with pytest.raises(OutlierBudgetError, match="variants, above the limit"):
        fuzzloc.contract(sc, outliers=2)
