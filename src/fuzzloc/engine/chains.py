"""Independent chains of work (the levels of a tracking run) dealt to threads a chunk at a time.

Each chain is a run of steps ``k0 .. k1 - 1`` that must be taken in order (a level's steps); the
chains are independent of each other. The cost per step differs much between chains (on MRCLAM
Dataset 7 a level whose cuts miss the truth costs 2-5x the others), so dealing whole chains to
threads in turn leaves one thread idle while the other finishes. Here a free thread takes the
next chunk of the least advanced chain that no thread holds (ties: the costliest so far): the
threads finish within about one chunk of each other, as long as no chain alone costs more than
the others together.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import wait

import numpy as np

__all__ = ["run_chains"]


def run_chains(work, chains: int, k0: int, k1: int, threads: int, chunk: int, pool, cost=None) -> None:
    """``work(chain, a, b)`` for every chain over steps ``k0 .. k1 - 1``, in chunks of ``chunk``
    steps taken in order within each chain, on ``threads`` threads of ``pool`` (an executor).

    ``cost`` (float array (chains,), optional) is added each chunk's seconds, and breaks ties
    (costliest first). ``work`` must release the GIL to run in parallel (compiled ``nogil``)."""
    pos = np.full(chains, k0, np.int64)
    busy = np.zeros(chains, bool)
    cost = np.zeros(chains) if cost is None else cost
    lock = threading.Lock()
    failed = []  # chains whose chunk raised: the threads take no more

    def take():
        with lock:
            c = None if failed else _next(pos, busy, cost, k1)
            if c is None:  # every chain left is held by another thread, which goes on with it
                return None
            busy[c] = True
            return c, int(pos[c]), int(min(pos[c] + chunk, k1))

    def worker():
        while (job := take()) is not None:
            c, a, b = job
            t0 = time.perf_counter()
            try:
                work(c, a, b)
            except BaseException:
                failed.append(c)  # the other threads stop after their chunk
                raise
            finally:
                with lock:
                    cost[c] += time.perf_counter() - t0
                    pos[c], busy[c] = b, False

    if threads <= 1 or chains <= 1:
        for c in range(chains):
            t0 = time.perf_counter()
            work(c, k0, k1)
            cost[c] += time.perf_counter() - t0
        return
    futures = [pool.submit(worker) for _ in range(min(threads, chains))]
    wait(futures)
    for f in futures:
        f.result()  # the first error, once every thread is back


def _next(pos, busy, cost, k1):
    """The least advanced chain not held and not done (ties: the costliest), or ``None``."""
    free = np.flatnonzero(~busy & (pos < k1))
    return int(free[np.lexsort((-cost[free], pos[free]))[0]]) if len(free) else None
