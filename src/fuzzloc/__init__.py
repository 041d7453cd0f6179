"""fuzzloc: guaranteed localization of groups of robots by fuzzy matrix contractors.

The public API, re-exported names only::

    import fuzzloc
    sc = fuzzloc.load_scenario("scenario.json")
    res = fuzzloc.contract(sc, constraints=("az", "dist", "azdist"), levels=(0.2, 0.4, 0.6, 0.8, 1.0))
    res.to_dict()
"""

import sys as _sys
import types as _types


def _numba_beside_a_coverage_folder():
    """numba imports ``coverage`` where it can, and fails on a plain folder of that name on the
    path, a namespace package (a campaign's ``--out coverage`` in the working folder did it: every
    Python started there crashed inside numba). Such a folder is no coverage tool: there numba is
    imported with ``coverage`` unimportable, and the name given back afterwards."""
    import importlib.util

    spec = importlib.util.find_spec("coverage")
    if spec is None or spec.origin is not None or "coverage" in _sys.modules:  # none, a module, or imported
        return
    _sys.modules["coverage"] = None  # `import coverage` raises ImportError while numba reads it
    try:
        import numba  # noqa: F401
    finally:
        del _sys.modules["coverage"]


_numba_beside_a_coverage_folder()

from .contractors import Contractor, FunctionContractor, fixpoint, lift
from .fuzzy import FuzzyArray, crisp, from_cuts, gfn, interval_fn, tfn, trap
from .intervals import IntervalArray
from .result_file import ResultError, load_result
from .result import Result
from .scenario import Scenario, ScenarioError
from .scenario_read import load_scenario
from .scenario_write import save_scenario
from .simulate import simulate
from .solve import CONSTRAINTS, contract, localize
from .track_result import TrackResult

# Imported on first use (PEP 562), so that `import fuzzloc` and a command that does not
# need them skip their modules: motion files, campaigns (fuzzloc.campaign is the package;
# dask and pyarrow only when one runs), and below, tracking (the compiled tracking engine).
_MOTION = ("Motion", "MotionError", "load_motion", "save_motion")


def __getattr__(name):
    if name in _MOTION:
        from . import io

        globals().update({k: getattr(io, k) for k in _MOTION})
    elif name in ("run_campaign", "campaign"):
        from .campaign import run_campaign  # the import binds the package fuzzloc.campaign here

        globals()["run_campaign"] = run_campaign
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return globals()[name]


def __dir__():
    return sorted(set(globals()) | set(__all__))


def _track():
    from .track import track

    return track


def _simulate_motion():
    from .simulate_motion import simulate_motion

    return simulate_motion


class _Function:
    """A function of the package imported on first use from the submodule of the same name.

    Importing that submodule binds the module to the package's name: the function stays;
    any other value assigned (a test's stand-in) replaces it.
    """

    def __init__(self, load):
        self.load = load

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, package, owner=None):
        if package is None:
            return self
        value = package.__dict__.get(self.name)
        return self.load() if value is None or isinstance(value, _types.ModuleType) else value

    def __set__(self, package, value):
        package.__dict__[self.name] = value

    def __delete__(self, package):
        package.__dict__.pop(self.name, None)


class _Package(_types.ModuleType):
    """This package: ``fuzzloc.track`` and ``fuzzloc.simulate_motion`` are the functions,
    though it holds modules of the same names (and tracking imports the compiled engine)."""

    track = _Function(_track)
    simulate_motion = _Function(_simulate_motion)


_sys.modules[__name__].__class__ = _Package

__all__ = [
    "IntervalArray",
    "FuzzyArray",
    "tfn",
    "gfn",
    "trap",
    "crisp",
    "interval_fn",
    "from_cuts",
    "Contractor",
    "FunctionContractor",
    "fixpoint",
    "lift",
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "save_scenario",
    "simulate",
    "simulate_motion",
    "Motion",
    "MotionError",
    "load_motion",
    "save_motion",
    "contract",
    "localize",
    "CONSTRAINTS",
    "Result",
    "ResultError",
    "load_result",
    "track",
    "TrackResult",
    "run_campaign",
]
__version__ = "0.1.0"
