"""The compiled engine cut into rounds for a progress report reaches the same fixed point."""

import numpy as np

import fuzzloc
from fuzzloc.simulate import simulate


def test_rounds_reported_to_progress_reach_the_fixed_point_of_one_round():
    sc = simulate(9, seed=3, measure=["azimuth", "distance"], truth_level=0.5, drop=0.2)  # 11 passes: 3 rounds
    kw = dict(constraints=("az", "dist", "azdist"), levels=(0.2, 0.5, 0.8, 1.0), engine="compiled", threads=1, rtol=1e-12)
    seen = []

    def progress(sweep, box):
        seen.append((sweep, {k: (v.lo.copy(), v.hi.copy()) for k, v in box.items()}))

    plain = fuzzloc.contract(sc, **kw)
    reported = fuzzloc.contract(sc, progress=progress, **kw)
    assert len(seen) >= 2, "not cut into rounds"
    assert [s for s, _ in seen] == sorted(s for s, _ in seen)
    for (_, a), (_, b) in zip(seen, seen[1:]):  # each round narrows (or keeps) every bound
        for k in a:
            assert np.all((b[k][0] >= a[k][0]) | np.isnan(b[k][0])) and np.all((b[k][1] <= a[k][1]) | np.isnan(b[k][1]))
    last = seen[-1][1]
    assert set(last) == {"azimuth", "distance"} and last["azimuth"][0].shape == (4, 9 * 8)
    for k, f in plain.matrices.items():
        g = reported.matrices[k]
        assert np.array_equal(f.cuts.lo, g.cuts.lo, equal_nan=True) and np.array_equal(f.cuts.hi, g.cuts.hi, equal_nan=True)
    assert reported.sweeps == plain.sweeps and reported.converged == plain.converged
