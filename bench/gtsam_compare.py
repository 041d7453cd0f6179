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
fuzzloc with outliers=1).
"""

from __future__ import annotations

import math
import time

import numpy as np

import fuzzloc
import fuzzloc.intervals
from fuzzloc.simulate import exact_measurements, simulate

from .common import markdown_table

LEVEL = 0.5
GROUPS = 12
N = 8


def _sigma(f):
    p = f.params
    if isinstance(f, fuzzloc.fuzzy.GaussianFN):
        return p[0], max(0.5 * (p[1] + p[2]), 1e-6)
    if isinstance(f, fuzzloc.fuzzy.TriangularFN):
        return p[1], max((p[2] - p[0]) / 6, 1e-6)
    raise TypeError(f)


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def _gtsam_azimuth(sc, init, ref):
    import gtsam

    graph = gtsam.NonlinearFactorGraph()
    values = gtsam.Values()
    n = sc.n
    for i in range(n):
        values.insert(i, np.array(init[i], dtype=float))
    graph.add(gtsam.PriorFactorPoint2(ref, np.zeros(2), gtsam.noiseModel.Isotropic.Sigma(2, 1e-6)))
    for i in range(n):
        for j in range(n):
            if i == j or sc.azimuth[i, j] is None or sc.distance[i, j] is None:
                continue
            a, sa = _sigma(sc.azimuth[i, j])
            d, sd = _sigma(sc.distance[i, j])
            model = gtsam.noiseModel.Diagonal.Sigmas(np.array([sa, sd]))

            def err(this, v, H, a=a, d=d):
                pi_, pj = v.atPoint2(this.keys()[0]), v.atPoint2(this.keys()[1])
                dx, dy = pj[0] - pi_[0], pj[1] - pi_[1]
                r2 = dx * dx + dy * dy
                r = math.sqrt(r2)
                e = np.array([_wrap(math.atan2(dx, dy) - a), r - d])
                if H is not None:
                    # d atan2(dx, dy) / d(dx, dy) = (dy, -dx) / r²; d r / d(dx, dy) = (dx, dy) / r
                    J = np.array([[dy / r2, -dx / r2], [dx / r, dy / r]])
                    H[0] = -J
                    H[1] = J
                return e

            graph.add(gtsam.CustomFactor(model, [i, j], err))
    return graph, values


def _gtsam_bearing(sc, init, ref):
    import gtsam

    graph = gtsam.NonlinearFactorGraph()
    values = gtsam.Values()
    n = sc.n
    for i in range(n):
        values.insert(i, gtsam.Pose2(*init[i]))
    graph.add(gtsam.PriorFactorPose2(ref, gtsam.Pose2(0, 0, 0), gtsam.noiseModel.Isotropic.Sigma(3, 1e-6)))
    for i in range(n):
        for j in range(n):
            if i == j or sc.bearing[i, j] is None or sc.distance[i, j] is None:
                continue
            b, sb = _sigma(sc.bearing[i, j])
            d, sd = _sigma(sc.distance[i, j])
            model = gtsam.noiseModel.Diagonal.Sigmas(np.array([sb, sd]))
            graph.add(gtsam.BearingRangeFactorPose2(i, j, gtsam.Rot2(b), d, model))
    return graph, values


def _containment_gtsam(kind, result, marginals, truth, ref):
    inside = []
    for i in range(len(truth["x"])):
        if i == ref:
            continue
        if kind == "azimuth":
            est = result.atPoint2(i)
            cov = marginals.marginalCovariance(i)
            mu = np.array([est[0], est[1]])
        else:
            pose = result.atPose2(i)
            c3 = marginals.marginalCovariance(i)
            R = np.array([[math.cos(pose.theta()), -math.sin(pose.theta())], [math.sin(pose.theta()), math.cos(pose.theta())]])
            cov = R @ c3[:2, :2] @ R.T  # the position block, from the pose's frame to the reference frame
            mu = np.array([pose.x(), pose.y()])
        e = np.array([truth["x"][i], truth["y"][i]]) - mu
        inside.append(float(e @ np.linalg.solve(cov, e)) <= 9.0)
    return np.array(inside)


def _biased(sc):
    """Distance peaks moved to one side of the truth, as far as the level-0.5 cut allows."""
    ex = exact_measurements(sc.truth)
    q = math.sqrt(-2 * math.log(LEVEL)) * 0.999
    for i in range(sc.n):
        for j in range(sc.n):
            f = sc.distance[i, j]
            if f is None:
                continue
            a, s1, s2 = f.params
            sc.distance[i, j] = fuzzloc.gfn(float(ex["distance"][i, j]) - s2 * q, s1, s2)  # truth at the upper side
    return sc


def _outlier(sc, rng):
    ex = exact_measurements(sc.truth)
    while True:
        i, j = rng.choice(sc.n, 2, replace=False)
        if sc.distance[i, j] is not None:
            break
    v = float(ex["distance"][i, j]) * 1.8 + 5
    sc.distance[i, j] = fuzzloc.gfn(v, 0.02 * v, 0.02 * v)
    return sc


def run(groups=GROUPS, n=N):
    """The table's rows (the compiled engine loaded first, so that no group pays for it)."""
    import gtsam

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
                    sc = _biased(sc)
                elif case == "one outlier":
                    sc = _outlier(sc, rng)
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
                    graph, values = _gtsam_azimuth(sc, init, res.reference)
                else:
                    H = res.poses["heading"].cuts[1]
                    init = np.stack([mid_x, mid_y, np.where(np.isfinite(H.lo), 0.5 * (H.lo + H.hi), 0.0)], axis=1)
                    graph, values = _gtsam_bearing(sc, init, res.reference)
                t0 = time.perf_counter()
                result = gtsam.LevenbergMarquardtOptimizer(graph, values).optimize()
                marginals = gtsam.Marginals(graph, result)
                t_gt += time.perf_counter() - t0
                inside = _containment_gtsam(kind, result, marginals, truth, res.reference)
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
    import gtsam

    init = np.stack([np.where(np.isfinite(X.hi - X.lo), 0.5 * (X.lo + X.hi), 0.0),
                     np.where(np.isfinite(Y.hi - Y.lo), 0.5 * (Y.lo + Y.hi), 0.0)], axis=1)
    graph, values = _gtsam_azimuth(sc, init, ref)
    t0 = time.perf_counter()
    result = gtsam.LevenbergMarquardtOptimizer(graph, values).optimize()
    marginals = gtsam.Marginals(graph, result)
    t_gt = time.perf_counter() - t0
    inside = _containment_gtsam("azimuth", result, marginals, truth, ref)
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
