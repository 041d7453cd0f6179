"""Propagation over time: the instances of each time step joined in turn, in a sliding window.

A tracking problem is one :class:`~fuzzloc.engine.problem.Problem` over the whole run (every
pose node, input and measurement), each instance tagged with the time step it belongs to.
Steps are taken in order: the instances of step ``k`` go into the queue, and the level is
propagated with only the instances of steps ``k - window .. k`` allowed to wake (a filter for
``window = 0``, a fixed-lag smoother otherwise, the whole run's smoother for ``window < 0``).
Older instances are left at the fixed point they reached: stopping a propagation early never
loses a solution, so every box stays an enclosure (a step converging slowly is stopped early too,
:func:`_propagate`). Each level runs on its own, the levels dealt to the threads a chunk of steps
at a time (:mod:`fuzzloc.engine.chains`).

A step found empty either stops its level, or (``restart``) is undone and the level restarts at
the next step: only the instances from there on wake again, and the variables they share with
the past are set back to what is known without it. With ``outliers``, each step is the hull over
the ways of leaving units (measurements, or groups of them) of its window out.
"""

from __future__ import annotations

import os
import time

import numpy as np
from numba import njit

from ..jit_internal import njit_entry, njit_internal
from .chains import run_chains
from .kernel_calls import addresses
from .problem import Problem
from .propagate import DONE, EMPTY, RUNNING, _pool, _run_level, enqueue
from .rounding import add_down, add_up

__all__ = ["TrackPropagation", "durations", "CHUNK_STEPS"]

#: steps of one level a thread takes at a time (MRCLAM Dataset 7: 1-10 ms a step, so that the
#: threads finish a round within a few tens of ms of each other, for one compiled call each)
CHUNK_STEPS = 16
#: smaller problems run on one thread (a thread's start costs more than they do)
PARALLEL_INSTANCES = 2000
_NEVER = np.iinfo(np.int64).max  # the first step of a variable no instance holds


# Arrays are made by np.empty and filled in loops: np.zeros, np.full, np.arange and np.concatenate each
# compile numba's own implementation per type they are called with (docs/engine.md, Compile cost).


@njit_entry(error_model="numpy")
def durations(ta, tb):
    """Bounds of the exact ``tb - ta`` for arrays of doubles (TwoSum, directed)."""
    lo = np.empty(ta.shape[0])
    hi = np.empty(ta.shape[0])
    for k in range(ta.shape[0]):
        lo[k] = add_down(tb[k], -ta[k])
        hi[k] = add_up(tb[k], -ta[k])
    return lo, hi


@njit_internal(error_model="numpy")
def _queued_from(queue, st, inst_step, first):
    """The earliest of ``first`` and the steps of the instances still in a level's queue (left by
    a step whose budget ran out: the next propagation contracts them, whatever its window)."""
    N = queue.shape[0]
    head = st[0]
    for i in range(st[1]):
        p = head + i
        first = min(first, inst_step[queue[p - N if p >= N else p]])
    return first


@njit_internal(error_model="numpy")
def _snapshot(vs, lo, hi, base_lo, base_hi):
    """The bounds (and wake bases) of the variables ``vs`` (repeats allowed), for :func:`_restore`."""
    out = np.empty((4, vs.shape[0]))
    for i in range(vs.shape[0]):
        v = vs[i]
        out[0, i], out[1, i], out[2, i], out[3, i] = lo[v], hi[v], base_lo[v], base_hi[v]
    return out


@njit_internal(error_model="numpy")
def _restore(vs, snap, lo, hi, base_lo, base_hi):
    for i in range(vs.shape[0]):
        v = vs[i]
        lo[v], hi[v], base_lo[v], base_hi[v] = snap[0, i], snap[1, i], snap[2, i], snap[3, i]


@njit_internal(error_model="numpy")
def _restart(lo, hi, base_lo, base_hi, rs, l, r):
    """Forget the steps before ``r`` at level ``l``: each variable shared by an instance of a step
    before ``r`` and one from ``r`` on (a robot's last node before ``r``, a landmark, an input) is
    set back to what is known without that past: a pose variable free (``rs[2], rs[3]``: x and y
    unbounded, the heading one turn, any branch), any other its initial domain (``rs[0], rs[1]``).
    The variables of the steps from ``r`` on were never contracted (no instance before ``r`` holds
    them), and those only held before ``r`` are never woken again. The variables held over a few
    steps are listed per boundary (``rs[9]``, ``rs[10]``), the long-lived ones (``rs[4]``: landmarks,
    say) tested one by one."""
    var_first, var_last, cross_ptr, cross = rs[5], rs[6], rs[9], rs[10]
    for v in rs[4]:
        if var_first[v] < r <= var_last[v]:
            _forget(lo, hi, base_lo, base_hi, rs, l, v)
    for i in range(cross_ptr[r], cross_ptr[r + 1]):
        _forget(lo, hi, base_lo, base_hi, rs, l, cross[i])


@njit_internal(error_model="numpy")
def _leave_crossing_spans_out(skip, step_of, inst_step, rs, seg):
    """Leave out of every window the spans of the run starting at step ``seg`` (after the empty
    step ``seg - 1``) whose start node is of a step before ``seg - 1`` (``rs[11]``: the spans'
    instances, ``rs[12]``: their start nodes' steps). Such a span links a node of the past, whose
    box is the fixed point before the restart, to the new run: kept, the new run's data would
    narrow that box (a misread after the restart moved the truth out of a box whose own steps'
    data held it). The new run loses nothing by it: from a node of a past it neither knows nor may
    narrow, the span would tell it nothing. A span from a node of the empty step itself stays: the
    restart sets that node free, as every node of the empty step held after it, and it is the new
    run's to narrow (:func:`_restart`)."""
    spans, reach = rs[11], rs[12]
    for i in range(spans.shape[0]):
        t = spans[i]
        if reach[i] + 1 < seg <= inst_step[t]:
            skip[t] = 1
            step_of[t] = -1


@njit_internal(error_model="numpy")
def _forget(lo, hi, base_lo, base_hi, rs, l, v):
    """Variable ``v`` of level ``l`` back to its domain at a restart (see :func:`_restart`)."""
    if rs[2][v] == rs[2][v]:  # a pose variable (NaN: any other)
        a, b = rs[2][v], rs[3][v]
    else:
        a, b = rs[0][l, v], rs[1][l, v]
    lo[v], hi[v], base_lo[v], base_hi[v] = a, b, a, b


@njit_internal(error_model="numpy")
def _propagate(lo, hi, base_lo, base_hi, queue, inq, st, block_kind, block_start, block_arity, block_argbase, args,
               kernels, inc_ptr, inc_inst, rtol, passes, slow, active, step_of, first, k):
    """One level's queue contracted with the instances of steps ``first .. k`` awake (``active`` of
    them), at most ``passes`` passes over them. After ``slow[0]`` passes a step still running is
    converging slowly (bounds creeping by a few tenths of a percent a pass, round motion chains
    and pose loops); from there on a variable wakes its relations only once it moved by ``slow[1]``
    times the tolerance. Either is a way of stopping early, which keeps every solution."""
    budget = passes * max(active, 1)
    fine = min(budget, int(slow[0] * max(active, 1)))
    tol, left, status = rtol, fine, RUNNING
    for phase in range(2):  # one call site: _run_level's code (inlined) is compiled once here
        if phase == 1:
            if status != RUNNING or budget <= fine:
                break
            tol, left = slow[1] * rtol, budget - fine
        status = _run_level(lo, hi, base_lo, base_hi, queue, inq, st, block_kind, block_start, block_arity,
                            block_argbase, args, kernels, inc_ptr, inc_inst, tol, left, step_of, first, k)
    return status


@njit(cache=True, error_model="numpy", inline="always")
def _track_levels(levels, lo, hi, base_lo, base_hi, queue, inq, state, block_kind, block_start, block_arity,
                  block_argbase, args, kernels, inc_ptr, inc_inst, inst_step, step_ptr, step_inst, window, k0, k1, rtol,
                  passes, empty_at, empty, seg_start, restart, rs, slow):
    """Steps ``k0 .. k1 - 1`` of each of ``levels`` (without the GIL: threads run other levels).

    A step found empty is marked in ``empty``, and the variables its propagation touched are put
    back as they were before it (the boxes of the steps before keep the fixed point of the step
    before). Without ``restart`` the level stops there; with it, the level restarts at the next
    step (:func:`_restart`; ``seg_start``: the first step of each level's run)."""
    for idx in range(levels.shape[0]):
        l = levels[idx]
        skip = np.empty(queue.shape[1], np.uint8)  # the spans crossing the run's start, left out
        for t in range(skip.shape[0]):
            skip[t] = 0
        step_of = inst_step.copy() if rs[11].shape[0] else inst_step
        _leave_crossing_spans_out(skip, step_of, inst_step, rs, seg_start[l])
        for k in range(k0, k1):
            if empty_at[l] >= 0 and not restart:
                break
            st = state[l]
            first = max(k - window, seg_start[l]) if window >= 0 else seg_start[l]
            # the variables this step's propagation may narrow, as they are: a step found empty is undone
            vs = rs[8][rs[7][_queued_from(queue[l], st, inst_step, first)]:rs[7][k + 1]]
            snap = _snapshot(vs, lo[l], hi[l], base_lo[l], base_hi[l])
            _seed(queue[l], inq[l], st, step_inst[step_ptr[k]:step_ptr[k + 1]], skip)
            st[3] = RUNNING
            status = _propagate(lo[l], hi[l], base_lo[l], base_hi[l], queue[l], inq[l], st, block_kind, block_start,
                                block_arity, block_argbase, args, kernels, inc_ptr, inc_inst, rtol, passes, slow,
                                step_ptr[k + 1] - step_ptr[first], step_of, first, k)
            if status == EMPTY:
                empty[l, k] = 1
                empty_at[l] = k if empty_at[l] < 0 else empty_at[l]
                _drain(queue[l], inq[l], st)
                _restore(vs, snap, lo[l], hi[l], base_lo[l], base_hi[l])
                if not restart:
                    break
                _restart(lo[l], hi[l], base_lo[l], base_hi[l], rs, l, k + 1)
                seg_start[l] = k + 1
                _leave_crossing_spans_out(skip, step_of, inst_step, rs, k + 1)


@njit_internal(error_model="numpy")
def _next_subset(c, m):
    """The next ``len(c)``-subset of ``0 .. m-1`` after ``c`` in lexicographic order; False after the last."""
    q = c.shape[0]
    i = q - 1
    while i >= 0 and c[i] == m - q + i:
        i -= 1
    if i < 0:
        return False
    c[i] += 1
    for j in range(i + 1, q):
        c[j] = c[j - 1] + 1
    return True


@njit_internal(error_model="numpy")
def _seed(queue, inq, st, insts, skip):
    """Put ``insts`` (but those marked in ``skip``) in a level's queue."""
    head, count = st[0], st[1]
    for w in insts:
        if inq[w] == 0 and skip[w] == 0:
            inq[w] = 1
            count = enqueue(queue, head, count, w)
    st[1] = count


@njit_internal(error_model="numpy")
def _window_variables(insts, block_start, block_arity, block_argbase, args, mark):
    """The variables the instances ``insts`` hold, each once (``mark`` is left all zero)."""
    out = np.empty(insts.shape[0] * 9, np.int64)
    count = 0
    for t in insts:
        b = 0
        while t >= block_start[b + 1]:
            b += 1
        base = block_argbase[b] + (t - block_start[b]) * block_arity[b]
        for r in range(block_arity[b]):
            v = args[base + r]
            if v >= 0 and mark[v] == 0:
                mark[v] = 1
                if count == out.shape[0]:  # twice as long
                    grown = np.empty(2 * out.shape[0], np.int64)
                    for i in range(count):
                        grown[i] = out[i]
                    out = grown
                out[count] = v
                count += 1
    out = out[:count]
    for v in out:
        mark[v] = 0
    return out


@njit_internal(error_model="numpy")
def _drain(queue, inq, st):
    """Empty a level's queue (an unfinished propagation stopped by its budget)."""
    N = queue.shape[0]
    head, count = st[0], st[1]
    while count > 0:
        inq[queue[head]] = 0
        head = head + 1 if head + 1 < N else 0
        count -= 1
    st[0], st[1] = head, 0


@njit_internal(error_model="numpy")
def _stable_order(g):
    """The stable ascending order of ``g``, as ``np.argsort(g, kind="mergesort")`` (a bottom-up merge
    sort: numba's own compiles its typed sort machinery for seconds, docs/engine.md, Compile cost)."""
    n = g.shape[0]
    a, b = np.empty(n, np.int64), np.empty(n, np.int64)
    for i in range(n):
        a[i] = i
    width = 1
    while width < n:
        for start in range(0, n, 2 * width):
            mid, end = min(start + width, n), min(start + 2 * width, n)
            i, j = start, mid
            for k in range(start, end):
                if i < mid and (j >= end or g[a[i]] <= g[a[j]]):
                    b[k] = a[i]
                    i += 1
                else:
                    b[k] = a[j]
                    j += 1
        a, b = b, a
        width *= 2
    return a


@njit_internal(error_model="numpy")
def _units(meas, group):
    """The window's measurement instances ``meas`` by unit: ``(order, ptr)``, unit ``u`` being
    ``meas[order[ptr[u]:ptr[u + 1]]]`` (the instances of one ``group`` id: one measurement, or one
    episode of a pair's measurements)."""
    g = group[meas]
    order = _stable_order(g)
    ptr = np.empty(meas.shape[0] + 1, np.int64)
    u = 0
    for i in range(meas.shape[0]):
        if i == 0 or g[order[i]] != g[order[i - 1]]:
            ptr[u] = i
            u += 1
    ptr[u] = meas.shape[0]
    return order, ptr[:u + 1]


# inlined (numba compiles a function once per literal argument: True and False were two dispatchers)
@njit(cache=True, error_model="numpy", inline="always")
def _leave_out(skip, step_of, inst_step, meas, order, ptr, c, companion, out):
    """Leave the units ``c`` out (each instance and its companion moved out of every window), or
    put them back (``out`` False)."""
    for u in c:
        for i in range(ptr[u], ptr[u + 1]):
            w = meas[order[i]]
            for t in (w, companion[w]):
                if t >= 0:
                    skip[t] = 1 if out else 0
                    step_of[t] = -1 if out else inst_step[t]


@njit(cache=True, error_model="numpy", inline="always")
def _hull_of_variants(lo, hi, base_lo, base_hi, queue, inq, st, block_kind, block_start, block_arity, block_argbase,
                      args, kernels, inc_ptr, inc_inst, inst_step, insts, meas, group, companion, wv, skip, step_of, first, k,
                      rtol, passes, q, slow):
    """One level's window ``insts`` contracted once per way of leaving ``q`` of its units out, each
    from the saved bounds of its variables ``wv``: ``(any_ok, save_lo, save_hi, acc_lo, acc_hi)``,
    the saved bounds and the hull of the variants not found empty."""
    order, ptr = _units(meas, group)
    m = ptr.shape[0] - 1
    qq = min(q, m)
    save_lo, save_hi = lo[wv], hi[wv]
    acc_lo, acc_hi = np.empty(wv.shape[0]), np.empty(wv.shape[0])
    for i in range(wv.shape[0]):
        acc_lo[i], acc_hi[i] = np.inf, -np.inf
    c = np.empty(qq, np.int64)
    for i in range(qq):
        c[i] = i
    more, any_ok = True, False
    while more:
        _leave_out(skip, step_of, inst_step, meas, order, ptr, c, companion, True)
        for i in range(wv.shape[0]):
            v = wv[i]
            lo[v], hi[v], base_lo[v], base_hi[v] = save_lo[i], save_hi[i], save_lo[i], save_hi[i]
        st[3] = RUNNING
        _seed(queue, inq, st, insts, skip)
        status = _propagate(lo, hi, base_lo, base_hi, queue, inq, st, block_kind, block_start, block_arity,
                            block_argbase, args, kernels, inc_ptr, inc_inst, rtol, passes, slow, insts.shape[0], step_of,
                            first,
                            k)
        _drain(queue, inq, st)
        if status != EMPTY:
            any_ok = True
            for i in range(wv.shape[0]):
                acc_lo[i] = min(acc_lo[i], lo[wv[i]])
                acc_hi[i] = max(acc_hi[i], hi[wv[i]])
        _leave_out(skip, step_of, inst_step, meas, order, ptr, c, companion, False)
        more = qq > 0 and _next_subset(c, m)
    return any_ok, save_lo, save_hi, acc_lo, acc_hi


@njit_entry(nogil=True, error_model="numpy")
def _relaxed_levels(levels, lo, hi, base_lo, base_hi, queue, inq, state, block_kind, block_start, block_arity,
                    block_argbase, args, kernels, inc_ptr, inc_inst, inst_step, step_ptr, step_inst, group, companion,
                    window, k0, k1, rtol, passes, q, empty_at, empty, seg_start, restart, rs, slow):
    """Steps ``k0 .. k1 - 1`` with at most ``q`` wrong units per window (a unit: the measurement
    instances of one ``group`` id, ``-1`` for no measurement): at each step, the hull over every
    way of leaving ``q`` of the window's units out of the window's fixed point (one of them leaves
    out every wrong one, and keeps the truth). A measurement left out takes its ``companion``
    instance (the SHAVE instance holding it, if any) with it. Only the window's variables are
    saved, restored and joined: the window's instances hold no other. A step whose every variant
    is empty is marked in ``empty`` and its window's variables are put back; with ``restart`` the
    level restarts at the next step, as in :func:`_track_levels`.

    With ``q = 0``, :func:`_track_levels`. This is the one compiled entry of tracking, with
    :func:`_track_levels` and :func:`_hull_of_variants` inlined, so one warm-up compiles both ways.
    The kernels are called at their addresses ``kernels`` (``kernel_calls``), not compiled in here."""
    if q <= 0:
        _track_levels(levels, lo, hi, base_lo, base_hi, queue, inq, state, block_kind, block_start, block_arity,
                      block_argbase, args, kernels, inc_ptr, inc_inst, inst_step, step_ptr, step_inst, window, k0, k1,
                      rtol, passes, empty_at, empty, seg_start, restart, rs, slow)
        return
    for idx in range(levels.shape[0]):
        l = levels[idx]
        skip, mark = np.empty(queue.shape[1], np.uint8), np.empty(lo.shape[1], np.uint8)
        for t in range(skip.shape[0]):
            skip[t] = 0
        for v in range(mark.shape[0]):
            mark[v] = 0
        step_of = inst_step.copy()  # instances left out are moved out of every window
        _leave_crossing_spans_out(skip, step_of, inst_step, rs, seg_start[l])
        for k in range(k0, k1):
            if empty_at[l] >= 0 and not restart:
                break
            first = max(k - window, seg_start[l]) if window >= 0 else seg_start[l]
            insts = step_inst[step_ptr[first]:step_ptr[k + 1]]
            meas = insts[group[insts] >= 0]
            wv = _window_variables(insts, block_start, block_arity, block_argbase, args, mark)
            any_ok, save_lo, save_hi, acc_lo, acc_hi = _hull_of_variants(
                lo[l], hi[l], base_lo[l], base_hi[l], queue[l], inq[l], state[l], block_kind, block_start, block_arity,
                block_argbase, args, kernels, inc_ptr, inc_inst, inst_step, insts, meas, group, companion, wv, skip,
                step_of, first, k, rtol, passes, q, slow)
            if not any_ok:  # every variant empty: more than q wrong units in the window; undone
                empty[l, k] = 1
                empty_at[l] = k if empty_at[l] < 0 else empty_at[l]
                acc_lo, acc_hi = save_lo, save_hi
            for i in range(wv.shape[0]):
                v = wv[i]
                lo[l, v], hi[l, v] = acc_lo[i], acc_hi[i]
                base_lo[l, v], base_hi[l, v] = acc_lo[i], acc_hi[i]
            if not any_ok and restart:
                _restart(lo[l], hi[l], base_lo[l], base_hi[l], rs, l, k + 1)
                seg_start[l] = k + 1
                _leave_crossing_spans_out(skip, step_of, inst_step, rs, k + 1)


@njit_entry(error_model="numpy")
def _step_tables(inc_ptr, inc_inst, inst_step, steps, held_last):
    """From the incidence (variable -> instances): the first and last step holding each variable
    (``int64`` max and -1 for none), an instance ``t`` counting at its own step for the first and
    at ``held_last[t]`` for the last (its own step, or for a span the step after its start
    node's: see :func:`_restart_tables`), and the CSR ``step -> variables its instances hold``,
    each once, in increasing order (a counting sort by step: one pass to count, one to fill)."""
    V = inc_ptr.shape[0] - 1
    first, last = np.empty(V, np.int64), np.empty(V, np.int64)
    for v in range(V):
        first[v], last[v] = _NEVER, -1
    seen, ptr = np.empty(steps, np.int64), np.empty(steps + 1, np.int64)  # seen: the last variable counted at each step
    for k in range(steps):
        seen[k], ptr[k + 1] = -1, 0
    ptr[0] = 0
    for v in range(V):
        for p in range(inc_ptr[v], inc_ptr[v + 1]):
            k = np.int64(inst_step[inc_inst[p]])  # min and max of int64 and int32 would compile two more
            first[v], last[v] = min(first[v], k), max(last[v], np.int64(held_last[inc_inst[p]]))
            if seen[k] != v:
                seen[k] = v
                ptr[k + 1] += 1
    for k in range(steps):
        ptr[k + 1] += ptr[k]
    fill = ptr[:-1].copy()
    out = np.empty(ptr[steps], np.int64)
    seen[:] = -1
    for v in range(V):
        for p in range(inc_ptr[v], inc_ptr[v + 1]):
            k = inst_step[inc_inst[p]]
            if seen[k] != v:
                seen[k] = v
                out[fill[k]] = v
                fill[k] += 1
    return first, last, ptr, out


#: a variable held by the instances of more steps than this (a landmark) is tested at every restart;
#: one held over fewer is listed at each boundary it crosses (at most this many entries each)
_LONG_LIVED = 8


def _restart_tables(problem: Problem, inst_step, lo, hi, free, steps, spans):
    """The arrays :func:`_restart` and the snapshots read: initial bounds, the free pose domains
    ``free = (free_lo, free_hi)`` (``(V,)``, NaN where not a pose variable), the long-lived
    variables held by instances of more than one step, the first and last step holding each
    variable, the CSR ``step -> variables its instances hold`` (``sv_ptr``, ``sv``), the CSR
    ``boundary r -> the other variables held before r and from r on`` (``cross_ptr``, ``cross``),
    and the spans (their instances and their start nodes' steps, ``spans``). A span is left out
    of a run that starts after the step following its start node's
    (:func:`_leave_crossing_spans_out`), so its start node is shared only across that one
    boundary: a span counts at its own step for a variable's first step (its end node's, its
    inputs'), and at the step after its start node's (its own, if sooner) for the last (its start
    node's). ``free = None``: empty tables of the same types (no restart; one compiled version)."""
    inst_step = np.asarray(inst_step, np.int32)
    if free is None:  # no restart: only the step -> variables CSR, for undoing a step found empty
        z, zi = np.zeros(0), np.zeros(0, np.int64)
        none = np.zeros((lo.shape[0], 0))
        _, _, sv_ptr, sv = _step_tables(problem.inc_ptr, problem.inc_inst, inst_step, steps, inst_step)
        return (none, none, z, z, zi, zi, zi, sv_ptr, sv, np.zeros(steps + 2, np.int64), zi, zi, zi)
    span_inst, reach = (np.asarray(a, np.int64) for a in spans)
    held_last = inst_step.copy()
    held_last[span_inst] = np.minimum(reach + 1, inst_step[span_inst])
    first, last, sv_ptr, sv = _step_tables(problem.inc_ptr, problem.inc_inst, inst_step, steps, held_last)
    free_lo, free_hi = (np.asarray(f, float) for f in free)
    held = np.flatnonzero(first < last).astype(np.int64)
    long_lived = last[held] - first[held] > _LONG_LIVED
    cross_ptr, cross = _crossings(held[~long_lived], first, last, steps)
    return (lo.copy(), hi.copy(), free_lo, free_hi, held[long_lived], first, last, sv_ptr, sv, cross_ptr, cross,
            span_inst, reach)


def _crossings(vs, first, last, steps):
    """The CSR ``r -> the variables of vs held before r and from r on`` (``first < r <= last``)
    over ``r = 0 .. steps``: ``(ptr (steps + 2,), variables)``."""
    n = last[vs] - first[vs]
    var = np.repeat(vs, n)
    start = np.cumsum(n) - n
    r = first[var] + 1 + (np.arange(len(var)) - np.repeat(start, n))
    order = np.argsort(r, kind="stable")
    return np.searchsorted(r[order], np.arange(steps + 2)).astype(np.int64), var[order]


class TrackPropagation:
    """The step-by-step propagation of a tracking problem over the levels of its bounds.

    Parameters
    ----------
    problem : Problem
    lo, hi : ndarray (L, V)
        Flat bounds, contracted in place.
    inst_step : int32 array (instances,)
        The time step of each instance (steps ``0 .. S - 1``).
    window : int
        Steps before the current one whose instances may still wake (``< 0``: all of them).
    rtol : float
        The wake-up tolerance (as :class:`~fuzzloc.engine.propagate.Propagation`).
    passes : int
        Contractions per step at most, in passes over the window's instances.
    outliers, is_measurement
        At most ``outliers`` wrong measurements per window (the instances marked in
        ``is_measurement``): each step is then the hull of the variants leaving ``outliers`` out.
    companion : int32 array (instances,), optional
        For a measurement instance, another instance that relies on it and is left out with it
        (-1: none): the SHAVE instance holding its row.
    group : int array (instances,), optional
        The unit of each measurement instance for ``outliers`` (default: each its own): the
        instances of one id are left out together, and count as one wrong measurement.
    restart : tuple of two (V,) arrays, optional
        The domains of the pose variables at a restart (x, y unbounded, headings a turn), NaN
        for any other variable: a level found empty at a step restarts at the next one
        (:func:`_restart`). ``None``: it stays empty from there on.
    slow : (float, float), optional
        ``(passes, factor)``: after that many passes over a step's window, only moves of ``factor``
        times ``rtol`` wake (:func:`_propagate`). ``None``: ``rtol`` throughout.
    spans : (int array, int array), optional
        The instances linking a node to a later one over many steps (odometry spans) and the
        steps of their start nodes: one crossing a restart is left out of the new run.
    """

    def __init__(self, problem: Problem, lo, hi, inst_step, window: int, rtol: float, passes: int = 50,
                 threads: int | None = None, outliers: int = 0, is_measurement=None, companion=None, group=None,
                 restart=None, slow=None, spans=None):
        self.problem, self.lo, self.hi = problem, lo, hi
        self.window, self.rtol, self.passes = int(window), float(rtol), int(passes)
        self.threads = max(1, threads or os.cpu_count() or 1)
        L, N = lo.shape[0], problem.instances
        self.inst_step = np.asarray(inst_step, dtype=np.int32)
        self.steps = int(self.inst_step.max(initial=-1)) + 1
        order = np.argsort(self.inst_step, kind="stable").astype(np.int32)
        self.step_inst = order
        self.step_ptr = np.searchsorted(self.inst_step[order], np.arange(self.steps + 1)).astype(np.int64)
        self.base_lo, self.base_hi = lo.copy(), hi.copy()
        self.queue = np.zeros((L, max(N, 1)), dtype=np.int32)
        self.inq = np.zeros((L, max(N, 1)), dtype=np.uint8)
        self.state = np.zeros((L, 4), dtype=np.int64)
        self.state[:, 3] = DONE
        self.empty_at = np.full(L, -1, dtype=np.int64)
        self.empty = np.zeros((L, max(self.steps, 1)), dtype=np.uint8)
        self.seg_start = np.zeros(L, dtype=np.int64)
        self.restart = restart is not None
        no_spans = (np.zeros(0, np.int64), np.zeros(0, np.int64))
        self.rs = _restart_tables(problem, self.inst_step, lo, hi, restart, self.steps, no_spans if spans is None else spans)
        self.outliers = int(outliers)
        is_meas = np.zeros(N, bool) if is_measurement is None else np.asarray(is_measurement, bool)
        self.group = np.where(is_meas, np.arange(N), -1) if group is None else np.where(is_meas, group, -1)
        self.group = self.group.astype(np.int64)
        self.companion = np.full(N, -1, np.int32) if companion is None else np.asarray(companion, np.int32)
        self.done_steps = 0
        self.seconds = 0.0
        self.slow = (float(passes), 1.0) if slow is None else (float(slow[0]), float(slow[1]))
        self.level_seconds = np.zeros(L)  # each level's tracking seconds so far (on whichever thread)

    @property
    def contractions(self) -> np.ndarray:
        return self.state[:, 2]

    def run(self, steps: int) -> None:
        """The next ``steps`` time steps, every level (the levels dealt to the threads a chunk of
        steps at a time, :func:`~fuzzloc.engine.chains.run_chains`)."""
        p = self.problem
        k0, k1 = self.done_steps, min(self.done_steps + int(steps), self.steps)
        t0 = time.perf_counter()
        L = self.lo.shape[0]
        threads = min(self.threads, L) if p.instances >= PARALLEL_INSTANCES else 1
        kernels = addresses(moving=True)

        def run(l, a, b):
            _relaxed_levels(np.array([l], np.int64), self.lo, self.hi, self.base_lo, self.base_hi, self.queue,
                            self.inq, self.state, p.block_kind, p.block_start, p.block_arity, p.block_argbase, p.args,
                            kernels, p.inc_ptr, p.inc_inst, self.inst_step, self.step_ptr, self.step_inst, self.group,
                            self.companion, self.window, a, b, self.rtol, self.passes, self.outliers, self.empty_at,
                            self.empty, self.seg_start, self.restart, self.rs, self.slow)

        run_chains(run, L, k0, k1, threads, CHUNK_STEPS, _pool(threads) if threads > 1 else None, self.level_seconds)
        self.done_steps = k1
        self.seconds += time.perf_counter() - t0

    @property
    def finished(self) -> bool:
        return self.done_steps >= self.steps

    @property
    def restarts(self) -> list:
        """Per level, the steps it restarted at (each after a step found empty), up to the last step."""
        return [[int(k) + 1 for k in np.flatnonzero(e[:self.steps - 1])] if self.restart else [] for e in self.empty]


