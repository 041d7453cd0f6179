"""The plan of a cold compile shared among processes: which compiled functions, with which
signatures, what each calls, what it cost where the plan was made, and which stages need it
(``engine``: the engine of still groups; ``solve``: ``localize`` and ``contract``; ``track``).

numba compiles one function at a time in a process (it holds a compiler lock), so a cold
compile of fuzzloc keeps one core busy for the whole of it. Its functions form a graph (a
kernel calls the interval arithmetic, the propagation calls the kernels), and functions
that do not call each other can be compiled at once in separate processes, each saving its
machine code to numba's cache, where the others (and every later process) load it. The
plan is what those processes need to know beforehand: numba learns a function's argument
types only by compiling its caller, so they are recorded from one cold compile
(``tools/make_compile_plan.py``) into ``compile_plan.json`` beside this module.

A plan only saves time: a function it names wrongly (renamed, other argument types) is
compiled by the call that needs it, as without a plan. ``stale`` says whether the compiled
modules changed since the plan was made, or it was made under another numba release.
"""

from __future__ import annotations

import heapq
import importlib
import json
import pkgutil
from pathlib import Path

import numba
from numba.core import types
from numba.core.dispatcher import Dispatcher

from .. import jit_cache

__all__ = ["PLAN_FILE", "encode_type", "decode_type", "dispatchers", "load", "current_stamp", "stale", "schedule", "order"]

PLAN_FILE = Path(__file__).with_name("compile_plan.json")

#: the packages whose modules hold fuzzloc's compiled functions
_PACKAGES = ("fuzzloc.engine", "fuzzloc.fuzzy")
_TYPES = {**vars(types), "literal": types.literal, "__builtins__": {}}


def encode_type(t) -> str:
    """A numba type as text that :func:`decode_type` reads back (its repr, but for literals
    and omitted arguments, whose reprs are not expressions)."""
    if isinstance(t, types.Literal):
        return f"literal({t.literal_value!r})"
    if isinstance(t, types.Omitted):
        return f"Omitted({t.value!r})"
    if isinstance(t, types.CPointer):
        return f"CPointer({encode_type(t.dtype)})"
    return repr(t)


def decode_type(text: str):
    """The numba type that :func:`encode_type` wrote as ``text``."""
    return eval(text, _TYPES)  # noqa: S307 (numba's type constructors and literals only)


def dispatchers() -> dict:
    """fuzzloc's compiled functions by name (``module:attribute``), each module of the compiled
    packages imported; a function bound to several names keeps the first in sorted order."""
    found, seen = {}, set()
    for package in _PACKAGES:
        root = importlib.import_module(package)
        names = sorted(m.name for m in pkgutil.iter_modules(root.__path__, package + "."))
        for module_name in [package, *names]:
            module = importlib.import_module(module_name)
            for attr, value in sorted(vars(module).items()):
                if isinstance(value, Dispatcher) and id(value) not in seen and value.py_func.__module__ == module_name:
                    seen.add(id(value))
                    found[f"{module_name}:{attr}"] = value
    return found


def current_stamp() -> str:
    """The stamp a plan of today's sources carries: the hash of the compiled modules that keys
    numba's cache of them (``jit_cache``), in hex."""
    return jit_cache.package_stamp(jit_cache.compiled_sources()).hex()


def stale(plan: dict) -> bool:
    """Whether the compiled modules changed since ``plan`` was recorded, or it was recorded under
    another numba release (its major and minor version: another release may type a call
    otherwise, and helpers would compile signatures that no call makes)."""
    return plan.get("stamp") != current_stamp() or _release(plan.get("numba")) != _release(numba.__version__)


def _release(version) -> str:
    """``"0.68"`` of ``"0.68.1"``."""
    return ".".join(str(version).split(".")[:2])


def load(path: Path = PLAN_FILE):
    """The plan at ``path``, or None where it is missing or unreadable; a function whose entry is
    not of the plan's form (the tool's) is left out."""
    try:
        plan = json.loads(Path(path).read_text())
        functions = plan["functions"]
        if not isinstance(functions, dict):
            return None
    except (OSError, ValueError, TypeError, KeyError):
        return None
    plan["functions"] = {name: spec for name, spec in functions.items() if _well_formed(spec)}
    return plan


def _well_formed(spec) -> bool:
    """Whether ``spec`` is a planned function as the tool writes it."""
    return (isinstance(spec, dict) and isinstance(spec.get("stages"), list) and all(isinstance(t, str) for t in spec["stages"])
            and isinstance(spec.get("cost"), (int, float)) and not isinstance(spec.get("cost"), bool)
            and isinstance(spec.get("callees"), list) and all(isinstance(c, str) for c in spec["callees"])
            and isinstance(spec.get("signatures"), list)
            and all(isinstance(sig, list) and all(isinstance(t, str) for t in sig) for sig in spec["signatures"]))


#: seconds a helper process takes to start compiling (a Python, numba and fuzzloc imported; measured
#: 0.6 s here): the calling process takes the first functions meanwhile, not waits for a helper's
HELPER_START_S = 0.6


def schedule(functions: dict, workers: int, helper_start: float = HELPER_START_S) -> list:
    """The functions (name -> ``{"cost", "callees"}``) dealt to ``workers`` processes, each list
    in the order its process compiles them: a function once its callees are compiled, the one
    with the longest chain of callers above it first, on the process free soonest (list
    scheduling over the measured costs; the first list's process, the caller, free at once, the
    others ``helper_start`` later). Callees outside ``functions`` are ignored."""
    return _list_schedule(functions, workers, helper_start)[0]


def order(functions: dict, workers: int, helper_start: float = HELPER_START_S) -> list:
    """All the functions in the order :func:`schedule` starts them, on whichever process: every
    function after its callees. The processes of a shared compile each take the next one ready
    (``parallel_warm.compile_part``), so the real costs, not the plan's, deal them."""
    start = _list_schedule(functions, workers, helper_start)[1]  # every function dealt, with its start
    return sorted(start, key=start.__getitem__)


def _list_schedule(functions, workers, helper_start):
    """:func:`schedule`'s lists, and each function's start ``(time, rank in the order dealt)``."""
    callees = {f: [c for c in spec.get("callees", ()) if c in functions and c != f] for f, spec in functions.items()}
    callers = {f: [] for f in functions}
    for f, cs in callees.items():
        for c in cs:
            callers[c].append(f)
    above = {}
    for f in _callers_first(callers):
        above[f] = functions[f].get("cost", 0.0) + max((above[p] for p in callers[f]), default=0.0)
    waiting = {f: len(cs) for f, cs in callees.items()}
    ready = [(-above[f], f) for f, n in waiting.items() if n == 0]
    heapq.heapify(ready)
    free_at, done_at, parts, starts = [0.0] + [helper_start] * (workers - 1), {}, [[] for _ in range(workers)], {}
    while ready:
        _, f = heapq.heappop(ready)
        w = min(range(workers), key=free_at.__getitem__)
        start = max([free_at[w]] + [done_at[c] for c in callees[f]])
        free_at[w] = done_at[f] = start + functions[f].get("cost", 0.0)
        starts[f] = (start, len(starts))
        parts[w].append(f)
        for p in callers[f]:
            waiting[p] -= 1
            if waiting[p] == 0:
                heapq.heappush(ready, (-above[p], p))
    return [part for part in parts if part], starts


def _callers_first(callers: dict) -> list:
    """The functions ordered so that every caller comes before its callees (the graph of calls
    has no cycles: numba compiles no recursion here)."""
    order, state = [], {}

    def visit(f):
        if state.get(f) == 2:
            return
        state[f] = 1
        for p in callers[f]:
            if state.get(p) != 1:
                visit(p)
        state[f] = 2
        order.append(f)

    for f in sorted(callers):
        visit(f)
    return order
