"""Tracking a moving group over time: pose nodes linked by the motion relation of eq. 1.

Each robot's trajectory is sampled at *nodes*: the step times, its odometry sample times (the
inputs are constant cuts between them), and the times of the measurements it takes part in.
Consecutive nodes of a robot are linked by :func:`fuzzloc.engine.kernels.motion_step` (see
:mod:`fuzzloc.motion`); a measurement links the nodes of both robots at its own time (or a
robot's node and a landmark) by the pose relations of still groups. Nothing is snapped to the
step grid: a measurement between two steps is related to them through the motion enclosure.
A node that takes two measurements or more at once (one camera frame) is also shaved
(:func:`fuzzloc.engine.kernels.shave`): its heading cut into slices, each contracted by the
node's measurements, which breaks the deadlock of a wide position and a wide heading; headings
are then seen modulo 2π by the motion relation too (``motion_step_mod``).

The whole run is one problem for the compiled engine; its steps are taken in order, each in
a fixed point over a sliding window of steps (:mod:`fuzzloc.engine.tracking`). A level found
empty at a step restarts at the next one from what is known without its past (``restart``);
``outliers`` allows wrong measurements, or wrong episodes of one pair's measurements.
"""

from __future__ import annotations

import numpy as np

from .angles import beyond_two_turns, same_angle
from .arguments import (check_callback, check_count, check_flag, check_positive, check_robot, check_tolerance, is_real,
                        level_values)
from .engine import kernels as K
from .engine.problem import _assemble
from .engine.rounding import PI_HI
from .engine.parallel_warm import before_first_call
from .engine.tracking import TrackPropagation, _relaxed_levels, durations
from .errors import warn_degrees
from .intervals import IntervalArray
from .names import TRACK_LEVELS
from .outliers import MAX_VARIANTS, discard_sets
from .track_result import TrackResult, TrackTruth
from .track_spans import span_blocks, span_bounds, span_events, span_sizes

__all__ = ["track", "best_connected_robot", "DEFAULT_LEVELS", "DEFAULT_WINDOW", "MAX_STEPS"]

__all__ = ["track", "DEFAULT_DT", "DEFAULT_WINDOW", "OUTLIER_UNITS", "DEFAULT_EPISODE_GAP", "episodes"]

DEFAULT_DT = 0.5
DEFAULT_WINDOW = 10
#: what ``outliers`` counts: single measurements, or episodes (a pair's run of measurements)
OUTLIER_UNITS = ("measurement", "episode")
#: an episode: one (from, to) pair's measurements, each less than this many seconds after the one
#: before (MRCLAM's bursts of misreads: one pair read every 0.24 s, gaps up to 0.69 s)
DEFAULT_EPISODE_GAP = 1.0
DEFAULT_LEVELS = TRACK_LEVELS
#: wake tolerance: a bound that moved by less than this share of its width wakes nothing (it decides
#: what is recomputed, never what is kept; 1e-6 does 4x the work for boxes within 0.3 % of these)
TRACK_RTOL = 1e-3
#: a step still propagating after this many passes over its window is converging slowly (bounds
#: creeping a few tenths of a percent a pass), and from there on only moves of ``TRACK_SLOW_FACTOR``
#: times ``rtol`` wake: MRCLAM Dataset 7 whole, 5 levels, 20 % fewer contractions (at r = 0.75, whose
#: cuts miss the truth and whose steps converge slowly towards empty, 33 %), box sides within 0.2 %
TRACK_SLOW_PASSES = 3
TRACK_SLOW_FACTOR = 10.0
#: a node is shaved again once its x, y or θ is narrower by this share of its width than its last
#: shave found it (scaled with ``rtol``: 2e-7 at ``rtol = 1e-9``). 0.1 was 4x faster than shaving again at
#: every wake, for boxes within 1.1 % of those; at 0.1, half the shaves of MRCLAM Dataset 7 narrowed their
#: node by less than 0.1 %. 0.2 shaves 26-30 % less than 0.1 (Dataset 7 whole, 5 levels: 17 % less CPU)
#: for boxes 1.1 % wider at r = 0 (median; p90 0.3 %), 0.8 % at r = 0.5, 1.3 % on 60 s stretches
SHAVE_RTOL = 0.2
_KINDS = ("azimuth", "bearing", "distance")
_ROUND_STEPS = 200  # steps per compiled call between progress reports
#: the most time steps of a run (about 42 days at 0.1 s; the times alone would take 80 MB)
MAX_STEPS = 10**7


def _check_levels(levels):
    """The levels sorted, as :func:`fuzzloc.contract` takes them: distinct numbers in [0, 1]."""
    lv = np.array(level_values(levels), dtype=float)
    shown = [float(r) for r in np.ravel(lv)]
    if lv.ndim == 1 and not len(lv):
        raise ValueError("no level given")
    if lv.ndim != 1 or not np.all((lv >= 0) & (lv <= 1)):
        raise ValueError(f"levels must be numbers in [0, 1], got {shown}")
    lv = np.sort(lv)
    if np.any(np.diff(lv) == 0):
        raise ValueError(f"levels must be distinct, got {shown}")
    return lv


def _warn_degrees(motion, rows, levels):
    """Warn (:class:`~fuzzloc.errors.AngleUnitWarning`) when an angle measurement's or an initial
    heading's cut at the top level lies beyond two turns on both ends, as a scenario's angles are
    checked: angles are in radians, and one given in degrees would be read, silently, as radians."""
    found = []
    for kind in ("azimuth", "bearing"):
        idx, cuts = rows[kind]
        beyond = beyond_two_turns(cuts.lo[-1], cuts.hi[-1])
        if beyond.any():
            k = int(idx[np.argmax(beyond)])
            found.append((int(beyond.sum()), f"the {kind} from robot {int(motion.meas_from[k])} to "
                                             f"{motion._target_name(motion.meas_to[k])} at t = {float(motion.meas_t[k])!r}"))
    head = motion.initial_cuts(levels[-1:])["heading"]
    beyond = beyond_two_turns(head.lo[0], head.hi[0])
    if beyond.any():
        found.append((int(beyond.sum()), f"the initial heading of robot {int(np.argmax(beyond))}"))
    if found:
        warn_degrees(f"{motion.source}: {found[0][1]}", levels[-1], sum(c for c, _ in found))


def step_times(motion, dt: float) -> np.ndarray:
    """``t_start + k dt`` up to the end of the data (and the truth), the end itself as last step."""
    if not (dt > 0 and np.isfinite(dt)):
        raise ValueError(f"dt must be a positive finite number, got {dt}")
    t0 = motion.t_start
    t1 = motion.t_end if motion.truth is None else max(motion.t_end, float(motion.truth.t[-1]))
    span = (t1 - t0) / dt  # inf when the data's times are far apart and dt tiny
    if not span < MAX_STEPS:
        raise ValueError(f"dt = {dt:g} s over the data's {t1 - t0:g} s (t = {t0:.17g} to {t1:.17g}) makes {span:.3g} steps, "
                         f"more than {MAX_STEPS:,}: give a larger dt (--dt), or the stretch of interest alone")
    k = int(np.floor(span + 1e-9)) + 1
    times = t0 + np.arange(k) * dt
    if times[-1] < t1 - 1e-9 * dt:
        times = np.append(times, t1)
    if np.any(np.diff(times) <= 0):  # rounded onto each other: a step narrower than the times' ulp
        raise ValueError(f"dt = {dt:g} s is finer than the times can tell apart (around t = {t0:.17g}, consecutive "
                         f"doubles are {np.spacing(max(abs(t0), abs(t1))):g} s apart): steps would coincide")
    return times


class _Nodes:
    """The pose nodes of every robot, sorted by (robot, time), and the node of each event."""

    def __init__(self, robots, times):
        order = np.lexsort((times, robots))
        r, t = robots[order], times[order]
        new = np.ones(len(r), dtype=bool)
        new[1:] = (r[1:] != r[:-1]) | (t[1:] != t[:-1])
        ids = np.cumsum(new) - 1
        self.robot, self.t = r[new], t[new]
        self.of_event = np.empty(len(order), dtype=np.int64)
        self.of_event[order] = ids

    def __len__(self):
        return len(self.robot)


def _inputs_in_force(nodes, seg_a, motion):
    """The odometry sample holding at each segment's start (``K``, past the last sample: unknown)."""
    Kn = len(motion.odo_t)
    robots = np.concatenate([motion.odo_robot, nodes.robot[seg_a]])
    times = np.concatenate([motion.odo_t, nodes.t[seg_a]])
    is_sample = np.concatenate([np.ones(Kn, bool), np.zeros(len(seg_a), bool)])
    # by robot, then time, a sample before a segment starting at the same time
    order = np.lexsort((~is_sample, times, robots))
    pos = np.where(is_sample[order], np.arange(len(order)), -1)
    last = np.maximum.accumulate(pos) if len(pos) else pos
    sample = np.where(last >= 0, order[np.maximum(last, 0)], Kn)
    sample = np.where((sample < Kn) & (robots[order] == robots[np.minimum(sample, len(robots) - 1)]), sample, Kn)
    out = np.empty(len(seg_a), dtype=np.int64)
    seg_rows = ~is_sample[order]
    out[order[seg_rows] - Kn] = sample[seg_rows]
    return out


class _Layout:
    """Variable offsets of the flat bounds (the order of :func:`_assemble`'s names)."""

    def __init__(self, sizes):
        self.names, self.offsets, start = tuple(sizes), {}, 0
        for k, size in sizes.items():
            self.offsets[k] = (start, size)
            start += size
        self.size = start

    def var(self, name, idx):
        return (self.offsets[name][0] + np.asarray(idx)).astype(np.int32)

    def put(self, lo, hi, name, l, h):
        s, n = self.offsets[name]
        lo[:, s:s + n], hi[:, s:s + n] = l, h


def _frame(motion, levels):
    """``(world, heading_fixed)``: landmarks or known initial positions fix the world frame;
    azimuths or known initial headings fix the north."""
    world = motion.landmarks > 0
    north = "azimuth" in motion.kinds
    if motion.initial_t is not None:
        ini = motion.initial_cuts(levels)
        world = world or bool(np.isfinite(ini["x"].lo).any() or np.isfinite(ini["y"].lo).any())
        north = north or bool(np.isfinite(ini["heading"].hi - ini["heading"].lo).any())
    return world, world or north


def _frame_and_reference(motion, levels, reference):
    """:func:`_frame` and the reference robot (default: the best connected); one given where the
    world's frame is fixed would be silently unused: refused."""
    world, north = _frame(motion, levels)
    if reference is not None:
        check_robot(reference, motion.n)
    if world and reference is not None:
        raise ValueError("reference: the landmarks or the initial positions fix the frame (the world's); "
                         "a reference robot is for a group without them")
    if reference is None:
        reference = best_connected_robot(motion)
    check_robot(reference, motion.n)
    return world, north, reference


def best_connected_robot(motion) -> int:
    """The robot in the most robot-robot measurements (ties: the lowest index)."""
    robot_to = motion.meas_to[motion.meas_to < motion.n]
    counts = np.bincount(motion.meas_from[motion.meas_to < motion.n], minlength=motion.n)
    counts += np.bincount(robot_to, minlength=motion.n)
    return int(np.argmax(counts))


def track(motion, levels=DEFAULT_LEVELS, window: int | None = DEFAULT_WINDOW, outliers: int = 0, dt: float | None = None,
          reference: int | None = None, rtol: float = TRACK_RTOL, passes: int = 50, progress=None,
          threads: int | None = None, shave: bool = True, restart: bool = True, outlier_unit: str = "measurement",
          episode_gap: float = DEFAULT_EPISODE_GAP, max_variants: int = MAX_VARIANTS) -> TrackResult:
    """Guaranteed boxes of every robot's pose at every step and level.

    Parameters
    ----------
    motion : fuzzloc.io.motion.Motion
    levels : sequence of float
        Distinct levels in [0, 1], in any order: they are sorted, and the result's ``levels``
        (ascending) index its boxes. By default the support (0, whose cuts carry the error
        model's bounds) and 0.5, as ``fuzzloc track``.
    window : int or None
        Steps before the current one whose relations are contracted again (0: a filter;
        ``None``: the whole run, a smoother).
    outliers : int
        At most this many wrong units (``outlier_unit``) per window (0: every cut holds its truth).
    dt : float, optional
        The step (default ``motion.meta["dt"]``, else 0.5 s).
    reference : int, optional
        Without landmarks or initial positions, the robot at the origin at the first time
        (default: the best-connected one).
    rtol : float
        The wake tolerance (see :data:`TRACK_RTOL`).
    passes : int
        Contractions per step at most, in passes over the window's relations.
    progress : callable, optional
        ``progress(done_steps, total_steps)`` between rounds of steps.
    threads : int, optional
        Levels tracked at once (default: the machine's cores).
    shave : bool
        Also contract each node that takes two measurements or more at once by shaving its
        heading (:func:`fuzzloc.engine.kernels.shave`, ``docs/tracking.md``, "Shaving").
    restart : bool
        A level found empty at a step is tracked again from the next step on, from what is known
        without its past (landmarks; robots unbounded): ``docs/tracking.md``, "Restarts".
        False: it stays empty to the end.
    outlier_unit : {"measurement", "episode"}
        What ``outliers`` counts: single measurements, or episodes (:func:`episodes`), each left
        out whole.
    episode_gap : float
        Seconds: a pair's measurements less than this apart are one episode.
    max_variants : int
        With ``outliers``, the most ways of leaving them out of one window (``C(m, outliers)``
        for ``m`` units in the window, each contracted): a larger run is refused before it
        starts, naming its busiest window (as ``localize`` refuses its variants).

    Returns
    -------
    TrackResult
    """
    check_callback(progress, "progress", "progress(done_steps, total_steps)")
    run, plan = prepare(motion, levels, window, dt, reference, rtol, passes, threads, outliers, shave, restart,
                        outlier_unit, episode_gap, max_variants)
    while not run.finished:
        run.run(_ROUND_STEPS)
        if progress is not None:
            progress(run.done_steps, run.steps)
    return assemble(motion, plan, run)


class _Plan:
    """What :func:`prepare` built, for :func:`assemble`."""


def prepare(motion, levels, window, dt, reference, rtol, passes, threads, outliers=0, shave=True, restart=True,
            outlier_unit="measurement", episode_gap=DEFAULT_EPISODE_GAP, max_variants=MAX_VARIANTS):
    """The tracking problem of ``motion`` and its propagation, not yet run."""
    if not all(hasattr(motion, a) for a in ("n", "odo_t", "meas_t", "t_start")):  # a path, a scenario, ...
        raise TypeError(f"expected a fuzzloc motion (fuzzloc.load_motion, fuzzloc.simulate_motion), got {type(motion).__name__}")
    lv = _check_levels(levels)
    check_tolerance(rtol, "rtol")
    check_positive(passes, "passes")
    check_positive(threads, "threads", allow_none=True)
    n, L = motion.n, len(lv)
    dt = _checked_options(motion, dt, shave, restart)
    times = step_times(motion, dt)
    S = len(times)
    world, north, reference = _frame_and_reference(motion, lv, reference)
    before_first_call(("track", "gauss") if motion.has_gaussian_numbers() else ("track",), _relaxed_levels)  # shared
    nodes, step_node, from_node, to_node, span_nodes = _node_events(motion, times)
    N = len(nodes)
    node_step = np.minimum(np.searchsorted(times, nodes.t, side="left"), S - 1)

    same = nodes.robot[1:] == nodes.robot[:-1]
    seg_a = np.flatnonzero(same)
    seg_b = seg_a + 1
    sample = _inputs_in_force(nodes, seg_a, motion)

    v, w = motion.odometry_cuts(lv)
    Kn = len(motion.odo_t)
    rows = {kind: motion.measurement_cuts(kind, lv) for kind in _KINDS}
    _warn_degrees(motion, rows, lv)
    lx, ly = motion.landmark_cuts(lv) if motion.landmarks else (None, None)
    sizes = {"x": N, "y": N, "heading": N, "v": Kn + 1, "omega": Kn + 1, "h": len(seg_a)}
    sizes.update({kind: len(rows[kind][0]) for kind in _KINDS})
    sizes.update({"lx": motion.landmarks, "ly": motion.landmarks})
    sizes.update(span_sizes(motion))
    shaving = _shave_rows(motion, rows, from_node) if shave else None
    sizes["shave"] = 3 * shaving.count if shaving is not None else 0  # each node's pose at its last shave
    sizes["shave_rtol"] = 1
    lay = _Layout(sizes)
    lo, hi = np.empty((L, lay.size)), np.empty((L, lay.size))
    _initial_bounds(lay, lo, hi, motion, lv, nodes, seg_a, seg_b, sample, v, w, rows, lx, ly, step_node, reference,
                    world, north)
    span_bounds(lay, lo, hi, motion, lv)
    again = min(SHAVE_RTOL * rtol / TRACK_RTOL, 0.5)
    lay.put(lo, hi, "shave_rtol", again, again)

    blocks, inst_step, companion, spans = _instances(lay, motion, nodes, seg_a, seg_b, sample, rows, from_node, to_node,
                                                     node_step, shaving, span_nodes)
    problem = _assemble(lay.names, lay.offsets, blocks)
    if window is not None:
        check_count(window, "window", " (or None for the whole run)", most=None)  # beyond the run: the run
    win = -1 if window is None else min(int(window), S)  # a window longer than the run is the run
    is_meas, group = _outlier_units(problem, motion, rows, outliers, outlier_unit, episode_gap)
    _check_variants(is_meas, group, inst_step, win, times, int(outliers), max_variants, outlier_unit)
    free = _free_poses(lay) if restart else None
    run = TrackPropagation(problem, lo, hi, inst_step, win, rtol, passes, threads, int(outliers), is_meas, companion,
                           group, free, (TRACK_SLOW_PASSES, TRACK_SLOW_FACTOR), spans)
    plan = _Plan()
    plan.__dict__.update(levels=lv, times=times, step_node=step_node, layout=lay, world=world, north=north,
                         reference=reference, dt=dt, window=window, nodes=N, restart=bool(restart),
                         outlier_unit=outlier_unit, episode_gap=float(episode_gap),
                         modular=bool((problem.block_kind == K.MOTION_MOD).any()),
                         shaved_nodes=shaving.count if shaving is not None else 0,
                         reach=_reach(S, window, inst_step, spans))
    return run, plan


def _reach(S, window, inst_step, spans):
    """Per step ``j``, the last step whose data the box of ``j`` may depend on, empty steps aside:
    ``max(j + W + 1, s_j + W)``, ``s_j`` the last end step of the spans from a node of step ``j``
    (a relation wakes while its own step is in the window); the run's end with ``window=None``."""
    j = np.arange(S, dtype=np.int64)
    if window is None:
        return np.full(S, np.iinfo(np.int64).max // 2)
    w = min(int(window), S)  # a window longer than the run is the run (as the propagation takes it)
    span_end = np.full(S, -1, np.int64)
    np.maximum.at(span_end, spans[1], np.asarray(inst_step, np.int64)[spans[0]])
    return np.maximum(j + w + 1, np.where(span_end >= 0, span_end + w, -1))


def episodes(motion, rows, gap: float) -> np.ndarray:
    """The episode of each measurement row ``rows``: a run of one (from, to) pair's measurements,
    each less than ``gap`` seconds after the one before. Returns ids ``0 .. E - 1``."""
    f, to, t = motion.meas_from[rows], motion.meas_to[rows], motion.meas_t[rows]
    order = np.lexsort((t, to, f))
    new = np.ones(len(order), dtype=bool)
    fo, too, tt = f[order], to[order], t[order]
    new[1:] = (fo[1:] != fo[:-1]) | (too[1:] != too[:-1]) | ~(np.diff(tt) < gap)
    ids = np.empty(len(order), dtype=np.int64)
    ids[order] = np.cumsum(new) - 1
    return ids


def _checked_options(motion, dt, shave, restart) -> float:
    """The step ``dt`` (the motion's own by default), after the checks of the flags: a string such
    as ``"no"`` would switch an option on, and ``"0.5"`` would be read as a step."""
    check_flag(shave, "shave")
    check_flag(restart, "restart")
    if dt is not None and not is_real(dt):
        raise ValueError(f"dt must be a positive finite number, got {dt!r}")
    return float(dt if dt is not None else motion.meta.get("dt", DEFAULT_DT))


def _outlier_units(problem, motion, rows, outliers, unit, gap):
    """``(is_measurement, group)`` per instance: the POSE instances (one per measurement row with
    some kind, in row order) and, for ``unit == "episode"``, their episodes (else ``None``: each
    measurement its own unit)."""
    check_count(outliers, "outliers")
    if unit not in OUTLIER_UNITS:
        raise ValueError(f"outlier unit must be one of {', '.join(OUTLIER_UNITS)}, got {unit!r}")
    if not is_real(gap) or not gap > 0:
        raise ValueError(f"episode gap must be a positive number, got {gap!r}")
    is_meas = np.zeros(problem.instances, np.uint8)
    group = None
    for b, kind in enumerate(problem.block_kind):
        if kind == K.POSE:
            a, z = problem.block_start[b], problem.block_start[b + 1]
            is_meas[a:z] = 1
            if unit == "episode":
                group = np.full(problem.instances, -1, np.int64)
                group[a:z] = episodes(motion, _measured_rows(motion, rows), gap)
    return is_meas, group


def _check_variants(is_meas, group, inst_step, window, times, q, max_variants, unit):
    """Refuse a run whose busiest window has more than ``max_variants`` ways of leaving ``q`` of
    its units out: a unit counts in the window of step ``k`` (steps ``k - window .. k``, the whole
    run so far for ``window < 0``) when its instances' steps span some of them (at least the
    units of that window: a restart shortens windows, it never lengthens them)."""
    check_positive(max_variants, "max_variants")
    meas = np.flatnonzero(is_meas)
    if q == 0 or len(meas) == 0:
        return
    ids = group[meas] if group is not None else np.arange(len(meas))
    steps = np.asarray(inst_step, np.int64)[meas]
    first, last = np.full(ids.max() + 1, np.iinfo(np.int64).max), np.full(ids.max() + 1, -1)
    np.minimum.at(first, ids, steps)
    np.maximum.at(last, ids, steps)
    used = last >= 0
    first, last = np.sort(first[used]), np.sort(last[used])
    k = np.arange(len(times))
    start = np.maximum(k - window, 0) if window >= 0 else np.zeros_like(k)
    units = np.searchsorted(first, k, side="right") - np.searchsorted(last, start, side="left")
    busiest = int(np.argmax(units))
    m = int(units[busiest])
    count = discard_sets(m, q)
    if count > max_variants:
        raise ValueError(f"outliers: leaving {q} of the {m} {unit}s of the window of step {busiest} (t = "
                         f"{times[busiest]:.3f}) out takes "
                         f"{count:,} variants, above the limit of {max_variants:,} (lower outliers / --outliers or the "
                         f"window / --window, or raise max_variants / --max-variants)")


def _measured_rows(motion, rows):
    """The measurement rows with some kind (those of the POSE block, in order)."""
    return np.flatnonzero(_kinds_of(motion, rows).any(axis=1))


def _kinds_of(motion, rows):
    """``(M, kinds)`` bool: which kinds each measurement row has (``rows``: kind -> (rows, cuts))."""
    has = np.zeros((len(motion.meas_t), len(_KINDS)), dtype=bool)
    for c, kind in enumerate(_KINDS):
        has[rows[kind][0], c] = True
    return has


def _free_poses(lay):
    """The domains of the pose variables at a restart (x, y unbounded, a heading one turn: any
    branch, as a robot's first), NaN for every other variable."""
    lo, hi = np.full(lay.size, np.nan), np.full(lay.size, np.nan)
    for key, (a, b) in (("x", (-np.inf, np.inf)), ("y", (-np.inf, np.inf)), ("heading", (-PI_HI, PI_HI))):
        s, n = lay.offsets[key]
        lo[s:s + n], hi[s:s + n] = a, b
    return lo, hi


def _node_events(motion, times):
    """The nodes of the step times, odometry samples, measurements (both ends) and initial poses:
    ``(nodes, step_node (S, n), from_node, to_node, (span start nodes, span end nodes))`` (``to_node``
    -1 for a landmark)."""
    n, S = motion.n, len(times)
    robot_meas = motion.meas_to < n
    ev_r = [np.repeat(np.arange(n), S), motion.odo_robot, motion.meas_from, motion.meas_to[robot_meas]]
    ev_t = [np.tile(times, n), motion.odo_t, motion.meas_t, motion.meas_t[robot_meas]]
    sr, st = span_events(motion)
    ev_r.append(sr)
    ev_t.append(st)
    if motion.initial_t is not None:
        ev_r.append(np.arange(n))
        ev_t.append(np.full(n, float(motion.initial_t)))
    nodes = _Nodes(np.concatenate(ev_r).astype(np.int64), np.concatenate(ev_t).astype(float))
    step_node = nodes.of_event[:n * S].reshape(n, S).T  # (S, n)
    k = n * S + len(motion.odo_t)
    from_node = nodes.of_event[k:k + len(motion.meas_t)]
    k += len(motion.meas_t)
    to_node = np.full(len(motion.meas_t), -1, dtype=np.int64)
    to_node[robot_meas] = nodes.of_event[k:k + int(robot_meas.sum())]
    k += int(robot_meas.sum())
    spans = nodes.of_event[k:k + len(sr)]
    return nodes, step_node, from_node, to_node, (spans[:len(sr) // 2], spans[len(sr) // 2:])


def _initial_bounds(lay, lo, hi, motion, lv, nodes, seg_a, seg_b, sample, v, w, rows, lx, ly, step_node, reference,
                    world, north):
    """Every variable's domain before contraction, all levels at once."""
    L, N = len(lv), len(nodes)
    free = np.full((L, N), np.inf)
    lay.put(lo, hi, "x", -free, free)
    lay.put(lo, hi, "y", -free, free)
    th_lo, th_hi = -free.copy(), free.copy()
    # A robot's first node, and a node after unknown turn rates, may take any branch: the
    # relations downstream of it only see headings modulo 2π or through differences.
    unknown = np.ones((L, N), dtype=bool)
    w_all_lo = np.concatenate([w.lo, np.full((L, 1), -np.inf)], axis=1)
    w_all_hi = np.concatenate([w.hi, np.full((L, 1), np.inf)], axis=1)
    unknown[:, seg_b] = ~np.isfinite(w_all_hi[:, sample] - w_all_lo[:, sample])
    th_lo[unknown], th_hi[unknown] = -PI_HI, PI_HI
    lay.put(lo, hi, "heading", th_lo, th_hi)
    if motion.initial_t is not None:
        ini = motion.initial_cuts(lv)
        first = np.flatnonzero(np.r_[True, nodes.robot[1:] != nodes.robot[:-1]])
        at_init = first[nodes.t[first] == float(motion.initial_t)]
        r = nodes.robot[at_init]
        for key in ("x", "y", "heading"):
            s = lay.offsets[key][0]
            c = ini[key]
            cl, ch = c.lo[:, r], c.hi[:, r]
            if key == "heading":  # unknown heading: any branch
                bad = ~np.isfinite(ch - cl)
                cl, ch = np.where(bad, -PI_HI, cl), np.where(bad, PI_HI, ch)
            lo[:, s + at_init], hi[:, s + at_init] = cl, ch
    if not world:
        ref = step_node[0, reference]
        for key in ("x", "y") + (() if north else ("heading",)):
            s = lay.offsets[key][0]
            lo[:, s + ref] = hi[:, s + ref] = 0.0
    inf_col = np.full((L, 1), np.inf)
    lay.put(lo, hi, "v", np.concatenate([v.lo, -inf_col], axis=1), np.concatenate([v.hi, inf_col], axis=1))
    lay.put(lo, hi, "omega", w_all_lo, w_all_hi)
    h_lo, h_hi = durations(nodes.t[seg_a], nodes.t[seg_b])
    lay.put(lo, hi, "h", np.broadcast_to(h_lo, (L, len(h_lo))), np.broadcast_to(h_hi, (L, len(h_hi))))
    for kind in _KINDS:
        c = rows[kind][1]
        lay.put(lo, hi, kind, c.lo, c.hi)
    if lx is not None:
        lay.put(lo, hi, "lx", lx.lo, lx.hi)
        lay.put(lo, hi, "ly", ly.lo, ly.hi)
    lay.put(lo, hi, "shave", -np.inf, np.inf)


def _instances(lay, motion, nodes, seg_a, seg_b, sample, rows, from_node, to_node, node_step, shaving, span_nodes):
    """The motion, span, measurement and (with ``shaving``, a :class:`_ShaveRows`) SHAVE instances, the
    time step of each, the SHAVE instance holding each measurement instance (-1: none; ``None``
    without SHAVE instances), and the spans' instances with the steps of their start nodes."""
    blocks, steps, companion = [], [], None
    # shaving narrows a heading to one branch, and a span may put it on a branch of its own (below):
    # the motion relations must then see headings modulo 2π too (every other relation does); with
    # plain differences beside a span a hunt found the truth lost (a heading of 3.19 cut to 3.1416)
    motion_kind = K.MOTION_MOD if (shaving is not None and shaving.count > 0) or len(motion.spans) else K.MOTION
    if len(seg_a):
        cols = [lay.var("x", seg_a), lay.var("y", seg_a), lay.var("heading", seg_a), lay.var("x", seg_b),
                lay.var("y", seg_b), lay.var("heading", seg_b), lay.var("v", sample), lay.var("omega", sample),
                lay.var("h", np.arange(len(seg_a)))]
        blocks.append((motion_kind, np.stack(cols, axis=1)))
        steps.append(node_step[seg_b])
    # A span links two nodes that need not be on one branch of the heading: a stretch of unknown
    # turn rate between them, or a restart, sets each node free on a branch of its own; so spans
    # always see headings modulo 2π (with plain differences they lost the truth: a hunt's case).
    first_span = sum(len(a) for _, a in blocks)
    b, s, reach = span_blocks(lay, motion, *span_nodes, node_step, K.MOTION_MOD)  # before the POSE block (SHAVE follows it)
    blocks += b
    steps += s
    reach = np.concatenate(reach).astype(np.int64) if reach else np.zeros(0, np.int64)
    spans = (np.arange(first_span, first_span + len(reach), dtype=np.int64), reach)
    M = len(motion.meas_t)
    if M:
        n = motion.n
        landmark = motion.meas_to >= n
        lm = np.where(landmark, motion.meas_to - n, 0)
        xj = np.where(landmark, lay.var("lx", lm) if motion.landmarks else -1, lay.var("x", np.maximum(to_node, 0)))
        yj = np.where(landmark, lay.var("ly", lm) if motion.landmarks else -1, lay.var("y", np.maximum(to_node, 0)))
        cols = [lay.var("x", from_node), xj, lay.var("y", from_node), yj, lay.var("heading", from_node)]
        for kind in _KINDS:
            col = np.full(M, -1, dtype=np.int32)
            r = rows[kind][0]
            col[r] = lay.var(kind, np.arange(len(r)))
            cols.append(col)
        args = np.stack(cols, axis=1).astype(np.int32)
        measured = (args[:, 5:] >= 0).any(axis=1)
        blocks.append((K.POSE, args[measured]))
        steps.append(node_step[from_node][measured])
        if shaving is not None and shaving.count:
            companion = _shave_instances(lay, shaving, args[measured], from_node[measured], node_step, blocks, steps)
    inst_step = np.concatenate(steps).astype(np.int32) if steps else np.zeros(0, np.int32)
    return blocks, inst_step, companion, spans


class _ShaveRows:
    """Which measurement rows go into which SHAVE instance: the nodes that take at least two
    measurements, one a bearing, each with up to ``SHAVE_ROWS`` of its rows.

    Parameters
    ----------
    node : int array (M,)
        The measuring node of each measurement row (the rows of the POSE block).
    bearing : bool array (M,)
        Whether the row has a bearing.
    """

    def __init__(self, node, bearing):
        order = np.argsort(node, kind="stable")
        nd = node[order]
        start = np.flatnonzero(np.r_[True, nd[1:] != nd[:-1]]) if len(nd) else np.zeros(0, np.int64)
        count = np.diff(np.r_[start, len(nd)])
        group = np.repeat(np.arange(len(start)), count)
        rank = np.arange(len(nd)) - start[group]
        keep = (count >= 2) & (np.bincount(group, weights=bearing[order], minlength=len(start)) >= 1)
        self.rows = int(min(count[keep].max(), K.SHAVE_ROWS)) if keep.any() else 0
        sel = keep[group] & (rank < self.rows)
        inst = np.cumsum(keep) - 1  # the instance of each kept node
        self.count = int(keep.sum())
        self.first_row = order[start[keep]]  # a row of each instance's node
        self.row, self.rank, self.inst = order[sel], rank[sel], inst[group[sel]]
        self.instance_of = np.full(len(node), -1, np.int64)  # per row: its instance, -1 if none
        self.instance_of[self.row] = self.inst

    def table(self, args, memo, tolerance):
        """The SHAVE argument rows: the node's x, y, θ, its copies ``memo`` (3 per instance), the
        ``tolerance`` variable, the rows."""
        table = np.full((self.count, K.SHAVE_HEAD + 8 * self.rows), -1, np.int32)
        table[:, :3] = args[self.first_row][:, [0, 2, 4]]
        table[:, 3:6] = memo.reshape(self.count, 3)
        table[:, 6] = tolerance
        table[self.inst[:, None], K.SHAVE_HEAD + 8 * self.rank[:, None] + np.arange(8)] = args[self.row]
        return table


def _shave_instances(lay, shaving, args, node, node_step, blocks, steps):
    """Append the SHAVE block (after the POSE block of the measurement ``args``) and its steps;
    returns the companion of each instance (the SHAVE instance of a measurement instance, -1)."""
    first = sum(len(b) for _, b in blocks)  # the first SHAVE instance
    companion = np.full(first + shaving.count, -1, np.int32)
    companion[first - len(args):first] = np.where(shaving.instance_of >= 0, first + shaving.instance_of, -1)
    memo = lay.var("shave", np.arange(3 * shaving.count))
    blocks.append((K.SHAVE, shaving.table(args, memo, lay.var("shave_rtol", 0))))
    steps.append(node_step[node[shaving.first_row]])
    return companion


def _shave_rows(motion, rows, from_node):
    """The :class:`_ShaveRows` of the measurement rows (those with some kind: the POSE block's)."""
    has = _kinds_of(motion, rows)
    measured = has.any(axis=1)
    return _ShaveRows(from_node[measured], has[measured, _KINDS.index("bearing")])


def assemble(motion, plan, run) -> TrackResult:
    """The :class:`TrackResult` of a finished run."""
    lv = plan.levels
    status, seg = _status(run, len(plan.times))
    poses = {}
    for key in ("x", "y", "heading"):
        s = plan.layout.offsets[key][0]
        poses[key] = (run.lo[:, s + plan.step_node].copy(), run.hi[:, s + plan.step_node].copy())  # (L, S, n)
    _meet_upwards(poses, status, seg, plan.modular, plan.reach)
    # a box left empty by a level found inconsistent later: that step is not ok either
    for lo, hi in poses.values():
        status &= ~np.isnan(lo).any(axis=2)
    for key, (lo, hi) in poses.items():
        lo[~status], hi[~status] = np.nan, np.nan
        poses[key] = IntervalArray(lo, hi)
    frame = "world" if plan.world else f"robot {plan.reference} at t={plan.times[0]:.6f}"
    truth = _truth_in_frame(motion, plan)
    landmarks = None
    if motion.landmarks:
        lx, ly = motion.landmark_cuts(lv[-1:])
        landmarks = np.stack([(lx.lo[0] + lx.hi[0]) / 2, (ly.lo[0] + ly.hi[0]) / 2], axis=1)
    info = {"dt": plan.dt, "outliers": run.outliers, "window": "all" if plan.window is None else int(plan.window), "nodes": int(plan.nodes),
            "instances": int(run.problem.instances), "contractions": int(run.contractions.sum()),
            "seconds": round(run.seconds, 6), "level_seconds": [round(float(t), 6) for t in run.level_seconds],
            "level_contractions": [int(c) for c in run.contractions],
            "reference": None if plan.world else int(plan.reference),
            "shaved_nodes": int(plan.shaved_nodes), "restart": plan.restart, "restarts": run.restarts}
    if run.outliers:
        info["outlier_unit"] = plan.outlier_unit
        if plan.outlier_unit == "episode":
            info["episode_gap"] = plan.episode_gap
    return TrackResult(plan.times, lv, frame, poses, status, truth, motion.name, landmarks, info)


def _status(run, S):
    """``(status, seg)``, both ``(L, S)``: whether each level is consistent at each step, and the
    step its run started from (0, or the step after the last one found empty before it).
    Without restarts a level is empty from the first step found empty on."""
    L = run.empty.shape[0]
    empty = run.empty[:, :S].astype(bool)
    if not run.restart:
        first = np.where(run.empty_at < 0, S, run.empty_at)
        return np.arange(S)[None, :] < first[:, None], np.zeros((L, S), np.int64)
    last = np.maximum.accumulate(np.where(empty, np.arange(S), -1), axis=1)  # the last empty step up to each
    seg = np.concatenate([np.zeros((L, 1), np.int64), last[:, :-1] + 1], axis=1)
    return ~empty, seg


def _meet_upwards(poses, status, seg, modular, reach):
    """Each level's boxes met with those of the level below it (nested cuts: every solution at a
    level is one at the levels below), in place, where the data the level below's box depends on
    are a part of this level's, and so hold the truth when this level's do: its run started at the
    same step or later, and it ends no later within the steps the box may depend on (``reach``:
    see :func:`_reach`; a level below running on past this level's next empty step may take in a
    misread there, consistent with its wider cuts). There a level below found empty makes this one
    empty too."""
    S = status.shape[1]
    steps = np.arange(S)
    # per level and step j, the last step before the next one found empty after j (tracking's own)
    nxt = np.minimum.accumulate(np.where(~status, steps, S)[:, ::-1], axis=1)[:, ::-1]
    upto = np.minimum(reach[None, :], np.concatenate([nxt[:, 1:], np.full((status.shape[0], 1), S)], axis=1) - 1)
    for l in range(1, status.shape[0]):  # a few levels, each over every step and robot at once
        below = (seg[l - 1] >= seg[l]) & (upto[l - 1] <= upto[l])
        status[l] &= status[l - 1] | ~below
        for key, (lo, hi) in poses.items():
            if key == "heading" and modular:  # the levels may hold a heading on different branches
                h = same_angle(IntervalArray.wrap(lo[l], hi[l], check=False),
                               IntervalArray.wrap(lo[l - 1], hi[l - 1], check=False))
                a, b = h.lo, h.hi
            else:
                a, b = np.maximum(lo[l], lo[l - 1]), np.minimum(hi[l], hi[l - 1])
            lo[l], hi[l] = np.where(below[:, None], a, lo[l]), np.where(below[:, None], b, hi[l])
        # A meet found empty (disjoint boxes: inconsistent levels) is an empty step, not an ok one
        # with nan or crossed boxes.
        with np.errstate(invalid="ignore"):
            void = below & np.any([~(poses[k][0][l] <= poses[k][1][l]) & status[l][:, None] for k in poses], axis=(0, 2))
        if void.any():
            status[l] &= ~void
            for lo, hi in poses.values():
                lo[l][void], hi[l][void] = np.nan, np.nan


def _truth_in_frame(motion, plan):
    """The truth at the step times, moved to the result's frame.

    In a robot's frame, with the ``slack`` of :class:`TrackTruth`: the file's world coordinates
    are the true ones rounded (half an ulp each), so their offsets from the reference are off by
    up to an ulp of the coordinates themselves, not of the offsets, and the rotation adds a few
    ulps of those. A box contracted onto the exact truth (crisp data) would read as lost."""
    if motion.truth is None:
        return None
    at = motion.truth.judged_at(plan.times)
    x, y, th = np.asarray(at["x"]), np.asarray(at["y"]), np.asarray(at["heading"])
    # between the truth's times: how far its position may lie from the chord's (None: nowhere)
    slack = at["slack"] if np.any(at["slack"]) else None
    if not plan.world:
        r = plan.reference
        x0, y0 = x[0, r], y[0, r]
        slack = 16.0 * np.finfo(float).eps * (np.abs(x) + np.abs(y) + abs(x0) + abs(y0))
        if at["slack"].any():  # the frame is set by the reference's true pose at the first step: its slack moves all
            slack = slack + at["slack"] + at["slack"][0, r]
        x, y = x - x0, y - y0
        if not plan.north:
            a = th[0, r]
            c, s = np.cos(a), np.sin(a)
            x, y = c * x + s * y, -s * x + c * y
            th = th - a
            x[0, r] = y[0, r] = th[0, r] = 0.0
    return TrackTruth(plan.times, x, y, th, slack)
