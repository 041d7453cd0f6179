"""Running a campaign on Dask: the tasks, the cluster, the rows as tasks finish, resume.

One Dask task per group (:func:`fuzzloc.campaign.task.run_task`), given its parameters only. By
default on a ``LocalCluster`` of this machine (one single-threaded worker process per core);
with ``scheduler`` on an existing cluster (``dask scheduler`` / ``dask worker``, or any
deployment). The rows of finished tasks are written in batches to ``DIR/results.parquet``
(:class:`~fuzzloc.campaign.store.Store`) every ``flush_seconds``, and on any exit, so a campaign
stopped at any moment keeps what it finished; ``resume`` computes only the tasks missing
from ``DIR``. A worker that dies has its tasks rerun by Dask's scheduler (a task that kills
several workers ends as ``KilledWorker``: a row with that error).
"""

from __future__ import annotations

import json
import os
import sys
import time
import uuid
from pathlib import Path

from .errors import CampaignError
from .spec import Spec, load_spec
from .store import Store
from .task import error_rows, run_task

__all__ = ["run_campaign", "CampaignError", "Progress"]

FORMAT = "fuzzloc-campaign/1"


class Progress:
    """Done / total and the estimated time left, on stderr (a rewritten line on a terminal,
    else a line every ``every`` seconds)."""

    def __init__(self, name, total, already, quiet=False, stream=None, every=5.0):
        self.name, self.total, self.done, self.failed = name, total, already, 0
        self.already, self.quiet, self.every = already, quiet, every
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = self.shown = time.perf_counter()

    def left_s(self) -> float | None:
        """Seconds left at this run's rate (None before its first task)."""
        ran = self.done - self.already
        return None if ran <= 0 else (time.perf_counter() - self.t0) / ran * (self.total - self.done)

    def line(self) -> str:
        left = self.left_s()
        eta = "" if left is None else f", about {left:.0f} s left"
        failed = f", {self.failed} failed" if self.failed else ""
        return (f"{self.name}: {self.done}/{self.total} tasks{failed}, {time.perf_counter() - self.t0:.0f} s elapsed"
                + (eta if self.done < self.total else ""))

    def update(self, failed: bool, final: bool = False):
        if not final:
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


def _check_dir(out: Path, spec: Spec, resume: bool, store: Store):
    """Refuse a directory holding another campaign's rows; record this campaign's settings."""
    meta = out / "campaign.json"
    has_rows = bool(store.parts())
    if has_rows and not resume:
        raise CampaignError(f"{out}: already holds a campaign's results; pass --resume (resume=True) to compute only "
                            "the missing tasks, or choose another directory")
    if resume and meta.exists():
        try:
            old = json.loads(meta.read_text())["settings"]
        except (OSError, ValueError, KeyError, TypeError):
            raise CampaignError(f"{meta}: not a campaign record (expected {FORMAT})") from None
        for k, v in spec.settings().items():
            if old.get(k) != v:
                raise CampaignError(f"{spec.source}: {k}: {v!r} differs from {old.get(k)!r}, the setting of the campaign "
                                    f"in {out} (--resume needs the same {k})")
    out.mkdir(parents=True, exist_ok=True)
    meta.write_text(json.dumps({"format": FORMAT, "name": spec.name, "settings": spec.settings()}, indent=1) + "\n")


def _connect(workers, scheduler):
    """A Dask client: on ``scheduler``, or on a new LocalCluster of ``workers`` processes."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:
        raise CampaignError(f"campaigns need dask[distributed] and pyarrow ({exc}): pip install 'fuzzloc[campaign]'") from None
    if scheduler:
        try:
            return Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise CampaignError(f"--scheduler {scheduler}: cannot connect ({' '.join(str(exc).split())})") from None
    n = int(workers or os.cpu_count() or 1)
    if n < 1:
        raise CampaignError(f"--workers: {n} (at least 1)")
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster


def run_campaign(spec, out, workers=None, scheduler=None, resume=False, quiet=False, threads=1,
                 flush_seconds=2.0, report_seconds=30.0, report=True):
    """Run (or resume) the campaign ``spec`` into the directory ``out``; see :func:`fuzzloc.campaign`."""
    spec = spec if isinstance(spec, Spec) else load_spec(spec)
    out, store = Path(out), Store(out)
    _check_dir(out, spec, resume, store)
    tasks = spec.tasks(threads)
    done = store.done_tasks() & {t["task"] for t in tasks}
    todo = [t for t in tasks if t["task"] not in done]
    progress = Progress(spec.name, len(tasks), len(done), quiet)
    progress.say(f"{spec.name}: {len(tasks)} tasks, {len(done)} already in {out}, {len(todo)} to compute")
    summary = {"tasks": len(tasks), "already": len(done), "computed": 0, "failed": 0, "unfinished": len(todo),
               "seconds": 0.0, "computed_tasks": []}
    if todo:
        _run(spec, out, store, todo, workers, scheduler, progress, summary, flush_seconds, report_seconds if report else None)
    summary["seconds"] = time.perf_counter() - progress.t0
    if report:
        from .report import write_report

        write_report(out, spec, store.read())
    if summary["unfinished"]:
        progress.say(f"{spec.name}: {summary['unfinished']} tasks did not finish; run again with --resume")
    return summary


def _run(spec, out, store, todo, workers, scheduler, progress, summary, flush_seconds, report_seconds):
    from dask.distributed import as_completed

    client, cluster = _connect(workers, scheduler)
    params = {t["task"]: t for t in todo}
    token = uuid.uuid4().hex[:8]  # keys unique to this run: a shared scheduler never hands back another run's result
    buffer, told, last_flush, last_report = [], set(), time.perf_counter(), time.perf_counter()
    try:
        futures = client.map(run_task, todo, key=[f"campaign-{t['task']}-{token}" for t in todo], pure=False)
        by_key = {f.key: t["task"] for f, t in zip(futures, todo)}
        for f in as_completed(futures):
            p = params[by_key[f.key]]
            if f.status == "finished":
                rows = f.result()
            elif f.status == "error":  # raised outside run_task's own handling: KilledWorker, unpicklable, ...
                exc = f.exception()
                rows = error_rows(p, " ".join(f"{type(exc).__name__}: {exc}".split()))
            else:  # cancelled (the scheduler went away): not written, a resume computes it
                continue
            f.release()
            buffer += rows
            summary["computed"] += 1
            summary["unfinished"] -= 1
            summary["computed_tasks"].append(p["task"])
            failed = any(r["status"] == "error" for r in rows)
            summary["failed"] += failed
            _tell_skips(rows, told, progress)
            progress.update(failed)
            now = time.perf_counter()
            if now - last_flush >= flush_seconds:
                store.write(buffer)
                buffer, last_flush = [], now
            if report_seconds is not None and now - last_report >= report_seconds:
                from .report import write_report

                store.write(buffer)
                buffer, last_report = [], now
                write_report(out, spec, store.read(), progress=progress.line(), figures=False)
    finally:
        store.write(buffer)  # whatever finished survives an interruption
        progress.update(False, final=True)
        client.close()
        if cluster is not None:
            cluster.close()


def _tell_skips(rows, told, progress):
    for r in rows:
        if r["status"] == "skipped" and r["method"] not in told:
            told.add(r["method"])
            progress.say(f"{r['method']}: {r['error']}")
