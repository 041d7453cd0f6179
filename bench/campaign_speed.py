"""Campaign throughput on Dask: groups per second with 1 and 2 workers, and the cost of a task over a plain loop.

Usage: ``python -m bench.campaign_speed [GROUPS]`` prints the table (default 1000 groups).

A campaign of GROUPS simulated groups of 10 robots (azimuths and distances, bounded noise,
levels 0.2 and 0.5, fuzzloc only) is run three ways on this machine: a plain loop in one
process (``simulate`` then ``localize`` per group, what a hand-written script does), and
``fuzzloc.campaign`` on its LocalCluster (``fuzzloc.campaign.run.local_cluster``) of 1 and of 2 worker
processes, one thread each.
Every ``localize`` runs the compiled engine on 1 thread (``threads=1``), so that a worker is one
core. The workers load the engine before the clock starts; the campaign's time runs from
submitting the tasks to the last row written to Parquet (each task also scores its group, the
rows are written in batches, no report), and the cluster's start is reported apart. Each way
runs twice, in turn, and its best wall time is kept.
'Overhead per task' is the campaign's wall time per group on 1 worker over the loop's, minus 1.
'localize in the task' is the mean of the rows' ``seconds`` (the ``localize`` call inside the
workers): when it grows with 2 workers, the cores are shared with the client and scheduler.
'CPU ms / group' adds the CPU time of every process (the loop's; the workers', the client's and
the scheduler's), which other jobs on the machine do not inflate as much as the wall time.
"""

from __future__ import annotations

import sys
import tempfile
import time

import numpy as np

from fuzzloc.campaign import Spec, run_campaign
from fuzzloc.campaign.run import local_cluster
from fuzzloc.campaign.store import Store
from fuzzloc.campaign.task import make_group
from fuzzloc.engine.warm import warm
from fuzzloc.solve import localize

from .common import markdown_table

GROUPS, N, LEVELS, REPEAT = 1000, 10, (0.2, 0.5), 2


def spec(groups=GROUPS) -> Spec:
    return Spec(name="bench", groups=groups, levels=LEVELS, methods=("fuzzloc",), robots=(N,),
                measure=("azimuth,distance",), noise=("bounded",), drop=(0.0,))


def loop(s: Spec) -> dict:
    """The plain loop: simulate and localize every group in this process."""
    warm(verbose=False)
    tasks = s.tasks()
    t0, c0 = time.perf_counter(), time.process_time()
    for p in tasks:
        sc, _ = make_group(p)
        localize(sc, levels=p["levels"], threads=1)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"way": "plain loop (simulate + localize)", "workers": 1, "seconds": seconds, "cpu_s": cpu, "groups": len(tasks)}


def on_cluster(s: Spec, workers: int) -> dict:
    """The campaign on a LocalCluster of ``workers`` single-threaded processes."""
    from dask.distributed import Client

    t0 = time.perf_counter()
    with local_cluster(workers) as cluster, Client(cluster) as client, tempfile.TemporaryDirectory() as out:
        client.run(warm, verbose=False)
        started = time.perf_counter() - t0
        w0, t0, c0 = client.run(time.process_time), time.perf_counter(), time.process_time()
        summary = run_campaign(s, out, client=client, quiet=True, report=False)
        seconds, cpu = time.perf_counter() - t0, time.process_time() - c0  # this process: client and scheduler
        cpu += sum(v - w0[k] for k, v in client.run(time.process_time).items())  # and the workers
        rows = Store(out).read(["status", "seconds"])
    status = np.array(rows.column("status").to_pylist())
    if summary["computed"] != s.groups or len(status) != s.groups * len(LEVELS) or (status == "error").any():
        raise RuntimeError(f"the campaign did not compute every group: {summary}")
    inner = np.array(rows.column("seconds").to_pylist(), dtype=float)[:: len(LEVELS)]
    return {"way": "fuzzloc.campaign, LocalCluster", "workers": workers, "seconds": seconds, "cpu_s": cpu, "groups": s.groups,
            "cluster_start_s": started, "localize_in_task_s": float(inner.mean())}


def run(groups=GROUPS, repeat=REPEAT) -> dict:
    """The three ways, each ``repeat`` times in turn (the best wall time of each kept: other jobs
    on a shared machine only ever slow a run down)."""
    s = spec(groups)
    ways = (loop, lambda s: on_cluster(s, 1), lambda s: on_cluster(s, 2))
    runs = [[way(s) for way in ways] for _ in range(repeat)]
    rows = [min((r[k] for r in runs), key=lambda r: r["seconds"]) for k in range(len(ways))]
    base, one, two = rows
    for r in rows:
        r["groups_per_s"] = r["groups"] / r["seconds"]
        r["ms_per_group"] = 1e3 * r["seconds"] / r["groups"]
    return {"rows": rows, "groups": groups, "robots": N, "levels": list(LEVELS), "repeat": repeat,
            "speedup_2_workers": two["groups_per_s"] / one["groups_per_s"],
            "overhead_per_task": one["seconds"] / base["seconds"] - 1.0, "cpu_overhead_per_task": one["cpu_s"] / base["cpu_s"] - 1.0}


def markdown(d) -> str:
    table = markdown_table(
        ["way", "workers", "groups", "wall s", "groups / s", "ms / group", "CPU ms / group", "localize in the task ms",
         "cluster start s"],
        [[r["way"], r["workers"], r["groups"], f"{r['seconds']:.2f}", f"{r['groups_per_s']:.1f}", f"{r['ms_per_group']:.2f}",
          f"{1e3 * r['cpu_s'] / r['groups']:.2f}",
          f"{1e3 * r['localize_in_task_s']:.2f}" if "localize_in_task_s" in r else "",
          f"{r['cluster_start_s']:.1f}" if "cluster_start_s" in r else ""] for r in d["rows"]], align="lrrrrrrrr")
    return (table + f"\n\n2 workers against 1: {d['speedup_2_workers']:.2f}x the groups per second (target: at least 1.8x). "
            f"Overhead per task on 1 worker against the plain loop: {100 * d['overhead_per_task']:.1f} % of wall time (target: at "
            f"most 10 %), {100 * d['cpu_overhead_per_task']:.1f} % of CPU time (every process: workers, client and scheduler).")


if __name__ == "__main__":
    print(markdown(run(int(sys.argv[1]) if len(sys.argv) > 1 else GROUPS)))
