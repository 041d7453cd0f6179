"""Campaign throughput on Dask: groups per second with 1 and 2 workers, and the cost of a task over a plain loop.

Usage: ``python -m bench.campaign_speed [GROUPS]`` prints the table (default 1000 groups).

A campaign of GROUPS simulated groups of 10 robots (azimuths and distances, bounded noise,
levels 0.2 and 0.5, fuzzloc only) is run on this machine by ``fuzzloc.run_campaign`` on its
LocalCluster (``fuzzloc.campaign.run.local_cluster``) of 1 and of 2 worker processes (each
computing one group at a time, a second thread holding the next; a Dask task computes 16
consecutive groups, the default of ``fuzzloc.campaign.chunks``), and by plain loops doing the
same work per group as a task
(``fuzzloc.campaign.task.run_task``: simulate, localize, score): one loop in this process, and
two loops side by side in two processes (half the groups each), which keep the same 2 cores
busy as 2 workers. Every ``localize`` runs the compiled engine on 1 thread (``threads=1``), so
that a worker or a loop is one core. The workers and loops load the engine (and import the
campaign's modules) before the clock starts; the campaign's time runs from submitting the
tasks to the last row written to Parquet (the rows are written in batches, no report), and the
cluster's start is reported apart. Each way runs twice, in turn, and its best wall time is
kept, with the 1-minute load average before and after that run ('load').
'Overhead per task' is the campaign's wall time per group on 1 worker over the one loop's,
minus 1 (the issue's target); 'with 2 cores busy', 2 workers over the two loops side by side.
'CPU ms / group' adds the CPU time of every process of the way (the loops'; the workers' and
this process's, which holds the client, the scheduler and the workers' nannies), which other
jobs on the machine do not inflate as much as the wall time; it is split below into the
workers' task threads, their other threads (Dask's event loop) and this process. 'localize in the task' is the mean of
the rows' ``seconds`` (the ``localize`` call inside the workers). Dask's own cost per task is
measured apart, with as many tasks that do nothing, submitted and fetched the campaign's way.
"""

from __future__ import annotations

import multiprocessing
import sys
import tempfile
import time

import numpy as np
import psutil

from fuzzloc.campaign import Spec, run_campaign
from fuzzloc.campaign.rows import Rows
from fuzzloc.campaign.run import WORKER_THREADS, local_cluster
from fuzzloc.campaign.store import Store
from fuzzloc.campaign.task import run_task
from fuzzloc.engine.warm import warm

from .common import load_average, markdown_table

GROUPS, N, LEVELS, REPEAT = 1000, 10, (0.2, 0.5), 2


def spec(groups=GROUPS) -> Spec:
    return Spec(name="bench", groups=groups, levels=LEVELS, methods=("fuzzloc",), robots=(N,),
                measure=("azimuth,distance",), noise=("bounded",), drop=(0.0,))


def _cpu_s(procs) -> float:
    """CPU seconds so far of ``procs`` (psutil processes; one that ended counts 0)."""
    total = 0.0
    for p in procs:
        try:
            t = p.cpu_times()
        except psutil.NoSuchProcess:
            continue
        total += t.user + t.system
    return total


def _loop_part(tasks, barrier, out):
    """One plain loop over ``tasks``, started with the others at ``barrier``: (start, end, CPU s)."""
    warm(verbose=False)
    barrier.wait()
    t0, c0 = time.perf_counter(), time.process_time()
    for p in tasks:
        run_task(p)
    out.put((t0, time.perf_counter(), time.process_time() - c0))


def loop(s: Spec) -> dict:
    """The plain loop in this process: every group simulated, localized and scored as a task does."""
    warm(verbose=False)
    tasks = s.tasks()
    t0, c0 = time.perf_counter(), time.process_time()
    for p in tasks:
        run_task(p)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"way": "plain loop (simulate, localize, score)", "workers": 1, "seconds": seconds, "cpu_s": cpu,
            "groups": len(tasks)}


def loops(s: Spec, n: int = 2) -> dict:
    """``n`` plain loops side by side in processes of their own, each on its share of the groups."""
    ctx = multiprocessing.get_context("spawn")
    tasks, barrier, out = s.tasks(), ctx.Barrier(n), ctx.Queue()
    procs = [ctx.Process(target=_loop_part, args=(tasks[k::n], barrier, out)) for k in range(n)]
    for p in procs:
        p.start()
    parts = [out.get() for _ in procs]
    for p in procs:
        p.join()
    seconds = max(e for _, e, _ in parts) - min(b for b, _, _ in parts)
    return {"way": f"{n} plain loops side by side", "workers": n, "seconds": seconds, "cpu_s": sum(c for _, _, c in parts),
            "groups": len(tasks)}


def _task_thread_cpu_s() -> float:
    """CPU seconds so far of this worker's task threads (Dask's executor)."""
    import threading

    return sum(time.clock_gettime(time.pthread_getcpuclockid(t.ident)) for t in threading.enumerate()
               if "Dask-Default-Threads" in t.name)


def _split(procs, client) -> dict:
    """CPU seconds so far of this process (the client, the scheduler and the nannies of a
    LocalCluster), of the worker processes, and of the workers' task threads."""
    return {"client_scheduler": _cpu_s(procs[:1]), "workers": _cpu_s(procs[1:]),
            "task_threads": sum(client.run(_task_thread_cpu_s).values())}


def _worker_batches(dask_worker) -> int:
    return dask_worker.batched_stream.batch_count


def _scheduler_batches(dask_scheduler) -> int:
    return sum(b.batch_count for b in [*dask_scheduler.stream_comms.values(), *dask_scheduler.client_comms.values()])


def _messages(client) -> dict:
    """Batches of messages sent so far (each wakes its receiver's event loop): by the workers to the
    scheduler, and by the scheduler to the workers and clients."""
    return {"workers": sum(client.run(_worker_batches).values()), "scheduler": client.run_on_scheduler(_scheduler_batches)}


def on_cluster(s: Spec, workers: int) -> dict:
    """The campaign on a LocalCluster of ``workers`` processes."""
    from dask.distributed import Client

    t0 = time.perf_counter()
    with local_cluster(workers, quiet=True) as cluster, Client(cluster) as client, tempfile.TemporaryDirectory() as out:
        client.run(warm, verbose=False)
        client.gather(client.map(time.sleep, [0.0] * workers * WORKER_THREADS, pure=False))  # the task threads started
        # The workers import this module (and so the campaign's modules and pyarrow, 0.3 s of CPU) at its
        # first client.run, not in the campaign's CPU time: this process has them already.
        client.run(_task_thread_cpu_s)
        started = time.perf_counter() - t0
        me = psutil.Process()
        procs = [me] + me.children(recursive=True)  # the worker processes (their nannies run in this one)
        m0 = _messages(client)
        c0, t0 = _split(procs, client), time.perf_counter()
        summary = run_campaign(s, out, client=client, quiet=True, report=False)
        seconds, c1 = time.perf_counter() - t0, _split(procs, client)
        m1 = _messages(client)
        rows = Store(out).read(["status", "seconds"])
    status = np.array(rows.column("status").to_pylist())
    if summary["computed"] != s.groups or len(status) != s.groups * len(LEVELS) or (status == "error").any():
        raise RuntimeError(f"the campaign did not compute every group: {summary}")
    inner = np.array(rows.column("seconds").to_pylist(), dtype=float)[:: len(LEVELS)]
    split = {k: c1[k] - c0[k] for k in c0}
    return {"way": "fuzzloc.run_campaign, LocalCluster", "workers": workers, "seconds": seconds,
            "cpu_s": split["client_scheduler"] + split["workers"], "groups": s.groups,
            "cluster_start_s": started, "localize_in_task_s": float(inner.mean()), "cpu_split_s": split,
            "batches": {k: m1[k] - m0[k] for k in m0}}


def _nothing(ks: list) -> list:
    return [Rows(((k,),)) for k in ks]


def empty_tasks(n: int) -> dict:
    """Dask's own cost per task: ``n`` tasks that do nothing, submitted, fetched and released the
    campaign's way (:func:`fuzzloc.campaign.run._finished`) on a LocalCluster of 1 worker."""
    from dask.distributed import Client

    from fuzzloc.campaign.run import _finished

    with local_cluster(1, quiet=True) as cluster, Client(cluster) as client:
        client.gather(client.map(_nothing, [[0], [1]], pure=False))
        client.run(_task_thread_cpu_s)  # the imports of this module, as in on_cluster
        me = psutil.Process()
        procs = [me] + me.children(recursive=True)
        c0, t0 = _split(procs, client), time.perf_counter()
        params = {f"nothing-{k}": [k] for k in range(n)}
        futures = dict(zip(params, client.map(_nothing, list(params.values()), key=list(params), pure=False)))
        done = sum(1 for _ in _finished(client, futures, params))
        seconds, c1 = time.perf_counter() - t0, _split(procs, client)
    assert done == n
    return {"tasks": n, "seconds": seconds, "cpu_split_s": {k: c1[k] - c0[k] for k in c0}}


def _with_load(way, s) -> dict:
    before = load_average()
    return {**way(s), "load": (before, load_average())}


def run(groups=GROUPS, repeat=REPEAT) -> dict:
    """Every way, each ``repeat`` times in turn (the best wall time of each kept: other jobs on a
    shared machine only ever slow a run down)."""
    s = spec(groups)
    ways = (loop, lambda s: on_cluster(s, 1), lambda s: on_cluster(s, 2), loops)
    runs = [[_with_load(way, s) for way in ways] for _ in range(repeat)]
    best = [min((r[k] for r in runs), key=lambda r: r["seconds"]) for k in range(len(ways))]
    for r in best:
        r["groups_per_s"] = r["groups"] / r["seconds"]
        r["ms_per_group"] = 1e3 * r["seconds"] / r["groups"]
    base, one, two, base2 = best
    return {"rows": [base, one, two], "loops_2": base2, "empty_tasks": empty_tasks(groups), "groups": groups, "robots": N, "levels": list(LEVELS),
            "repeat": repeat, "speedup_2_workers": two["groups_per_s"] / one["groups_per_s"],
            "overhead_per_task": one["seconds"] / base["seconds"] - 1.0,
            "cpu_overhead_per_task": one["cpu_s"] / base["cpu_s"] - 1.0,
            "overhead_2_cores": two["seconds"] / base2["seconds"] - 1.0,
            "cpu_overhead_2_cores": two["cpu_s"] / base2["cpu_s"] - 1.0}


def markdown(d) -> str:
    rows = d["rows"] + ([d["loops_2"]] if "loops_2" in d else [])
    table = markdown_table(
        ["way", "workers", "groups", "wall s", "groups / s", "ms / group", "CPU ms / group", "localize in the task ms",
         "cluster start s", "load"],
        [[r["way"], r["workers"], r["groups"], f"{r['seconds']:.2f}", f"{r['groups_per_s']:.1f}", f"{r['ms_per_group']:.2f}",
          f"{1e3 * r['cpu_s'] / r['groups']:.2f}",
          f"{1e3 * r['localize_in_task_s']:.2f}" if "localize_in_task_s" in r else "",
          f"{r['cluster_start_s']:.1f}" if "cluster_start_s" in r else "",
          "{:.1f}-{:.1f}".format(*r["load"]) if "load" in r else ""] for r in rows], align="lrrrrrrrrl")
    split = markdown_table(
        ["workers", "task threads", "workers' other threads", "client, scheduler and nannies"],
        [[r["workers"]] + [f"{1e3 * v / r['groups']:.2f}" for v in (
            r["cpu_split_s"]["task_threads"], r["cpu_split_s"]["workers"] - r["cpu_split_s"]["task_threads"],
            r["cpu_split_s"]["client_scheduler"])] for r in d["rows"] if "cpu_split_s" in r],
        align="rrrr")
    batches = "".join(
        f" {r['workers']} worker{'s' if r['workers'] > 1 else ''}: {r['batches']['workers'] / r['groups']:.2f} from the workers, "
        f"{r['batches']['scheduler'] / r['groups']:.2f} from the scheduler;" for r in d["rows"] if "batches" in r)
    two_cores = (f" With 2 cores busy, 2 workers against 2 plain loops side by side: {100 * d['overhead_2_cores']:.1f} % of "
                 f"wall time, {100 * d['cpu_overhead_2_cores']:.1f} % of CPU time." if "overhead_2_cores" in d else "")
    return (table + f"\n\n2 workers against 1: {d['speedup_2_workers']:.2f}x the groups per second (target: at least 1.8x). "
            f"Overhead per task on 1 worker against the plain loop: {100 * d['overhead_per_task']:.1f} % of wall time (target: at "
            f"most 10 %), {100 * d['cpu_overhead_per_task']:.1f} % of CPU time (every process: workers, client, scheduler "
            "and nannies)." + two_cores
            + ("\n\nCPU ms per group of the campaign's processes:\n\n" + split if "cpu_split_s" in d["rows"][1] else "")
            + (f"\n\nBatches of Dask messages sent per group (each wakes an event loop):{batches[:-1]}." if batches else "")
            + (_empty_line(d["empty_tasks"]) if "empty_tasks" in d else ""))


def _empty_line(e) -> str:
    c = {k: 1e3 * v / e["tasks"] for k, v in e["cpu_split_s"].items()}
    return (f"\n\nDask's own cost per task, {e['tasks']} tasks that do nothing run the campaign's way on 1 worker: "
            f"{1e3 * e['seconds'] / e['tasks']:.2f} ms of wall time per task, CPU {c['workers']:.2f} ms in the worker "
            f"(its task thread {c['task_threads']:.2f}) and {c['client_scheduler']:.2f} ms in the client, scheduler and nanny.")


if __name__ == "__main__":
    print(markdown(run(int(sys.argv[1]) if len(sys.argv) > 1 else GROUPS)))
