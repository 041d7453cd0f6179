"""The levels shared among threads: the same bounds and work as one thread, each contraction counted once."""

import numpy as np
import pytest

import fuzzloc
from fuzzloc.engine import propagate
from fuzzloc.engine.problem import build_problem
from fuzzloc.simulate import simulate
from fuzzloc.solve import COMPILED_WAKE_RTOL, _prepare


def _run(sc, levels, threads, budget, poses=False, sweep_first=False):
    plan = _prepare(sc, ("az", "dist", "azdist"), np.asarray(levels, dtype=float), poses=poses)
    p = build_problem(plan.constraints, plan.pairs, plan.box, plan.pose_matrices)
    lo, hi = p.flatten(plan.box)
    run = propagate.Propagation(p, lo, hi, COMPILED_WAKE_RTOL, threads=threads, sweep_first=sweep_first)
    while not run.finished and run.contractions.max() < 400 * p.instances:
        run.run(budget)
    return run, p


@pytest.mark.parametrize("sweep_first", [False, True])
@pytest.mark.parametrize("budget", [10**9, 5, propagate._PROBE + 1, 1500])
def test_two_threads_reach_the_bounds_of_one_with_the_same_contractions(budget, sweep_first):
    # levels up to 1: the cuts hold the truth up to 0.5, so the upper levels are empty (found by the first round)
    sc = simulate(14, seed=14, measure=["azimuth", "distance"], truth_level=0.5)
    levels = np.linspace(0.1, 1.0, 10)
    one, p = _run(sc, levels, 1, budget, sweep_first=sweep_first)
    two, _ = _run(sc, levels, 2, budget, sweep_first=sweep_first)
    assert p.instances * len(levels) >= propagate._PARALLEL_MIN_WORK, "too small to be threaded"
    assert (one.status == propagate.EMPTY).any() and (one.status == propagate.DONE).any()
    assert np.array_equal(one.status, two.status)
    assert np.array_equal(one.contractions, two.contractions)
    assert np.array_equal(one.lo, two.lo, equal_nan=True) and np.array_equal(one.hi, two.hi, equal_nan=True)
    for run in (one, two):  # every contraction counted on exactly one thread
        assert run.thread_contractions.sum() == run.contractions.sum()
    # (how the levels are shared depends on when the other thread wakes: measured in bench small, not here)


def test_contract_on_two_threads_gives_the_doubles_of_one():
    sc = simulate(12, seed=4, measure=["azimuth", "distance"], truth_level=0.4, drop=0.1)
    kw = dict(constraints=("az", "dist", "azdist"), levels=np.linspace(0.05, 1.0, 12))
    a, b = (fuzzloc.localize(sc, threads=t, **kw) for t in (1, 2))
    assert a.status == b.status and "empty" in a.status
    for k in a.matrices:
        assert np.array_equal(a.matrices[k].cuts.lo, b.matrices[k].cuts.lo, equal_nan=True)
        assert np.array_equal(a.matrices[k].cuts.hi, b.matrices[k].cuts.hi, equal_nan=True)
    for k in a.poses:
        assert np.array_equal(a.poses[k].cuts.lo, b.poses[k].cuts.lo, equal_nan=True)
        assert np.array_equal(a.poses[k].cuts.hi, b.poses[k].cuts.hi, equal_nan=True)


def test_tickets_are_taken_once_each_by_threads_at_once():
    """The atomic ticket the threads take their levels from: 4 threads drawing 200 000 tickets
    each from one counter (compiled, without the GIL) get every value exactly once (a plain load
    and store loses increments under contention)."""
    from concurrent.futures import ThreadPoolExecutor

    from numba import njit

    from fuzzloc.engine.atomics import take_ticket

    @njit(nogil=True)
    def draw(counter, out):
        for k in range(out.shape[0]):
            out[k] = take_ticket(counter)

    counter, outs = np.zeros(1, np.int64), [np.empty(200_000, np.int64) for _ in range(4)]
    draw(counter, np.empty(1, np.int64))  # compiled before the threads start
    counter[0] = 0
    with ThreadPoolExecutor(4) as pool:
        list(pool.map(lambda out: draw(counter, out), outs))
    got = np.sort(np.concatenate(outs))
    assert counter[0] == got.size and np.array_equal(got, np.arange(got.size))
