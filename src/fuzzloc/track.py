"""Tracking a moving group over time: pose nodes linked by the motion relation of eq. 1.

Each robot's trajectory is sampled at *nodes*: the step times, its odometry sample times (the
inputs are constant cuts between them), and the times of the measurements it takes part in.
Consecutive nodes of a robot are linked by :func:`fuzzloc.engine.motion_kernels.motion_step` (see
:mod:`fuzzloc.motion`); a measurement links the nodes of both robots at its own time (or a
robot's node and a landmark) by the pose relations of still groups. Nothing is snapped to the
step grid: a measurement between two steps is related to them through the motion enclosure.
A node that takes two measurements or more at once (one camera frame) is also shaved
(:func:`fuzzloc.engine.shaving.shave`): its heading cut into slices, each contracted by the
node's measurements, which breaks the deadlock of a wide position and a wide heading; headings
are then seen modulo 2π by the motion relation too (``motion_step_mod``).

The whole run is one problem for the compiled engine; its steps are taken in order, each in
a fixed point over a sliding window of steps (:mod:`fuzzloc.engine.tracking`). A level found
empty at a step restarts at the next one from what is known without its past (``restart``);
``outliers`` allows wrong measurements, or wrong episodes of one pair's measurements.
"""

from __future__ import annotations

import numpy as np

from .angles import angle_too_large, beyond_two_turns, too_large_text
from .arguments import (check_callback, check_count, check_flag, check_positive, check_robot, check_tolerance, is_real,
                        level_values)
from .engine import kernels as K
from .engine.problem import _assemble
from .engine.parallel_warm import before_first_call
from .engine.tracking import TrackPropagation, _relaxed_levels
from .errors import warn_degrees
from .names import TRACK_LEVELS
from .outliers import MAX_VARIANTS, discard_sets
from .track_assemble import assemble
from .track_nodes import (KINDS, Layout, free_poses, initial_bounds, inputs_in_force, instances, measured_rows, node_events,
                          shave_rows)
from .track_result import TrackResult
from .track_spans import span_bounds, span_sizes

__all__ = ["track", "step_times", "best_connected_robot", "episodes", "DEFAULT_DT", "DEFAULT_LEVELS", "DEFAULT_WINDOW",
           "OUTLIER_UNITS", "DEFAULT_EPISODE_GAP", "MAX_STEPS"]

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


def _check_angles(motion, rows, levels):
    """Refuse an angle measurement whose cut at the top level lies wholly beyond
    :data:`~fuzzloc.angles.ANGLE_MAX` (its sines would be [-1, 1]: it would count for nothing,
    silently); warn (:class:`~fuzzloc.errors.AngleUnitWarning`) when an angle measurement's or an
    initial heading's cut there lies beyond two turns on both ends, as a scenario's angles are
    checked: angles are in radians, and one given in degrees would be read, silently, as radians."""

    def measurement(kind, k):
        return (f"the {kind} from robot {int(motion.meas_from[k])} to {motion._target_name(motion.meas_to[k])} "
                f"at t = {float(motion.meas_t[k])!r}")

    found = []
    for kind in ("azimuth", "bearing"):
        idx, cuts = rows[kind]
        lo, hi = cuts.lo[-1], cuts.hi[-1]
        huge = angle_too_large(lo, hi)
        if huge.any():
            first = int(np.argmax(huge))
            raise ValueError(f"{motion.source}: {measurement(kind, int(idx[first]))}: {too_large_text(float(lo[first]))}")
        beyond = beyond_two_turns(lo, hi)
        if beyond.any():
            found.append((int(beyond.sum()), measurement(kind, int(idx[np.argmax(beyond)]))))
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
        heading (:func:`fuzzloc.engine.shaving.shave`, ``docs/tracking.md``, "Shaving").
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
    L = len(lv)
    dt = _checked_options(motion, dt, shave, restart)
    times = step_times(motion, dt)
    S = len(times)
    world, north, reference = _frame_and_reference(motion, lv, reference)
    before_first_call(("track", "gauss") if motion.has_gaussian_numbers() else ("track",), _relaxed_levels)  # shared
    nodes, step_node, from_node, to_node, span_nodes = node_events(motion, times)
    N = len(nodes)
    node_step = np.minimum(np.searchsorted(times, nodes.t, side="left"), S - 1)

    same = nodes.robot[1:] == nodes.robot[:-1]
    seg_a = np.flatnonzero(same)
    seg_b = seg_a + 1
    sample = inputs_in_force(nodes, seg_a, motion)

    v, w = motion.odometry_cuts(lv)
    Kn = len(motion.odo_t)
    rows = {kind: motion.measurement_cuts(kind, lv) for kind in KINDS}
    _check_angles(motion, rows, lv)
    lx, ly = motion.landmark_cuts(lv) if motion.landmarks else (None, None)
    sizes = {"x": N, "y": N, "heading": N, "v": Kn + 1, "omega": Kn + 1, "h": len(seg_a)}
    sizes.update({kind: len(rows[kind][0]) for kind in KINDS})
    sizes.update({"lx": motion.landmarks, "ly": motion.landmarks})
    sizes.update(span_sizes(motion))
    shaving = shave_rows(motion, rows, from_node) if shave else None
    sizes["shave"] = 3 * shaving.count if shaving is not None else 0  # each node's pose at its last shave
    sizes["shave_rtol"] = 1
    lay = Layout(sizes)
    lo, hi = np.empty((L, lay.size)), np.empty((L, lay.size))
    initial_bounds(lay, lo, hi, motion, lv, nodes, seg_a, seg_b, sample, v, w, rows, lx, ly, step_node, reference,
                    world, north)
    span_bounds(lay, lo, hi, motion, lv)
    again = min(SHAVE_RTOL * rtol / TRACK_RTOL, 0.5)
    lay.put(lo, hi, "shave_rtol", again, again)

    blocks, inst_step, companion, spans = instances(lay, motion, nodes, seg_a, seg_b, sample, rows, from_node, to_node,
                                                     node_step, shaving, span_nodes)
    problem = _assemble(lay.names, lay.offsets, blocks)
    if window is not None:
        check_count(window, "window", " (or None for the whole run)", most=None)  # beyond the run: the run
    win = -1 if window is None else min(int(window), S)  # a window longer than the run is the run
    is_meas, group = _outlier_units(problem, motion, rows, outliers, outlier_unit, episode_gap)
    _check_variants(is_meas, group, inst_step, win, times, int(outliers), max_variants, outlier_unit)
    free = free_poses(lay) if restart else None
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


def _check_initial_time(motion):
    """Refuse initial poses after the data: no step reaches them, and they would go unused."""
    if motion.initial_t is not None and (len(motion.odo_t) or len(motion.meas_t)) and motion.initial_t > motion.t_end:
        raise ValueError(f"{motion.source}: initial.t = {motion.initial_t!r} is after the data's last record "
                         f"(t = {motion.t_end!r}): the initial poses would not be used")


def _checked_options(motion, dt, shave, restart) -> float:
    """The step ``dt`` (the motion's own by default), after the checks of the flags (a string such
    as ``"no"`` would switch an option on, and ``"0.5"`` would be read as a step) and of the initial
    time."""
    check_flag(shave, "shave")
    check_flag(restart, "restart")
    _check_initial_time(motion)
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
                group[a:z] = episodes(motion, measured_rows(motion, rows), gap)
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


