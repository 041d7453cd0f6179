"""How many groups a worker process computes at once, on threads of fuzzloc's own that run them back to back.

A Dask worker hands its thread the next task only after its event loop has handled the task
before (the result stored, the scheduler told, the next task started in the thread pool): about
2 ms here, during which the core of a single-threaded worker idles. A worker with one thread
more than :data:`ENVIRON` says (the campaign's local cluster: 2 threads, ``FUZZLOC_CAMPAIGN_SLOTS=1``)
holds the next group ready in that thread. The groups themselves are computed by
:data:`ENVIRON` threads of this module (:func:`pool`), started once per process: a Dask thread
hands its group over and waits for the rows. So one thread computes every group of a worker,
one after the other the moment the one before ends, and Dask's own work around a task (its
wrapper in the task's thread, ``set_result``, the thread pool's hand-offs) runs in the Dask
threads while the next group computes, instead of between two groups on the computing thread.
Without the variable (any cluster whose workers were not started so) every Dask thread
computes its own group, as Dask does.

With the pool, the process hands the GIL over at most every :data:`SWITCH_SECONDS` instead of
Python's 5 ms: the worker's event loop then mostly runs while the group's compiled calls have
released the GIL, instead of taking it from the group's Python parts (simulation, set-up,
scoring: about 45 % of the CPU of a group of 10 robots), which it would otherwise make wait. A message
waits that much longer at worst; the campaign's are batched every 50 ms anyway.
"""

from __future__ import annotations

import concurrent.futures
import os
import queue
import sys
import threading

__all__ = ["ENVIRON", "SWITCH_SECONDS", "THREAD_NAME", "Pool", "pool"]

#: environment variable of a worker process: the groups it computes at once (a whole number >= 1)
ENVIRON = "FUZZLOC_CAMPAIGN_SLOTS"
#: the name of the threads that compute the groups (their CPU time is the groups' own)
THREAD_NAME = "fuzzloc-campaign-group"
#: the longest the GIL stays with one thread while another waits for it, in a process with a pool
SWITCH_SECONDS = 0.02
_POOLS: dict[int, Pool] = {}
_LOCK = threading.Lock()


class Pool:
    """``threads`` daemon threads computing the calls handed to :meth:`run`, in the order given."""

    def __init__(self, threads: int):
        self.threads = threads
        self._calls: queue.SimpleQueue = queue.SimpleQueue()
        for k in range(threads):
            threading.Thread(target=self._serve, name=f"{THREAD_NAME}-{k}", daemon=True).start()

    def _serve(self):
        while True:
            fn, arg, done = self._calls.get()
            if not done.set_running_or_notify_cancel():
                continue
            try:
                done.set_result(fn(arg))
            except BaseException as exc:  # handed back to the caller, which raises it
                done.set_exception(exc)

    def run(self, fn, arg):
        """``fn(arg)`` computed on one of the pool's threads, once the calls before it have started.

        Parameters
        ----------
        fn : callable
            Called with ``arg`` alone.
        arg : object
            Its argument.

        Returns
        -------
        object
            What ``fn`` returned (what it raised is raised here).
        """
        done: concurrent.futures.Future = concurrent.futures.Future()
        self._calls.put((fn, arg, done))
        return done.result()


def pool() -> Pool | None:
    """The pool every group of this process is computed on, or None when :data:`ENVIRON` is unset.

    Raises
    ------
    ValueError
        :data:`ENVIRON` is not a whole number >= 1 (the task's rows carry the message).
    """
    text = os.environ.get(ENVIRON, "").strip()
    if not text:
        return None
    try:
        slots = int(text)
    except ValueError:
        slots = 0
    if slots < 1:
        raise ValueError(f"{ENVIRON}={text!r} in the worker's environment: not a whole number >= 1")
    with _LOCK:  # the first tasks of a worker's threads may ask at once: one pool per value
        if slots not in _POOLS:
            sys.setswitchinterval(max(sys.getswitchinterval(), SWITCH_SECONDS))
            _POOLS[slots] = Pool(slots)
        return _POOLS[slots]
