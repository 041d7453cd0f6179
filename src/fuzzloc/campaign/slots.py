"""How many groups a worker process computes at once, so that its spare threads hold the next ones.

A Dask worker hands its thread the next task only after its event loop has handled the task
before (the result stored, the scheduler told, the next task started in the thread pool): about
2 ms here, during which the core of a single-threaded worker idles. A worker with one thread
more than :data:`ENVIRON` says (the campaign's local cluster: 2 threads, ``FUZZLOC_CAMPAIGN_SLOTS=1``)
holds the next group ready in that thread, waiting on a semaphore: it starts the moment the group
before it ends, and the event loop's work overlaps the group's. Without the variable (any
cluster whose workers were not started so) every thread computes a group at once, as Dask does.
"""

from __future__ import annotations

import os
import threading

__all__ = ["ENVIRON", "gate"]

#: environment variable of a worker process: the groups it computes at once (a whole number >= 1)
ENVIRON = "FUZZLOC_CAMPAIGN_SLOTS"
_GATES: dict[int, threading.BoundedSemaphore] = {}
_LOCK = threading.Lock()


def gate() -> threading.BoundedSemaphore | None:
    """The semaphore every group of this process computes under, or None when :data:`ENVIRON` is unset.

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
    with _LOCK:  # the first tasks of a worker's threads may ask at once: one semaphore per value
        return _GATES.setdefault(slots, threading.BoundedSemaphore(slots))
