"""fuzzloc: guaranteed localization of groups of robots by fuzzy matrix contractors.

The public API, re-exported names only::

    import fuzzloc
    sc = fuzzloc.load_scenario("scenario.json")
    res = fuzzloc.contract(sc, constraints=("az", "dist", "azdist"), levels=(0.2, 0.4, 0.6, 0.8, 1.0))
    res.to_dict()
"""

from .contractors import Contractor, FunctionContractor, fixpoint, lift
from .fuzzy import FuzzyArray, crisp, from_cuts, gfn, interval_fn, tfn, trap
from .intervals import IntervalArray
from .io.motion import Motion, MotionError, load_motion, save_motion
from .result import Result
from .scenario import Scenario, ScenarioError, load_scenario, save_scenario
from .simulate import simulate
from .simulate_motion import simulate_motion
from .solve import CONSTRAINTS, contract, localize
from .track import track  # the function; the module stays importable as fuzzloc.track's home by `from fuzzloc.track import ...`
from .track_result import TrackResult
from .campaign import run_campaign  # dask and pyarrow are imported only when a campaign runs; fuzzloc.campaign is the package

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
    "track",
    "TrackResult",
    "run_campaign",
]
__version__ = "0.1.0"
