"""Localize a simulated group from fuzzy azimuths and distances, and check the truth is kept.

Every level whose measurement cuts hold the truth (here r <= 0.5) must keep every robot's
true position inside its box: the guarantee, checked; the script exits with status 1 if not.
"""
import pathlib
import sys

import numpy as np

import fuzzloc
from fuzzloc.plot import localization_figure, save_figure

sc = fuzzloc.simulate(8, seed=7, measure=("azimuth", "distance"), truth_level=0.5, drop=0.2)
res = fuzzloc.localize(sc, constraints=("az", "dist", "azdist"), levels=(0.2, 0.35, 0.5))
if not res.truth_kept().all():  # every level here is at most truth_level: each must keep the truth
    lost = {float(r): res.robots_outside(l).tolist() for l, r in enumerate(res.levels) if not res.truth_kept()[l]}
    sys.exit(f"plot_02: the truth is lost (robots outside their boxes, by level: {lost})")
truth = res.truth_in_frame()
X, Y = res.poses["x"].cuts, res.poses["y"].cuts
for r, w in zip(res.levels, (X.hi - X.lo).mean(axis=1)):
    print(f"r = {r:.2f}: mean x-width of the position boxes {w:.3f}")
print("membership of robot 3's true position:", res.membership(3, truth["x"][3], truth["y"][3]))
out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent
out.mkdir(parents=True, exist_ok=True)
save_figure(localization_figure(res, paving_depth=4), str(out / "gallery_localize"))
