"""One campaign task, as a worker runs it: simulate a group, localize it by every method, score it.

:func:`run_task` takes the task's parameters only (a dict of :meth:`Spec.tasks`; nothing else
travels to a worker) and returns its rows, one per method and level (the columns of
:data:`fuzzloc.campaign.store.SCHEMA`); :func:`task_rows` returns them as a compact
:class:`~fuzzloc.campaign.rows.Rows`, and :func:`chunk_rows`, what a Dask task runs, those of
several tasks. It never raises: a method that fails gives rows with
``status = "error"`` and its message, a task that fails as a whole gives such rows for every
method. Everything is seeded by the task's ``seed``: the same parameters give the same rows
(but for ``seconds``).
"""

from __future__ import annotations

import time

import numpy as np

from ..names import STATUS_OK
from ..outliers import OutlierBudgetError
from ..simulate import simulate
from ..solve import localize
from . import factor_graph, noise, slots
from .rows import Rows

__all__ = ["run_task", "task_rows", "chunk_rows", "error_rows", "make_group", "GRID_COLUMNS"]

GRID_COLUMNS = ("robots", "measure", "noise", "drop")
_WARM = []  # this process has loaded the compiled engine
#: second word of the seed of the outlier draws (the simulator uses the seed's own streams)
_OUTLIER_STREAM = 1
_MAX_ERROR = 500


def make_group(p: dict):
    """The task's simulated group with its noise model applied, and its number of outliers."""
    sc = simulate(p["robots"], seed=p["seed"], measure=tuple(p["measure"].split(",")), truth_level=p["truth_level"],
                  angle_spread=p["angle_spread"], distance_spread=p["distance_spread"], drop=p["drop"])
    return noise.apply(sc, p["noise"], p["truth_level"], np.random.default_rng([p["seed"], _OUTLIER_STREAM]))


def _base(p: dict) -> dict:
    return {"task": p["task"], **{k: p[k] for k in GRID_COLUMNS}, "seed": p["seed"]}


def _message(exc: BaseException) -> str:
    text = " ".join(f"{type(exc).__name__}: {exc}".split())
    if isinstance(exc, OutlierBudgetError):  # its cure names options of localize, not of a campaign
        text = text.split(" (lower outliers")[0] + " (the default max_variants of localize: a smaller K, fewer robots or more drop)"
    return text if len(text) <= _MAX_ERROR else text[:_MAX_ERROR - 3] + "..."


def _row(p, method, level, status, **values):
    row = {**_base(p), "method": method, "level": float(level), "status": status, "truth_kept": None,
           "robots_inside": None, "mean_box_side": None, "seconds": None, "sweeps": None, "error": None}
    row.update(values)
    return row


def error_rows(p: dict, message: str, methods=None, status: str = "error") -> list[dict]:
    """The rows of a task (or of some of its methods) that did not run: ``status`` and ``message``."""
    return [_row(p, m, r, status, error=message) for m in (methods or p["methods"]) for r in p["levels"]]


def _fuzzloc(sc, p, outliers):
    """``localize`` on the task's levels, tolerating ``outliers``: ``(result, seconds)``."""
    if not _WARM:  # loading the engine (once per worker process) is no group's time
        from ..engine.warm import warm

        warm(verbose=False)
        _WARM.append(True)
    t0 = time.perf_counter()
    res = localize(sc, levels=p["levels"], outliers=outliers, threads=p["threads"])
    return res, time.perf_counter() - t0


def _fuzzloc_rows(p, res, seconds):
    """Scored by the result's own truth report: every pose in its box, and the robots inside."""
    kept = res.truth_kept()
    n, ref = len(res.truth.x), res.reference
    X, Y = res.poses["x"].cuts, res.poses["y"].cuts
    with np.errstate(invalid="ignore"):
        side = np.delete(0.5 * ((X.hi - X.lo) + (Y.hi - Y.lo)), ref, axis=1).mean(axis=1)
    rows = []
    for k, r in enumerate(res.levels):
        outside = np.setdiff1d(res.robots_outside(k), [ref])
        rows.append(_row(p, "fuzzloc", r, res.status[k], truth_kept=bool(kept[k]),
                         robots_inside=1.0 - len(outside) / max(n - 1, 1),
                         mean_box_side=None if res.status[k] == "empty" else float(side[k]),
                         seconds=seconds, sweeps=int(res.sweeps)))
    return rows


def _gtsam_rows(sc, p, res):
    """GTSAM from the midpoints of fuzzloc's boxes (``res``) at its lowest consistent level."""
    kind = "azimuth" if "azimuth" in p["measure"].split(",") else "bearing"
    if p["measure"] not in ("azimuth,distance", "bearing,distance"):
        return error_rows(p, f"skipped: the gtsam method takes azimuth,distance or bearing,distance, not {p['measure']}",
                          ["gtsam"], "skipped")
    ok = [k for k, s in enumerate(res.status) if s == STATUS_OK]
    at = ok[0] if ok else 0
    cols = [res.poses[c].cuts[at] for c in ("x", "y", "heading") if c in res.poses]
    with np.errstate(invalid="ignore"):  # -inf + inf of an unbounded box, replaced by 0
        init = np.stack([np.where(np.isfinite(c.hi - c.lo), 0.5 * (c.lo + c.hi), 0.0) for c in cols], axis=1)
    graph, values = (factor_graph.azimuth_graph if kind == "azimuth" else factor_graph.bearing_graph)(sc, init, res.reference)
    t0 = time.perf_counter()
    result, marginals, iterations = factor_graph.solve(graph, values)
    seconds = time.perf_counter() - t0
    mu, cov = factor_graph.positions(kind, result, marginals, sc.n)
    t = res.truth_in_frame()
    keep = np.arange(sc.n) != res.reference
    rows = []
    for r in p["levels"]:
        k = factor_graph.sigma_multiple(r, p["gtsam_sigmas"])
        inside = factor_graph.inside(mu, cov, np.stack([t["x"], t["y"]], axis=1), k)[keep]
        rows.append(_row(p, "gtsam", r, STATUS_OK, truth_kept=bool(inside.all()), robots_inside=float(inside.mean()),
                         mean_box_side=float(factor_graph.box_side(cov, k)[keep].mean()), seconds=seconds, sweeps=iterations))
    return rows


def _method_rows(method, fn, p):
    try:
        return fn()
    except Exception as exc:  # a method that fails is a row with its error; the task goes on
        return error_rows(p, _message(exc), [method])


def run_task(p: dict) -> list[dict]:
    """The rows of one task (see the module's doc); ``p["debug"]`` holds the test hooks."""
    try:
        debug = p.get("debug") or {}
        if debug.get("sleep"):
            time.sleep(debug["sleep"])
        if p["seed"] in debug.get("fail_seeds", ()):
            raise RuntimeError(f"made to fail by debug.fail_seeds (seed {p['seed']})")
        sc, outliers = make_group(p)
    except Exception as exc:  # the task as a whole failed: every method's rows carry the error
        return error_rows(p, _message(exc))
    runs = {}  # outliers tolerated -> (result, seconds), or the exception it raised

    def fuzzloc_run(k):
        if k not in runs:
            try:
                runs[k] = _fuzzloc(sc, p, k)
            except Exception as exc:  # kept: the other method that needs it is told the same
                runs[k] = exc
        if isinstance(runs[k], Exception):
            raise runs[k]
        return runs[k]

    def gtsam_start():
        """fuzzloc's result GTSAM starts from: the method's own, or without outliers if that one failed."""
        try:
            return fuzzloc_run(outliers)[0]
        except Exception:
            if not outliers:
                raise
            return fuzzloc_run(0)[0]

    rows = []
    for method in p["methods"]:
        if method == "fuzzloc":
            rows += _method_rows(method, lambda: _fuzzloc_rows(p, *fuzzloc_run(outliers)), p)
        elif method == "gtsam":
            reason = factor_graph.unavailable()
            rows += (error_rows(p, f"skipped: {reason}", ["gtsam"], "skipped") if reason
                     else _method_rows(method, lambda: _gtsam_rows(sc, p, gtsam_start()), p))
    return rows


def task_rows(p: dict) -> Rows:
    """:func:`run_task`'s rows as :class:`~fuzzloc.campaign.rows.Rows` (:func:`chunk_rows` of one task).

    Computed under the worker's :func:`~fuzzloc.campaign.slots.gate` when it has one: a task
    handed to a spare thread waits there for the group before it to end.
    """
    return chunk_rows([p])[0]


def chunk_rows(ps: list) -> list:
    """:func:`task_rows` of each task of ``ps`` in turn (one list of
    :class:`~fuzzloc.campaign.rows.Rows` per Dask task: :mod:`fuzzloc.campaign.chunks`), under
    the worker's gate once for all of them; a task that raises is its own error rows, the others
    go on."""
    try:
        gate = slots.gate()
    except ValueError as exc:
        return [Rows.of(error_rows(p, _message(exc))) for p in ps]
    if gate is None:
        return [_own_rows(p) for p in ps]
    with gate:
        return [_own_rows(p) for p in ps]


def _own_rows(p: dict) -> Rows:
    try:
        return Rows.of(run_task(p))
    except Exception as exc:  # run_task handles its own; this is what escapes it (building the rows)
        return Rows.of(error_rows(p, _message(exc)))
