"""Simulated moving groups: true trajectories of eq. 1 and fuzzy odometry and measurements
that hold the truth up to a chosen level, each at its own time.

The robots follow the model of eq. 1 (``x' = v cos theta``, ``y' = v sin theta``,
``theta' = omega``) with true inputs ``v``, ``omega`` that are constant between a robot's
odometry samples (drawn uniformly in ``v_range``, ``omega_range``), integrated exactly: a
circular arc, a straight line where ``omega = 0`` (:func:`arc`). Each odometry sample is a
fuzzy speed and turn rate whose cuts hold the true inputs up to ``truth_level``, and each
measurement a fuzzy azimuth, bearing or distance whose cuts hold the exact value at its
own time (between two steps, never on the step grid) up to ``truth_level``: the noise is
drawn as in :func:`fuzzloc.simulate.simulate`, inside the support, by construction.

Examples
--------
>>> from fuzzloc.simulate_motion import simulate_motion
>>> m = simulate_motion(3, steps=10, dt=0.5, seed=1)
>>> m.n, len(m.truth.t), m.meta["dt"]
(3, 11, 0.5)
"""

from __future__ import annotations

import math

import numpy as np

from .arguments import check_flag, check_names, check_seed
from .entries import CRISP, GFN, TFN
from .io.motion import Motion, MotionTruth, build_motion, sequence
from .random_poses import random_poses
from .scenario import Truth
from .simulate import MEASUREMENTS, _check_fuzzy, _fuzzy_entries, _noisy_peak, entry_params, exact_at, finite_params

__all__ = ["simulate_motion", "arc"]

#: measurement times lie in ``(k + OFF_GRID, k + 1 - OFF_GRID) dt``: never on the step grid
OFF_GRID = 0.05
# Child streams of the seed, by purpose: the trajectories and the measurement times do not
# depend on the noise (truth_level, spreads, family), nor one kind's noise on another's.
_STREAMS = {"poses": 0, "inputs": 1, "odometry-phase": 2, "events": 3, "silent": 4, "targets": 5,
            "landmarks": 6, "noise-v": 7, "noise-omega": 8, "noise-azimuth": 9, "noise-distance": 10,
            "noise-bearing": 11, "noise-landmarks": 12, "noise-initial": 13}


def arc(x, y, theta, v, omega, h):
    """The exact pose after ``h`` seconds of eq. 1 with constant ``v`` and ``omega``.

    The chord of the arc is ``v h sinc(omega h / 2)`` in the direction
    ``theta + omega h / 2``: exact for every ``omega``, a straight line at ``omega = 0``,
    with no division by a small ``omega`` (``numpy.sinc`` is accurate near 0). Elementwise.

    Returns
    -------
    tuple of numpy.ndarray
        ``x``, ``y``, ``theta`` (the heading not wrapped).
    """
    half = 0.5 * np.asarray(omega, dtype=np.float64) * h
    chord = np.asarray(v, dtype=np.float64) * h * np.sinc(half / math.pi)
    return x + chord * np.cos(theta + half), y + chord * np.sin(theta + half), theta + omega * h


def _odometry_times(n, end, period, phase):
    """Per robot, samples at 0, at ``(k + phase_r) period`` in ``(0, end)`` and at ``end``:
    ``(robot, t)`` arrays sorted by ``(robot, t)``."""
    k = np.arange(1, int(math.ceil(end / period)) + 2, dtype=np.float64)
    t = (k[None, :] + phase[:, None]) * period
    keep = (t > 0) & (t < end)
    robot = np.repeat(np.arange(n), keep.sum(axis=1))
    t = t[keep]
    robot = np.concatenate([np.arange(n), robot, np.arange(n)])
    t = np.concatenate([np.zeros(n), t, np.full(n, end)])
    order = np.lexsort((t, robot))
    return robot[order], t[order]


def _segment_starts(robot, t, v, omega, x0, y0, theta0):
    """The pose of each robot at each of its odometry samples (sorted by ``(robot, t)``),
    integrated sample to sample by :func:`arc`, one robot per row of a padded array: the
    running sums are each robot's own (no cancellation across robots)."""
    n = len(x0)
    counts = np.bincount(robot, minlength=n)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    col = np.arange(len(t)) - first[robot]
    grid = np.zeros((4, n, counts.max()))  # h, v, omega, dt-weighted increments
    h = np.zeros(len(t))
    h[:-1] = np.where(robot[1:] == robot[:-1], t[1:] - t[:-1], 0.0)
    for a, values in enumerate((h, v, omega)):
        grid[a][robot, col] = values
    hh, vv, ww = grid[0], grid[1], grid[2]
    theta = np.concatenate([theta0[:, None], theta0[:, None] + np.cumsum(ww * hh, axis=1)[:, :-1]], axis=1)
    dx, dy, _ = arc(0.0, 0.0, theta, vv, ww, hh)
    x = np.concatenate([x0[:, None], x0[:, None] + np.cumsum(dx, axis=1)[:, :-1]], axis=1)
    y = np.concatenate([y0[:, None], y0[:, None] + np.cumsum(dy, axis=1)[:, :-1]], axis=1)
    return x[robot, col], y[robot, col], theta[robot, col]


def _last_sample(robot, t, q_robot, q_t):
    """For each query ``(q_robot, q_t)``, the index of the robot's last sample at or before
    ``q_t`` (samples sorted by ``(robot, t)``; every query is at or after its robot's first)."""
    K = len(t)
    r = np.concatenate([robot, q_robot])
    tt = np.concatenate([t, q_t])
    is_query = np.concatenate([np.zeros(K, dtype=np.int8), np.ones(len(q_t), dtype=np.int8)])
    order = np.lexsort((is_query, tt, r))  # a sample before a query at the same time
    seen = np.where(order < K, order, -1)
    last = np.maximum.accumulate(seen)
    out = np.empty(len(q_t), dtype=np.intp)
    out[order[order >= K] - K] = last[order >= K]
    return out


def _poses_at(odo, q_robot, q_t):
    """The exact poses of robots ``q_robot`` at times ``q_t``."""
    robot, t, v, omega, x, y, theta = odo
    k = _last_sample(robot, t, q_robot, q_t)
    return arc(x[k], y[k], theta[k], v[k], omega[k], q_t - t[k])


def _noisy(rng, exact, scale, family, truth_level, noise, asymmetry, what):
    """Fuzzy numbers (a sequence) holding the real quantities ``exact`` up to ``truth_level``:
    peaks drawn as the static simulator's (:func:`fuzzloc.simulate._noisy_peak`); crisp if ``scale == 0``.
    ``what``: the option giving ``scale`` (named where the numbers would pass the largest double)."""
    exact = np.asarray(exact, dtype=np.float64)
    f = rng.uniform(1.0 - asymmetry, 1.0 + asymmetry, (2, len(exact)))
    u = rng.random((2, len(exact)))
    if scale == 0:
        return sequence(CRISP, np.stack([exact] + [np.full_like(exact, np.nan)] * 3, axis=1))
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused by the option's name
        s1, s2 = scale * f[0], scale * f[1]
        peak = _noisy_peak(exact, s1, s2, u[0], u[1], family, truth_level, noise)
        params = finite_params(family, peak, s1, s2, what, f"{what.removesuffix('_spread')} values")
    return sequence(GFN if family == "gfn" else TFN, params)


def _measurement(rng, name, exact, distance, p):
    """One kind's fuzzy measurements of the exact values (:func:`fuzzloc.simulate._fuzzy_entries`)."""
    M = len(exact)
    draws = (*rng.uniform(1.0 - p["asymmetry"], 1.0 + p["asymmetry"], (2, M)), *rng.random((2, M)))
    angle = name != "distance"
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused by the options' names
        scale = p["angle_spread"] if angle else p["distance_spread"] * distance + p["distance_floor"]
        peak, s1, s2 = _fuzzy_entries(exact, scale, draws, p["family"], float(p["truth_level"]), p["noise"], angle,
                                      float(p["min_level"]))
        return sequence(GFN if p["family"] == "gfn" else TFN, entry_params(p["family"], peak, s1, s2, name, angle))


def _events(streams, n, steps, dt, rate, silent):
    """Measurement times: per robot a Poisson number of events (``rate`` per second), each
    inside a random step, off its ends; none in the silent steps. ``(robot, t)`` arrays."""
    rng = streams[_STREAMS["events"]]
    counts = rng.poisson(rate * steps * dt, n)
    robot = np.repeat(np.arange(n), counts)
    step = rng.integers(0, steps, len(robot))
    frac = rng.uniform(OFF_GRID, 1.0 - OFF_GRID, len(robot))
    quiet = streams[_STREAMS["silent"]].random(steps) < silent
    keep = ~quiet[step]
    return robot[keep], (step[keep] + frac[keep]) * dt


def _targets(streams, odo, robot, t, lm, p):
    """Every (event, target) pair in sensing range and not dropped, with the exact geometry:
    ``(t, from, to, exact values by kind, distances)``."""
    n, L = p["n"], len(lm[0])
    E, J = len(t), n + L
    ev = np.repeat(np.arange(E), J)
    to = np.tile(np.arange(J), E)
    ok = to != robot[ev]
    ev, to = ev[ok], to[ok]
    xi, yi, thi = _poses_at(odo, robot, t)
    is_robot = to < n
    xj, yj = np.empty(len(to)), np.empty(len(to))
    xj[is_robot], yj[is_robot], _ = _poses_at(odo, to[is_robot], t[ev[is_robot]])
    xj[~is_robot], yj[~is_robot] = lm[0][to[~is_robot] - n], lm[1][to[~is_robot] - n]
    # The exact values by the static simulator's code: points i = 0..P-1 (the measuring
    # robots, headings wrapped into [-pi, pi) for its bearing) and P..2P-1 (their targets).
    P = len(ev)
    pts = Truth(np.concatenate([xi[ev], xj]), np.concatenate([yi[ev], yj]),
                np.concatenate([np.remainder(thi[ev] + math.pi, 2 * math.pi) - math.pi, np.zeros(P)]))
    exact = exact_at(pts, np.arange(P), np.arange(P, 2 * P), MEASUREMENTS)
    inside = np.ones(P, dtype=bool) if p["sensing_range"] is None else exact["distance"] <= p["sensing_range"]
    kept = inside & ~(streams[_STREAMS["targets"]].random(P) < p["drop"])
    return t[ev][kept], robot[ev][kept], to[kept], {k: v[kept] for k, v in exact.items()}


def _check(p):
    """Validate the arguments of :func:`simulate_motion` (``ValueError`` naming the argument)."""
    def positive_int(name, low=1):
        v = p[name]
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")

    positive_int("n")
    positive_int("steps")
    positive_int("landmarks", 0)
    for name in ("dt", "size"):
        if not (math.isfinite(p[name]) and p[name] > 0):
            raise ValueError(f"{name} must be a positive finite number, got {p[name]!r}")
    for name in ("rate", "speed_spread", "turn_spread", "landmark_spread"):
        if not (math.isfinite(p[name]) and p[name] >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {p[name]!r}")
    if p["odometry_rate"] is not None and not (math.isfinite(p["odometry_rate"]) and p["odometry_rate"] > 0):
        raise ValueError(f"odometry_rate must be a positive finite number, got {p['odometry_rate']!r}")
    if p["initial_spread"] is not None and not (math.isfinite(p["initial_spread"]) and p["initial_spread"] >= 0):
        raise ValueError(f"initial_spread must be None or a finite number >= 0, got {p['initial_spread']!r}")
    for name in ("v_range", "omega_range"):
        lo, hi = p[name]
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"{name} must be (low, high) with low <= high, got {p[name]!r}")
    for name in ("noise", "async_odometry"):
        check_flag(p[name], name)
    for name in ("silent", "drop"):
        if not 0.0 <= p[name] <= 1.0:
            raise ValueError(f"{name} must be in [0, 1], got {p[name]!r}")
    check_seed(p["seed"])
    if p["sensing_range"] is not None and not p["sensing_range"] >= 0:
        raise ValueError(f"sensing_range must be >= 0, got {p['sensing_range']!r}")
    _check_fuzzy(p["family"], p["truth_level"], p["min_level"], p["angle_spread"], p["distance_spread"],
                 p["distance_floor"], p["asymmetry"])


def simulate_motion(n, steps, dt, seed=0, landmarks=0, measure=("bearing", "distance"), sensing_range=None,
                    rate=1.0, odometry_rate=None, async_odometry=False, v_range=(0.0, 1.0), omega_range=(-0.5, 0.5),
                    speed_spread=0.05, turn_spread=0.05, angle_spread=0.05, distance_spread=0.05, distance_floor=0.1,
                    landmark_spread=0.0, initial_spread=None, family="tfn", truth_level=0.5, asymmetry=0.5,
                    drop=0.0, silent=0.2, size=20.0, noise=True, min_level=0.01) -> Motion:
    """A simulated moving group whose fuzzy data hold the truth up to ``truth_level``.

    Parameters
    ----------
    n, steps : int
        Robots, and steps of the run: the truth is given at every ``k dt``, ``k = 0..steps``.
    dt : float
        The step (seconds), also ``meta["dt"]``.
    seed : int
        Seed of everything random; trajectories, odometry times and measurement times come
        from streams of their own, so ``truth_level``, the spreads, ``family`` or ``measure``
        change only the fuzzy numbers.
    landmarks : int
        Landmarks, placed uniformly in ``[0, size]^2``; robots measure them as they measure
        each other (``"to": "L<k>"``).
    measure : iterable of str
        The kinds each measurement has, among ``"azimuth"``, ``"bearing"``, ``"distance"``.
    sensing_range : float, optional
        A robot measures only targets at most this far (default: all).
    rate : float
        Measurement events per robot and second (a Poisson process); at each event the robot
        measures every target in range (each dropped with probability ``drop``).
    odometry_rate : float, optional
        Odometry samples per robot and second (default ``1 / dt``: one per step). Every robot
        has a sample at 0 and at ``steps dt``; the others at ``k / odometry_rate`` (shifted by
        a random fraction of a period per robot with ``async_odometry``).
    v_range, omega_range : (float, float)
        The true speed (m/s) and turn rate (rad/s) of each odometry period, uniform in these.
    speed_spread, turn_spread : float
        Spread scales of the fuzzy speeds and turn rates (0: crisp, exactly the truth).
    angle_spread, distance_spread, distance_floor, family, asymmetry, min_level, noise
        The measurements' fuzzy numbers, as in :func:`fuzzloc.simulate.simulate`, but
        ``family`` is ``"tfn"`` by default (as ``fuzzloc simulate --steps``): triangular numbers
        have a 0-cut, and :func:`fuzzloc.track` tracks from level 0 by default (a ``"gfn"``
        group needs levels above 0).
    landmark_spread : float
        0: crisp landmark positions; otherwise fuzzy ones of this spread (m).
    initial_spread : float, optional
        None: no initial poses in the file; otherwise every robot's pose at 0 with this
        spread on ``x``, ``y`` (0: crisp) and ``angle_spread`` on the heading.
    truth_level : float
        Every cut at a level ``r <= truth_level`` holds the truth: the true inputs, the exact
        measurements at their times, the true landmark and initial positions.
    drop : float
        Probability that a measurement in range is not taken.
    silent : float
        Probability that a step (the interval between two step times) has no measurement.
    size : float
        Side of the square the robots start in (:func:`fuzzloc.random_poses.random_poses`).

    Returns
    -------
    Motion
        With ``truth`` (headings unwrapped) and ``meta = {"dt", "truth_level", "seed",
        "simulate": every parameter}``.
    """
    p = dict(locals())
    p["measure"] = check_names(measure, MEASUREMENTS, "measure")
    _check(p)
    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(len(_STREAMS))]
    start = random_poses(n, streams[_STREAMS["poses"]], size=size)
    end = steps * dt
    period = dt if odometry_rate is None else 1.0 / odometry_rate
    phase = streams[_STREAMS["odometry-phase"]].random(n) if async_odometry else np.zeros(n)
    robot, t = _odometry_times(n, end, period, phase)
    inputs = streams[_STREAMS["inputs"]]
    v, omega = inputs.uniform(*v_range, len(t)), inputs.uniform(*omega_range, len(t))
    odo = (robot, t, v, omega, *_segment_starts(robot, t, v, omega, start.x, start.y, start.heading))
    grid = np.arange(steps + 1) * dt
    tx, ty, th = _poses_at(odo, np.tile(np.arange(n), steps + 1), np.repeat(grid, n))
    truth = MotionTruth(grid, tx.reshape(-1, n), ty.reshape(-1, n), th.reshape(-1, n))
    lm = streams[_STREAMS["landmarks"]].uniform(0.0, size, (2, landmarks))
    mt, mfrom, mto, exact = _targets(streams, odo, *_events(streams, n, steps, dt, rate, silent), lm, p)
    fuzzy = dict(family=family, truth_level=float(truth_level), noise=noise, asymmetry=asymmetry)
    odometry = (t, robot, _noisy(streams[_STREAMS["noise-v"]], v, speed_spread, **fuzzy, what="speed_spread"),
                _noisy(streams[_STREAMS["noise-omega"]], omega, turn_spread, **fuzzy, what="turn_spread"))
    numbers = {k: _measurement(streams[_STREAMS["noise-" + k]], k, exact[k], exact["distance"], p) for k in measure}
    noise_lm = streams[_STREAMS["noise-landmarks"]]
    marks = tuple(_noisy(noise_lm, c, landmark_spread, **fuzzy, what="landmark_spread") for c in lm) if landmarks else None
    initial = None
    if initial_spread is not None:
        rng = streams[_STREAMS["noise-initial"]]
        initial = (0.0, {"x": _noisy(rng, start.x, initial_spread, **fuzzy, what="initial_spread"),
                         "y": _noisy(rng, start.y, initial_spread, **fuzzy, what="initial_spread"),
                         "heading": _noisy(rng, start.heading, angle_spread if initial_spread else 0.0, **fuzzy,
                                           what="angle_spread")})
    meta = {"dt": dt, "truth_level": truth_level, "seed": seed,
            "simulate": {k: list(v) if isinstance(v, tuple) else v for k, v in p.items()}}
    return build_motion(n, odometry, (mt, mfrom, mto, numbers), name=f"moving-n{n}-steps{steps}-seed{seed}",
                        landmarks=marks, initial=initial, truth=truth, meta=meta)
