"""Calibrate the MRCLAM error model on Datasets 6 and 7 against their ground truth, and check it.

Run: .venv/bin/python tools/calibrate_mrclam.py [--data DIR] [--merge S] [--lag S] [--margin K] [--spans 2,5,10]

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

Spans (``--spans L1,L2,...``, instead of the rest): per span length, the true turn, sweep and path
length against the commands integrated over the span (``fuzzloc.io.mrclam_spans``), the fitted
``SpanSpread`` times the margin (the advance's lower terms the least that keep the tracker's
relation on every span's true poses), what falls outside, and the cross-check of one dataset's fit
on the other (``docs/tracking.md``, "Spans").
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
from fuzzloc.io.mrclam_model import (MARGIN, MrclamErrorModel, RangeBand, SpanSpread, Spread, merge_odometry,  # noqa: E402
                                     range_params, trap_params)
from fuzzloc.io.mrclam_spans import span_commands  # noqa: E402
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
            if kind == "range":  # by the bearing it was read at, where the model has a band
                p = range_params(model, prefix, both[:, 3], both[:, 4])
            else:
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
    dt = model.merge or 0.5
    print(f"\nthe motion relation between consecutive nodes (odometry, measurement and {dt:g} s step times), "
          "true poses allowed off by (position m, heading rad):")
    for k in (6, 7):
        ds = read_dataset(os.path.join(data_dir, f"MRCLAM_Dataset{k}"))
        for tol in ((0.0, 0.0), (0.001, 0.01), (0.003, 0.03)):
            steps, bad = relation_check(ds, model, *tol, dt=dt)
            print(f"  Dataset{k} tolerance {tol}: {bad} of {steps} node steps break it ({100.0 * bad / steps:.3f} %)")


#: spans: the truth sampled every SPAN_GRID s, a span starting every SPAN_EVERY s (every phase of a
#: 0.5 s merge period pooled)
SPAN_GRID, SPAN_EVERY = 0.05, 0.1


def span_samples(ds, length, lag):
    """Per span of ``length`` s (every robot, a start every ``SPAN_EVERY`` s): the true turn, sweep
    (lo, hi), path length, heading at both ends, displacement, and the commanded turn, sweep (lo, hi),
    distance: ``(S, 13)`` columns ``turn, sweep_lo, sweep_hi, dist, th_a, th_b, dx, dy, c_turn,
    c_lo, c_hi, c_dist, robot``. Spans with an unknown truth anywhere are left out (counted)."""
    from numpy.lib.stride_tricks import sliding_window_view as windows

    rows, unknown = [], 0
    m = int(round(length / SPAN_GRID))
    step = int(round(SPAN_EVERY / SPAN_GRID))
    for r, (odo, gt) in enumerate(zip(ds.odometry, ds.truth)):
        t = np.arange(odo[0, 0] + lag, min(odo[-1, 0], gt[-1, 0]), SPAN_GRID)
        if len(t) <= m:
            continue
        x, y, th = poses_at(gt, t)
        W, X, Y = (windows(a, m + 1)[::step] for a in (th, x, y))
        ok = np.isfinite(W).all(axis=1) & np.isfinite(X[:, [0, -1]]).all(axis=1)
        unknown += int((~ok).sum())
        W, X, Y = W[ok], X[ok], Y[ok]
        ta = t[: len(ok) * step: step][ok]
        pre, suf = W - W[:, :1], W[:, -1:] - W
        turn = W[:, -1] - W[:, 0]
        half = 0.5 * turn
        small = np.abs(half) < 1e-9
        arc = np.where(small, 1.0, half / np.sin(np.where(small, 1.0, half)))  # the arc of a constant turn over its chord
        dx, dy = X[:, -1] - X[:, 0], Y[:, -1] - Y[:, 0]
        c = span_commands(odo, ta, ta + m * SPAN_GRID, lag)
        rows.append(np.column_stack([turn, np.minimum(pre.min(1), suf.min(1)), np.maximum(pre.max(1), suf.max(1)),
                                     np.hypot(dx, dy) * arc, W[:, 0], W[:, -1], dx, dy, c["turn"], *c["sweep"],
                                     c["distance"], np.full(len(ta), r)]))
    return np.concatenate(rows), unknown


def span_fit(a, length):
    """The exact-fit :class:`SpanSpread` of span samples ``a`` (turn and advance cores at the median).

    The advance's upper terms hold every true path length (the chord times the arc of a constant
    turn); its lower terms are the least that keep the relation on every span's true poses: a robot
    turning on the spot moves its tracked point backwards or sideways by a centimetre or two (the
    Vicon's centre is not the wheels' axis), which only an advance below 0 allows."""
    turn = fit_spread(a[:, 0], a[:, 8], a[:, 8], a[:, 8], core="abs")
    sweep = Spread(*fit_side(a[:, 9] - a[:, 1], np.abs(a[:, 9])), *fit_side(a[:, 2] - a[:, 10], np.abs(a[:, 10])))
    up = fit_spread(a[:, 3], a[:, 11], a[:, 11], a[:, 11], core="rel")
    probe = SpanSpread(length, turn, sweep, dataclasses.replace(up, below_abs=0.0, below_rel=0.0))
    need = _advance_below(probe, a)
    below = fit_side(need, np.abs(a[:, 11]))
    return dataclasses.replace(probe, advance=dataclasses.replace(up, below_abs=below[0], below_rel=below[1]))


def _advance_below(sp, a, iterations=40):
    """Per span, the least amount below the commanded distance the advance must reach for the
    relations to hold on its true poses (bisection, all spans at once)."""
    lo, hi = np.zeros(len(a)), np.full(len(a), 2.0)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        ok = ~_relation_broken(sp, a, below=mid)
        hi, lo = np.where(ok, mid, hi), np.where(ok, lo, mid)
    return hi


def _relation_broken(sp, a, tol_pos=0.0, tol_heading=0.0, below=None):
    """Per span: its true poses break ``x_b − x_a ∈ A cos Φ`` or ``y_b − y_a ∈ A sin Φ`` (``below``:
    the advance's low end moved to the commanded distance minus it)."""
    W = trap_params(sp.sweep, a[:, 9], a[:, 10])
    D = trap_params(sp.advance, a[:, 11], a[:, 11])
    d_lo = D[:, 0] if below is None else a[:, 11] - below
    wl, wh = np.minimum(W[:, 0], 0.0), np.maximum(W[:, 3], 0.0)
    lo = np.maximum(a[:, 4] + wl, a[:, 5] - wh) - tol_heading
    hi = np.minimum(a[:, 4] + wh, a[:, 5] - wl) + tol_heading
    ex = _times_hull(d_lo, D[:, 3], *_cos_hull(lo, hi))
    ey = _times_hull(d_lo, D[:, 3], *_cos_hull(lo - np.pi / 2, hi - np.pi / 2))
    e = 2 * tol_pos
    return (lo > hi) | (a[:, 6] < ex[0] - e) | (a[:, 6] > ex[1] + e) | (a[:, 7] < ey[0] - e) | (a[:, 7] > ey[1] + e)


def span_outside(sp, a, tol_pos=0.0, tol_heading=0.0):
    """``(turn, sweep, distance, relation, samples)``: spans whose truth falls outside the supports,
    and those whose true poses, each allowed ``tol_pos`` m and ``tol_heading`` rad off (the ground
    truth's own noise), break the tracker's relations (docs/tracking.md, "Spans")."""
    T = trap_params(sp.turn, a[:, 8], a[:, 8])
    W = trap_params(sp.sweep, a[:, 9], a[:, 10])
    D = trap_params(sp.advance, a[:, 11], a[:, 11])
    turn = (a[:, 0] < T[:, 0]) | (a[:, 0] > T[:, 3])
    sweep = (a[:, 1] < np.minimum(W[:, 0], 0)) | (a[:, 2] > np.maximum(W[:, 3], 0))
    dist = a[:, 3] > D[:, 3]  # a path length above the advance's support
    rel = _relation_broken(sp, a, tol_pos, tol_heading) | turn
    return int(turn.sum()), int(sweep.sum()), int(dist.sum()), int(rel.sum()), len(a)


def report_spans(data_dir, lengths, lag, margin):
    """Fit the spans of each length on Datasets 6 and 7, print the quantiles, fits and checks."""
    per = {k: read_dataset(os.path.join(data_dir, f"MRCLAM_Dataset{k}")) for k in (6, 7)}
    print(f"\nspans (lag {lag} s; truth every {SPAN_GRID} s, a span starting every {SPAN_EVERY} s):")
    for L in lengths:
        got = {k: span_samples(ds, L, lag) for k, ds in per.items()}
        a = np.concatenate([g[0] for g in got.values()])
        print(f"  {L:g} s: {len(a)} spans ({sum(g[1] for g in got.values())} with the truth unknown on the way)")
        for name, x in (("turn - commanded [rad]", a[:, 0] - a[:, 8]), ("sweep low - commanded", a[:, 1] - a[:, 9]),
                        ("sweep high - commanded", a[:, 2] - a[:, 10]), ("path length - commanded [m]", a[:, 3] - a[:, 11])):
            print(f"    {name:26s} {_q(x)}")
        sp = span_fit(a, L).widened(margin)
        print(f"    ({L:g}, {_tuple_text(sp.turn)}, {_tuple_text(sp.sweep)}, {_tuple_text(sp.advance)}),  # fit x {margin:g}")
        print(f"    truth outside (turn, sweep, path length above the advance, the relations; of spans): {span_outside(sp, a)}")
        for tol in ((0.001, 0.01), (0.003, 0.03)):
            print(f"    the relations with the true poses allowed {tol} (m, rad) off: {span_outside(sp, a, *tol)[3]}")
        for f, g in ((6, 7), (7, 6)):
            alone = span_fit(got[f][0], L).widened(margin)
            print(f"    fitted on Dataset{f} alone, Dataset{g} outside: {span_outside(alone, got[g][0])}")


def _tuple_text(s):
    up = [float(np.ceil(round(x * 1e4, 6)) / 1e4) for x in (s.below_abs, s.below_rel, s.above_abs, s.above_rel)]
    return "(" + ", ".join(f"{v:.4f}" for v in (*up, s.core_abs, s.core_rel)) + ")"


def band_fit(e, b2, side):
    """The tightest ``c + k b2`` (least mean over the samples) below (``side < 0``) or above every
    relative error ``e`` at squared bearing ``b2``: ``(c, k)``, ``k`` on a grid of 0.005."""
    best = None
    for k in np.linspace(-1.5, 1.5, 601):
        c = float(np.min(e - k * b2)) if side < 0 else float(np.max(e - k * b2))
        w = -(c + k * float(np.mean(b2))) if side < 0 else c + k * float(np.mean(b2))
        if best is None or w < best[0]:
            best = (w, c, float(k))
    return best[1], best[2]


def range_band(e, b):
    """The exact-fit :class:`RangeBand` of relative range errors ``e`` at bearings ``b``: the band's
    coefficients rounded outward to 1e-4 at ``β = 0`` (the ``β²`` terms as found), the core the
    least-squares line of the errors in ``β²`` (their mean), ``abs`` 1 mm (the landmarks' listed
    positions and the truth's noise)."""
    b2 = b * b
    (l0, l2), (h0, h2) = band_fit(e, b2, -1), band_fit(e, b2, 1)
    c2, c0 = np.polyfit(b2, e, 1)
    return RangeBand(float(np.floor(l0 * 1e4) / 1e4), l2, float(np.ceil(h0 * 1e4) / 1e4), h2, round(float(c0), 4),
                     round(float(c2), 4), 0.001)


def _band_text(band):
    """The band's terms as code, each rounded outward to 1e-4 (the low ones down, the high ones up)."""
    f, c = (lambda x: float(np.floor(round(x * 1e4, 6)) / 1e4)), (lambda x: float(np.ceil(round(x * 1e4, 6)) / 1e4))
    terms = (f(band.lo0), f(band.lo2), c(band.hi0), c(band.hi2), round(band.core0, 4), round(band.core2, 4), c(band.abs))
    return "(" + ", ".join(f"{x:.4f}" for x in terms) + ")"


def band_of(samples, kind):
    """The exact-fit :class:`RangeBand` of one dataset's ``kind`` (``"robot"``, ``"landmark"``) ranges."""
    a = samples[kind]
    return range_band((a[:, 5] - a[:, 3]) / a[:, 3], np.abs(a[:, 4]))


def report_range_by_bearing(per, margin):
    """Range errors against the bearing they were read at (the camera reads a subject near the
    edge of its image as nearer): binned quantiles, the band ``[L0 + L2 β², H0 + H2 β²]`` of the
    relative error holding every sample, its mean width against the plain support's, and the
    cross-check (the band fitted on one dataset, times the margin around its centre, on the other)."""
    print("\nrange errors by bearing (relative, (true - read) / read), gross outliers left out:")
    for kind in ("landmark", "robot"):
        a = np.concatenate([p[kind] for p in per.values()])
        e, b = (a[:, 5] - a[:, 3]) / a[:, 3], np.abs(a[:, 4])
        for lo, hi in ((0, 0.1), (0.1, 0.2), (0.2, 0.3), (0.3, 0.4), (0.4, 0.5), (0.5, 2.0)):
            k = (b >= lo) & (b < hi)
            if k.any():
                print(f"  {kind:8s} |bearing| {lo:.1f}-{hi:.1f} rad ({int(k.sum()):5d}): {_q(e[k])}")
        band = range_band(e, b)
        (l0, l2), (h0, h2) = (band.lo0, band.lo2), (band.hi0, band.hi2)
        width = float(np.mean((h0 - l0) + (h2 - l2) * b * b))
        print(f"  {kind}: band L0 {l0:.4f} L2 {l2:.4f} H0 {h0:.4f} H2 {h2:.4f}, mean width {width:.4f} "
              f"(one band for all bearings: {float(e.max() - e.min()):.4f})")
        wide = band.widened(margin)
        print(f"    x {margin:g} around its centre: {_band_text(wide)}")
        for f, g in ((6, 7), (7, 6)):
            af, ag = per[f][kind], per[g][kind]
            ef, bf = (af[:, 5] - af[:, 3]) / af[:, 3], af[:, 4] ** 2
            eg, bg = (ag[:, 5] - ag[:, 3]) / ag[:, 3], ag[:, 4] ** 2
            (l0, l2), (h0, h2) = band_fit(ef, bf, -1), band_fit(ef, bf, 1)
            lo, hi = l0 + l2 * bg, h0 + h2 * bg
            c = 0.5 * (lo + hi)
            out = (eg < c - margin * (c - lo)) | (eg > c + margin * (hi - c))
            print(f"    fitted on Dataset{f} alone (x {margin:g} around the band's centre): {int(out.sum())} of {len(eg)} of Dataset{g} outside")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=os.environ.get("FUZZLOC_MRCLAM", str(ROOT.parent / "shared" / "data" / "real" / "mrclam")))
    ap.add_argument("--merge", type=float, default=MrclamErrorModel().merge)
    ap.add_argument("--lag", type=float, default=MrclamErrorModel().lag)
    ap.add_argument("--margin", type=float, default=MARGIN)
    ap.add_argument("--spans", default="", help="span lengths (s, comma-separated) to calibrate instead of the rest")
    ap.add_argument("--range-by-bearing", action="store_true", help="only the range errors against the bearing")
    args = ap.parse_args(argv)
    if not os.path.isdir(os.path.join(args.data, "MRCLAM_Dataset6")):
        print(f"{args.data}: no MRCLAM_Dataset6 here (give --data or set FUZZLOC_MRCLAM)", file=sys.stderr)
        return 2
    model = dataclasses.replace(MrclamErrorModel(), merge=args.merge, lag=args.lag)
    if args.spans:
        report_spans(args.data, [float(x) for x in args.spans.split(",")], model.span_lag, args.margin)
        return 0
    per, notes = collect(args.data, model)
    if args.range_by_bearing:
        report_range_by_bearing(per, args.margin)
        return 0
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
        alone = dataclasses.replace(model, **{k: sp.widened(args.margin) for k, sp in fits(per[a]).items()},
                                    **{k: band_of(per[a], kind).widened(args.margin) if getattr(model, k) is not None else None
                                       for k, kind in (("range_band", "robot"), ("landmark_range_band", "landmark"))})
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
