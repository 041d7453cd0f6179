"""The compiled contraction engine (numba): one fused forward-backward routine per relation
instance (``kernels``), outward rounding inside compiled code (``rounding``, ``arith``,
``reverse``), the tables of a problem (``problem``) and queue propagation over the levels
in parallel (``propagate``). :func:`contract_box` is its one entry point; the numpy engine
(:func:`fuzzloc.contractors.fixpoint` over ``fuzzloc.constraints``) is kept as the
reference it is tested against.
"""

from __future__ import annotations

import os

from .. import jit_cache  # noqa: F401 (first: numba's cache stamped before any njit here)
from ..arguments import check_callback
from ..contractors import DEFAULT_RTOL, FixpointInfo
from ..intervals import IntervalArray
from .nesting import settle, settle_run
from .parallel_warm import before_first_call
from .problem import POSE_KEYS, RELATIONS, build_problem
from .propagate import EMPTY, RUNNING, Propagation, _run_levels

__all__ = ["contract_box", "RELATIONS"]

#: contractions per level between two progress reports, in passes over the instances
_ROUND_PASSES = 4
#: the default number of threads, asked once (``os.cpu_count`` reads the system each time)
_CORES = os.cpu_count() or 1


def contract_box(constraints, pairs, box: dict, pose_matrices=(), rtol: float = DEFAULT_RTOL, max_sweeps: int = 1000,
                 progress=None, threads: int | None = None, group: int = 0):
    """Contract ``box`` (matrices in pair form ``(L, E)`` over ``pairs``, poses ``(L, n)``) to the
    fixed point of ``constraints`` and, with ``pose_matrices``, the pose relations.

    Each level (leading axis) is propagated on its own until no variable moves by more than
    ``rtol`` of its width, or for at most ``max_sweeps`` passes' worth of contractions. A
    level found empty is empty in every variable. With ``group`` > 0 the leading axis is groups of
    ``group`` levels in ascending order (nested cuts), and the threads take the highest first.
    Returns ``(box, FixpointInfo)``; the info's ``sweeps`` counts the contractions of the
    busiest level in passes over the instances.
    """
    check_callback(progress, "progress", "progress(sweep, box)")
    before_first_call(("engine",), _run_levels)  # a cold compile shared among the cores
    problem = build_problem(constraints, pairs, box, pose_matrices)
    lo, hi = problem.flatten(box)
    run = Propagation(problem, lo, hi, rtol, threads or _CORES, group)
    N = max(problem.instances, 1)
    limit = min(int(max_sweeps) * N, 2**62)  # the engine counts in int64
    if progress is None:  # one round: each level until its fixed point or its budget
        if limit > 0:  # (a level finished already is left as it is)
            run.run(limit)
    else:
        while not run.finished and run.contractions.max(initial=0) < limit:
            run.run(min(_ROUND_PASSES * N, limit))
            progress(run.sweeps, _unpack(problem, lo.copy(), hi.copy(), run.status == EMPTY))
    # the empty levels emptied, the others canonical, and the counts, in one compiled pass
    busiest, total, running = settle_run(lo, hi, run.state, EMPTY, RUNNING)
    info = FixpointInfo(sweeps=-(-busiest // N), converged=running == 0, seconds=run.seconds)
    info.contractions = total
    return _views(problem, lo, hi), info


def _unpack(problem, lo, hi, empty):
    """The box of the flat bounds ``lo``, ``hi`` (taken over, not copied), empty on the ``empty``
    levels, made canonical at once (one compiled pass); each variable's bounds a view of them."""
    settle(lo, hi, empty)
    return _views(problem, lo, hi)


def _views(problem, lo, hi):
    """The box whose variables' bounds are views of the canonical flat bounds ``lo``, ``hi``."""
    return {name: IntervalArray.wrap(l, h, check=False) for name, (l, h) in problem.unflatten(lo, hi).items()}
