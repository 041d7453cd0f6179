"""A terminal's Ctrl-C left to the process that runs the campaign, not to its local workers.

A Ctrl-C reaches every process of the terminal's process group, and a campaign's local cluster
runs its workers in processes of their own in that group. Each of them then stopped its event
loop with Dask's tracebacks (``KeyboardInterrupt`` after ``CancelledError``), even with ``-q``,
while the campaign's own process stopped them anyway, kept the rows and said so. The workers load
this module at their start (a Dask preload: :func:`dask_setup`, a worker restarted after a death
too) and ignore SIGINT: the campaign's process closes them as at the end of any run. A cluster
given by ``--scheduler`` is left as it is.
"""

from __future__ import annotations

import multiprocessing
import signal

__all__ = ["dask_setup"]


def dask_setup(worker):
    """Dask's preload hook: in a worker's own process, SIGINT ignored (in a worker that shares the
    campaign's process, as a thread, nothing is changed)."""
    if multiprocessing.parent_process() is not None:
        try:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        except ValueError:  # not the process's main thread: its signals are not this worker's to set
            pass
