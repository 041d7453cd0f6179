"""Exact moving groups for the tracking guarantee tests: true trajectories of eq. 1 integrated in
mpmath (circular arcs from double inputs and times), fuzzy odometry and measurements whose cuts
hold the exact values up to a truth level (at the cuts' very ends where asked), and an exact
containment check of the tracker's boxes in the result's frame (positions against the exact
reals, headings modulo 2π)."""

from __future__ import annotations

import bisect
import math

import mpmath
import numpy as np

from fuzzloc.io.motion_read import parse_motion
from fuzzloc.track import step_times, track

MP = mpmath.MPContext()
MP.prec = 200
AXIS_HEADINGS = (0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi)
POSE = ("x", "y", "heading")


def rd(v):
    """The largest double <= the real v."""
    f = float(v)
    return math.nextafter(f, -math.inf) if MP.mpf(f) > v else f


def ru(v):
    return -rd(-v)


class Trajectories:
    """Per robot, true inputs ``(t, v, omega)`` (doubles) constant from ``t`` to the next piece,
    integrated exactly from the start poses ``(x0, y0, th0)`` (doubles)."""

    def __init__(self, x0, y0, th0, pieces):
        self.pieces, self.init = pieces, (x0, y0, th0)
        self.times = [[p[0] for p in ps] for ps in pieces]
        self.refine(MP.prec)

    def refine(self, prec):
        """Integrate again at ``prec`` bits."""
        MP.prec = prec
        self.start = []
        for r, ps in enumerate(self.pieces):
            poses = [tuple(MP.mpf(c[r]) for c in self.init)]
            for k in range(1, len(ps)):
                poses.append(_arc(*poses[-1], ps[k - 1][1], ps[k - 1][2], MP.mpf(ps[k][0]) - MP.mpf(ps[k - 1][0])))
            self.start.append(poses)

    def at(self, r, t):
        """The exact pose ``(x, y, theta)`` of robot ``r`` at the double ``t``."""
        k = bisect.bisect_right(self.times[r], t) - 1
        t0, v, w = self.pieces[r][k]
        return _arc(*self.start[r][k], v, w, MP.mpf(t) - MP.mpf(t0))


def _arc(x, y, th, v, w, h):
    v, w = MP.mpf(v), MP.mpf(w)
    if w == 0:
        return x + v * h * MP.cos(th), y + v * h * MP.sin(th), th
    th1 = th + w * h
    return x + v / w * (MP.sin(th1) - MP.sin(th)), y - v / w * (MP.cos(th1) - MP.cos(th)), th1


def fuzzy(A, B, family, tau, rng, spread, edge=None, nonneg=False):
    """A fuzzy number (JSON) whose cuts at every level <= ``tau`` hold the reals ``[A, B]``.

    ``edge`` "lo" / "hi": the real value at that end of the cut (at ``tau = 0`` the support's, at
    ``tau = 1`` the core's), no margin; otherwise margins of up to half a spread. ``crisp``: the
    value itself where it is a double, else the tightest interval of doubles around it."""
    lo, hi = rd(A), ru(B)
    if family == "crisp":
        return float(A) if A == B and MP.mpf(float(A)) == A else {"interval": [lo, hi]}
    s1, s2 = (min(spread * rng.uniform(0.5, 1.5), 0.9) for _ in range(2))
    if edge is None:
        lo, hi = lo - s1 * rng.uniform(0.0, 0.5), hi + s2 * rng.uniform(0.0, 0.5)
    floor = (lambda a: max(a, 0.0)) if nonneg else (lambda a: a)
    lo = floor(lo)
    exact = A == B and MP.mpf(float(A)) == A
    if family == "interval":
        return {"interval": [lo, hi]}
    if family == "tfn" and tau == 0:
        if edge == "lo":
            return {"tfn": [lo, hi + s2 * 0.5, hi + s2]}
        if edge == "hi":
            return {"tfn": [floor(lo - s1), floor(lo - 0.5 * s1), hi]}
        return {"tfn": [lo, lo + (hi - lo) * rng.uniform(0, 1), hi]}
    if family == "tfn" and tau < 1:  # the cut [b - (1 - tau)(b - a), b + (1 - tau)(c - b)], 5 % to spare
        b = lo + rng.uniform(0.05, 0.95) * (hi - lo)
        a = b - (b - lo) / (1 - tau) * 1.05 - s1
        if floor(a) > a:  # a support cut at 0 moves the cut's low end up to tau b: the peak at lo keeps it <= lo
            a, b = 0.0, lo
        return {"tfn": [a, b, b + (hi - b) / (1 - tau) * 1.05 + s2]}
    if family == "gfn" and tau < 1:  # the cut b -/+ s sqrt(-2 ln tau)
        k = math.sqrt(-2 * math.log(tau))
        b = lo + rng.uniform(0.05, 0.95) * (hi - lo)
        return {"gfn": [b, (b - lo) / k * 1.05 + s1 * 0.1, (hi - b) / k * 1.05 + s2 * 0.1]}
    if family in ("tfn", "gfn") and exact:  # tau = 1: the peak is the value
        return {family: [floor(lo - s1), float(A), hi + s2] if family == "tfn" else [float(A), s1, s2]}
    # trap (or a tfn / gfn whose core could not be the real value): the cut at tau holds [lo, hi]
    if tau == 0 and edge == "lo":
        return {"trap": [lo, hi + s2 * 0.1, hi + s2 * 0.1, hi + s2]}
    if tau == 0 and edge == "hi":
        return {"trap": [floor(lo - s1), floor(lo - s1 * 0.1), floor(lo - s1 * 0.1), hi]}
    if tau == 0:
        return {"trap": [lo, lo + (hi - lo) * 0.3, lo + (hi - lo) * 0.6, hi]}
    return {"trap": [floor(lo - s1), lo, hi, hi + s2]}


def exact_value(kind, p, q):
    """The exact ``kind`` measured from the pose ``p`` towards the point ``q`` (a bearing in (-π, π])."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    if kind == "distance":
        return MP.sqrt(dx * dx + dy * dy)
    if kind == "azimuth":
        return MP.atan2(dx, dy)
    b = MP.atan2(dy, dx) - p[2]
    return b + 2 * MP.pi * MP.floor((MP.pi - b) / (2 * MP.pi))


def _inputs(rng, mode, dt):
    """True ``(v, omega)`` of one odometry period for a motion ``mode``."""
    if mode == "still":
        return 0.0, 0.0
    if mode == "spin":  # on the spot, up to several turns a step
        return 0.0, float(rng.choice([-1, 1])) * float(rng.choice([0.5, 3.0, math.pi / dt, 1.3 * math.pi / dt, 7.0 / dt]))
    if mode == "fast":  # omega dt near and above pi
        return float(rng.uniform(0, 1)), float(rng.choice([-1, 1])) * float(rng.choice([0.95, 1, 1.05, 1.5, 2.2, 3.7])) * math.pi / dt
    if mode == "axis":  # straight along an axis (the headings are chosen on them)
        return float(rng.choice([0.0, 0.5, 1.0, 0.25])), 0.0
    if mode == "reverse":
        return float(rng.uniform(-1, 1)), float(rng.uniform(-0.5, 0.5))
    return float(rng.uniform(0, 1)), float(rng.uniform(-0.5, 0.5))


def _sample_times(rng, odo, t0, dt, steps, late):
    if odo == "grid":
        ts = [t0 + k * dt for k in range(steps)]
    elif odo == "irregular":
        ts = sorted({t0, *(t0 + np.sort(rng.uniform(0, steps * dt, max(1, steps))))})
    elif odo == "sparse":
        ts = [t0 + k * dt for k in range(0, steps, int(rng.integers(3, 8)))]
    else:  # fine: four samples a step
        ts = [t0 + k * dt / 4 for k in range(4 * steps)]
    ts = [float(t) for t in ts if t < t0 + steps * dt]
    return [t for t in ts if t >= t0 + steps * dt / 3] if late else ts


def _robot_inputs(rng, mode, ts, t0, end, dt, vary, late):
    """The true input pieces of one robot and, per odometry sample, the hull of its inputs."""
    pieces, hulls = [], []
    if late or not ts or ts[0] > t0:  # before the first sample the inputs are anything
        pieces.append((t0, float(rng.uniform(-1, 1)), float(rng.uniform(-2, 2))))
    for k, t in enumerate(ts):
        v, w = _inputs(rng, mode, dt)
        nxt = ts[k + 1] if k + 1 < len(ts) else end
        pieces.append((t, v, w))
        vs, ws = [v], [w]
        if vary and mode != "still":  # the inputs change inside the sample's cuts
            for tt in sorted(rng.uniform(t, nxt, 2)):
                if t < tt < nxt:
                    dv, dw = rng.uniform(-0.05, 0.05, 2)
                    pieces.append((float(tt), v + float(dv), w + float(dw)))
                    vs.append(v + float(dv))
                    ws.append(w + float(dw))
        hulls.append((t, min(vs), max(vs), min(ws), max(ws)))
    return pieces, hulls


def _measurement_times(rng, steps, t0, dt, rate, silent, when, n, odo_times):
    end = t0 + steps * dt
    quiet = rng.random(steps) < silent
    events = []
    for k in np.flatnonzero(~quiet):
        for _ in range(rng.poisson(rate)):
            if when == "off":
                t = t0 + (k + rng.uniform(0.05, 0.95)) * dt
            elif when == "grid":
                t = t0 + (k + 1) * dt
            elif when == "odo":
                t = float(rng.choice(odo_times))
            else:
                t = [t0 + (k + rng.uniform(0.0, 1.0)) * dt, t0 + (k + 1) * dt, t0 + k * dt][int(rng.integers(3))]
            events.append((float(min(max(t, t0), end)), int(rng.integers(n))))
    return events


def _measurements(rng, truth, events, n, marks, kinds, family, tau, spread, edge, oneway, turns):
    meas, seen = [], set()
    for t, r in events:
        targets = [j for j in range(n) if j != r] + [n + k for k in range(len(marks))]
        if not targets:
            continue
        p = truth.at(r, t)
        for j in [j for j in targets if rng.random() < 0.7] or [int(rng.choice(targets))]:
            if (oneway and j < r) or (t, r, j) in seen:
                continue
            seen.add((t, r, j))
            q = truth.at(j, t)[:2] if j < n else marks[j - n]
            item = {"t": t, "from": r, "to": j if j < n else f"L{j - n}"}
            for kind in kinds:
                V = exact_value(kind, p, q)
                if kind == "distance":
                    item[kind] = fuzzy(V, V, family, tau, rng, spread * (1 + float(V) * 0.1), edge, nonneg=True)
                else:  # peaks written up to `turns` turns away
                    V = V + 2 * MP.pi * int(rng.integers(-turns, turns + 1))
                    item[kind] = fuzzy(V, V, family, tau, rng, spread, edge)
            meas.append(item)
    return meas


def _spans(rng, truth, count, t0, end, family, tau, spread, edge):
    """``count`` spans per robot whose speed is never below 0 on them: the exact turn, sweep
    (the extremes of the piecewise-linear heading, at the pieces' ends) and path length."""
    out = []
    for r, ps in enumerate(truth.pieces):
        for _ in range(count):
            a, b = sorted(float(t) for t in rng.uniform(t0, end, 2))
            inside = [p for k, p in enumerate(ps) if p[0] < b and (k + 1 == len(ps) or ps[k + 1][0] > a)]
            if a == b or any(p[1] < 0 for p in inside):
                continue
            ends = [a, b] + [p[0] for p in inside if a < p[0] < b]
            th = {t: truth.at(r, t)[2] for t in ends}
            sweep = [th[t] - th[a] for t in ends] + [th[b] - th[t] for t in ends]
            bounds = [max(p[0], a) for p in inside] + [b]
            advance = sum(MP.mpf(p[1]) * (MP.mpf(bounds[k + 1]) - MP.mpf(bounds[k])) for k, p in enumerate(inside))
            out.append({"robot": r, "t0": a, "t1": b, "turn": fuzzy(th[b] - th[a], th[b] - th[a], family, tau, rng, spread, edge),
                        "sweep": fuzzy(min(sweep), max(sweep), family, tau, rng, spread, edge),
                        "advance": fuzzy(advance, advance, family, tau, rng, spread, edge, nonneg=True)})
    return out


def build(seed, n=3, steps=40, dt=0.5, t0=0.0, modes=None, odo="grid", odo_family="tfn", odo_spread=0.05,
          kinds=("bearing", "distance"), rate=1.0, when="off", meas_family="tfn", meas_spread=0.05, edge=None,
          landmarks=0, lm_fuzzy=False, initial=None, silent=0.2, oneway=False, tau=0.5, late_odometry=False,
          size=10.0, vary=False, peaks_turns=0, spans=0, initial_at=None):
    """A ``fuzzloc-motion/1`` dict (no truth yet) and its exact :class:`Trajectories`.

    ``initial_at``: the initial poses at that fraction of the run instead of at its start, each
    heading written up to a turn away from the truth's lift (any copy is a true heading)."""
    rng = np.random.default_rng(seed)
    modes = modes or ["random"] * n
    end = t0 + steps * dt
    x0, y0 = ([float(np.round(v, 6)) for v in rng.uniform(0, size, n)] for _ in range(2))
    th0 = [float(rng.choice(AXIS_HEADINGS)) if m in ("axis", "still") or rng.random() < 0.3
           else float(rng.uniform(-math.pi, math.pi)) for m in modes]
    pieces, odometry = [], []
    for r in range(n):
        ts = _sample_times(rng, odo, t0, dt, steps, late_odometry and r == 0)
        p, hulls = _robot_inputs(rng, modes[r], ts, t0, end, dt, vary, late_odometry and r == 0)
        pieces.append(p)
        odometry += [{"t": t, "robot": r, "v": fuzzy(MP.mpf(vl), MP.mpf(vh), odo_family, tau, rng, odo_spread, edge),
                      "omega": fuzzy(MP.mpf(wl), MP.mpf(wh), odo_family, tau, rng, odo_spread, edge)}
                     for t, vl, vh, wl, wh in hulls]
    truth = Trajectories(x0, y0, th0, pieces)
    marks = [tuple(float(np.round(c, 3)) for c in rng.uniform(0, size, 2)) for _ in range(landmarks)]
    lm_family = "gfn" if odo_family == "gfn" else "tfn"
    lms = [{c: fuzzy(MP.mpf(v), MP.mpf(v), lm_family, tau, rng, 0.2) if lm_fuzzy else v for c, v in zip("xy", m)}
           for m in marks]
    events = _measurement_times(rng, steps, t0, dt, rate, silent, when, n, sorted({o["t"] for o in odometry}))
    meas = _measurements(rng, truth, events, n, [tuple(map(MP.mpf, m)) for m in marks], kinds, meas_family, tau,
                         meas_spread, edge, oneway, peaks_turns)
    d = {"format": "fuzzloc-motion/1", "n": n, "name": f"exact-{seed}", "meta": {"dt": dt},
         "odometry": odometry, "measurements": meas}
    if lms:
        d["landmarks"] = lms
    if spans:
        d["spans"] = _spans(rng, truth, spans, t0, end, odo_family, tau, odo_spread, edge)
    if initial is not None:  # "all" or "some" robots' poses at t0 (or later: initial_at)
        known = [initial == "all" or rng.random() < 0.5 for _ in range(n)]
        ti, poses = t0, list(zip(x0, y0, th0))
        if initial_at is not None:
            ti = float(t0 + initial_at * (end - t0))
            poses = [truth.at(r, ti) for r in range(n)]
            poses = [(x, y, th + 2 * MP.pi * int(rng.integers(-1, 2))) for x, y, th in poses]
        d["initial"] = {"t": ti, **{key: [fuzzy(MP.mpf(poses[r][c]), MP.mpf(poses[r][c]), odo_family, tau, rng, 0.1)
                                          if known[r] else None for r in range(n)] for c, key in enumerate(POSE)}}
    return d, truth


def with_truth(d, truth, dt=None):
    """The motion of ``d`` with its truth at the tracker's step times (each the nearest double)."""
    m = parse_motion(d)
    times = step_times(m, float(dt or d["meta"]["dt"]))
    poses = [[truth.at(r, float(t)) for r in range(m.n)] for t in times]
    return parse_motion(dict(d, truth={"t": [float(t) for t in times],
                                       **{key: [[float(p[c]) for p in row] for row in poses] for c, key in enumerate(POSE)}}))


def exact_in_frame(truth, res, motion):
    """The exact true poses at ``res.times`` in ``res``'s frame (rows of ``(x, y, theta)`` tuples)."""
    P = [[truth.at(r, float(t)) for r in range(motion.n)] for t in res.times]
    if res.frame == "world":
        return P
    north = "azimuth" in motion.kinds
    if motion.initial_t is not None:
        ini = motion.initial_cuts(res.levels)["heading"]
        north = north or bool(np.isfinite(ini.hi - ini.lo).any())
    x0, y0, a = P[0][res.info["reference"]]
    c, s = (MP.mpf(1), MP.mpf(0)) if north else (MP.cos(a), MP.sin(a))
    a = 0 if north else a
    return [[(c * (x - x0) + s * (y - y0), -s * (x - x0) + c * (y - y0), th - a) for x, y, th in row] for row in P]


def _heading_in(lo, hi, th):
    """Whether some ``th + 2πk`` lies in ``[lo, hi]`` (exactly)."""
    if lo != lo or hi != hi:  # an empty box holds nothing
        return False
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo >= 6.3:
        return True
    k = MP.ceil((MP.mpf(lo) - th) / (2 * MP.pi))
    return th + 2 * MP.pi * k <= MP.mpf(hi)


def outside(res, P, upto):
    """``(level, step, robot, key)`` of every box of a consistent step at a level <= ``upto`` that
    misses the exact truth ``P``."""
    S, n = len(res.times), res.n
    bounds = {c: np.array([[[rd(P[s][r][c]), ru(P[s][r][c])] for r in range(n)] for s in range(S)]) for c in (0, 1)}
    lost = []
    for l in np.flatnonzero(res.levels <= upto):
        ok = res.status[l][:, None]
        for c, key in enumerate(POSE[:2]):
            lo, hi = res.poses[key].lo[l], res.poses[key].hi[l]
            with np.errstate(invalid="ignore"):
                miss = ok & ~((lo <= bounds[c][..., 0]) & (bounds[c][..., 1] <= hi))
            lost += [(int(l), int(s), int(r), key) for s, r in np.argwhere(miss)]
        lo, hi = res.poses["heading"].lo[l], res.poses["heading"].hi[l]
        th = np.array([[float(P[s][r][2]) for r in range(n)] for s in range(S)])
        with np.errstate(invalid="ignore"):
            d = np.mod(th - lo, 2 * math.pi)
            sure = (hi - lo >= 6.3) | ((d > 1e-9) & (d < hi - lo - 1e-9)) | ~ok
        lost += [(int(l), int(s), int(r), "heading") for s, r in np.argwhere(~sure)
                 if not _heading_in(lo[s, r], hi[s, r], P[s][r][2])]
    return lost


def check(d, truth, tau, levels, **opts):
    """Track ``d`` and check it: ``(lost boxes, (level, step) found empty at levels <= tau, result,
    robot-steps)``. A loss is confirmed at 2000 bits, where a value below 2^-1800 is 0 (offsets
    that are exactly 0 come out near 2^-200 at 200 bits)."""
    m = with_truth(d, truth, opts.get("dt"))
    res = track(m, levels=levels, **opts)
    lost = outside(res, exact_in_frame(truth, res, m), tau)
    if lost:
        truth.refine(2000)
        P = [[tuple(MP.mpf(0) if abs(c) < MP.mpf(2) ** -1800 else c for c in p) for p in row]
             for row in exact_in_frame(truth, res, m)]
        lost = outside(res, P, tau)
        truth.refine(200)
    upto = res.levels <= tau
    empty = [(int(l), int(s)) for l, s in np.argwhere(~res.status & upto[:, None])]
    return lost, empty, res, len(res.times) * m.n
