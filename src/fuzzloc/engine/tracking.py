"""Propagation over time: the instances of each time step joined in turn, in a sliding window.

A tracking problem is one :class:`~fuzzloc.engine.problem.Problem` over the whole run (every
pose node, input and measurement), each instance tagged with the time step it belongs to.
Steps are taken in order: the instances of step ``k`` go into the queue, and the level is
propagated with only the instances of steps ``k - window .. k`` allowed to wake (a filter for
``window = 0``, a fixed-lag smoother otherwise, the whole run's smoother for ``window < 0``).
Older instances are left at the fixed point they reached: stopping a propagation early never
loses a solution, so every box stays an enclosure. Each level runs on its own, the levels
shared among the cores as for still groups.
"""

from __future__ import annotations

import os
import time

import numpy as np
from numba import njit

from .problem import Problem
from .propagate import DONE, EMPTY, RUNNING, _pool, _run_level
from .rounding import add_down, add_up

__all__ = ["TrackPropagation", "durations"]


@njit(cache=True, error_model="numpy")
def durations(ta, tb):
    """Bounds of the exact ``tb - ta`` for arrays of doubles (TwoSum, directed)."""
    lo = np.empty(ta.shape[0])
    hi = np.empty(ta.shape[0])
    for k in range(ta.shape[0]):
        lo[k] = add_down(tb[k], -ta[k])
        hi[k] = add_up(tb[k], -ta[k])
    return lo, hi


@njit(cache=True, nogil=True, error_model="numpy")
def _track_levels(levels, lo, hi, base_lo, base_hi, queue, inq, state, block_kind, block_start, block_arity,
                  block_argbase, args, inc_ptr, inc_inst, inst_step, step_ptr, step_inst, window, k0, k1, rtol,
                  passes, empty_at):
    """Steps ``k0 .. k1 - 1`` of each of ``levels`` (without the GIL: threads run other levels)."""
    N = queue.shape[1]
    for idx in range(levels.shape[0]):
        l = levels[idx]
        for k in range(k0, k1):
            if empty_at[l] >= 0:
                break
            st = state[l]
            head, count = st[0], st[1]
            for p in range(step_ptr[k], step_ptr[k + 1]):
                w = step_inst[p]
                if inq[l, w] == 0:
                    inq[l, w] = 1
                    tail = head + count
                    queue[l, tail - N if tail >= N else tail] = w
                    count += 1
            st[1] = count
            st[3] = RUNNING
            first = k - window if window >= 0 else 0
            active = step_ptr[k + 1] - step_ptr[max(first, 0)]
            status = _run_level(lo[l], hi[l], base_lo[l], base_hi[l], queue[l], inq[l], st, block_kind, block_start,
                                block_arity, block_argbase, args, inc_ptr, inc_inst, rtol, passes * max(active, 1),
                                inst_step, first, k)
            if status == EMPTY:
                empty_at[l] = k


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def _seed(queue, inq, st, insts, skip):
    """Put ``insts`` (but those marked in ``skip``) in a level's queue."""
    N = queue.shape[0]
    head, count = st[0], st[1]
    for w in insts:
        if inq[w] == 0 and skip[w] == 0:
            inq[w] = 1
            tail = head + count
            queue[tail - N if tail >= N else tail] = w
            count += 1
    st[1] = count


@njit(cache=True, error_model="numpy")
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
                if count == out.shape[0]:
                    out = np.concatenate((out, np.empty(out.shape[0], np.int64)))
                out[count] = v
                count += 1
    out = out[:count]
    for v in out:
        mark[v] = 0
    return out


@njit(cache=True, error_model="numpy")
def _drain(queue, inq, st):
    """Empty a level's queue (an unfinished propagation stopped by its budget)."""
    N = queue.shape[0]
    head, count = st[0], st[1]
    while count > 0:
        inq[queue[head]] = 0
        head = head + 1 if head + 1 < N else 0
        count -= 1
    st[0], st[1] = head, 0


@njit(cache=True, error_model="numpy")
def _leave_out(skip, step_of, inst_step, w, companion, out):
    """Leave measurement instance ``w`` and its companion out (moved out of every window), or put
    them back (``out`` False)."""
    for t in (w, companion[w]):
        if t >= 0:
            skip[t] = 1 if out else 0
            step_of[t] = -1 if out else inst_step[t]


@njit(cache=True, nogil=True, error_model="numpy")
def _relaxed_levels(levels, lo, hi, base_lo, base_hi, queue, inq, state, block_kind, block_start, block_arity,
                    block_argbase, args, inc_ptr, inc_inst, inst_step, step_ptr, step_inst, is_meas, companion,
                    window, k0, k1, rtol, passes, q, empty_at):
    """Steps ``k0 .. k1 - 1`` with at most ``q`` wrong measurements per window: at each step, the hull
    over every way of leaving out ``q`` of the window's measurements of the window's fixed point
    (one of them leaves out every wrong one, and keeps the truth). A measurement left out takes
    its ``companion`` instance (the SHAVE instance holding it, if any) with it. Only the window's
    variables are saved, restored and joined: the window's instances hold no other."""
    for idx in range(levels.shape[0]):
        l = levels[idx]
        skip = np.zeros(queue.shape[1], np.uint8)
        mark = np.zeros(lo.shape[1], np.uint8)
        step_of = inst_step.copy()  # instances left out are moved out of every window
        for k in range(k0, k1):
            if empty_at[l] >= 0:
                break
            first = max(k - window if window >= 0 else 0, 0)
            insts = step_inst[step_ptr[first]:step_ptr[k + 1]]
            meas = insts[is_meas[insts] == 1]
            m = meas.shape[0]
            qq = min(q, m)
            wv = _window_variables(insts, block_start, block_arity, block_argbase, args, mark)
            save_lo, save_hi = lo[l][wv], hi[l][wv]
            acc_lo = np.full(wv.shape[0], np.inf)
            acc_hi = np.full(wv.shape[0], -np.inf)
            c = np.arange(qq)
            more, any_ok = True, False
            st = state[l]
            while more:
                for j in range(qq):
                    _leave_out(skip, step_of, inst_step, meas[c[j]], companion, True)
                for i in range(wv.shape[0]):
                    v = wv[i]
                    lo[l, v], hi[l, v] = save_lo[i], save_hi[i]
                    base_lo[l, v], base_hi[l, v] = save_lo[i], save_hi[i]
                st[3] = RUNNING
                _seed(queue[l], inq[l], st, insts, skip)
                status = _run_level(lo[l], hi[l], base_lo[l], base_hi[l], queue[l], inq[l], st, block_kind,
                                    block_start, block_arity, block_argbase, args, inc_ptr, inc_inst, rtol,
                                    passes * max(insts.shape[0], 1), step_of, first, k)
                _drain(queue[l], inq[l], st)
                if status != EMPTY:
                    any_ok = True
                    for i in range(wv.shape[0]):
                        acc_lo[i] = min(acc_lo[i], lo[l, wv[i]])
                        acc_hi[i] = max(acc_hi[i], hi[l, wv[i]])
                for j in range(qq):
                    _leave_out(skip, step_of, inst_step, meas[c[j]], companion, False)
                more = qq > 0 and _next_subset(c, m)
            if not any_ok:
                empty_at[l] = k  # every variant empty: more than q wrong measurements in the window
                for i in range(wv.shape[0]):
                    lo[l, wv[i]], hi[l, wv[i]] = np.nan, np.nan
                continue
            for i in range(wv.shape[0]):
                v = wv[i]
                lo[l, v], hi[l, v] = acc_lo[i], acc_hi[i]
                base_lo[l, v], base_hi[l, v] = acc_lo[i], acc_hi[i]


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
    """

    def __init__(self, problem: Problem, lo, hi, inst_step, window: int, rtol: float, passes: int = 50,
                 threads: int | None = None, outliers: int = 0, is_measurement=None, companion=None):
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
        self.outliers = int(outliers)
        self.is_meas = np.zeros(N, np.uint8) if is_measurement is None else np.asarray(is_measurement, np.uint8)
        self.companion = np.full(N, -1, np.int32) if companion is None else np.asarray(companion, np.int32)
        self.done_steps = 0
        self.seconds = 0.0

    @property
    def contractions(self) -> np.ndarray:
        return self.state[:, 2]

    def run(self, steps: int) -> None:
        """The next ``steps`` time steps, every level."""
        p = self.problem
        k0, k1 = self.done_steps, min(self.done_steps + int(steps), self.steps)
        t0 = time.perf_counter()
        L = self.lo.shape[0]
        threads = min(self.threads, L) if p.instances >= 2000 else 1
        shares = [np.arange(k, L, threads) for k in range(threads)]

        def run(levels):
            if self.outliers:
                _relaxed_levels(levels, self.lo, self.hi, self.base_lo, self.base_hi, self.queue, self.inq, self.state,
                                p.block_kind, p.block_start, p.block_arity, p.block_argbase, p.args, p.inc_ptr,
                                p.inc_inst, self.inst_step, self.step_ptr, self.step_inst, self.is_meas, self.companion,
                                self.window, k0, k1, self.rtol, self.passes, self.outliers, self.empty_at)
                return
            _track_levels(levels, self.lo, self.hi, self.base_lo, self.base_hi, self.queue, self.inq, self.state,
                          p.block_kind, p.block_start, p.block_arity, p.block_argbase, p.args, p.inc_ptr, p.inc_inst,
                          self.inst_step, self.step_ptr, self.step_inst, self.window, k0, k1, self.rtol, self.passes,
                          self.empty_at)

        if len(shares) == 1:
            run(shares[0])
        else:
            list(_pool(len(shares)).map(run, shares))
        self.done_steps = k1
        self.seconds += time.perf_counter() - t0

    @property
    def finished(self) -> bool:
        return self.done_steps >= self.steps


