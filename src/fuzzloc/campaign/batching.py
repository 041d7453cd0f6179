"""Dask's messages of a campaign's local cluster, sent in batches every 50 ms instead of every 2 to 10 ms.

Every task costs its worker, its scheduler and its client a few messages (the task to compute,
finished, its result in memory, released), each sent by a ``BatchedSend`` of Dask at most
``interval`` after the one before: 2 ms for a worker's messages to the scheduler and the
scheduler's to a client, 5 ms for the scheduler's to a worker. Tasks of 10 to 20 ms then
travel one or two per message, and each message wakes a process's event loop: about 1 ms of
CPU per task for the scheduler and the client, 0.5 ms for the worker, on this machine. At
:data:`MESSAGE_SECONDS` several tasks share each message; nothing waits for them: a worker holds
its next tasks already (``worker-saturation: inf``), and the rows are fetched every 0.5 s.

Dask has no setting for these intervals: they are set on its ``BatchedSend`` objects, only on
the campaign's own local cluster (:func:`fuzzloc.campaign.run.local_cluster`), never on a
cluster given by ``--scheduler`` (others may share it). A Dask without these attributes is left
as it is (only slower). The workers load this module at their start (a Dask preload:
:func:`dask_setup`), a worker restarted after a death too; the scheduler, in the client's
process, is given :class:`SchedulerBatching`.
"""

from __future__ import annotations

from distributed.diagnostics.plugin import SchedulerPlugin  # this module is loaded by campaigns only

__all__ = ["MESSAGE_SECONDS", "SchedulerBatching", "dask_setup", "preload", "tune"]

#: the longest a message of the cluster waits for others to travel with it
MESSAGE_SECONDS = 0.05


def preload(config) -> list:
    """The worker preloads of Dask's ``config`` (``distributed.worker.preload``) and this module."""
    given = config.get("distributed.worker.preload", None) or []
    return [*([given] if isinstance(given, str) else given), __name__]


def _set(batched) -> bool:
    """``batched`` (a Dask ``BatchedSend``) sending at most every :data:`MESSAGE_SECONDS`."""
    if batched is None or not hasattr(batched, "interval"):
        return False
    batched.interval = MESSAGE_SECONDS
    return True


def dask_setup(worker):
    """Dask's preload hook, in a worker process: its messages to the scheduler batched."""
    _set(getattr(worker, "batched_stream", None))


class SchedulerBatching(SchedulerPlugin):
    """The scheduler's messages to each worker (as it joins) and to each client (at its first
    tasks: a client's stream is opened after the scheduler tells its plugins) batched."""

    name = "fuzzloc-campaign-batching"

    def add_worker(self, scheduler=None, worker=None, **kw):
        _set(getattr(scheduler, "stream_comms", {}).get(worker))

    def update_graph(self, scheduler, *args, client=None, **kw):
        _set(getattr(scheduler, "client_comms", {}).get(client))


async def _install(scheduler) -> bool:
    scheduler.add_plugin(SchedulerBatching(), name=SchedulerBatching.name, idempotent=True)
    return all([_set(b) for b in list(scheduler.stream_comms.values())])


def tune(cluster) -> bool:
    """The scheduler of ``cluster`` (a LocalCluster: in this process) batching its messages to
    the workers already there and to those and the clients to come, on the cluster's event loop.
    False when Dask has no such objects (the cluster is left as it is)."""
    scheduler = getattr(cluster, "scheduler", None)
    if scheduler is None or not hasattr(scheduler, "stream_comms") or not hasattr(scheduler, "add_plugin"):
        return False
    return cluster.sync(_install, scheduler)
