"""A terminal's Ctrl-C left to the process that runs the campaign, not to its local workers.

A Ctrl-C reaches every process of the terminal's process group, and a campaign's local cluster
runs its workers in processes of their own in that group. Each of them then stopped its event
loop with Dask's tracebacks (``KeyboardInterrupt`` after ``CancelledError``), even with ``-q``,
while the campaign's own process stopped them anyway, kept the rows and said so. The workers load
this module at their start (a Dask preload: :func:`dask_setup`, a worker restarted after a death
too) and ignore SIGINT: the campaign's process closes them as at the end of any run. A worker still
busy with a task as its scheduler closes may then log its lost connection (an error with a
traceback: a heartbeat that found the stream closed); a local worker's connection is lost only when
the campaign's process closes the cluster or dies, so those records are dropped
(:class:`QuietLostScheduler`). A cluster given by ``--scheduler`` is left as it is.
"""

from __future__ import annotations

import logging
import multiprocessing
import signal

__all__ = ["dask_setup", "QuietLostScheduler"]


class QuietLostScheduler(logging.Filter):
    """Drops a log record of a lost connection (one raised as an ``OSError``: Dask's
    ``CommClosedError`` is one), which a local worker sees only as its campaign stops."""

    def filter(self, record):
        return not (record.exc_info and isinstance(record.exc_info[1], OSError))


def dask_setup(worker):
    """Dask's preload hook: in a worker's own process, SIGINT ignored and the lost connection of a
    stopping campaign not logged (in a worker that shares the campaign's process, as a thread,
    nothing is changed)."""
    if multiprocessing.parent_process() is not None:
        try:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        except ValueError:  # not the process's main thread: its signals are not this worker's to set
            return
        logging.getLogger("distributed.worker").addFilter(QuietLostScheduler())
