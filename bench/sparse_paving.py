"""The figure's pavings and the memberships of a large sparse group (hunt J's case).

Usage: ``python -m bench.sparse_paving [N]`` (default 1000): a group of N robots measuring
bearings and distances within a sensing range of 8 (about 20 neighbours each, on a square of
side ``100 sqrt(N / 1000)``, seed 1), localized at 3 levels (one thread); then, timed, the
pavings of every region at every level as ``localize --plot`` draws them (depth 6, one pass:
``plot._PAVING_PASSES``), the same with two passes at depth 4, and the membership of 1000 points
of robot 0's region.
"""

from __future__ import annotations

import sys
import time

import numpy as np


def main(argv):
    import fuzzloc
    from fuzzloc.engine.warm import warm
    from fuzzloc.regions import pavings

    n = int(argv[0]) if argv else 1000
    warm(verbose=False)
    sc = fuzzloc.simulate(n, seed=1, measure=("bearing", "distance"), sensing_range=8.0, family="tfn",
                          size=100.0 * np.sqrt(n / 1000))
    res = fuzzloc.localize(sc, levels=(0.05, 0.275, 0.5), threads=1, max_robots=max(n, 5000))
    for depth, passes in ((6, 1), (4, 2)):
        t0 = time.perf_counter()
        pv = pavings(res, depth=depth, passes=passes)
        print(f"{n} robots: pavings depth {depth}, {passes} pass(es): {time.perf_counter() - t0:.2f} s, {len(pv)} boxes",
              flush=True)
    x = res.poses["x"].cuts
    t0 = time.perf_counter()
    res.membership(0, np.linspace(x.lo[0, 0], x.hi[0, 0], 1000), np.full(1000, 0.5 * (res.poses["y"].cuts.lo[0, 0]
                                                                                        + res.poses["y"].cuts.hi[0, 0])))
    print(f"membership of 1000 points: {time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
