"""Bearings and distances only (no compass): poses and headings in the frame of robot 0."""
import numpy as np

import fuzzloc

sc = fuzzloc.simulate(6, seed=5, measure=("bearing", "distance"), truth_level=0.5)
res = fuzzloc.localize(sc, constraints=("br", "dist", "brdist"), levels=(0.25, 0.5))
truth = res.truth_in_frame()
H = res.poses["heading"].cuts
k = np.round((0.5 * (H.lo + H.hi) - truth["heading"]) / (2 * np.pi))
h = truth["heading"] + 2 * np.pi * k
assert ((H.lo <= h + 1e-12) & (h - 1e-12 <= H.hi)).all(), "a true heading was lost"
print("heading widths per level (rad):", np.round(H.hi - H.lo, 3).tolist())
