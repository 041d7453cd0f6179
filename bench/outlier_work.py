"""How much a campaign group tolerating outliers costs against one without (``campaign.chunks.outlier_factor``).

Usage: ``python -m bench.outlier_work``: for groups of 6 and 10 robots (azimuths and distances,
levels 0.2 and 0.5, one thread), the best of 3 ``localize`` calls with the campaign's noise
models ``bounded``, ``outlier:1`` and ``outlier:2`` applied, and the number of variants.
"""

from __future__ import annotations

import time
from math import comb

import numpy as np


def main():
    import fuzzloc
    from fuzzloc.campaign import noise
    from fuzzloc.engine.warm import warm
    from fuzzloc.outliers import MAX_VARIANTS

    warm(verbose=False)
    for n in (6, 10):
        sc = fuzzloc.simulate(n, seed=3, measure=("azimuth", "distance"), truth_level=0.5)
        base = None
        for name in ("bounded", "outlier:1", "outlier:2"):
            group, q = noise.apply(sc, name, 0.5, np.random.default_rng(1))
            measured = sum(len(group.entries(k)) for k in group.kinds)
            variants = comb(measured, q) if q else 1
            if variants > MAX_VARIANTS:
                print(f"{n} robots, {name}: {variants} variants, refused by localize")
                continue
            best = float("inf")
            for _ in range(3):
                t0 = time.perf_counter()
                fuzzloc.localize(group, levels=[0.2, 0.5], outliers=q, threads=1)
                best = min(best, time.perf_counter() - t0)
            base = best if base is None else base
            print(f"{n} robots, {name}: {variants} variants, {best * 1e3:.2f} ms, {best / base:.1f} times bounded")


if __name__ == "__main__":
    main()
