"""The levels of a tracking run dealt to threads a chunk of steps at a time
(``fuzzloc.engine.chains``): every step of every level once, in order, one thread per level at a
time, and the same boxes on any number of threads."""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from fuzzloc.engine import tracking
from fuzzloc.engine.chains import _next, run_chains
from fuzzloc.simulate_motion import simulate_motion
from fuzzloc.track import track


@pytest.mark.parametrize("threads, chunk, k0, k1", [(1, 4, 0, 30), (2, 1, 3, 17), (2, 5, 0, 31), (3, 100, 2, 40),
                                                    (4, 3, 0, 0)])
def test_every_step_once_in_order_one_thread_per_chain(threads, chunk, k0, k1):
    chains = 5
    done = [[] for _ in range(chains)]
    holders = np.zeros(chains, int)
    lock = threading.Lock()
    overlap = []

    def work(c, a, b):
        with lock:
            holders[c] += 1
            overlap.append(holders[c] > 1)
        time.sleep(0.0005 * (c + 1))  # uneven costs, the GIL released
        done[c].append((a, b))
        with lock:
            holders[c] -= 1

    with ThreadPoolExecutor(4) as pool:
        run_chains(work, chains, k0, k1, threads, chunk, pool)
    assert not any(overlap)
    for runs in done:
        steps = [k for a, b in runs for k in range(a, b)]
        assert steps == list(range(k0, k1))
        assert all(b - a <= chunk for a, b in runs) or threads == 1


def test_the_least_advanced_free_chain_first_then_the_costliest():
    pos = np.array([5, 3, 3, 3, 9])
    busy = np.array([False, True, False, False, False])
    cost = np.array([0.0, 9.0, 1.0, 2.0, 0.0])
    assert _next(pos, busy, cost, 9) == 3  # chain 1 is held; 2 and 3 tie on steps, 3 costs more
    busy[3] = True
    assert _next(pos, busy, cost, 9) == 2
    busy[2] = True
    assert _next(pos, busy, cost, 9) == 0  # chain 4 is done
    busy[0] = True
    assert _next(pos, busy, cost, 9) is None


def test_an_error_in_a_chunk_reaches_the_caller():
    def work(c, a, b):
        if c == 2 and a >= 4:
            raise RuntimeError("chunk failed")

    with ThreadPoolExecutor(2) as pool, pytest.raises(RuntimeError, match="chunk failed"):
        run_chains(work, 4, 0, 10, 2, 2, pool)


@pytest.mark.parametrize("outliers", [0, 1])
def test_the_same_boxes_on_one_thread_or_several(monkeypatch, outliers):
    """Levels are independent: dealt to threads a few steps at a time (restarts included), each
    level's boxes are those of one thread, bit for bit."""
    monkeypatch.setattr(tracking, "PARALLEL_INSTANCES", 0)
    monkeypatch.setattr(tracking, "CHUNK_STEPS", 3)
    motion = simulate_motion(3, 40, 0.5, seed=4, landmarks=3, rate=2.0, family="tfn", truth_level=0.4)
    levels = (0.0, 0.3, 0.6, 0.9)
    one, two = (track(motion, levels=levels, window=2, outliers=outliers, threads=t) for t in (1, 2))
    assert one.info["restarts"] == two.info["restarts"] and one.info["contractions"] == two.info["contractions"]
    assert any(one.info["restarts"])  # the levels above the truth level restart
    np.testing.assert_array_equal(one.status, two.status)
    for key in ("x", "y", "heading"):
        np.testing.assert_array_equal(one.poses[key].lo, two.poses[key].lo)
        np.testing.assert_array_equal(one.poses[key].hi, two.poses[key].hi)
