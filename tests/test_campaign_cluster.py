"""Campaigns on a real Dask cluster on this machine: a scheduler and two workers on 127.0.0.1
(``dask scheduler`` / ``dask worker`` from the venv, one thread each, random ports), a worker
killed while the campaign runs, a campaign interrupted and resumed, and the local cluster."""

import json
import os
import pathlib
import re
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("distributed", reason="campaigns need dask[distributed]: pip install 'fuzzloc[campaign]'")
pytest.importorskip("pyarrow", reason="campaigns need pyarrow: pip install 'fuzzloc[campaign]'")

import pyarrow as pa  # noqa: E402

from fuzzloc.campaign import load_spec  # noqa: E402
from fuzzloc.campaign.store import SCHEMA, Store  # noqa: E402
from fuzzloc.campaign.task import run_task  # noqa: E402

BIN = pathlib.Path(sys.executable).parent
WAIT_S = 120  # no step of these tests takes nearly this long; past it, a test fails instead of hanging


def _start(args, log):
    # Own process group: the worker and its nanny are killed together, and nothing outlives the test.
    return subprocess.Popen([str(BIN / "dask"), *args], stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def _kill(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=30)  # reaps it and closes its pipes


def _until(check, what, timeout=WAIT_S):
    t0 = time.monotonic()
    while not check():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _workers(scheduler_file):
    """The number of workers the scheduler knows (it rewrites no file: asked through a client)."""
    from distributed import Client

    with Client(scheduler_file=str(scheduler_file), timeout="20s") as c:
        return len(c.scheduler_info()["workers"])


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    d = tmp_path_factory.mktemp("cluster")
    sf = d / "scheduler.json"
    log = open(d / "cluster.log", "w")
    procs = {"scheduler": _start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                  "--scheduler-file", str(sf), "--idle-timeout", "600"], log)}
    try:
        _until(lambda: sf.exists() and sf.stat().st_size > 0, "the scheduler's file")
        address = json.loads(sf.read_text())["address"]
        for name in ("a", "b"):
            procs[name] = _start(["worker", address, "--nthreads", "1", "--nworkers", "1", "--host", "127.0.0.1",
                                  "--no-dashboard", "--name", f"w{name}", "--death-timeout", "60"], log)
        _until(lambda: _workers(sf) == 2, "two workers")
        yield {"address": address, "procs": procs, "file": sf}
    finally:
        for p in procs.values():
            _kill(p)
        log.close()


def _spec(tmp_path, groups, sleep, fail=(), robots=(4, 5), noise=("bounded", "outlier")):
    p = tmp_path / "spec.toml"
    p.write_text(f"""name = "cluster-test"
groups = {groups}
levels = [0.2, 0.5]
methods = ["fuzzloc", "gtsam"]
[grid]
robots = {list(robots)}
measure = ["azimuth,distance"]
noise = {json.dumps(list(noise))}
[debug]
sleep = {sleep}
fail_seeds = {list(fail)}
""")
    return p


def _cli(spec, out, *args):
    return subprocess.Popen([sys.executable, "-m", "fuzzloc.cli", "campaign", str(spec), "--out", str(out), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)


def _rows(out):
    return Store(out).read().to_pylist()


def _check_complete(spec, rows):
    """Every task of the spec exactly once per method and level."""
    keys = [(r["task"], r["method"], r["level"]) for r in rows]
    want = {(t["task"], m, lv) for t in spec.tasks() for m in spec.methods for lv in spec.levels}
    assert len(keys) == len(set(keys)), "a row is there twice"
    assert set(keys) == want


def _same_rows(rows, p):
    """The rows of task ``p`` in the dataset are those of a rerun in this process (but seconds)."""
    mine = pa.Table.from_pylist(run_task(p), schema=SCHEMA).to_pylist()
    stored = sorted((r for r in rows if r["task"] == p["task"]), key=lambda r: (r["method"], r["level"]))
    strip = [{k: v for k, v in r.items() if k != "seconds"} for r in mine]
    assert strip == [{k: v for k, v in r.items() if k != "seconds"} for r in stored]


def _kill_when_busy(cluster, name, run):
    """Kill worker ``name`` (and its nanny) as soon as it is running a task of the campaign."""
    from distributed import Client

    with Client(cluster["address"], timeout="20s") as c:
        def busy():
            addr = [a for a, w in c.scheduler_info()["workers"].items() if w["name"] == f"w{name}"]
            return run.poll() is not None or any(str(k).startswith("campaign-") for k in c.processing(addr).get(addr[0], ()))

        _until(busy, f"worker w{name} to run a task")
        assert run.poll() is None, "the campaign ended before a worker could be killed"
        _kill(cluster["procs"][name])


def test_a_worker_killed_while_it_runs(cluster, tmp_path):
    pytest.importorskip("gtsam", reason="the gtsam method needs gtsam: pip install gtsam")
    spec_path = _spec(tmp_path, groups=10, sleep=0.1, fail=(7,))
    spec, out = load_spec(spec_path), tmp_path / "out"
    run = _cli(spec_path, out, "--scheduler", cluster["address"])
    try:
        _kill_when_busy(cluster, "a", run)
        so, se = run.communicate(timeout=WAIT_S)
    finally:
        _kill(run)
    assert run.returncode == 0, se
    assert "40 tasks (0 already there, 40 computed, 4 failed, 0 unfinished)" in so
    assert "cluster-test: 40/40 tasks, 4 failed" in se  # progress on stderr
    rows = _rows(out)
    _check_complete(spec, rows)
    failed = [r for r in rows if r["status"] == "error"]
    assert {r["seed"] for r in failed} == {7} and len(failed) == 4 * 2 * 2
    assert all(r["error"] == "RuntimeError: made to fail by debug.fail_seeds (seed 7)" for r in failed)
    assert all(r["status"] == "ok" for r in rows if r["seed"] != 7)
    # fuzzloc keeps the truth of every group with bounded noise or a tolerated outlier.
    assert all(r["truth_kept"] for r in rows if r["method"] == "fuzzloc" and r["seed"] != 7)
    tasks = spec.tasks()
    for p in (tasks[0], tasks[13], tasks[27], tasks[7]):  # groups of 4 and 5, both noises, the failing seed
        _same_rows(rows, p)
    md = (out / "summary.md").read_text()
    assert "## Coverage per method and noise" in md and "## Failed tasks (4)" in md
    assert (out / "coverage.png").exists() and (out / "size_time.png").exists()


def test_resume_computes_only_what_is_missing_and_what_failed(cluster, tmp_path):
    import fuzzloc

    spec_path = _spec(tmp_path, groups=12, sleep=0.3, fail=(1,), robots=(4,), noise=("bounded", "biased:2"))
    spec, out = load_spec(spec_path), tmp_path / "out"
    # Dask tasks of 3 groups interrupted; the resumes deal theirs by default (one group each here).
    run = _cli(spec_path, out, "--scheduler", cluster["address"], "--groups-per-task", "3")
    try:
        _until(lambda: Store(out).parts() or run.poll() is not None, "the first rows")
    finally:
        _kill(run)  # interrupted at once (SIGKILL: no clean-up of its own)
    before, failed_before = Store(out).done_tasks(), Store(out).failed_tasks()
    assert 0 < len(before) < 24, "the campaign ended before it could be interrupted"
    # Without --resume the directory is refused.
    r = subprocess.run([sys.executable, "-m", "fuzzloc.cli", "campaign", str(spec_path), "--out", str(out),
                        "--scheduler", cluster["address"]], capture_output=True, text=True)
    assert r.returncode == 2 and "already holds a campaign's results; pass --resume" in r.stderr
    # --resume with other settings is refused, naming the setting.
    other = tmp_path / "other.toml"
    other.write_text(spec_path.read_text().replace("levels = [0.2, 0.5]", "levels = [0.3]"))
    r = subprocess.run([sys.executable, "-m", "fuzzloc.cli", "campaign", str(other), "--out", str(out), "--resume",
                        "--scheduler", cluster["address"]], capture_output=True, text=True)
    assert r.returncode == 2 and f"{other}: levels: [0.3] differs from [0.2, 0.5]" in r.stderr
    s = fuzzloc.run_campaign(spec, out, scheduler=cluster["address"], resume=True, quiet=True)
    assert set(s["computed_tasks"]) == ({t["task"] for t in spec.tasks()} - before) | failed_before
    assert s["already"] == len(before - failed_before) and s["retried"] == len(failed_before) and s["unfinished"] == 0
    rows = _rows(out)
    _check_complete(spec, rows)
    _same_rows(rows, spec.tasks()[-1])
    # A resume computes the tasks that failed again, and only them (here the failure is gone: they succeed).
    seed1 = {t["task"] for t in spec.tasks() if t["seed"] == 1}
    assert Store(out).failed_tasks() == seed1
    fixed = tmp_path / "fixed.toml"
    fixed.write_text(spec_path.read_text().replace("fail_seeds = [1]", "fail_seeds = []"))
    s = fuzzloc.run_campaign(load_spec(fixed), out, scheduler=cluster["address"], resume=True, quiet=True)
    assert set(s["computed_tasks"]) == seed1 and s["retried"] == 2 and s["failed"] == 0 and s["already"] == 22
    rows = _rows(out)
    _check_complete(spec, rows)  # the failed rows replaced, never there twice
    # (gtsam's rows are "skipped", with their reason, where it is not installed)
    assert all(r["status"] != "error" and (r["error"] is None or r["status"] == "skipped") for r in rows if r["task"] in seed1)
    _same_rows(rows, next(t for t in load_spec(fixed).tasks() if t["seed"] == 1))
    # A last resume has nothing left to do.
    assert fuzzloc.run_campaign(spec_path, out, scheduler=cluster["address"], resume=True, quiet=True)["computed"] == 0


def test_local_cluster(tmp_path):
    spec_path = _spec(tmp_path, groups=2, sleep=0, robots=(4,), noise=("bounded",))
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "fuzzloc.cli", "campaign", str(spec_path), "--out", str(out),
                        "--workers", "1", "--quiet"], capture_output=True, text=True, timeout=WAIT_S)
    assert r.returncode == 0, r.stderr
    # --quiet: no progress. (A worker process may log a Dask warning of its own before its
    # logging is set, e.g. an event loop slow on a loaded machine: not fuzzloc's output.)
    assert [line for line in r.stderr.splitlines() if not _DASK_LOG.match(line)] == [], r.stderr
    _check_complete(load_spec(spec_path), _rows(out))
    assert "Campaign cluster-test" in (out / "index.html").read_text()


def _stopped_once_rows_are_in(run, out, stop, what):
    """``stop()`` once the campaign ``run`` has written rows into ``out``; its error output."""
    try:
        _until(lambda: Store(out).parts() or run.poll() is not None, "the first rows")
        assert run.poll() is None, f"the campaign ended before {what}"
        stop()
        return run.communicate(timeout=WAIT_S)[1]
    finally:
        _kill(run)


def test_a_scheduler_that_goes_away_is_said_in_one_line(tmp_path):
    """A --scheduler that goes away mid-run: the campaign says so, keeps the rows and exits 1,
    without Dask's log of its client's reconnection cut short (audit D14: 36 lines, two tracebacks)."""
    sf, log = tmp_path / "scheduler.json", open(tmp_path / "cluster.log", "w")
    scheduler = _start(["scheduler", "--port", "0", "--scheduler-file", str(sf), "--no-dashboard"], log)
    worker = None
    try:
        _until(lambda: sf.exists() and sf.stat().st_size > 0, "the scheduler file")
        address = json.loads(sf.read_text())["address"]
        worker = _start(["worker", "--scheduler-file", str(sf), "--nthreads", "1", "--no-dashboard"], log)
        spec_path = _spec(tmp_path, groups=40, sleep=0.3, robots=(4,), noise=("bounded",))
        out = tmp_path / "out"
        run = _cli(spec_path, out, "--scheduler", address, "--groups-per-task", "1")
        err = _stopped_once_rows_are_in(run, out, lambda: os.killpg(scheduler.pid, signal.SIGTERM), "its scheduler could go")
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                _kill(proc)
        log.close()
    assert run.returncode == 1, err
    assert "Traceback" not in err and "distributed.client" not in err, err
    assert f"cluster-test: lost the scheduler {address}" in err.splitlines(), err
    assert "tasks did not finish; run again with --resume" in err
    assert 0 < len(Store(out).done_tasks()) < 40


def test_a_terminals_ctrl_c_stops_a_local_campaign_with_one_line(tmp_path):
    """A terminal's Ctrl-C reaches its whole process group, the local workers too (audit D4: each
    printed Dask's tracebacks of its interrupted event loop, even with -q). The campaign's process
    stops them: its one line, exit status 1, the rows kept, nothing from the workers."""
    spec_path = _spec(tmp_path, groups=40, sleep=0.3, robots=(4,), noise=("bounded",))
    out = tmp_path / "out"
    run = _cli(spec_path, out, "--workers", "2", "--quiet", "--groups-per-task", "1")  # its own process group
    err = _stopped_once_rows_are_in(run, out, lambda: os.killpg(run.pid, signal.SIGINT), "it could be interrupted")
    assert run.returncode == 1, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert [line for line in err.splitlines() if not _DASK_LOG.match(line)] == [
        f"fuzzloc: stopped; the rows so far are kept in {out} (run again with --resume for the rest)"], err
    assert 0 < len(Store(out).done_tasks()) < 40


#: a line of Dask's logging: "2026-12-16 21:50:00,123 - distributed.core - WARNING - ..."
_DASK_LOG = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3} - (distributed|tornado|asyncio)[.\w]* - ")


def _worker_view(dask_worker):
    from fuzzloc.campaign import slots

    return dask_worker.state.nthreads, os.environ.get(slots.ENVIRON), dask_worker.batched_stream.interval


def test_local_cluster_settings_reach_workers_and_scheduler():
    # The local cluster's speed settings (docs/campaigns.md, Speed): if a Dask release renames what they
    # set, this fails instead of the campaign silently running slower.
    from distributed import Client

    from fuzzloc.campaign.batching import MESSAGE_SECONDS
    from fuzzloc.campaign.run import WORKER_THREADS, local_cluster

    with local_cluster(1, quiet=True) as cluster, Client(cluster) as client:
        assert list(client.run(_worker_view).values()) == [(WORKER_THREADS, "1", MESSAGE_SECONDS)]
        client.gather(client.map(time.sleep, [0.0, 0.0], pure=False))
        s = cluster.scheduler
        assert [b.interval for b in s.stream_comms.values()] == [MESSAGE_SECONDS]
        assert s.client_comms[client.id].interval == MESSAGE_SECONDS
        client.restart()  # a worker restarted (as after a death) is set up the same way
        assert list(client.run(_worker_view).values()) == [(WORKER_THREADS, "1", MESSAGE_SECONDS)]
        assert [b.interval for b in s.stream_comms.values()] == [MESSAGE_SECONDS]


def test_a_local_workers_lost_connection_is_not_logged_and_other_errors_are():
    """The filter a local worker's preload puts on Dask's worker log (campaign/interrupts.py): a record
    of a lost connection (an OSError, as Dask's CommClosedError) is dropped, any other kept."""
    import logging

    from distributed.comm.core import CommClosedError

    from fuzzloc.campaign.interrupts import QuietLostScheduler

    def record(exc):
        info = (type(exc), exc, None) if exc is not None else None
        return logging.LogRecord("distributed.worker", logging.ERROR, __file__, 1, "msg", None, info)

    f = QuietLostScheduler()
    assert not f.filter(record(CommClosedError("in <TCP (closed)>: Stream is closed")))
    assert f.filter(record(ValueError("a task's own error"))) and f.filter(record(None))
