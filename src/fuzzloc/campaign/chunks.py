"""The groups of a campaign dealt into Dask tasks, several small groups per task.

Dask's own work per task (its worker's state machine, the scheduler's transitions, the
messages) takes 0.85-1.5 ms of wall time here whatever the task does (``docs/campaigns.md``,
Speed), a fifth to a third of a group of 10 robots. A Dask task therefore computes several
consecutive groups of the campaign (:func:`fuzzloc.campaign.task.chunk_rows`), each still a
task of the campaign of its own: its own rows, its own error, its own place in a resume. The
price is the granularity: a worker that dies has its whole Dask task computed again, a Dask task
that kills workers (``KilledWorker``) gives each of its groups that error, and a campaign stopped
loses the groups of the Dask tasks still running, finished or not (a resume computes them).
"""

from __future__ import annotations

from ..outliers import MAX_VARIANTS, discard_sets
from . import noise

__all__ = ["deal", "work", "outlier_factor", "MAX_GROUPS_PER_TASK", "TASKS_PER_WORKER", "UNKNOWN_SLOTS"]

#: the most groups of 10 robots at 2 levels (:func:`work`) that one Dask task computes
MAX_GROUPS_PER_TASK = 16
#: at least this many Dask tasks per worker thread where there are groups enough, so that the
#: workers finish together (every task is handed out at the start)
TASKS_PER_WORKER = 8
#: the worker threads assumed of a scheduler that knows none yet (workers that join later get tasks)
UNKNOWN_SLOTS = 64


def work(p: dict) -> float:
    """A group's work in groups of 10 robots at 2 levels by one method: a dense group's triples
    grow as the cube of its robots, its contractions as its levels, and each method localizes it,
    as many times over as its outliers make variants (:func:`outlier_factor`)."""
    return (p["robots"] / 10) ** 3 * len(p["levels"]) / 2 * max(1, len(p.get("methods", ()))) * outlier_factor(p)


def outlier_factor(p: dict) -> float:
    """How many groups without outliers a group of the ``outlier:K`` noise costs: its ``C(M, K)``
    variants (``M`` measured entries, as simulated) are contracted together, at about a tenth of
    a group each (``python -m bench.outlier_work``: 10 robots, ``K = 1``, 180 variants, 14-19 times
    the time; 6 robots, ``K = 2``, 1770 variants, 174-190 times); 1 where they pass the limit of
    ``localize``, which refuses them at once."""
    kind, k = noise.parse(p.get("noise", "bounded"))
    if kind != "outlier":
        return 1.0
    n = p["robots"]
    measured = round(n * (n - 1) * (1 - p.get("drop", 0.0))) * len(p["measure"].split(","))
    count = discard_sets(measured, k)
    return 1.0 if count > MAX_VARIANTS else 1.0 + count / 10


def deal(todo: list, groups_per_task: int | None = None, slots: int = 1) -> list[list]:
    """The tasks ``todo`` (a campaign's task parameters) in Dask tasks, in order, each once.

    ``groups_per_task`` groups each; by default (None) as many as make about
    :data:`MAX_GROUPS_PER_TASK` groups of 10 robots at 2 levels of work (:func:`work`; a group
    of more work alone), and no more than leave :data:`TASKS_PER_WORKER` Dask tasks to each of
    ``slots`` worker threads.
    """
    if groups_per_task is None:
        most = max(1, min(MAX_GROUPS_PER_TASK, len(todo) // (TASKS_PER_WORKER * max(1, slots))))
        budget = float(MAX_GROUPS_PER_TASK)
    else:
        most, budget = groups_per_task, float("inf")
    out, part, part_work = [], [], 0.0
    for p in todo:
        w = work(p)
        if part and (len(part) >= most or part_work + w > budget):
            out.append(part)
            part, part_work = [], 0.0
        part.append(p)
        part_work += w
    if part:
        out.append(part)
    return out
