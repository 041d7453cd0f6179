"""Bearings and distances only (no compass): poses and headings in the frame of the reference robot."""
import sys

import numpy as np

import fuzzloc

sc = fuzzloc.simulate(6, seed=5, measure=("bearing", "distance"), truth_level=0.5)
res = fuzzloc.localize(sc, constraints=("br", "dist", "brdist"), levels=(0.25, 0.5))
# Positions in their boxes, headings in their arcs (modulo 2π), at every level (both at most truth_level).
if not res.truth_kept().all():
    sys.exit(f"plot_04: a true pose was lost (truth kept per level: {res.truth_kept().tolist()})")
H = res.poses["heading"].cuts
print("heading widths per level (rad):", np.round(H.hi - H.lo, 3).tolist())
