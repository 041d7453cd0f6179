"""Build your own contractor from backward projections, compose with &, iterate to a fixed point.

The constraint x + y = z and x * y = w, over arrays of intervals, contracted forward-backward.
"""
import sys

import fuzzloc
from fuzzloc import intervals as I
from fuzzloc.reverse import bwd_add, bwd_mul


def sum_constraint(box):
    z = I.intersect(box["z"], box["x"] + box["y"])
    x, y = bwd_add(z, box["x"], box["y"])
    return {"x": x, "y": y, "z": z}


def product_constraint(box):
    w = I.intersect(box["w"], box["x"] * box["y"])
    x, y = bwd_mul(w, box["x"], box["y"])
    return {"x": x, "y": y, "w": w}


ctc = fuzzloc.FunctionContractor(sum_constraint, ("x", "y", "z")) & fuzzloc.FunctionContractor(product_constraint, ("x", "y", "w"))
box = {"x": I.IntervalArray(0.0, 10.0), "y": I.IntervalArray(2.0, 2.0), "z": I.IntervalArray(3.0, 4.0), "w": I.IntervalArray(-100.0, 100.0)}
out, info = fuzzloc.fixpoint(ctc, box)
print({k: (float(v.lo), float(v.hi)) for k, v in out.items()}, info)
# x = 1.5, y = 2, z = 3.5, w = 3 is a solution: it must be kept, and x <= 2 follows from z <= 4.
if not (I.contains(out["x"], 1.5) and float(out["x"].hi) <= 2.0 + 1e-12):
    sys.exit(f"plot_03: the fixed point lost the solution x = 1.5 or kept x above 2: x = {out['x']}")
