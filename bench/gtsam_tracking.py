"""GTSAM on the MRCLAM stretches the tracker is measured on (``bench/tracking.py``), side by side.

    python -m bench gtsam-tracking
    python -m bench.gtsam_tracking [--json]

The graph: a Pose2 per robot at every step time (those of ``fuzzloc.track``) and at the time of
every measurement it takes part in (as the tracker's nodes: nothing is moved to the grid).
Consecutive poses of a robot: a BetweenFactorPose2 of the commanded speed and turn rate (the
midpoints of the merged odometry samples' cores, as the tracker reads them) integrated exactly
(arcs) over the interval; its covariance that of a speed and a turn rate of sigma = support
half-width / 3 (the support as 3 sigma; the widest sample over the interval), to first order.
Measurements: BearingRangeFactor2D to the landmarks (known Point2 with priors of the same
model: their tfn's half-width / 3) and BearingRangeFactorPose2 between robots, mean the core's
midpoint, sigma the support's half-width / 3, under a Huber kernel (k = 1.345). Each robot's first
pose has a weak prior (10 m, pi rad), so that a robot no measurement reaches stays defined.
Levenberg-Marquardt (batch, the whole stretch: a smoother) starts from the ground truth at every
pose (so that the figures compare the estimate and its covariance, not convergence), then the
marginals; iSAM2 (relinearization threshold 0.01, QR) takes the factors step by step and estimates each
step's poses from the data up to it (a filter).

At the step times, for each method: the RMSE of the position (for fuzzloc, of the box's centre,
bounded boxes only); the share of the (step, robot) whose true position lies in the 3-sigma ellipse
of GTSAM's marginal (Mahalanobis distance <= 3) or in fuzzloc's box (position only, as GTSAM's;
window 10, levels 0 and 0.5; an empty step holds nothing), and of the steps with all 5 robots
inside; sides, the larger side of the box around the 3-sigma ellipse (2 x 3 sigma along x and y) or
of fuzzloc's box, median and p90 (fuzzloc: over the steps it reports, not empty); for GTSAM, the
factor by which its ellipses must be inflated to hold 98 % of the true positions, and the sides so
inflated. Seconds: GTSAM's graph building, optimization and marginals (iSAM2: building and the
updates with each step's marginals); fuzzloc's ``track``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .common import markdown_table, warm_tracking
from .mrclam_stretches import DATASETS, DURATION, STARTS, data_dir, missing_reason, quantile, section_main

SIGMAS_PER_SUPPORT = 3.0  # a support's half-width is this many sigmas
HUBER_K = 1.345
WEAK_PRIOR = (10.0, 10.0, math.pi)
FLOOR = 1e-4  # m or rad: the smallest sigma of a factor (keeps crisp numbers from a singular model)
INFLATE_TO = 0.98


def _mid_sigma(cuts):
    """``(mean, sigma)`` from the cuts at levels ``(0, 1)`` (an ``(2, K)`` interval array): the core's
    midpoint, the support's half-width / 3."""
    return 0.5 * (cuts.lo[1] + cuts.hi[1]), np.maximum((cuts.hi[0] - cuts.lo[0]) / (2 * SIGMAS_PER_SUPPORT), FLOOR)


def _arcs(theta, v, w, h):
    """World displacement of constant ``(v, w)`` over ``h`` from heading ``theta`` (exact arcs)."""
    turn = w * h
    small = np.abs(turn) < 1e-9
    ws = np.where(small, 1.0, w)
    dx = np.where(small, v * h * np.cos(theta), v / ws * (np.sin(theta + turn) - np.sin(theta)))
    dy = np.where(small, v * h * np.sin(theta), -v / ws * (np.cos(theta + turn) - np.cos(theta)))
    return dx, dy, turn


def odometry_between(odo, node_t):
    """Relative poses (in the first pose's frame) and their covariances between consecutive
    ``node_t`` of one robot, from its merged samples ``odo = (t, (v, sigma_v), (omega, sigma_omega))``.

    Returns ``rel (K - 1, 3)``, ``cov (K - 1, 3, 3)``.
    """
    ot, vt, wt = odo
    cuts = np.union1d(node_t, ot[(ot > node_t[0]) & (ot < node_t[-1])])
    h = np.diff(cuts)
    k = np.searchsorted(ot, cuts[:-1], side="right") - 1  # the sample in force (-1: none yet: still)
    (v, sv), (w, sw) = vt, wt
    kk = np.maximum(k, 0)
    v, w, sv, sw = np.where(k >= 0, v[kk], 0.0), np.where(k >= 0, w[kk], 0.0), sv[kk], sw[kk]
    theta = np.concatenate([[0.0], np.cumsum(w * h)])
    dx, dy, _ = _arcs(theta[:-1], v, w, h)
    x, y = np.concatenate([[0.0], np.cumsum(dx)]), np.concatenate([[0.0], np.cumsum(dy)])
    at = np.searchsorted(cuts, node_t)
    a, b = at[:-1], at[1:]
    ca, sa = np.cos(theta[a]), np.sin(theta[a])
    ex, ey = x[b] - x[a], y[b] - y[a]
    rel = np.stack([ca * ex + sa * ey, -sa * ex + ca * ey, theta[b] - theta[a]], axis=1)
    # the widest sample over each interval, and the mean speed: the first-order covariance of
    # (dx, dy, dθ) ~ (v H, v H² ω / 2, ω H) in (v, ω)
    seg_of = np.searchsorted(at, np.arange(len(h)), side="right") - 1
    sv_max, sw_max = np.zeros(len(a)), np.zeros(len(a))
    np.maximum.at(sv_max, seg_of, sv)
    np.maximum.at(sw_max, seg_of, sw)
    H = node_t[1:] - node_t[:-1]
    vm = np.abs(rel[:, 0]) / np.maximum(H, 1e-12)
    J = np.zeros((len(a), 3, 2))
    J[:, 0, 0], J[:, 1, 1], J[:, 2, 1] = H, vm * H * H / 2, H
    cov = J @ (np.stack([sv_max ** 2, sw_max ** 2], axis=1)[:, :, None] * np.swapaxes(J, 1, 2))
    return rel, cov + np.eye(3) * FLOOR ** 2


def _truth_at(truth, t, robot):
    """One robot's true pose at ``t`` (clamped to the truth's span; headings unwrapped): the start."""
    th = np.unwrap(truth.heading[:, robot])
    return [np.interp(t, truth.t, a) for a in (truth.x[:, robot], truth.y[:, robot], th)]


class Graph:
    """The factor graph of a stretch (see the module's docstring) and its pose keys."""

    def __init__(self, motion, times):
        import gtsam

        self.graph, self.values = gtsam.NonlinearFactorGraph(), gtsam.Values()
        self.factor_t = []  # each factor's time (its latest pose's), for the incremental solver
        n, lv = motion.n, (0.0, 1.0)
        v, w = motion.odometry_cuts(lv)
        rows, brg = motion.measurement_cuts("bearing", lv)
        rows_d, dst = motion.measurement_cuts("distance", lv)
        assert np.array_equal(rows, rows_d), "every MRCLAM measurement has a bearing and a range"
        self.node_t, self.offset, start = [], [], 0
        for r in range(n):
            t = np.unique(np.concatenate([times, motion.meas_t[motion.meas_from == r], motion.meas_t[motion.meas_to == r]]))
            self.node_t.append(t)
            self.offset.append(start)
            start += len(t)
        self.landmark_key, self.landmarks = start, motion.landmarks
        self._poses(motion, v, w)
        self._landmarks(motion)
        self._measurements(motion, rows, _mid_sigma(brg), _mid_sigma(dst))
        self.step_keys = np.stack([self.offset[r] + np.searchsorted(self.node_t[r], times) for r in range(n)], axis=1)

    def _add(self, factor, t):
        self.graph.add(factor)
        self.factor_t.append(t)

    def _poses(self, motion, v, w):
        """Initial values (the truth), weak priors, and the odometry between consecutive poses."""
        import gtsam

        (vm, vs), (wm, ws) = _mid_sigma(v), _mid_sigma(w)
        weak = gtsam.noiseModel.Diagonal.Sigmas(np.array(WEAK_PRIOR))
        for r, t in enumerate(self.node_t):
            x, y, th = _truth_at(motion.truth, t, r)
            k0 = self.offset[r]
            for k in range(len(t)):  # GTSAM's Python API takes one value and one factor at a time
                self.values.insert(k0 + k, gtsam.Pose2(x[k], y[k], th[k]))
            self._add(gtsam.PriorFactorPose2(k0, gtsam.Pose2(x[0], y[0], th[0]), weak), t[0])
            s = motion.odo_robot == r
            rel, cov = odometry_between((motion.odo_t[s], (vm[s], vs[s]), (wm[s], ws[s])), t)
            for k in range(len(rel)):
                self._add(gtsam.BetweenFactorPose2(k0 + k, k0 + k + 1, gtsam.Pose2(*rel[k]),
                                                   gtsam.noiseModel.Gaussian.Covariance(cov[k])), t[k + 1])

    def _landmarks(self, motion):
        import gtsam

        (xm, xs), (ym, ys) = (_mid_sigma(c) for c in motion.landmark_cuts((0.0, 1.0)))
        for k in range(motion.landmarks):
            p = np.array([xm[k], ym[k]])
            self.values.insert(self.landmark_key + k, p)
            self._add(gtsam.PriorFactorPoint2(self.landmark_key + k, p,
                                              gtsam.noiseModel.Diagonal.Sigmas(np.array([xs[k], ys[k]]))), -math.inf)

    def _measurements(self, motion, rows, brg, dst):
        """Bearing-range factors under a Huber kernel, each at its own time's poses."""
        import gtsam

        n = motion.n
        huber = gtsam.noiseModel.mEstimator.Huber.Create(HUBER_K)
        t, i, j = motion.meas_t[rows], motion.meas_from[rows], motion.meas_to[rows]
        ki = np.array([self.offset[a] + np.searchsorted(self.node_t[a], b) for a, b in zip(i.tolist(), t.tolist())])
        for m, (a, b) in enumerate(zip(i.tolist(), j.tolist())):
            model = gtsam.noiseModel.Robust.Create(huber, gtsam.noiseModel.Diagonal.Sigmas(np.array([brg[1][m], dst[1][m]])))
            bearing, rng = gtsam.Rot2(float(brg[0][m])), float(dst[0][m])
            if b >= n:
                self._add(gtsam.BearingRangeFactor2D(int(ki[m]), self.landmark_key + b - n, bearing, rng, model), t[m])
            else:
                kj = self.offset[b] + int(np.searchsorted(self.node_t[b], t[m]))
                self._add(gtsam.BearingRangeFactorPose2(int(ki[m]), kj, bearing, rng, model), t[m])


def solve(graph: Graph):
    """Batch Levenberg-Marquardt and the marginals: ``(result, marginals, optimize_s, marginals_s)``."""
    import gtsam

    t0 = time.perf_counter()
    result = gtsam.LevenbergMarquardtOptimizer(graph.graph, graph.values, gtsam.LevenbergMarquardtParams()).optimize()
    t1 = time.perf_counter()
    marginals = gtsam.Marginals(graph.graph, result)
    return result, marginals, t1 - t0, time.perf_counter() - t1


def incremental(graph: Graph, times):
    """iSAM2 as a filter: at each step, the factors and poses up to its time are added, and the
    step's poses are estimated from the data so far. Returns ``(mu, cov, seconds)`` as
    :func:`step_estimates`."""
    import gtsam

    params = gtsam.ISAM2Params()
    params.setRelinearizeThreshold(0.01)
    # QR: a robot seen by nothing yet has only its weak prior, 1e8 below its odometry's information,
    # which Cholesky reports as an indeterminate system
    params.setFactorization("QR")
    isam = gtsam.ISAM2(params)
    ft = np.asarray(graph.factor_t)
    key_t = np.concatenate(graph.node_t + [np.full(graph.landmarks, -np.inf)])
    S, n = graph.step_keys.shape
    mu, cov = np.empty((S, n, 2)), np.empty((S, n, 2, 2))
    f_done, k_done = np.zeros(len(ft), bool), np.zeros(len(key_t), bool)
    t0 = time.perf_counter()
    for s, t in enumerate(times):  # GTSAM's Python API: one update per step, one factor at a time
        f_new, k_new = ~f_done & (ft <= t), ~k_done & (key_t <= t)
        f_done |= f_new
        k_done |= k_new
        new, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
        for i in np.flatnonzero(f_new).tolist():
            new.add(graph.graph.at(i))
        for k in np.flatnonzero(k_new).tolist():
            values.insert(k, graph.values.atPose2(k) if k < graph.landmark_key else graph.values.atPoint2(k))
        isam.update(new, values)
        est = isam.calculateEstimate()
        for r in range(n):
            key = int(graph.step_keys[s, r])
            mu[s, r], cov[s, r] = _world(est.atPose2(key), isam.marginalCovariance(key))
    return mu, cov, time.perf_counter() - t0


def _world(pose, c3):
    """A Pose2's position and its covariance from the pose's frame to the world's."""
    c, si = math.cos(pose.theta()), math.sin(pose.theta())
    R = np.array([[c, -si], [si, c]])
    return (pose.x(), pose.y()), R @ c3[:2, :2] @ R.T


def step_estimates(graph: Graph, result, marginals):
    """Positions ``(S, n, 2)`` and their world-frame covariances ``(S, n, 2, 2)`` at the step times."""
    keys = graph.step_keys
    S, n = keys.shape
    mu, cov = np.empty((S, n, 2)), np.empty((S, n, 2, 2))
    for s in range(S):  # one marginal per pose: GTSAM's Python API
        for r in range(n):
            mu[s, r], cov[s, r] = _world(result.atPose2(int(keys[s, r])), marginals.marginalCovariance(int(keys[s, r])))
    return mu, cov


def gtsam_arrays(mu, cov, truth_x, truth_y) -> dict:
    """Per (step, robot): the error of the estimate, whether the truth is in the 3-sigma ellipse,
    the ellipse's larger side along the axes (2 x 3 sigma) and the Mahalanobis distance."""
    e = np.stack([truth_x, truth_y], axis=-1) - mu
    known = np.isfinite(e).all(axis=-1)
    d2 = np.einsum("...i,...ij,...j->...", np.where(known[..., None], e, 0.0), np.linalg.inv(cov), np.where(known[..., None], e, 0.0))
    maha = np.sqrt(d2)
    return {"known": known, "err": e, "inside": maha <= 3.0, "maha": maha, "reported": np.ones(len(e), bool),
            "side": 2 * 3.0 * np.sqrt(np.maximum(cov[..., 0, 0], cov[..., 1, 1]))}


def fuzzloc_arrays(res, level) -> dict:
    """The same for a level of a tracking result: the box's centre, the truth's position in the box."""
    t, X, Y = res.truth, res.poses["x"], res.poses["y"]
    ok = res.status[level][:, None]
    with np.errstate(invalid="ignore"):
        inside = (X.lo[level] <= t.x) & (t.x <= X.hi[level]) & (Y.lo[level] <= t.y) & (t.y <= Y.hi[level]) & ok
        centre = np.stack([0.5 * (X.lo[level] + X.hi[level]), 0.5 * (Y.lo[level] + Y.hi[level])], axis=-1)
        e = np.stack([t.x, t.y], axis=-1) - centre  # NaN where unbounded or empty: left out of the RMSE
    side = np.where(ok, np.fmax(X.hi[level] - X.lo[level], Y.hi[level] - Y.lo[level]), np.nan)
    return {"known": np.isfinite(t.x) & np.isfinite(t.y), "err": e, "inside": inside, "maha": None, "side": side,
            "reported": res.status[level].copy()}


def metrics(a) -> dict:
    """RMSE, coverage, sides (and for an estimate with covariances, the inflation to 98 %)."""
    known, e = a["known"], a["err"]
    fin = known & np.isfinite(e).all(axis=-1)
    side = a["side"][known & ~np.isnan(a["side"])]
    rep = known & a["reported"][:, None]
    out = {"robot_steps": int(known.sum()), "inside": float(a["inside"][known].mean()),
           "inside_reported": float(a["inside"][rep].mean()) if rep.any() else float("nan"),
           "all_inside_steps": float(a["inside"][known.all(axis=1)].all(axis=1).mean()),
           "rmse": float(np.sqrt(np.mean(np.sum(e[fin] ** 2, axis=-1)))) if fin.any() else float("nan"),
           "side_median": quantile(side, 0.5), "side_p90": quantile(side, 0.9), "reported": float(a["reported"].mean())}
    if a["maha"] is not None:
        k = max(quantile(a["maha"][known], INFLATE_TO) / 3.0, 1.0)
        out.update(inflate_98=k, inflated_side_median=k * out["side_median"], inflated_side_p90=k * out["side_p90"])
    return out


def _timed(fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def stretch(ds, start, pool) -> dict:
    """GTSAM (batch and iSAM2) and fuzzloc on one 60 s stretch (their arrays go to ``pool``)."""
    from fuzzloc.io.motion_read import parse_motion
    from fuzzloc.io.mrclam import import_mrclam
    from fuzzloc.track import step_times, track

    from .tracking import LEVELS, WINDOW

    motion = parse_motion(import_mrclam(ds, start, DURATION))
    times = step_times(motion, float(motion.meta["dt"]))
    truth = motion.truth.at(times)
    graph, build_s = _timed(Graph, motion, times)
    result, marginals, opt_s, marg_s = solve(graph)
    (mu, cov), est_s = _timed(step_estimates, graph, result, marginals)
    imu, icov, isam_s = incremental(graph, times)
    res, fz_s = _timed(lambda: track(motion, levels=LEVELS, window=WINDOW))
    arrays = {"GTSAM batch LM": gtsam_arrays(mu, cov, truth["x"], truth["y"]),
              "GTSAM iSAM2 (filter)": gtsam_arrays(imu, icov, truth["x"], truth["y"]),
              **{f"fuzzloc r = {lv:g}": fuzzloc_arrays(res, l) for l, lv in enumerate(res.levels)}}
    seconds = {"GTSAM batch LM": build_s + opt_s + marg_s + est_s, "GTSAM iSAM2 (filter)": build_s + isam_s,
               **{f"fuzzloc r = {lv:g}": fz_s for lv in res.levels}}
    pool.append(arrays)
    return {"dataset": ds.name, "start": start, "factors": int(graph.graph.size()), "poses": int(graph.landmark_key),
            "times": {"build_s": build_s, "optimize_s": opt_s, "marginals_s": marg_s + est_s, "isam2_s": isam_s, "fuzzloc_s": fz_s},
            "methods": {k: {**metrics(a), "seconds": seconds[k]} for k, a in arrays.items()}}


def _pooled(name, rows, pool) -> dict:
    methods = {}
    for k in pool[0]:
        cat = {f: (None if pool[0][k][f] is None else np.concatenate([p[k][f] for p in pool])) for f in pool[0][k]}
        methods[k] = {**metrics(cat), "seconds": sum(r["methods"][k]["seconds"] for r in rows)}
    return {"dataset": name, "stretches": len(rows), "methods": methods}
def run(starts=None) -> dict:
    """Every stretch of ``bench/tracking.py`` (``{"skipped": reason}`` without GTSAM or the recordings)."""
    try:
        import gtsam  # noqa: F401  (optional: pip install gtsam)
    except ImportError:
        return {"skipped": "GTSAM is not installed (`pip install gtsam`)"}
    root = data_dir()
    if root is None:
        return {"skipped": missing_reason()}
    from fuzzloc.io.mrclam_files import read_dataset

    warm_tracking()
    rows, pooled_rows = [], []
    for name in DATASETS:
        ds = read_dataset(root / name)
        mine, pool = [], []
        for s in (starts or STARTS)[name]:
            print(f"  GTSAM {name} +{s:g} s ...", flush=True)
            mine.append(stretch(ds, s, pool))
        rows += mine
        pooled_rows.append(_pooled(name, mine, pool))
    return {"rows": rows, "pooled": pooled_rows}


# ---------------------------------------------------------------- markdown

def _cells(m) -> list:
    pct = lambda x: f"{100 * x:.1f} %"  # noqa: E731
    inflated = ([f"{m['inflate_98']:.2f}", f"{m['inflated_side_median']:.2f} / {m['inflated_side_p90']:.2f}"]
                if "inflate_98" in m else ["", ""])
    return [pct(m["reported"]), f"{m['rmse']:.3f}", pct(m["inside"]), pct(m["inside_reported"]), pct(m["all_inside_steps"]), f"{m['side_median']:.2f} / {m['side_p90']:.2f}",
            *inflated, f"{m['seconds']:.1f}"]


_HEAD = ["steps reported (not empty)", "RMSE m (estimate or box centre)", "truth inside (3-sigma ellipse or box)", "inside, over the steps reported", "steps all 5 inside",
         "sides m (median / p90)", "inflation for 98 %", "inflated sides m", "seconds"]


def render(d) -> str:
    """The markdown section of ``docs/benchmarks.md`` (and of ``docs/tracking.md``)."""
    head = "## fuzzloc and GTSAM tracking the MRCLAM recordings\n\n"
    if "skipped" in d:
        return head + f"Skipped: {d['skipped']}."
    short = lambda name: "D" + name[-1]  # noqa: E731
    pool = markdown_table(["dataset", "stretches", "method"] + _HEAD, [
        [short(p["dataset"]), p["stretches"], k] + _cells(m) for p in d["pooled"] for k, m in p["methods"].items()])
    per = markdown_table(["stretch", "GTSAM factors (poses)", "method"] + _HEAD, [
        [f"{short(r['dataset'])} +{r['start']:g} s", f"{r['factors']} ({r['poses']})", k] + _cells(m)
        for r in d["rows"] for k, m in r["methods"].items()])
    load = d.get("load")
    note = f" Load average before this section: {load:.2f} (2 cores, shared)." if load is not None and load > 1 else ""
    doc = " ".join(" ".join(p.split()) for p in __doc__.split("\n\n")[2:])
    return (head + "Command: `.venv/bin/python -m bench gtsam-tracking` (`bench/gtsam_tracking.py`, GTSAM from "
            f"`pip install gtsam`), on the stretches of the section above. {doc}{note}\n\nPooled over the stretches "
            "(seconds summed):\n\n" + pool + "\n\nPer stretch:\n\n" + per)


def csv_rows(d) -> list:
    """One flat row per (stretch, method) and per pooled method, for ``bench/results/gtsam_tracking.csv``."""
    if "skipped" in d:
        return []
    rows = [{"dataset": r["dataset"], "start": r["start"], "factors": r["factors"], "method": k, **m}
            for r in d["rows"] for k, m in r["methods"].items()]
    return rows + [{"dataset": p["dataset"], "start": "pooled", "method": k, **m} for p in d["pooled"] for k, m in p["methods"].items()]


def main(argv=None):
    section_main(__doc__, run, render, argv)


if __name__ == "__main__":
    main()
