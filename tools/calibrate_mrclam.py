"""Calibrate the MRCLAM error model on Datasets 6 and 7 against their ground truth, and check it.

Run: .venv/bin/python tools/calibrate_mrclam.py [--data DIR] [--merge S] [--lag S] [--margin K]

DIR holds ``MRCLAM_Dataset6`` and ``MRCLAM_Dataset7`` (default ``$FUZZLOC_MRCLAM``, else
``../shared/data/real/mrclam``). For every quantity it prints the quantiles of the true value minus
the measured one, the smallest support terms holding every sample (gross outliers excluded:
bearing more than 0.2 rad off or range more than 20 % off, as in the dataset's README), those terms
times the margin (the defaults of ``MrclamErrorModel``), and, for the model in the code, how many
samples fall outside the supports (``docs/tracking.md``, "The MRCLAM error model").

Odometry: over each merged sample's interval the true speed and turn rate are those of the
constant-input arc of eq. 1 between the interpolated ground-truth poses at its ends
(``fuzzloc.io.mrclam_truth.true_motion``); the errors are measured against the hull of the commands
(with the response lag) the sample's number is built from.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from fuzzloc.io.mrclam_files import read_dataset  # noqa: E402
from fuzzloc.io.mrclam_model import MARGIN, MrclamErrorModel, Spread, merge_odometry, trap_params  # noqa: E402
from fuzzloc.io.mrclam_truth import poses_at, true_measurements, true_motion, wrap  # noqa: E402

GROSS_BEARING, GROSS_RANGE = 0.2, 0.2
QUANTILES = (0, 0.1, 1, 50, 99, 99.9, 100)
REL_GRID = np.linspace(0.0, 0.9, 181)
#: merge periods starting at this many evenly spaced phases are pooled (a window may start anywhere)
PHASES = 5


def odometry_samples(ds, model, phases=PHASES):
    """Per merged odometry interval of every robot: true v, omega and the hulls (NaN truth dropped).

    The merge periods start at the window's start, which the user chooses: the intervals of
    ``phases`` evenly spaced starts within one period are pooled.
    """
    rows = []
    for phase in np.arange(phases) / phases * model.merge:
        for r, odo in enumerate(ds.odometry):
            m = merge_odometry(odo, ds.t0 + phase, odo[-1, 0] + 1e-9, model.merge, model.lag)
            t = m["t"]
            v, w = true_motion(ds.truth[r], t[:-1], t[1:])
            rows.append(np.column_stack([np.full(len(v), r), t[:-1], v, w,
                                         *(x[:-1] for x in m["v"]), *(x[:-1] for x in m["omega"])]))
    a = np.concatenate(rows)
    known = np.isfinite(a[:, 2]) & np.isfinite(a[:, 3])
    return a[known], int((~known).sum())


def measurement_samples(ds):
    """Measurement rows with their true range and bearing, split into robot and landmark targets."""
    rng, brg = true_measurements(ds, ds.meas)
    a = np.column_stack([ds.meas, rng, brg])
    known = np.isfinite(rng) & np.isfinite(brg)
    a = a[known]
    gross = (np.abs(wrap(a[:, 6] - a[:, 4])) > GROSS_BEARING) | (np.abs(a[:, 5] - a[:, 3]) > GROSS_RANGE * a[:, 5])
    robot = a[:, 2] < len(ds.truth)
    return {"robot": (a[robot & ~gross], a[robot & gross]), "landmark": (a[~robot & ~gross], a[~robot & gross])}, int((~known).sum())


def fit_side(excess, magnitude, relative=True):
    """The smallest ``(abs, rel)`` with ``abs + rel |m| >= excess`` for all samples, least mean width."""
    best = None
    for rel in (REL_GRID if relative else (0.0,)):
        ab = max(0.0, float(np.max(excess - rel * magnitude)))
        width = ab + rel * float(np.mean(magnitude))
        if best is None or width < best[0] - 1e-12:
            best = (width, ab, float(rel))
    return best[1], best[2]


def fit_spread(true, lo, hi, mid, relative=True, core="abs"):
    """Support terms (exact fit) and the core offset at the median error."""
    below = fit_side(lo - true, np.abs(lo), relative)
    above = fit_side(true - hi, np.abs(hi), relative)
    if core == "rel":
        s = np.abs(mid) > 0.02
        med = float(np.median((true[s] - mid[s]) / mid[s]))
        return Spread(*below, *above, 0.0, med)
    return Spread(*below, *above, float(np.median(true - mid)), 0.0)


def _q(x):
    return " ".join(f"{v:9.4f}" for v in np.percentile(x, QUANTILES))


def _angle_hull(true, m):
    """The measured angle's branch nearest the truth: ``true`` is compared to ``m + wrap(true - m)``."""
    return m + wrap(true - m)


def collect(data_dir, model):
    """The calibration samples of Datasets 6 and 7 (a dict of arrays each) and what was left out."""
    per, notes = {}, []
    for k in (6, 7):
        ds = read_dataset(os.path.join(data_dir, f"MRCLAM_Dataset{k}"))
        o, o_unknown = odometry_samples(ds, model)
        ms, m_unknown = measurement_samples(ds)
        per[k] = {"odo": o, "robot": ms["robot"][0], "robot_gross": ms["robot"][1],
                  "landmark": ms["landmark"][0], "landmark_gross": ms["landmark"][1]}
        notes.append(f"Dataset{k}: {len(o)} odometry intervals over {PHASES} phases ({o_unknown} without ground truth at an end), "
                     f"{sum(len(x) for x in ms['robot'])} robot and {sum(len(x) for x in ms['landmark'])} landmark "
                     f"measurements with ground truth ({m_unknown} without), misread barcodes dropped {ds.dropped_unknown}, "
                     f"gross outliers {len(ms['robot'][1])} robot / {len(ms['landmark'][1])} landmark")
    return per, notes


def pooled(per):
    return {key: np.concatenate([p[key] for p in per.values()]) for key in next(iter(per.values()))}


def fits(s):
    """The exact-fit spreads of every quantity (before the margin) on the samples ``s``."""
    odo = s["odo"]
    mid = lambda lo, hi: 0.5 * (lo + hi)  # noqa: E731
    out = {
        "v": fit_spread(odo[:, 2], odo[:, 4], odo[:, 5], mid(odo[:, 6], odo[:, 7]), core="rel"),
        "omega": fit_spread(odo[:, 3], odo[:, 8], odo[:, 9], mid(odo[:, 10], odo[:, 11]), core="rel"),
    }
    for name, a in (("", s["robot"]), ("landmark_", s["landmark"])):
        out[name + "range"] = fit_spread(a[:, 5], a[:, 3], a[:, 3], a[:, 3], core="rel")
        out[name + "bearing"] = fit_spread(_angle_hull(a[:, 6], a[:, 4]), a[:, 4], a[:, 4], a[:, 4], relative=False)
    return out


def outside(model, s):
    """Per quantity: ``(samples outside the support, samples)``; for measurements also the gross
    outliers, and per target kind the measurements with their range or bearing outside."""
    res = {}
    odo = s["odo"]
    for name, true, cols in (("v", 2, (4, 5, 6, 7)), ("omega", 3, (8, 9, 10, 11))):
        p = trap_params(getattr(model, name), *(odo[:, c] for c in cols))
        res[name] = (int(np.sum((odo[:, true] < p[:, 0]) | (odo[:, true] > p[:, 3]))), len(odo))
    for prefix, target in (("", "robot"), ("landmark_", "landmark")):
        a, g = s[target], s[target + "_gross"]
        both = np.concatenate([a, g])
        either = np.zeros(len(both), dtype=bool)
        for kind, true, meas, floor in (("range", 5, 3, 0.0), ("bearing", 6, 4, None)):
            p = trap_params(getattr(model, prefix + kind), both[:, meas], both[:, meas], floor=floor)
            t = both[:, true] if kind == "range" else _angle_hull(both[:, true], both[:, meas])
            out = (t < p[:, 0]) | (t > p[:, 3])
            either |= out
            res[prefix + kind] = (int(out[: len(a)].sum()), len(a), int(out[len(a):].sum()), len(g))
        res[target + " measurements"] = (int(either[: len(a)].sum()), len(a), int(either[len(a):].sum()), len(g))
    return res


def _cos_hull(lo, hi):
    """The range of cos over each ``[lo, hi]`` (floats, a statistic, not an enclosure)."""
    c1, c2 = np.cos(lo), np.cos(hi)
    top = np.ceil(lo / (2 * np.pi)) * 2 * np.pi <= hi
    bottom = np.ceil((lo - np.pi) / (2 * np.pi)) * 2 * np.pi + np.pi <= hi
    return np.where(bottom, -1.0, np.minimum(c1, c2)), np.where(top, 1.0, np.maximum(c1, c2))


def _times_hull(v0, v1, c0, c1):
    p = np.stack([v0 * c0, v0 * c1, v1 * c0, v1 * c1])
    return p.min(axis=0), p.max(axis=0)


def relation_check(ds, model, tol_pos, tol_heading, dt=0.5):
    """Node steps whose true poses break the motion relation of docs/tracking.md with the model's
    supports (at r = 0): ``θ_b - θ_a ∈ h Ω``, ``x_b - x_a ∈ h V cos Φ``, ``y_b - y_a ∈ h V sin Φ``.

    Nodes as the tracker places them: odometry sample times, the times of the robot's measurements
    (either end) and steps of ``dt``. The true poses may be off by ``tol_pos`` (m) and ``tol_heading``
    (rad) at each node (the ground truth's own noise). Returns ``(steps, violations)``.
    """
    steps = bad = 0
    end = max(o[-1, 0] for o in ds.odometry)
    for r, odo in enumerate(ds.odometry):
        m = merge_odometry(odo, ds.t0, end + 1e-9, model.merge, model.lag)
        V, W = trap_params(model.v, *m["v"]), trap_params(model.omega, *m["omega"])
        meas = ds.meas[(ds.meas[:, 1] == r) | (ds.meas[:, 2] == r), 0]
        nodes = np.unique(np.r_[m["t"], meas, ds.t0 + dt * np.arange(int((end - ds.t0) / dt) + 1)])
        nodes = nodes[nodes >= m["t"][0]]
        ta, tb = nodes[:-1], nodes[1:]
        g = np.searchsorted(m["t"], ta, side="right") - 1
        v0, v1, w0, w1 = V[g, 0], V[g, 3], W[g, 0], W[g, 3]
        (xa, ya, tha), (xb, yb, thb) = poses_at(ds.truth[r], ta), poses_at(ds.truth[r], tb)
        h = tb - ta
        known = np.isfinite(xa + xb + tha + thb)
        turn = ((thb - tha) < h * w0 - 2 * tol_heading) | ((thb - tha) > h * w1 + 2 * tol_heading)
        lo = np.maximum(tha + np.minimum(0, h * w0), thb - np.maximum(0, h * w1)) - tol_heading
        hi = np.minimum(tha + np.maximum(0, h * w1), thb - np.minimum(0, h * w0)) + tol_heading
        lo, hi = np.where(lo <= hi, lo, np.minimum(tha, thb)), np.where(lo <= hi, hi, np.maximum(tha, thb))
        ex = _times_hull(v0, v1, *_cos_hull(lo, hi))
        ey = _times_hull(v0, v1, *_cos_hull(lo - np.pi / 2, hi - np.pi / 2))
        move = ((xb - xa < h * ex[0] - 2 * tol_pos) | (xb - xa > h * ex[1] + 2 * tol_pos)
                | (yb - ya < h * ey[0] - 2 * tol_pos) | (yb - ya > h * ey[1] + 2 * tol_pos))
        steps += int(known.sum())
        bad += int(((turn | move) & known).sum())
    return steps, bad


def report_relation(data_dir, model):
    print("\nthe motion relation between consecutive nodes (odometry, measurement and 0.5 s step times), "
          "true poses allowed off by (position m, heading rad):")
    for k in (6, 7):
        ds = read_dataset(os.path.join(data_dir, f"MRCLAM_Dataset{k}"))
        for tol in ((0.0, 0.0), (0.001, 0.01), (0.003, 0.03)):
            steps, bad = relation_check(ds, model, *tol)
            print(f"  Dataset{k} tolerance {tol}: {bad} of {steps} node steps break it ({100.0 * bad / steps:.3f} %)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=os.environ.get("FUZZLOC_MRCLAM", str(ROOT.parent / "shared" / "data" / "real" / "mrclam")))
    ap.add_argument("--merge", type=float, default=MrclamErrorModel().merge)
    ap.add_argument("--lag", type=float, default=MrclamErrorModel().lag)
    ap.add_argument("--margin", type=float, default=MARGIN)
    args = ap.parse_args(argv)
    if not os.path.isdir(os.path.join(args.data, "MRCLAM_Dataset6")):
        print(f"{args.data}: no MRCLAM_Dataset6 here (give --data or set FUZZLOC_MRCLAM)", file=sys.stderr)
        return 2
    model = dataclasses.replace(MrclamErrorModel(), merge=args.merge, lag=args.lag)
    per, notes = collect(args.data, model)
    s = pooled(per)
    print(f"merge {model.merge} s, lag {model.lag} s")
    print("\n".join(notes))
    report_quantiles(s)
    found = fits(s)
    print(f"\nexact fit (support terms: below_abs, below_rel, above_abs, above_rel; core_abs, core_rel), then x {args.margin}:")
    for k, sp in found.items():
        print(f"  {k:17s} fit  {_spread_text(sp)}\n  {'':17s} x{args.margin:<4g} {_spread_text(sp.widened(args.margin))}")
    print(f"\nthe model in the code (merge and lag as above), truth outside the support:")
    report_outside(outside(model, s))
    for a, b in ((6, 7), (7, 6)):
        alone = dataclasses.replace(model, **{k: sp.widened(args.margin) for k, sp in fits(per[a]).items()})
        print(f"\ncross-check: fitted on Dataset{a} alone (x {args.margin}), truth of Dataset{b} outside the support:")
        report_outside(outside(alone, per[b]))
    report_relation(args.data, model)
    return 0


def _spread_text(s):
    """The spread as code, support terms rounded up to 1e-4 (never below what was found)."""
    up = [float(np.ceil(round(x * 1e4, 6)) / 1e4) for x in (s.below_abs, s.below_rel, s.above_abs, s.above_rel)]
    return f"Spread({up[0]:.4f}, {up[1]:.4f}, {up[2]:.4f}, {up[3]:.4f}, {s.core_abs:.4f}, {s.core_rel:.4f})"


def report_quantiles(s):
    odo, rr, rl = s["odo"], s["robot"], s["landmark"]
    print(f"\ntrue - measured, percentiles {QUANTILES} (gross outliers left out):")
    rows = [
        ("v - lagged hull low [m/s]", odo[:, 2] - odo[:, 4]),
        ("v - lagged hull high [m/s]", odo[:, 2] - odo[:, 5]),
        ("omega - lagged hull low [rad/s]", odo[:, 3] - odo[:, 8]),
        ("omega - lagged hull high [rad/s]", odo[:, 3] - odo[:, 9]),
        ("robot range [m]", rr[:, 5] - rr[:, 3]),
        ("robot range / true range", (rr[:, 5] - rr[:, 3]) / rr[:, 5]),
        ("robot bearing [rad]", wrap(rr[:, 6] - rr[:, 4])),
        ("landmark range [m]", rl[:, 5] - rl[:, 3]),
        ("landmark range / true range", (rl[:, 5] - rl[:, 3]) / rl[:, 5]),
        ("landmark bearing [rad]", wrap(rl[:, 6] - rl[:, 4])),
    ]
    for name, x in rows:
        print(f"  {name:34s} {_q(x)}   (n = {len(x)})")


def report_outside(res):
    for k, v in res.items():
        extra = f"; gross outliers outside {v[2]} of {v[3]}" if len(v) > 2 else ""
        print(f"  {k:20s} {v[0]} of {v[1]} ({100.0 * v[0] / max(v[1], 1):.3f} %){extra}")


if __name__ == "__main__":
    sys.exit(main())
