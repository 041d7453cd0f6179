"""Propagation: contract in place, with a queue of the instances whose entries changed.

Every level is an independent problem; the levels are shared among the cores (compiled
code without the GIL, one thread per core). In
a level, instances are taken from a FIFO queue (AC-3 / HC4 propagation): each is contracted
in place, so the next one reads the bounds it narrowed, and when a variable has moved by
more than ``rtol`` of its width (plus a few ulps of its magnitude) since the last time it
woke its instances, every instance holding it goes back in the queue (the one just
contracted too: a forward-backward pass is not idempotent). The level is at its fixed
point (within the tolerance) when the queue is empty, and has no solution when an
instance finds an empty domain.

Where a variable is in hundreds of instances (dense groups of more than about 60 robots), a
level is first contracted by sweeps over its instances in order, each instance testing whether
a bound it reads has moved since its last contraction (stamps), so that the first passes, where
nearly every variable moves, pay no incidence scans; once a sweep contracts less than half of
the instances, those still to contract are queued and the queue goes on.

The queue state lives in arrays the caller keeps (:class:`Propagation`), so a run can be
cut into rounds of a bounded number of contractions, with progress reported between them.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ThreadPoolExecutor, wait

import numpy as np
from numba import njit

from ..jit_internal import njit_entry, njit_internal
from .borrow import borrowed
from .atomics import take_ticket
from .kernel_calls import addresses, call
from .kernels import MOTION, TRI, triangle_bounds
from .problem import Problem

__all__ = ["Propagation", "RUNNING", "DONE", "EMPTY"]

RUNNING, DONE, EMPTY = 0, 1, 2
#: instances x levels below which the levels are contracted in one thread
_PARALLEL_MIN_WORK = 20_000
#: instances per variable (mean) from which a level is contracted by sweeps before its queue
SWEEP_MIN_INCIDENCE = 128
#: contractions per level of a threaded run's first round, all levels in one call on the calling thread
_PROBE = 16
_POOL = None


def _pool(workers: int) -> ThreadPoolExecutor:
    """One pool of threads for the process (the compiled calls release the GIL)."""
    global _POOL
    if _POOL is None or _POOL._max_workers < workers:
        _POOL = ThreadPoolExecutor(max(workers, os.cpu_count() or 1), thread_name_prefix="fuzzloc-engine")
    return _POOL


@njit_internal(error_model="numpy")
def _moved(lo0, hi0, lo1, hi1, rtol):
    """Whether ``[lo0, hi0]`` shrank to ``[lo1, hi1]`` by more than the tolerance (as
    :func:`fuzzloc.contractors.bounds_moved`): it decides what to recompute, never what to keep."""
    w = hi0 - lo0
    mag = max(abs(lo0), abs(hi0))
    tol = rtol * (w if w < np.inf else 0.0) + 1e-15 * (mag if mag < np.inf else 0.0)
    return (lo1 - lo0) > tol or (hi0 - hi1) > tol or (lo1 != lo1 and lo0 == lo0)


# inlined into its callers' code by numba
@njit(cache=True, error_model="numpy", inline="always")
def _triangle_idle(lo, hi, args, c):
    """Whether ``kernels.triangle`` on the entries ``args[c:c + 3]`` would leave every bound as it is:
    its projections (``kernels.triangle_bounds``) computed, nothing written (a nan compares false:
    not idle)."""
    a0, a1, a2 = args[c], args[c + 1], args[c + 2]
    u, l1, l2 = triangle_bounds(lo, hi, a0, a1, a2)
    return u >= hi[a0] and l1 <= lo[a1] and l2 <= lo[a2]


# inlined into its callers' code by numba
@njit(cache=True, error_model="numpy", inline="always")
def _triangle_block(block_kind, block_start, block_arity, block_argbase):
    """``(first, end, argbase)`` of the block of triangle inequalities, ``(0, 0, 0)`` without one."""
    for b in range(block_kind.shape[0]):
        if block_kind[b] == TRI and block_arity[b] == 3:
            return block_start[b], block_start[b + 1], block_argbase[b]
    return 0, 0, 0


# inlined into its callers' code by numba
@njit(cache=True, error_model="numpy", inline="always")
def enqueue(queue, head, count, w):
    """Instance ``w`` at the tail of the ring ``queue`` (``count`` queued from ``head``); returns
    the new count (the ring's state in scalars, which a compiled loop keeps in registers)."""
    tail = head + count
    queue[tail - queue.shape[0] if tail >= queue.shape[0] else tail] = w
    return count + 1


# inlined into its callers' code by numba (no dispatcher of its own to compile and cache: docs/engine.md, Compile cost)
@njit(cache=True, error_model="numpy", inline="always")
def _run_level(lo, hi, base_lo, base_hi, queue, inq, state, block_kind, block_start, block_arity, block_argbase,
               args, kernels, inc_ptr, inc_inst, rtol, budget, inst_step, step_lo, step_hi, still=None, made=None,
               moved=None, sides=None):
    """Contract one level until its queue is empty, an instance is empty, or ``budget``
    contractions; ``state`` = [head, count, contractions, status]. A variable that moved wakes
    only the instances ``w`` with ``step_lo <= inst_step[w] <= step_hi`` (a window of time steps
    when tracking; every instance of a still group is at step 0). The kernels are called at their
    addresses ``kernels`` (:func:`~fuzzloc.engine.kernel_calls.addresses`: the still relations', then
    the moving ones'). Given ``still`` (any value), only the relations of a group standing still
    are dispatched, and the steps are not read: numba prunes the branch of an argument left
    ``None`` at compile time, so a still group needs the first address only. Given ``made`` and ``moved`` (arrays over
    the relation kinds), each contraction is counted in ``made`` and, when it moved a variable
    beyond the tolerance, in ``moved`` (a diagnostic: ``bench/wakeups.py``). Given ``sides``
    (``Problem.inc_sides``), a variable whose bound moved on one side only wakes the instances that
    a change of that side can narrow (the incidence grouped so by ``problem._incidence_by_side``)."""
    N = queue.shape[0]
    # The kernels get views without reference counts: no atomic counter per call (borrow.py).
    lo, hi, args = borrowed(lo), borrowed(hi), borrowed(args)
    # A still group's triangle is queued only if its contraction would narrow a bound (most do not).
    t0, t1, tbase = 0, 0, 0
    if still is not None:
        t0, t1, tbase = _triangle_block(block_kind, block_start, block_arity, block_argbase)
    head, count = state[0], state[1]
    done = 0
    status = RUNNING
    while count > 0 and done < budget:
        t = queue[head]
        head = head + 1 if head + 1 < N else 0
        count -= 1
        inq[t] = 0
        b = 0
        while t >= block_start[b + 1]:
            b += 1
        ar = block_arity[b]
        base = block_argbase[b] + (t - block_start[b]) * ar
        a = args[base:base + ar]
        done += 1
        k = block_kind[b]
        ok = call(kernels[1] if still is None and k >= MOTION else kernels[0], k, lo, hi, a)
        if made is not None:
            made[block_kind[b]] += 1
        if not ok:
            status = EMPTY
            break
        any_moved = False
        for r in range(ar):
            v = a[r]
            if v < 0 or not _moved(base_lo[v], base_hi[v], lo[v], hi[v], rtol):
                continue
            any_moved = True
            p0, p1 = inc_ptr[v], inc_ptr[v + 1]
            if sides is not None:
                if not hi[v] < base_hi[v]:  # only the lower bound rose
                    p1 = sides[v, 1]
                elif not lo[v] > base_lo[v]:  # only the upper bound fell
                    p0 = sides[v, 0]
            base_lo[v], base_hi[v] = lo[v], hi[v]
            for p in range(p0, p1):
                w = inc_inst[p]
                if inq[w] == 0 and (still is not None or step_lo <= inst_step[w] <= step_hi):
                    if t0 <= w < t1 and _triangle_idle(lo, hi, args, tbase + (w - t0) * 3):
                        continue
                    inq[w] = 1
                    count = enqueue(queue, head, count, w)
        if moved is not None:
            moved[block_kind[b]] += any_moved
    if status == RUNNING and count == 0:
        status = DONE
    state[0], state[1] = head, count
    state[2] += done
    state[3] = status
    return status


#: a sweep that contracts fewer than this share of the instances hands its level over to the queue
_SWEEP_TO_QUEUE = 0.5
#: the clock of a sweeping level stays below this (its stamps are int32)
_CLOCK_MAX = 2**31 - 2


# inlined into its callers' code by numba
@njit(cache=True, error_model="numpy", inline="always")
def _dirty(args, base, ar, tri, vstamp, s):
    """Whether a bound that the instance of entries ``args[base:base + ar]`` reads has moved at or
    after clock ``s`` (``tri``: a triangle, which reads ``lo`` of its first entry and ``hi`` of the others)."""
    for r in range(ar):
        v = args[base + r]
        if v >= 0:
            if tri:
                if vstamp[v, 0 if r == 0 else 1] >= s:
                    return True
            elif vstamp[v, 0] >= s or vstamp[v, 1] >= s:
                return True
    return False


# inlined into its caller's code by numba
@njit(cache=True, error_model="numpy", inline="always")
def _hand_over(queue, inq, vstamp, block_kind, block_start, block_arity, block_argbase, args):
    """The instances still to contract (their stamps in ``queue``) queued in order, in place: the
    count never passes ``t``, and stamp ``t`` is read before slot ``t`` is written. Returns the count."""
    count = 0
    b = 0
    for t in range(queue.shape[0]):
        while t >= block_start[b + 1]:
            b += 1
        ar = block_arity[b]
        base = block_argbase[b] + (t - block_start[b]) * ar
        dirty = _dirty(args, base, ar, block_kind[b] == TRI and ar == 3, vstamp, queue[t])
        inq[t] = dirty
        if dirty:
            queue[count] = t
            count += 1
    return count


# inlined into its caller's code by numba
@njit(cache=True, error_model="numpy", inline="always")
def _sweep_level(lo, hi, base_lo, base_hi, vstamp, sweep, state, queue, inq, block_kind, block_start, block_arity,
                 block_argbase, args, kernels, rtol, budget):
    """Contract one level by sweeps over its instances in order, until a sweep contracts fewer than
    ``_SWEEP_TO_QUEUE`` of them, a whole sweep none, an instance is empty, or ``budget``
    contractions; returns the contractions made. At the hand-over, the instances still to contract
    are queued in order and ``sweep[3]`` is set: :func:`_run_level` goes on from there.

    An instance is contracted when a bound it reads has moved beyond the tolerance since its last
    contraction began, the queue's wake-up test made by the instance instead of by scans of the
    variables' incidence: a move stamps the variable's side (``vstamp[v, 0]`` its lower bound,
    ``[v, 1]`` its upper) with the clock (the level's contraction count), and until the hand-over
    ``queue[t]`` holds the clock at instance ``t``'s last contraction (-1: never). ``sweep`` =
    [position, instances found clean in a row, contractions of this sweep, hand-over done]."""
    T = queue.shape[0]
    lo, hi, args = borrowed(lo), borrowed(hi), borrowed(args)
    pos, quiet, swept = sweep[0], sweep[1], sweep[2]
    clock = state[2]
    done = 0
    status = RUNNING
    handover = False
    b = 0
    while done < budget:
        if quiet >= T:  # every instance found clean since the last contraction
            status = DONE
            break
        if pos == 0:
            if 0 < swept < _SWEEP_TO_QUEUE * T or clock + T > _CLOCK_MAX:
                handover = True
                break
            swept = 0
            b = 0
        t = pos
        pos = pos + 1 if pos + 1 < T else 0
        while t >= block_start[b + 1]:
            b += 1
        ar = block_arity[b]
        base = block_argbase[b] + (t - block_start[b]) * ar
        if not _dirty(args, base, ar, block_kind[b] == TRI and ar == 3, vstamp, queue[t]):
            quiet += 1
            continue
        quiet = 0
        clock += 1
        done += 1
        swept += 1
        queue[t] = clock
        a = args[base:base + ar]
        if not call(kernels[0], block_kind[b], lo, hi, a):
            status = EMPTY
            break
        for r in range(ar):
            v = a[r]
            if v < 0 or not _moved(base_lo[v], base_hi[v], lo[v], hi[v], rtol):
                continue
            if not lo[v] <= base_lo[v]:  # (a nan too)
                vstamp[v, 0] = clock
            if not hi[v] >= base_hi[v]:
                vstamp[v, 1] = clock
            base_lo[v], base_hi[v] = lo[v], hi[v]
    if handover:
        count = _hand_over(queue, inq, vstamp, block_kind, block_start, block_arity, block_argbase, args)
        state[0], state[1] = 0, count
        sweep[3] = 1
        status = RUNNING if count > 0 else DONE
    sweep[0], sweep[1], sweep[2] = pos, quiet, swept
    state[2] = clock
    state[3] = status
    return done


@njit_entry(nogil=True, error_model="numpy")
def _run_levels(levels, lo, hi, base_lo, base_hi, queue, inq, state, block_kind, block_start, block_arity,
                block_argbase, args, kernels, inc_ptr, inc_inst, rtol, budget, inst_step, inc_sides, vstamp, sweep,
                ticket, worker, taken_by):
    """Contract ``levels[ticket[0]]``, then the next one, ..., each until its fixed point, an empty
    instance or ``budget`` more contractions: by sweeps (:func:`_sweep_level`) while
    ``sweep[l, 3] == 0``, then by its queue (:func:`_run_level`). Threads sharing ``ticket`` (without
    the GIL) take each level once (:func:`~fuzzloc.engine.atomics.take_ticket`); ``taken_by[l]``
    records the ``worker`` that took level ``l``. The kernels are called at their addresses
    ``kernels`` (``kernel_calls``): not compiled in here."""
    while True:
        idx = take_ticket(ticket)
        if idx >= levels.shape[0]:
            break
        l = levels[idx]
        taken_by[l] = worker
        left = budget
        if state[l, 3] == RUNNING and sweep[l, 3] == 0:
            left -= _sweep_level(lo[l], hi[l], base_lo[l], base_hi[l], vstamp[l], sweep[l], state[l], queue[l],
                                 inq[l], block_kind, block_start, block_arity, block_argbase, args, kernels, rtol, budget)
        if state[l, 3] == RUNNING and sweep[l, 3] == 1 and left > 0:
            _run_level(lo[l], hi[l], base_lo[l], base_hi[l], queue[l], inq[l], state[l], block_kind, block_start,
                       block_arity, block_argbase, args, kernels, inc_ptr, inc_inst, rtol, left, inst_step, 0, 0, True,
                       sides=inc_sides)


class Propagation:
    """The propagation of one :class:`~fuzzloc.engine.problem.Problem` over the levels of a box.

    Parameters
    ----------
    problem : Problem
    lo, hi : ndarray (L, V)
        Flat bounds (see :meth:`Problem.flatten`), contracted in place.
    rtol : float
        The wake-up tolerance: a variable whose bounds moved by more than ``rtol`` of its
        width since it last woke its instances wakes them again.
    threads : int, optional
        Levels contracted at once (default: the machine's cores).
    group : int
        If > 0, the leading axis is groups of ``group`` levels in ascending order (nested cuts):
        the threads take the highest levels of the groups first (see :meth:`run`).
    sweep_first : bool, optional
        Contract each level by sweeps over its instances before its queue takes over
        (:func:`_sweep_level`). Default: where a variable is in ``SWEEP_MIN_INCIDENCE`` instances or
        more on average, where the queue's wake-ups (scans of the variables' incidence) cost the
        most (``docs/engine.md``, "Sweeps first"). Either way the level ends at a fixed point
        within the tolerance.

    Attributes
    ----------
    thread_contractions : ndarray (threads,)
        Contractions made by each thread so far (the busiest one sets the wall time).
    """

    def __init__(self, problem: Problem, lo, hi, rtol: float, threads: int | None = None, group: int = 0,
                 sweep_first: bool | None = None):
        self.problem = problem
        self.group = int(group)
        self.threads = max(1, threads or os.cpu_count() or 1)
        self.lo, self.hi = lo, hi
        self.rtol = float(rtol)
        L, N = lo.shape[0], problem.instances
        self.base_lo, self.base_hi = lo.copy(), hi.copy()
        self.queue, self.inq, self.state = problem.start(L)  # every instance queued, in order
        if sweep_first is None:
            sweep_first = problem.inc_inst.shape[0] >= SWEEP_MIN_INCIDENCE * max(lo.shape[1], 1)
        self.sweep_first = bool(sweep_first)
        # [position, clean in a row, contractions of this sweep, handed over to the queue] (_sweep_level)
        self.sweep_state = np.zeros((L, 4), dtype=np.int64)
        if self.sweep_first:  # the queue holds each instance's stamp until the hand-over: none yet
            self.queue[...] = -1
            self.vstamp = np.zeros((L, lo.shape[1], 2), dtype=np.int32)
        else:
            self.sweep_state[:, 3] = 1
            self.vstamp = np.zeros((L, 0, 2), dtype=np.int32)
        self.inst_step, self.inc_sides = problem.still_tables()  # read only
        if N == 0:
            self.state[:, 3] = DONE
        self.seconds = 0.0
        self.thread_contractions = np.zeros(self.threads, dtype=np.int64)

    @property
    def status(self) -> np.ndarray:
        return self.state[:, 3]

    @property
    def finished(self) -> bool:
        return bool((self.status != RUNNING).all())

    @property
    def contractions(self) -> np.ndarray:
        """Instances contracted so far, per level."""
        return self.state[:, 2]

    @property
    def sweeps(self) -> int:
        """The contractions of the busiest level in whole passes over the instances."""
        N = max(self.problem.instances, 1)
        return int(-(-self.contractions.max(initial=0) // N))

    def run(self, budget: int) -> None:
        """At most ``budget`` more contractions per level.

        Levels are independent problems, each contracted from its own cuts (starting one from
        the fixed point of the level below saves no contractions: measured, ``docs/engine.md``),
        so the result does not depend on how they are shared. With several threads, the calling
        thread first gives every level a few contractions in one compiled call (``_PROBE``): the
        levels above the narrowest consistent one are found empty there, without a thread
        hand-off each. Then each thread takes the next level of a list, highest first: the
        narrowest consistent level costs the most (longest first balances the cores).
        """
        p = self.problem
        t0 = time.perf_counter()
        running = (self.status == RUNNING).nonzero()[0]
        # A small problem in one compiled call: starting threads would cost more than it saves.
        threads = min(self.threads, len(running)) if p.instances * len(running) >= _PARALLEL_MIN_WORK else 1
        start = self.state[:, 2].copy()
        kernels = addresses()

        taken_by = np.full(self.state.shape[0], -1, np.int64)  # the thread that took each level

        def run(levels, allowed, ticket=None, worker=0):
            ticket = np.zeros(1, np.int64) if ticket is None else ticket
            _run_levels(levels, self.lo, self.hi, self.base_lo, self.base_hi, self.queue, self.inq, self.state,
                        p.block_kind, p.block_start, p.block_arity, p.block_argbase, p.args, kernels, p.inc_ptr,
                        p.inc_inst, self.rtol, int(allowed), self.inst_step, self.inc_sides, self.vstamp, self.sweep_state,
                        ticket, worker, taken_by)

        rank = running % self.group if self.group > 0 else running
        order = running[np.argsort(-rank, kind="stable")]  # highest first
        if threads > 1 and budget > _PROBE:
            run(order, _PROBE)  # a level still running has made exactly _PROBE contractions
            budget -= _PROBE
            order = order[self.state[order, 3] == RUNNING]
            threads = min(threads, len(order))
        probed = self.state[:, 2].copy()
        self.thread_contractions[0] += int((probed - start).sum())
        if threads <= 1:
            if len(order):
                run(order, budget)
            self.thread_contractions[0] += int((self.state[:, 2] - probed).sum())
        else:
            ticket = np.zeros(1, np.int64)  # each compiled call takes its next level from it, atomically
            # the calling thread is one of the workers: one thread fewer to wake and wait for
            others = [_pool(threads - 1).submit(run, order, budget, ticket, k) for k in range(1, threads)]
            try:
                run(order, budget, ticket, 0)
            finally:
                wait(others)  # they contract rows of the same arrays: never return before them
            for f in others:
                f.result()
            np.add.at(self.thread_contractions, taken_by[order], self.state[order, 2] - probed[order])
        self.seconds += time.perf_counter() - t0
