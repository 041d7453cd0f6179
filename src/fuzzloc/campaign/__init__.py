"""Campaigns: thousands of simulated groups over a grid, localized and scored on Dask.

``spec`` (the TOML grid and its validation), ``noise`` (the noise models), ``task`` (one group:
simulate, every method, score), ``factor_graph`` (the GTSAM method), ``rows`` (a task's rows on
their way back), ``store`` (the Parquet rows), ``run`` (the cluster, progress, resume),
``report`` and ``figures`` (summary.md, index.html). Dask and pyarrow (``pip install
'fuzzloc[campaign]'``) are imported only when a campaign runs: ``import fuzzloc`` never imports
them. See ``docs/campaigns.md``.

The function is :func:`run_campaign` (also ``fuzzloc.run_campaign``); ``fuzzloc.campaign`` is
this package. Calling the package, ``fuzzloc.campaign(spec, out)``, the name of the function
before, still works with a ``DeprecationWarning``.
"""

from __future__ import annotations

import sys
import types
import warnings

from .errors import CampaignError
from .spec import Spec, SpecError, load_spec, parse_spec

__all__ = ["run_campaign", "Spec", "SpecError", "CampaignError", "load_spec", "parse_spec"]


def run_campaign(spec, out, workers: int | None = None, scheduler: str | None = None, resume: bool = False,
                 quiet: bool = False, threads: int = 1, **kw) -> dict:
    """Run the campaign ``spec`` into the directory ``out`` (rows, summary.md, index.html).

    Parameters
    ----------
    spec : str, path or Spec
        A TOML spec file (see ``docs/campaigns.md``) or a validated :class:`Spec`.
    out : str or path
        The campaign directory: ``results.parquet/`` (the rows), ``campaign.json`` (its
        settings), ``summary.md``, ``index.html`` and the figures.
    workers : int, optional
        Worker processes of the local cluster (default: the machine's cores); ignored with
        ``scheduler``.
    scheduler : str, optional
        The address of an existing Dask scheduler (``tcp://HOST:PORT``).
    resume : bool
        Compute only the tasks missing from ``out`` (which must hold the same settings), and
        those that failed (their rows replaced). Without it, a directory that already holds rows
        is refused.
    quiet : bool
        No progress on stderr.
    threads : int
        Levels the compiled engine contracts at once in each task (1: one task per core).
    **kw
        ``flush_seconds`` (rows written at least this often, default 1), ``report_seconds``
        (summary.md and index.html rewritten this often while running, default 30),
        ``report`` (False: no report), ``client`` (a ``dask.distributed.Client`` of the caller's
        to run on, left open; ``workers`` and ``scheduler`` are then ignored),
        ``groups_per_task`` (the groups each Dask task computes, each still a task of the
        campaign with its own rows; default: up to 16 groups of 10 robots at 2 levels of work,
        at least 8 Dask tasks per worker thread: :mod:`fuzzloc.campaign.chunks`; 1: a Dask task
        per group).

    Returns
    -------
    dict
        ``tasks`` (in the spec), ``already`` (in ``out`` before), ``computed`` (by this call),
        ``retried`` (of those computed, the tasks that had failed before: ``resume`` computes them
        again), ``failed`` (tasks with an error row), ``unfinished``, ``seconds`` and
        ``computed_tasks``.

    Raises
    ------
    SpecError
        A bad spec (one line: the spec, the key, the reason).
    CampaignError
        A directory of another campaign (or of other files), one another run is writing into,
        an unreachable scheduler, dask missing, a results or report file that cannot be read or
        written.
    TypeError, ValueError
        An option of the wrong type or range (before anything starts).
    """
    from .run import execute  # dask and pyarrow: only now

    return execute(spec, out, workers=workers, scheduler=scheduler, resume=resume, quiet=quiet, threads=threads, **kw)


class _Package(types.ModuleType):
    """This package, callable as the function it was shadowed by before (``fuzzloc.campaign(...)``)."""

    def __call__(self, *args, **kw):
        warnings.warn("fuzzloc.campaign(...) is deprecated: call fuzzloc.run_campaign(...)", DeprecationWarning,
                      stacklevel=2)
        return run_campaign(*args, **kw)


sys.modules[__name__].__class__ = _Package
