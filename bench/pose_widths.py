"""Mean width of the position boxes per level, Examples 4 and 5, before and after the joint fixed point."""

from __future__ import annotations

import pathlib

import numpy as np

import fuzzloc

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"
LEVELS = (0.2, 0.4, 0.6, 0.8)
CASES = [
    ("Example 4 (14 robots)", "paper-example-4.json", ("az", "dist", "azdist"), ("azimuth", "distance")),
    ("Example 5 (10 robots)", "paper-example-5.json", ("br", "dist", "brdist"), ("bearing", "distance")),
]


def _mean_box(res):
    X, Y = res.poses["x"].cuts, res.poses["y"].cuts
    w = 0.5 * ((X.hi - X.lo) + (Y.hi - Y.lo))  # mean side of each robot's box
    w = w[:, [i for i in range(w.shape[1]) if i != res.reference]]
    return [float(np.mean(row)) if np.isfinite(row).all() else float("inf") for row in w]


def run():
    rows = []
    for title, file, constraints, matrices in CASES:
        sc = fuzzloc.load_scenario(EXAMPLES / file)
        one_pass = fuzzloc.localize(sc, (), levels=LEVELS, pose_matrices=matrices, max_sweeps=1)
        poses_only = fuzzloc.localize(sc, (), levels=LEVELS, pose_matrices=matrices)
        joint = fuzzloc.localize(sc, constraints, levels=LEVELS)
        t = joint.truth_in_frame()
        X, Y = joint.poses["x"].cuts, joint.poses["y"].cuts
        kept = bool(((X.lo <= t["x"]) & (t["x"] <= X.hi) & (Y.lo <= t["y"]) & (t["y"] <= Y.hi)).all())
        for l, r in enumerate(LEVELS):
            rows.append((title, ",".join(constraints), r, _mean_box(one_pass)[l], _mean_box(poses_only)[l],
                         _mean_box(joint)[l], joint.sweeps, kept))
    return rows


def _matrix_width(f):
    w = f.cuts.hi - f.cuts.lo
    n = w.shape[-1]
    off = ~np.eye(n, dtype=bool)
    return [float(np.mean(np.where(np.isfinite(row), row, np.nan)[off])) for row in w]


def stronger():
    """Mean matrix cut widths: the paper's contractors alone, and with the pose relations."""
    rows = []
    for title, file, constraints, matrices in CASES:
        sc = fuzzloc.load_scenario(EXAMPLES / file)
        extra = "azloop" if "az" in constraints else "brcos"
        paper = fuzzloc.contract(sc, constraints, levels=LEVELS)
        stronger = fuzzloc.contract(sc, constraints + (extra,), levels=LEVELS)
        joint = fuzzloc.localize(sc, constraints + (extra,), levels=LEVELS)
        for m in matrices:
            a, b = _matrix_width(paper.initial[m]), _matrix_width(paper.matrices[m])
            c, d = _matrix_width(stronger.matrices[m]), _matrix_width(joint.matrices[m])
            for l, r in enumerate(LEVELS):
                rows.append((title, m, r, a[l], b[l], extra, c[l], d[l]))
    return rows
