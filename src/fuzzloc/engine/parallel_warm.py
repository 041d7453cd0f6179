"""A cold compile shared among processes, one per core, by the plan of ``compile_plan``.

:func:`compile_ahead` deals the planned functions of the asked stages to the calling process
and to helper processes (:func:`_helper_main`, one Python each), which compile their
share into numba's cache, each function once its callees are there (compiled by itself or
loaded from what another saved). The caller then makes its usual calls, which load it all.
Nothing depends on the plan being right or the helpers succeeding: whatever is not in the
cache by then is compiled by the call that needs it, as without them.

``FUZZLOC_COMPILE_WORKERS`` sets the number of processes (``1``: no plan, each function
compiled by the call that needs it, in the calling process); by default one per core
available, at most :data:`MAX_WORKERS`.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from numba.core import types

from .. import jit_cache
from . import compile_plan

__all__ = ["compile_ahead", "before_first_call", "compile_part", "workers_available", "tell_cold_compiles", "MAX_WORKERS"]

#: more processes than this gain little: each compiles numba's own helpers again
MAX_WORKERS = 4
#: how long a process waits for another's callee, beyond three times its planned cost, before
#: compiling it itself
_PATIENCE_S = 2.0

_log = logging.getLogger(__name__)


def workers_available() -> int:
    """``FUZZLOC_COMPILE_WORKERS`` if set (at least 1, at most the machine's cores), else the
    cores this process may use (its CPU affinity, and a container's CPU quota), at most
    :data:`MAX_WORKERS`."""
    cores = os.cpu_count() or 1
    asked = os.environ.get("FUZZLOC_COMPILE_WORKERS", "").strip()
    if asked:
        try:
            return max(1, min(int(asked), cores))
        except ValueError:
            return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        pass
    return max(1, min(cores, _cpu_quota() or cores, MAX_WORKERS))


def _cpu_quota(root: str = "/sys/fs/cgroup"):
    """The CPUs a Linux container's quota allows this process (cgroup v2 ``cpu.max``, or v1
    ``cpu.cfs_quota_us`` over ``cpu.cfs_period_us``), rounded down; None where there is none."""
    for quota_file, period_file in ((f"{root}/cpu.max", None),
                                    (f"{root}/cpu/cpu.cfs_quota_us", f"{root}/cpu/cpu.cfs_period_us")):
        try:
            fields = Path(quota_file).read_text().split()
            quota, period = fields[0], (fields[1] if period_file is None else Path(period_file).read_text().strip())
            if quota in ("max", "-1"):
                return None
            return max(1, int(int(quota) // int(period)))
        except (OSError, ValueError, IndexError, ZeroDivisionError):
            continue
    return None


def _signatures(spec: dict) -> list:
    """The argument types of a planned function's signatures (those that no longer decode left out)."""
    out = []
    for texts in spec.get("signatures", ()):
        try:
            sig = tuple(compile_plan.decode_type(t) for t in texts)
        except Exception:  # a plan from another numba: that signature is compiled when called
            continue
        if all(isinstance(t, types.Type) for t in sig):
            out.append(sig)
    return out


def _in_cache(dispatcher, sigs) -> bool:
    """Whether this process holds, or numba's cache saved, machine code of ``dispatcher`` for every
    one of ``sigs``. True where numba's cache index cannot be read (nothing to wait for)."""
    if all(sig in dispatcher.overloads for sig in sigs):
        return True
    saved = jit_cache.saved_signatures(dispatcher)
    return saved is None or all(sig in saved for sig in sigs)


def compile_part(names, plan: dict, registry: dict, others_alive=lambda: True, go_on=lambda: True) -> int:
    """Compile the planned functions ``names`` in order, each after its planned callees are in
    numba's cache; returns how many compiled. A callee is waited for while ``others_alive()``
    and for a little longer than it should take (:data:`_PATIENCE_S` plus three times its
    planned cost); after one wait in vain (a process that died, a plan naming a signature no
    call makes), this process waits no more and compiles what it needs itself. It stops before a
    function once ``go_on()`` is false."""
    functions, done, patient = plan["functions"], 0, True
    for name in names:
        dispatcher, spec = registry.get(name), functions.get(name, {})
        if not go_on():
            break
        if dispatcher is None:
            continue
        for callee in spec.get("callees", ()) if patient else ():
            other = registry.get(callee)
            if other is not None and callee in functions:
                limit = time.monotonic() + _PATIENCE_S + 3.0 * functions[callee].get("cost", 0.0)
                sigs = _signatures(functions[callee])
                while not _in_cache(other, sigs):
                    if not (time.monotonic() < limit and others_alive()):
                        patient = False
                        break
                    time.sleep(0.005)
        for sig in _signatures(spec):
            try:
                dispatcher.compile(sig)
                done += 1
            except Exception:  # a stale plan: the call that needs this function compiles it
                pass
    return done


def _planned(stages, plan):
    """The plan's functions of ``stages`` and every function they call, those numba's cache does
    not hold yet; and every compiled function by name."""
    registry, functions = compile_plan.dispatchers(), plan["functions"]
    todo = [name for name, spec in functions.items() if set(spec["stages"]) & set(stages)]
    wanted = set(todo)
    while todo:
        for callee in functions[todo.pop()]["callees"]:
            if callee in functions and callee not in wanted:
                wanted.add(callee)
                todo.append(callee)
    chosen = {name: functions[name] for name in sorted(wanted)
              if name in registry and not _in_cache(registry[name], _signatures(functions[name]))}
    return chosen, registry


def compile_ahead(stages=("engine",), workers: int | None = None, plan_file=compile_plan.PLAN_FILE) -> int:
    """Compile the planned functions of ``stages`` that numba's cache does not hold yet, shared
    among ``workers`` processes (:func:`workers_available` by default); returns the number of
    processes that took part (0: nothing to compile, no plan or a stale one, or one process
    asked)."""
    workers = workers or workers_available()
    plan = compile_plan.load(plan_file) if workers > 1 else None
    if plan is None or compile_plan.stale(plan):  # a plan of other sources could only cost time
        return 0
    chosen, registry = _planned(stages, plan)
    if not chosen:
        return 0
    parts = compile_plan.schedule(chosen, workers)
    started, mine, interrupted = [], parts[0], True
    try:
        failed, can_start = [], _can_start_helpers()
        for part in parts[1:]:  # each one counted as it starts: an interrupt kills those started
            helper = _start_helper(part, plan_file) if can_start else None
            if helper is None:
                failed.append(part)
            else:
                started.append(helper)
        if failed:  # a helper did not start: its share too, callees first
            mine = compile_plan.schedule({name: chosen[name] for name in set(mine).union(*failed)}, 1)[0]
        compile_part(mine, plan, registry, lambda: any(h.poll() is None for h in started))
        interrupted = False
    except BaseException:  # Ctrl-C, or a failure of this process: no helper goes on without it
        for helper in started:
            helper.kill()
        raise
    finally:
        for helper in started:
            helper.wait()
        _ended(started, report=not interrupted)
    return 1 + len(started)


def _ended(helpers, report: bool) -> None:
    """Close the helpers' error outputs; with ``report``, a warning (``logging``) for each helper
    that did not end well, with the last line of its error output: only time was lost (its share
    was compiled by the calls that needed it)."""
    for helper in helpers:
        log = getattr(helper, "log", None)
        lines = []
        if log is not None:
            log.seek(0)
            lines = log.read().decode(errors="replace").strip().splitlines()
            log.close()
        if report and helper.returncode:
            _log.warning("a helper compiling fuzzloc ahead (pid %s) ended with status %s%s; the calls that needed its share "
                         "compiled it, only time was lost", helper.pid, helper.returncode, f": {lines[-1]}" if lines else "")


_first_calls, _first_lock = set(), threading.Lock()
#: what each stage compiles, in a cold compile's notice
_STAGE_WORDS = {"engine": "the engine", "solve": "the engine and the passes around it", "track": "the tracking kernels",
                "gauss": "the cuts of Gaussian numbers"}
_tell = [True]


def tell_cold_compiles(on: bool) -> None:
    """Whether a process's first call that compiles (a cold cache) says so: one line through
    ``logging`` (logger ``fuzzloc.engine.parallel_warm``, a warning: shown on stderr where logging
    is not set up); the command line turns it off and says it its own way."""
    _tell[0] = bool(on)


def before_first_call(stages, probe) -> None:
    """On a process's first call of a part of the package (once per ``stages``): when numba's
    cache does not hold ``probe`` (the part's top function), a cold compile: say so
    (:func:`tell_cold_compiles`), and share it among the cores (:func:`compile_ahead`) before the
    call compiles it alone."""
    with _first_lock:
        if stages in _first_calls:
            return
        _first_calls.add(stages)
        if jit_cache.cached(probe) is False:
            if _tell[0]:
                what = " and ".join(_STAGE_WORDS.get(s, s) for s in stages)
                _log.warning("fuzzloc: compiling %s for this machine into numba's cache: once after an install, "
                             "15-60 s ('fuzzloc warm' does it ahead); later processes load it in about a second", what)
            compile_ahead(stages)


def _can_start_helpers() -> bool:
    """Whether ``sys.executable`` is a Python interpreter to start helpers with (not an
    application that embeds Python, nor a frozen program)."""
    exe = os.path.basename(sys.executable or "").lower()
    return exe.startswith("python") and not getattr(sys, "frozen", False)


#: a helper's program: no module of the working folder (``-c`` puts it first on the path), this
#: very fuzzloc (the folder holding it, put first only where another, or none, would be found),
#: then its share of the plan
_HELPER = ("import sys\n"
           "if sys.path and sys.path[0] in ('', '.'):\n"
           "    del sys.path[0]\n"
           "import importlib.util, os\n"
           "root = sys.argv[1]\n"
           "spec = importlib.util.find_spec('fuzzloc')\n"
           "if spec is None or os.path.dirname(os.path.dirname(os.path.realpath(spec.origin))) != root:\n"
           "    sys.path.insert(0, root)\n"
           "from fuzzloc.engine.parallel_warm import _helper_main\n"
           "sys.exit(_helper_main(sys.argv[2:]))\n")


def _start_helper(names, plan_file):
    """A helper process compiling ``names``, or None where it cannot start. It imports this very
    fuzzloc, and saves to numba's cache where this process does (``numba.config.CACHE_DIR``, which
    a program may have set itself, or the same environment)."""
    from numba.core import config

    root = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ, NUMBA_CACHE_DIR=config.CACHE_DIR) if config.CACHE_DIR else None
    log = tempfile.TemporaryFile()  # its error output, read should it fail (a pipe could fill and stall it)
    try:
        helper = subprocess.Popen([sys.executable, "-c", _HELPER, root, str(os.getpid()), str(plan_file), json.dumps(names)],
                                  env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log)
    except OSError:
        log.close()
        return None
    helper.log = log
    return helper


def _helper_main(argv) -> int:
    """A helper: ``CALLER_PID PLAN_FILE NAMES`` (a JSON list), compiled in that order while the
    process that started it lives (an orphan stops at its next function)."""
    parent = int(argv[0])
    alive = lambda: os.getppid() == parent  # noqa: E731
    plan, names = compile_plan.load(argv[1]), json.loads(argv[2])
    if not alive():
        return 1
    if plan is None:
        print(f"the compile plan {argv[1]} is missing or unreadable", file=sys.stderr)
        return 1
    compile_part(names, plan, compile_plan.dispatchers(), alive, alive)
    return 0


if __name__ == "__main__":  # python -m fuzzloc.engine.parallel_warm CALLER_PID PLAN_FILE NAMES
    sys.exit(_helper_main(sys.argv[1:]))
