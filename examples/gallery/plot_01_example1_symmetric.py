"""Example 1 of the paper: the symmetric-matrix contractor C_sym (eq. 28).

S21 = tfn(-1, 3, 5) is contracted by S = S^T to S21 ∩ S12 = tfn(1, 3, 4) (Table 1, Fig. 9).
"""
import pathlib
import sys

import numpy as np

import fuzzloc
from fuzzloc.plot import membership_figure, save_figure

HERE = pathlib.Path(__file__).resolve().parent
sc = fuzzloc.load_scenario(HERE.parent / "paper-example-1.json")
levels = np.linspace(0, 1, 6)
res = fuzzloc.contract(sc, constraints=("sym",), levels=levels)
s21 = res.matrices["matrix"].cuts[:, 1, 0]
for r, lo, hi in zip(levels, s21.lo, s21.hi):
    print(f"r = {r:.1f}: C_sym(S21) = [{lo:.4g}, {hi:.4g}]")
expected = fuzzloc.tfn(1, 3, 4).cut(levels)
if not (np.allclose(s21.lo, expected.lo) and np.allclose(s21.hi, expected.hi)):
    sys.exit("plot_01: C_sym(tfn(-1,3,5)) is not tfn(1,3,4), as the paper's Table 1 has it")
out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else HERE
out.mkdir(parents=True, exist_ok=True)
before = res.initial["matrix"].cuts[:, 1, 0]
fig = membership_figure([("before", levels, before.lo, before.hi, {}), ("after", levels, s21.lo, s21.hi, {"lw": 2})], xlabel="S21")
save_figure(fig, str(out / "gallery_example1"))
