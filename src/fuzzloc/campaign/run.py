"""Running a campaign on Dask: the tasks, the cluster, the rows as tasks finish, resume.

A Dask task computes a few consecutive groups, each a task of the campaign with its own rows
(:mod:`fuzzloc.campaign.chunks`, :func:`fuzzloc.campaign.task.chunk_rows`), given their
parameters only. By
default on a ``LocalCluster`` of this machine (one worker process per core, computing one group
at a time while a second thread holds the next: :mod:`fuzzloc.campaign.slots`);
with ``scheduler`` on an existing cluster (``dask scheduler`` / ``dask worker``, or any
deployment). The results of finished tasks are fetched together every ``GATHER_SECONDS`` (one
round trip, not one per task) and their rows written in batches to ``DIR/results.parquet``
(:class:`~fuzzloc.campaign.store.Store`) every ``flush_seconds``, and on any exit, so a campaign
stopped at any moment keeps what it fetched; ``resume`` computes only the tasks missing from
``DIR`` and those that failed (their rows removed first). A worker that dies has its tasks rerun
by Dask's scheduler (a task that kills several workers ends as ``KilledWorker``: a row with that
error).
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
import time
import uuid
from pathlib import Path

from ..arguments import check_positive
from . import chunks
from .errors import CampaignError
from .rows import Rows
from .spec import Spec, load_spec
from .slots import ENVIRON as SLOTS_ENVIRON
from .store import Store
from .task import chunk_rows, error_rows

__all__ = ["execute", "local_cluster", "CampaignError", "Progress"]

FORMAT = "fuzzloc-campaign/1"


class Progress:
    """Done / total and the estimated time left, on stderr (a rewritten line on a terminal,
    else a line every ``every`` seconds)."""

    def __init__(self, name, total, already, quiet=False, stream=None, every=5.0):
        self.name, self.total, self.done, self.failed = name, total, already, 0
        self.already, self.quiet, self.every = already, quiet, every
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = self.shown = self.first = time.perf_counter()

    def left_s(self) -> float | None:
        """Seconds left at this run's rate since its first task finished (the cluster's start and
        the workers' loading of the engine are not the tasks' pace); None before two tasks."""
        ran = self.done - self.already
        if ran < 2:
            return None
        return (time.perf_counter() - self.first) / (ran - 1) * (self.total - self.done)

    def line(self) -> str:
        left = self.left_s()
        eta = "" if left is None else f", about {left:.0f} s left"
        failed = f", {self.failed} failed" if self.failed else ""
        return (f"{self.name}: {self.done}/{self.total} tasks{failed}, {time.perf_counter() - self.t0:.0f} s elapsed"
                + (eta if self.done < self.total else ""))

    def update(self, failed: bool, final: bool = False):
        if not final:
            if self.done == self.already:
                self.first = time.perf_counter()
            self.done += 1
            self.failed += bool(failed)
        now = time.perf_counter()
        if self.quiet or not (final or now - self.shown >= (0.2 if self.tty else self.every)):
            return
        self.shown = now
        end = "\n" if final or not self.tty else ""
        print(("\r" if self.tty else "") + self.line(), end=end, file=self.stream, flush=True)

    def say(self, text):
        if not self.quiet:
            print(("\n" if self.tty else "") + text, file=self.stream, flush=True)


def _setting(key, value):
    """A setting as a resume compares it: the methods as a set (their order changes no row)."""
    return sorted(value) if key == "methods" and isinstance(value, list) else value


def _check_dir(out: Path, spec: Spec, resume: bool, store: Store):
    """Refuse a directory holding another campaign's rows; record this campaign's settings."""
    meta = out / "campaign.json"
    if store.path.exists() and not store.path.is_dir():  # else found only when the first rows are written
        raise CampaignError(f"{store.path}: is a file, not the folder of a campaign's rows (remove it, or choose "
                            "another directory)")
    has_rows = bool(store.parts())
    if has_rows and not resume:
        raise CampaignError(f"{out}: already holds a campaign's results; pass --resume (resume=True) to compute only "
                            "the missing tasks, or choose another directory")
    if resume and has_rows and not meta.exists():  # their settings unknown: a resume could not compare them
        raise CampaignError(f"{meta}: missing, so the settings of the rows in {store.path} are unknown; a resume needs "
                            "it (put it back, or choose another directory)")
    if not meta.exists() and not has_rows and out.is_dir() and any(p.name != LOCK for p in out.iterdir()):
        raise CampaignError(f"{out}: holds other files and no campaign (no campaign.json); its summary.md and "
                            "index.html would be overwritten: choose a new or empty directory")
    if resume and meta.exists():
        try:
            old = json.loads(meta.read_text())["settings"]
        except (OSError, ValueError, KeyError, TypeError):
            raise CampaignError(f"{meta}: not a campaign record (expected {FORMAT})") from None
        if not isinstance(old, dict):
            raise CampaignError(f"{meta}: settings: expected an object, got {type(old).__name__} (not a campaign record)")
        for k, v in spec.settings().items():
            if _setting(k, old.get(k)) != _setting(k, v):
                raise CampaignError(f"{spec.source}: {k}: {v!r} differs from {old.get(k)!r}, the setting of the campaign "
                                    f"in {out} (--resume needs the same {k})")
    lock = None
    try:
        out.mkdir(parents=True, exist_ok=True)
        lock = _lock(out)
        meta.write_text(json.dumps({"format": FORMAT, "name": spec.name, "settings": spec.settings()}, indent=1) + "\n")
    except OSError as exc:
        if lock is not None:
            lock.close()
        raise CampaignError(f"{out}: cannot be a campaign directory ({exc.strerror})") from None
    return lock


#: the file a running campaign holds locked in its directory
LOCK = ".lock"


def _lock(out: Path):
    """The open lock file of ``out``, locked for this process (released when it closes, or the process
    ends however it ends); a :class:`CampaignError` where another run holds it: two runs at once
    would each write every row. None where the system has no ``fcntl`` (no lock: one run at a time is
    then the user's to keep)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        return None
    fh = open(out / LOCK, "a+")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.seek(0)
        pid = fh.read().strip()
        fh.close()
        raise CampaignError(f"{out}: another run of a campaign is writing into it{f' (pid {pid})' if pid else ''}; "
                            "wait for it to end, or choose another directory") from None
    fh.seek(0)
    fh.truncate()
    fh.write(str(os.getpid()))
    fh.flush()
    return fh


def _connect(workers, scheduler, quiet=False):
    """A Dask client: on ``scheduler``, or on a new LocalCluster of ``workers`` processes."""
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise CampaignError(f"campaigns need dask[distributed] and pyarrow ({exc}): pip install 'fuzzloc[campaign]'") from None
    if scheduler:
        try:
            return Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise CampaignError(f"--scheduler {scheduler}: cannot connect ({' '.join(str(exc).split())})") from None
    cluster = local_cluster(int(workers or os.cpu_count() or 1), quiet)  # workers checked by execute
    return Client(cluster), cluster


#: Dask settings of a campaign's local cluster (see :func:`local_cluster`)
SETTINGS = {
    "distributed.scheduler.worker-saturation": "inf",
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "1s",
}
#: environment of the worker processes (read when they import distributed, so set before they start):
#: one group computed at a time (:mod:`fuzzloc.campaign.slots`)
WORKER_ENVIRON = {"DASK_DISTRIBUTED__COMM__OFFLOAD": "False", SLOTS_ENVIRON: "1"}
#: threads of a local worker: the group it computes and the next one, waiting for it
WORKER_THREADS = 2


def local_cluster(workers: int, quiet: bool = False):
    """A LocalCluster of ``workers`` processes for a campaign, one group at a time each (closed with its client).

    Every task is handed to a worker at once (``worker-saturation: inf``) instead of one at a time
    as workers finish: a campaign's tasks are independent and small, and each hand-off costs a
    round trip through the scheduler. Each worker has :data:`WORKER_THREADS` threads but computes
    one group at a time (:mod:`fuzzloc.campaign.slots`): the next group waits in the second
    thread and starts as the first ends, instead of after the worker's event loop has handled
    it (about 2 ms of an idle core per group here). The worker's own work competes with the
    task's for the GIL and the cores, so it is kept small (:data:`SETTINGS`): no sampling
    profiler (it takes the GIL every 10 ms), the event loop's health check every 1 s instead of
    20 ms, the system and memory monitors every 2 s and 1 s instead of 0.5 s and 0.1 s, no size
    measured of every message the worker sends to decide whether to serialize it on another
    thread (:data:`WORKER_ENVIRON`: a campaign's messages are small), and the messages of the
    workers and the scheduler sent in batches every 50 ms instead of one or two tasks' at a time
    (:mod:`fuzzloc.campaign.batching`). Idle, a worker takes 5 ms of CPU per second instead of
    29, and the client, scheduler and nanny 10 instead of 50 (measured here). The dashboard
    (with bokeh) is on a free port. The workers leave a terminal's Ctrl-C to the campaign's
    process (:mod:`fuzzloc.campaign.interrupts`). ``quiet``: Dask's own warnings (a worker slow to
    close, ...) are not shown, its errors are.
    """
    import logging

    import dask
    from dask.distributed import LocalCluster

    from . import batching, interrupts

    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {})) | WORKER_ENVIRON
    with dask.config.set({**SETTINGS, "distributed.nanny.pre-spawn-environ": environ,
                          "distributed.worker.preload": [*batching.preload(dask.config), interrupts.__name__]}):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=WORKER_THREADS, processes=True,
                               dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR if quiet else logging.WARNING)
    batching.tune(cluster)
    return cluster


def execute(spec, out, workers=None, scheduler=None, resume=False, quiet=False, threads=1,
            flush_seconds=1.0, report_seconds=30.0, report=True, client=None, groups_per_task=None):
    """Run (or resume) the campaign ``spec`` into the directory ``out``; see :func:`fuzzloc.run_campaign`."""
    check_positive(threads, "threads")  # before any task: each would fail on it
    check_positive(workers, "workers", allow_none=True)
    check_positive(groups_per_task, "groups_per_task", allow_none=True)
    if not isinstance(spec, (Spec, str, os.PathLike)):
        raise TypeError(f"spec: expected a spec file's path or a Spec (fuzzloc.campaign.parse_spec), got "
                        f"{type(spec).__name__}")
    _check_options(out, resume, flush_seconds, report_seconds, report, scheduler, client)
    spec = spec if isinstance(spec, Spec) else load_spec(spec)
    out, store = Path(out), Store(out)
    lock = _check_dir(out, spec, resume, store)
    try:
        return _execute(spec, out, store, workers, scheduler, resume, quiet, threads, flush_seconds, report_seconds,
                        report, client, groups_per_task)
    finally:
        if lock is not None:
            lock.close()


def _check_options(out, resume, flush_seconds, report_seconds, report, scheduler, client):
    """The options :func:`execute` takes as they are, checked before anything starts."""
    if scheduler is not None and not isinstance(scheduler, str):
        raise TypeError(f"scheduler: expected an address such as 'tcp://HOST:PORT', got {scheduler!r}")
    if client is not None and not callable(getattr(client, "submit", None)):
        raise TypeError(f"client: expected a dask.distributed.Client, got {type(client).__name__}")
    if not isinstance(out, (str, os.PathLike)) or not os.fspath(out).strip():
        raise CampaignError(f"out: expected the path of a directory, got {out!r}")
    for name, value in (("resume", resume), ("report", report)):
        if not isinstance(value, bool):
            raise TypeError(f"{name}: expected True or False, got {value!r}")
    for name, value in (("flush_seconds", flush_seconds), ("report_seconds", report_seconds)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < float("inf"):
            raise ValueError(f"{name}: expected a positive number of seconds, got {value!r}")


def _execute(spec, out, store, workers, scheduler, resume, quiet, threads, flush_seconds, report_seconds, report, client,
             groups_per_task):
    tasks = spec.tasks(threads)
    ids = {t["task"] for t in tasks}
    retried = store.failed_tasks() & ids if resume else set()
    store.drop_tasks(retried)  # before any of them is computed again: never a row twice
    done = (store.done_tasks() & ids) - retried
    todo = [t for t in tasks if t["task"] not in done]
    progress = Progress(spec.name, len(tasks), len(done), quiet)
    again = f" ({len(retried)} of them failed before)" if retried else ""
    progress.say(f"{spec.name}: {len(tasks)} tasks, {len(done)} already in {out}, {len(todo)} to compute{again}")
    summary = {"tasks": len(tasks), "already": len(done), "retried": len(retried), "computed": 0, "failed": 0,
               "unfinished": len(todo), "seconds": 0.0, "computed_tasks": []}
    # Connected first: a scheduler that cannot be reached ran nothing, so no report and no "resume" advice.
    connection = ((client, None) if client is not None else _connect(workers, scheduler, quiet)) if todo else None
    try:
        if todo:
            _run(spec, out, store, todo, connection, client is None, progress, summary, flush_seconds,
                 report_seconds if report else None, ids, groups_per_task)
    finally:  # also when interrupted: the report says what the directory holds, not "about 10 s left"
        summary["seconds"] = time.perf_counter() - progress.t0
        if report:
            _write_report(out, spec, store, ids)
        if summary["unfinished"]:
            progress.say(f"{spec.name}: {summary['unfinished']} tasks did not finish; run again with --resume")
    return summary


def _write_report(out, spec, store, ids, **kw):
    """The report of the rows in ``out`` (:func:`fuzzloc.campaign.report.write_report`); a file it
    cannot write is a :class:`CampaignError` naming it (the rows are kept)."""
    from .report import write_report

    try:
        write_report(out, spec, store.read_tasks(ids), **kw)
    except OSError as exc:
        raise CampaignError(f"{exc.filename or out}: cannot write the report ({exc.strerror}); the rows are kept in "
                            f"{store.path}") from None


class _Batches:
    """The rows of finished tasks, written every ``flush_seconds`` (or at ``MAX_ROWS``) and when
    closed; summary.md and index.html rewritten every ``report_seconds`` (None: never) while the
    campaign runs."""

    MAX_ROWS = 20_000

    def __init__(self, store, out, spec, progress, flush_seconds, report_seconds, ids):
        self.store, self.out, self.spec, self.progress, self.ids = store, out, spec, progress, ids
        self.flush_seconds, self.report_seconds = flush_seconds, report_seconds
        self.values, self.flushed = [], time.perf_counter()
        self.reported = self.flushed

    def add(self, values):
        self.values += values
        now = time.perf_counter()
        if now - self.flushed >= self.flush_seconds or len(self.values) >= self.MAX_ROWS:
            self.close()
        if self.report_seconds is not None and now - self.reported >= self.report_seconds:
            self.close()
            self.reported = now
            _write_report(self.out, self.spec, self.store, self.ids, progress=self.progress.line(), figures=False)

    def close(self):
        self.store.write_values(self.values)
        self.values, self.flushed = [], time.perf_counter()


def _rows_of(future, result, ps) -> list:
    """The rows of each task of ``ps`` that the Dask task ``future`` computed: its ``result``;
    error rows for a Dask task that raised outside ``run_task``'s own handling (KilledWorker,
    ...); None for one cancelled (the scheduler went away: a resume computes it)."""
    if future.status == "finished" and isinstance(result, list) and len(result) == len(ps) \
            and all(isinstance(r, Rows) for r in result):
        return result
    if future.status == "error":
        exc = future.exception()
        message = " ".join(f"{type(exc).__name__}: {exc}".split())
        return [Rows.of(error_rows(p, message)) for p in ps]
    return [None] * len(ps)


#: seconds between two fetches of finished results (one round trip for all of them), and between
#: two looks at the futures' states once what is left may finish before the next fetch
GATHER_SECONDS, POLL_SECONDS = 0.5, 0.02
#: states of a future that is done (a "lost" one is being computed again)
_DONE = ("finished", "error", "cancelled")


def _finished(client, futures, params):
    """Yield ``(params, rows)`` of the tasks of ``futures`` (key -> future; taken over: each future
    is released once yielded) as they finish, their results fetched together every
    ``GATHER_SECONDS``, not one round trip per task.

    The futures' states are those the client keeps from the scheduler's reports, looked at here
    on this thread: no coroutine per future on the client's event loop (as ``as_completed`` has),
    and this thread wakes once per fetch, every ``POLL_SECONDS`` only once fewer tasks are left
    than finished in the last fetch (the end of the campaign is seen at once).
    """
    done, fetched, last = [], time.perf_counter(), 0
    while futures or done:
        done += [futures.pop(k) for k in [k for k, f in futures.items() if f.status in _DONE]]
        if done and (not futures or time.perf_counter() - fetched >= GATHER_SECONDS):
            ready = {f.key: f for f in done if f.status == "finished"}
            # A result lost with its worker is computed again by gather itself; one that then fails is skipped.
            values = client.gather(ready, errors="skip") if ready else {}
            last = 0
            for f in done:
                if f.key in values or f.status in ("error", "cancelled"):
                    last += 1
                    yield params[f.key], _rows_of(f, values.get(f.key), params[f.key])
                else:  # lost, being computed again: waited for again
                    futures[f.key] = f
            done, fetched = [], time.perf_counter()
        if futures:
            wait = GATHER_SECONDS - (time.perf_counter() - fetched)
            time.sleep(POLL_SECONDS if len(futures) <= last else max(POLL_SECONDS, wait))


def _slots(client) -> int:
    """The worker threads the scheduler knows now, that a campaign deals its Dask tasks to
    (:data:`~fuzzloc.campaign.chunks.UNKNOWN_SLOTS` while it knows none: workers may join)."""
    try:
        threads = sum(client.nthreads().values())
    except (OSError, TimeoutError, RuntimeError):  # a scheduler that does not answer: the tasks will tell
        threads = 0
    return threads or chunks.UNKNOWN_SLOTS


def _run(spec, out, store, todo, connection, own_client, progress, summary, flush_seconds, report_seconds, ids,
         groups_per_task):
    """The tasks ``todo`` on ``connection`` (a client and its local cluster or None), closed at
    the end but for a client of the caller's (``own_client`` False)."""
    client, cluster = connection
    batches, told, lost = _Batches(store, out, spec, progress, flush_seconds, report_seconds, ids), set(), False
    try:
        if importlib.util.find_spec("bokeh") is not None:  # Dask's dashboard needs bokeh
            progress.say(f"{spec.name}: Dask dashboard {client.dashboard_link}")
        token = uuid.uuid4().hex[:8]  # keys unique to this run: a shared scheduler never hands back another run's result
        dealt = chunks.deal(todo, groups_per_task, _slots(client))
        params = {f"campaign-{ps[0]['task']}+{len(ps) - 1}-{token}": ps for ps in dealt}
        # No other reference to the futures is kept: each is released once its rows are fetched.
        futures = dict(zip(params, client.map(chunk_rows, list(params.values()), key=list(params), pure=False)))
        for ps, computed in _finished(client, futures, params):
            for p, rows in zip(ps, computed):
                if rows is not None:
                    _take(p, rows, summary, told, progress, batches)
        lost = client.status != "running"  # its tasks were cancelled: say why they did not finish
    finally:
        batches.close()  # whatever finished survives an interruption
        progress.update(False, final=True)
        if lost:
            progress.say(f"{spec.name}: lost the scheduler {getattr(client.scheduler, 'address', '')}".rstrip())
        if own_client:  # a client given by the caller stays open
            _close_quietly(client)
        if cluster is not None:
            cluster.close()


def _close_quietly(client):
    """Close ``client`` without Dask's log of a reconnection cut short: a client whose scheduler
    went away logs it as an error with two tracebacks (audit D14) as it closes, after the
    campaign has said what it kept."""
    import logging

    log = logging.getLogger("distributed.client")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        client.close()
    finally:
        log.setLevel(level)


def _take(p, rows, summary, told, progress, batches):
    """The rows of the finished task ``p``: counted, told, written in the next batch."""
    failed = rows.failed()
    summary["computed"] += 1
    summary["unfinished"] -= 1
    summary["failed"] += failed
    summary["computed_tasks"].append(p["task"])
    _tell_skips(rows, told, progress)
    progress.update(failed)
    batches.add(rows.values)


def _tell_skips(rows, told, progress):
    for method, reason in rows.skipped():
        if method not in told:
            told.add(method)
            progress.say(f"{method}: {reason}")
