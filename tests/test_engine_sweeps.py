"""Sweeps first, then the queue (``propagate._sweep_level``): where the engine chooses it, and that
it ends as the queue does.

That it reaches the reference engine's fixed point and keeps the truth is tested with the other
way on the differential test's 216 random groups (``test_engine_differential.py``), and its
rounds and threads in ``test_engine_threads.py``.
"""

import numpy as np
import pytest

from fuzzloc.engine import propagate
from fuzzloc.intervals import IntervalArray
from fuzzloc.engine.problem import build_problem
from fuzzloc.simulate import simulate, truth_contained
from fuzzloc.solve import COMPILED_WAKE_RTOL, _prepare

LEVELS = np.array([0.1, 0.3, 0.5, 0.8, 1.0])  # the cuts hold the truth up to 0.5: the upper levels are empty


def _propagation(n, seed, sweep_first, poses=False, drop=0.0):
    sc = simulate(n, seed=seed, measure=["azimuth", "distance"], truth_level=0.5, drop=drop)
    plan = _prepare(sc, ("az", "dist", "azdist"), LEVELS, poses=poses)
    p = build_problem(plan.constraints, plan.pairs, plan.box, plan.pose_matrices)
    lo, hi = p.flatten(plan.box)
    run = propagate.Propagation(p, lo, hi, COMPILED_WAKE_RTOL, threads=1, sweep_first=sweep_first)
    run.sc, run.pairs = sc, plan.pairs
    return sc, p, run


def test_the_engine_sweeps_first_only_where_variables_are_in_many_instances():
    for n, expected in ((14, False), (40, False), (64, True)):
        _, p, run = _propagation(n, n, None)
        mean = p.inc_inst.shape[0] / run.lo.shape[1]
        assert run.sweep_first == expected, f"n = {n}: {mean:.0f} instances per variable"
        assert (mean >= propagate.SWEEP_MIN_INCIDENCE) == expected


@pytest.mark.parametrize("poses, drop", [(False, 0.0), (True, 0.2)])
def test_sweeps_then_the_queue_end_at_the_queues_fixed_point_and_keep_the_truth(poses, drop):
    ends = []
    for sweep_first in (False, True):
        sc, p, run = _propagation(12, 3, sweep_first, poses=poses, drop=drop)
        run.run(10**9)
        assert run.finished
        ends.append(run)
    queue, swept = ends
    assert np.array_equal(queue.status, swept.status)
    assert (swept.status == propagate.DONE).any() and (swept.status == propagate.EMPTY).any()
    assert swept.sweep_state[:, 3].any(), "no level was handed over to the queue"
    ok = queue.status == propagate.DONE
    w_queue = np.minimum(queue.hi - queue.lo, 1e6)[ok].sum()
    w_swept = np.minimum(swept.hi - swept.lo, 1e6)[ok].sum()
    assert abs(w_swept - w_queue) <= 1e-6 * w_queue, (w_swept, w_queue)
    box = p.unflatten(swept.lo[ok], swept.hi[ok])
    cuts = {k: IntervalArray.wrap(lo, hi, check=False) for k, (lo, hi) in box.items() if k in ("azimuth", "distance")}
    assert set(cuts) == {"azimuth", "distance"}
    for name, inside in truth_contained(sc.truth, cuts, by_name=True, pairs=swept.pairs).items():
        assert inside.all(), f"{name}: the truth lost at levels {LEVELS[ok][~inside]}"


def test_a_clock_near_its_limit_hands_the_level_to_the_queue_at_once():
    """The stamps are int32: a level whose clock would pass ``_CLOCK_MAX`` in its next sweep goes
    on by its queue, from every instance still to contract, and ends where the queue alone ends."""
    _, _, queue = _propagation(10, 5, False)
    _, _, late = _propagation(10, 5, True)
    late.state[:, 2] = propagate._CLOCK_MAX - late.problem.instances + 1
    late.run(10**9)
    queue.run(10**9)
    assert late.sweep_state[:, 3].all() and not late.sweep_state[:, 2].any(), "not handed over before a sweep"
    assert np.array_equal(late.lo, queue.lo, equal_nan=True) and np.array_equal(late.hi, queue.hi, equal_nan=True)
    assert np.array_equal(late.contractions - (propagate._CLOCK_MAX - late.problem.instances + 1), queue.contractions)
