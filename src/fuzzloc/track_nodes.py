"""The tracking problem's variables and relations (:func:`fuzzloc.track.prepare` builds it from them).

The pose *nodes* of every robot (at the step times, its odometry sample times and the times of
its measurements), the layout of all the variables in the flat bounds, their domains before
contraction, and the instances that relate them: the motion relation of eq. 1 between a
robot's consecutive nodes, the spans (odometry over seconds, :mod:`fuzzloc.track_spans`), the
pose relations of each measurement, and the shaving of the nodes that take two measurements or
more at once.
"""

from __future__ import annotations

import numpy as np

from .engine import kernels as K
from .engine.shaving import SHAVE_HEAD, SHAVE_ROWS
from .engine.rounding import PI_HI
from .engine.tracking import durations
from .track_spans import span_blocks, span_events

__all__ = ["KINDS", "Nodes", "Layout", "ShaveRows", "inputs_in_force", "node_events", "initial_bounds", "instances",
           "shave_rows", "measured_rows", "free_poses"]

#: the measurement kinds, in the order of the POSE instances' columns
KINDS = ("azimuth", "bearing", "distance")


class Nodes:
    """The pose nodes of every robot, sorted by (robot, time), and the node of each event
    (``initial``: each robot's node at the initial time, set by :func:`node_events`)."""

    def __init__(self, robots, times):
        order = np.lexsort((times, robots))
        r, t = robots[order], times[order]
        new = np.ones(len(r), dtype=bool)
        new[1:] = (r[1:] != r[:-1]) | (t[1:] != t[:-1])
        ids = np.cumsum(new) - 1
        self.robot, self.t = r[new], t[new]
        self.of_event = np.empty(len(order), dtype=np.int64)
        self.of_event[order] = ids
        self.initial = None

    def __len__(self):
        return len(self.robot)


def inputs_in_force(nodes, seg_a, motion):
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


class Layout:
    """Variable offsets of the flat bounds (the order of the names of :func:`fuzzloc.engine.problem._assemble`)."""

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


def measured_rows(motion, rows):
    """The measurement rows with some kind (those of the POSE block, in order)."""
    return np.flatnonzero(_kinds_of(motion, rows).any(axis=1))


def _kinds_of(motion, rows):
    """``(M, kinds)`` bool: which kinds each measurement row has (``rows``: kind -> (rows, cuts))."""
    has = np.zeros((len(motion.meas_t), len(KINDS)), dtype=bool)
    for c, kind in enumerate(KINDS):
        has[rows[kind][0], c] = True
    return has


def free_poses(lay):
    """The domains of the pose variables at a restart (x, y unbounded, a heading one turn: any
    branch, as a robot's first), NaN for every other variable."""
    lo, hi = np.full(lay.size, np.nan), np.full(lay.size, np.nan)
    for key, (a, b) in (("x", (-np.inf, np.inf)), ("y", (-np.inf, np.inf)), ("heading", (-PI_HI, PI_HI))):
        s, n = lay.offsets[key]
        lo[s:s + n], hi[s:s + n] = a, b
    return lo, hi


def node_events(motion, times):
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
    nodes = Nodes(np.concatenate(ev_r).astype(np.int64), np.concatenate(ev_t).astype(float))
    step_node = nodes.of_event[:n * S].reshape(n, S).T  # (S, n)
    k = n * S + len(motion.odo_t)
    from_node = nodes.of_event[k:k + len(motion.meas_t)]
    k += len(motion.meas_t)
    to_node = np.full(len(motion.meas_t), -1, dtype=np.int64)
    to_node[robot_meas] = nodes.of_event[k:k + int(robot_meas.sum())]
    k += int(robot_meas.sum())
    spans = nodes.of_event[k:k + len(sr)]
    k += len(sr)
    # each robot's node at the initial time (None without initial poses)
    nodes.initial = nodes.of_event[k:k + n] if motion.initial_t is not None else None
    return nodes, step_node, from_node, to_node, (spans[:len(sr) // 2], spans[len(sr) // 2:])


def initial_bounds(lay, lo, hi, motion, lv, nodes, seg_a, seg_b, sample, v, w, rows, lx, ly, step_node, reference,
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
    if motion.initial_t is not None:  # the poses at the initial time, at each robot's node there
        ini = motion.initial_cuts(lv)
        at_init = nodes.initial
        for key in ("x", "y", "heading"):
            s = lay.offsets[key][0]
            cl, ch = ini[key].lo, ini[key].hi
            if key == "heading":  # unknown: the node's own domain (any branch at a first node, else a lift)
                bad = ~np.isfinite(ch - cl)
                cl, ch = np.where(bad, lo[:, s + at_init], cl), np.where(bad, hi[:, s + at_init], ch)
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
    for kind in KINDS:
        c = rows[kind][1]
        lay.put(lo, hi, kind, c.lo, c.hi)
    if lx is not None:
        lay.put(lo, hi, "lx", lx.lo, lx.hi)
        lay.put(lo, hi, "ly", ly.lo, ly.hi)
    lay.put(lo, hi, "shave", -np.inf, np.inf)


def initial_heading_later(motion, nodes) -> bool:
    """Whether some robot's initial heading is known (at some level) on a node after its first one."""
    if nodes.initial is None:
        return False
    first = np.searchsorted(nodes.robot, np.arange(motion.n))  # nodes are sorted by robot, then time
    head = motion.initial_cuts([1.0])["heading"]  # the narrowest cut: bounded if any is
    known = np.isfinite(head.hi[0] - head.lo[0])
    return bool(np.any(known & (nodes.initial != first)))


def instances(lay, motion, nodes, seg_a, seg_b, sample, rows, from_node, to_node, node_step, shaving, span_nodes):
    """The motion, span, measurement and (with ``shaving``, a :class:`ShaveRows`) SHAVE instances, the
    time step of each, the SHAVE instance holding each measurement instance (-1: none; ``None``
    without SHAVE instances), and the spans' instances with the steps of their start nodes."""
    blocks, steps, companion = [], [], None
    # shaving narrows a heading to one branch, and a span may put it on a branch of its own (below):
    # the motion relations must then see headings modulo 2π too (every other relation does); with
    # plain differences beside a span a hunt found the truth lost (a heading of 3.19 cut to 3.1416)
    # so must they where a known initial heading is on a node after a robot's first: the heading's
    # lift there, from the first node's branch, may differ from the given angle by whole turns
    modular = (shaving is not None and shaving.count > 0) or len(motion.spans) or initial_heading_later(motion, nodes)
    motion_kind = K.MOTION_MOD if modular else K.MOTION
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
        for kind in KINDS:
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


class ShaveRows:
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
        self.rows = int(min(count[keep].max(), SHAVE_ROWS)) if keep.any() else 0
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
        table = np.full((self.count, SHAVE_HEAD + 8 * self.rows), -1, np.int32)
        table[:, :3] = args[self.first_row][:, [0, 2, 4]]
        table[:, 3:6] = memo.reshape(self.count, 3)
        table[:, 6] = tolerance
        table[self.inst[:, None], SHAVE_HEAD + 8 * self.rank[:, None] + np.arange(8)] = args[self.row]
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


def shave_rows(motion, rows, from_node):
    """The :class:`ShaveRows` of the measurement rows (those with some kind: the POSE block's)."""
    has = _kinds_of(motion, rows)
    measured = has.any(axis=1)
    return ShaveRows(from_node[measured], has[measured, KINDS.index("bearing")])
