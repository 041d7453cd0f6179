"""fuzzloc against GTSAM's factor-graph estimate with marginal covariances, on the same groups.

Each fuzzy measurement gfn(a, s1, s2) becomes a Gaussian measurement of mean a and sigma (s1 + s2) / 2.
GTSAM: azimuth-distance groups use Point2 unknowns and a custom factor (azimuth clockwise from north,
distance); bearing-distance groups use Pose2 unknowns and BearingRangeFactorPose2. The reference robot
is fixed by a tight prior; the optimizer (Levenberg-Marquardt) starts from the midpoints of the
position boxes that fuzzloc computed (a good start, so that the figures compare covariances, not
convergence). A robot counts as covered by GTSAM when its true position lies inside the 3-sigma
ellipse of its marginal (Mahalanobis distance <= 3); by fuzzloc when it lies inside its box at the
level whose cuts contain the simulated errors (r = 0.5 here).

Cases: bounded noise (the simulator's), biased noise (every distance peak shifted to one side of the
truth as far as the level-0.5 cut allows), and one outlier (one distance 1.8 times too long plus 5;
fuzzloc with outliers=1). The noise models and the factor graphs are the campaigns' own
(``fuzzloc.campaign.noise``, ``fuzzloc.campaign.factor_graph``; ``docs/campaigns.md``).
"""

from __future__ import annotations

import time

import numpy as np

import fuzzloc
import fuzzloc.intervals
from fuzzloc.campaign import factor_graph, noise
from fuzzloc.simulate import simulate

from .common import markdown_table

LEVEL = 0.5
GROUPS = 12
N = 8


def _covered(kind, result, marginals, truth, ref):
    """Per robot but the reference, whether its true position lies in the 3-sigma ellipse of its marginal."""
    mu, cov = factor_graph.positions(kind, result, marginals, len(truth["x"]))
    inside = factor_graph.inside(mu, cov, np.stack([truth["x"], truth["y"]], axis=1), 3.0)
    return np.delete(inside, ref)


def run(groups=GROUPS, n=N):
    """The table's rows (the compiled engine loaded first, so that no group pays for it)."""
    from fuzzloc.engine.warm import warm

    warm(verbose=False)
    rows = []
    for kind, measure, constraints in (("azimuth", ("azimuth", "distance"), ("az", "dist", "azdist")),
                                       ("bearing", ("bearing", "distance"), ("br", "dist", "brdist"))):
        for case in ("bounded noise", "biased noise", "one outlier"):
            fz_in = gt_in = fz_groups = gt_groups = 0
            t_fz = t_gt = 0.0
            robots = 0
            for g in range(groups):
                rng = np.random.default_rng(7000 + g)
                sc = simulate(n, seed=100 + g, measure=measure, truth_level=LEVEL, angle_spread=0.03, distance_spread=0.04)
                if case == "biased noise":
                    sc = noise.biased(sc, LEVEL)
                elif case == "one outlier":
                    sc = noise.outlier(sc, rng)
                t0 = time.perf_counter()
                res = fuzzloc.localize(sc, constraints, levels=(0.2, LEVEL), outliers=1 if case == "one outlier" else 0)
                t_fz += time.perf_counter() - t0
                truth = res.truth_in_frame()
                X, Y = res.poses["x"].cuts[1], res.poses["y"].cuts[1]
                ok = (X.lo <= truth["x"]) & (truth["x"] <= X.hi) & (Y.lo <= truth["y"]) & (truth["y"] <= Y.hi)
                ok = np.delete(ok, res.reference)
                fz_in += int(ok.sum())
                fz_groups += bool(ok.all())
                mid_x = np.where(np.isfinite(X.hi - X.lo), 0.5 * (X.lo + X.hi), 0.0)
                mid_y = np.where(np.isfinite(Y.hi - Y.lo), 0.5 * (Y.lo + Y.hi), 0.0)
                if kind == "azimuth":
                    init = np.stack([mid_x, mid_y], axis=1)
                    graph, values = factor_graph.azimuth_graph(sc, init, res.reference)
                else:
                    H = res.poses["heading"].cuts[1]
                    init = np.stack([mid_x, mid_y, np.where(np.isfinite(H.lo), 0.5 * (H.lo + H.hi), 0.0)], axis=1)
                    graph, values = factor_graph.bearing_graph(sc, init, res.reference)
                t0 = time.perf_counter()
                result, marginals, _ = factor_graph.solve(graph, values)
                t_gt += time.perf_counter() - t0
                inside = _covered(kind, result, marginals, truth, res.reference)
                gt_in += int(inside.sum())
                gt_groups += bool(inside.all())
                robots += len(inside)
            rows.append({"measurements": f"{kind}+distance", "case": case, "groups": groups, "robots": robots,
                         "fuzzloc_robots_in": fz_in, "fuzzloc_groups_in": fz_groups, "fuzzloc_s": t_fz / groups,
                         "gtsam_robots_in": gt_in, "gtsam_groups_in": gt_groups, "gtsam_s": t_gt / groups})
    return rows


def dense_case(n=100, levels=10, engine="compiled", gtsam_too=True):
    """One dense group of ``n`` robots (azimuths and distances between all pairs), timed both ways.

    fuzzloc: ``python -m bench.dense_localize`` in its own process on the scenario saved to a
    file, ``localize`` with ``levels`` levels, matrices and poses to the fixed point; the
    whole process is timed (start to exit: interpreter, imports, loading the compiled engine
    from numba's cache, reading the file, the fixed point, writing the boxes). GTSAM
    (imported beforehand): Levenberg-Marquardt from the midpoints of fuzzloc's boxes at
    r = 0.5, plus the marginals. Returns a dict of seconds and containment.
    """
    import tempfile

    from .common import run_case_timed

    sc = simulate(n, seed=n, measure=("azimuth", "distance"), truth_level=LEVEL, angle_spread=0.03, distance_spread=0.04)
    with tempfile.TemporaryDirectory() as tmp:
        path, out = f"{tmp}/dense-{n}.json", f"{tmp}/boxes-{n}.npz"
        fuzzloc.save_scenario(sc, path)
        fz = run_case_timed(["bench.dense_localize", path, str(levels), out, engine])
        b = dict(np.load(out))
    lv = b["levels"]
    at = int(np.argmin(np.abs(lv - LEVEL)))
    ref = int(b["reference"])
    X = fuzzloc.intervals.IntervalArray(b["xlo"][at], b["xhi"][at])
    Y = fuzzloc.intervals.IntervalArray(b["ylo"][at], b["yhi"][at])
    truth = {"x": b["tx"], "y": b["ty"]}
    ok = np.delete((X.lo <= truth["x"]) & (truth["x"] <= X.hi) & (Y.lo <= truth["y"]) & (truth["y"] <= Y.hi), ref)
    row = {"n": n, "levels": levels, "engine": engine, "fuzzloc_s": fz["process_s"], "fuzzloc_in_process_s": fz["in_process_s"],
           "fuzzloc_localize_s": fz["localize_s"], "fuzzloc_fixed_point_s": fz["fixed_point_s"], "fuzzloc_import_s": fz["import_s"],
           "fuzzloc_sweeps": fz["sweeps"], "fuzzloc_converged": fz["converged"], "fuzzloc_robots_in": int(ok.sum()),
           "robots": n - 1, "peak_rss_mb": fz["peak_rss_mb"],
           **{k: fz[k] for k in ("instances", "contractions", "passes_per_level", "thread_ns_per_contraction",
                                 "busiest_thread_share", "threads") if k in fz}}
    if not gtsam_too:
        return row
    init = np.stack([np.where(np.isfinite(X.hi - X.lo), 0.5 * (X.lo + X.hi), 0.0),
                     np.where(np.isfinite(Y.hi - Y.lo), 0.5 * (Y.lo + Y.hi), 0.0)], axis=1)
    graph, values = factor_graph.azimuth_graph(sc, init, ref)
    t0 = time.perf_counter()
    result, marginals, _ = factor_graph.solve(graph, values)
    t_gt = time.perf_counter() - t0
    inside = _covered("azimuth", result, marginals, truth, ref)
    row.update({"factors": int(graph.size()), "gtsam_s": t_gt, "gtsam_robots_in": int(inside.sum())})
    return row


def markdown(rows):
    header = ["measurements", "case", "groups (robots)", "fuzzloc: robots inside box at r = 0.5", "groups all inside", "s / group",
              "GTSAM: robots inside 3-sigma", "groups all inside", "s / group (optimize + marginals)"]
    return markdown_table(header, [
        [r["measurements"], r["case"], f"{r['groups']} ({r['robots']})", f"{100 * r['fuzzloc_robots_in'] / r['robots']:.1f} %",
         f"{r['fuzzloc_groups_in']}/{r['groups']}", f"{r['fuzzloc_s']:.4f}", f"{100 * r['gtsam_robots_in'] / r['robots']:.1f} %",
         f"{r['gtsam_groups_in']}/{r['groups']}", f"{r['gtsam_s']:.4f}"] for r in rows], align="llrrrrrrr")


if __name__ == "__main__":
    print(markdown(run()))
