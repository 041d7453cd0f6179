"""A cold compile shared among processes, one per core, by the plan of ``compile_plan``.

:func:`compile_ahead` shares the planned functions of the asked stages between the calling process
and helper processes (:func:`_helper_main`, one Python each): all of them go through one list,
callees first, and each takes the next function whose callees are in numba's cache (compiled by
itself or loaded from what another saved) and that no other took, so none idles while work is
ready. The caller then makes its usual calls, which load it all.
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
import shutil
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


def compile_part(names, plan: dict, registry: dict, others_alive=lambda: True, go_on=lambda: True, claims=None) -> int:
    """Compile the planned functions ``names``, each once its planned callees are in numba's cache
    (compiled here, or saved by another process); returns how many signatures compiled here.

    The first function of ``names`` that is ready is compiled next, so a process never idles
    while another compiles a callee it waits for and something else could be compiled. With
    ``claims`` (a folder all the processes share), a function is compiled by the one process that
    claims it first (a file created there), so the processes can all be given every function,
    in one order: each takes the next one ready that no other took. Where nothing is ready, the
    process waits while ``others_alive()`` and for a little longer than the awaited callee should
    take (:data:`_PATIENCE_S` plus three times its planned cost); after one wait in vain (a process
    that died, a plan naming a signature no call makes), it waits no more and compiles the rest in
    order, each with what it needs. It stops before a function once ``go_on()`` is false."""
    functions, todo, done, patient = plan["functions"], [n for n in names if registry.get(n) is not None], 0, True
    ready, deadline = set(), {}  # callees seen in the cache; when the wait for each ends
    while todo and go_on():
        if claims is not None:
            todo = [n for n in todo if not os.path.exists(_claim_path(claims, n))]
        pick, awaited = _next_ready(todo, functions, registry, ready) if patient else (todo[0] if todo else None, None)
        if pick is None:
            if awaited is None:
                break
            limit = deadline.setdefault(awaited, time.monotonic() + _PATIENCE_S + 3.0 * functions[awaited].get("cost", 0.0))
            if time.monotonic() < limit and others_alive():
                time.sleep(_POLL_S)
            else:
                patient = False
            continue
        todo.remove(pick)
        if claims is not None and not _claim(claims, pick):
            continue
        for sig in _signatures(functions.get(pick, {})):
            try:
                registry[pick].compile(sig)
                done += 1
            except Exception:  # a stale plan: the call that needs this function compiles it
                pass
        ready.add(pick)
    return done


#: how often a process that waits for a callee looks again (each look reads the awaited functions' cache indexes)
_POLL_S = 0.01


def _next_ready(todo, functions, registry, ready):
    """The first of ``todo`` whose planned callees are all in ``ready`` or in numba's cache (those
    found there join ``ready``), or None and the first callee still awaited (None: nothing to wait for)."""
    awaited, looked = None, {}
    for name in todo:
        pending = None
        for callee in functions.get(name, {}).get("callees", ()):
            other = registry.get(callee)
            if callee in ready or other is None or callee not in functions:
                continue
            if callee not in looked:
                looked[callee] = _in_cache(other, _signatures(functions[callee]))
                if looked[callee]:
                    ready.add(callee)
            if not looked[callee]:
                pending = callee
                break
        if pending is None:
            return name, None
        awaited = awaited or pending
    return None, awaited


def _claim_path(claims, name) -> str:
    return os.path.join(claims, name.replace(":", "--"))


def _claim(claims, name) -> bool:
    """Whether this process claimed ``name`` (no other had: the file is created atomically)."""
    try:
        os.close(os.open(_claim_path(claims, name), os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        return True
    except FileExistsError:
        return False
    except OSError:  # a folder gone or unwritable: compile it here (at worst twice, never not at all)
        return True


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
    names = compile_plan.order(chosen, workers)  # every process takes the next one ready that none took
    started, interrupted = [], True
    try:
        claims = tempfile.mkdtemp(prefix="fuzzloc-compile-")
    except OSError:  # no temporary folder to share the claims in: each call compiles what it needs, alone
        return 0
    try:
        for _ in range(workers - 1 if _can_start_helpers() else 0):  # each counted as it starts: an interrupt kills it
            helper = _start_helper(names, plan_file, claims)
            if helper is not None:
                started.append(helper)
        compile_part(names, plan, registry, lambda: any(h.poll() is None for h in started), claims=claims)
        interrupted = False
    except BaseException:  # Ctrl-C, or a failure of this process: no helper goes on without it
        for helper in started:
            helper.kill()
        raise
    finally:
        for helper in started:
            helper.wait()
        _ended(started, report=not interrupted)
        shutil.rmtree(claims, ignore_errors=True)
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
                             "10-60 s ('fuzzloc warm' does it ahead); later processes load it in about a second", what)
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


def _start_helper(names, plan_file, claims):
    """A helper process compiling ``names`` (those it claims first in the folder ``claims``), or None
    where it cannot start. It imports this very fuzzloc, and saves to numba's cache where this
    process does (``numba.config.CACHE_DIR``, which a program may have set itself, or the same
    environment)."""
    from numba.core import config

    root = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ, NUMBA_CACHE_DIR=config.CACHE_DIR) if config.CACHE_DIR else None
    try:
        log = tempfile.TemporaryFile()  # its error output, read should it fail (a pipe could fill and stall it)
    except OSError:
        return None
    try:
        helper = subprocess.Popen([sys.executable, "-c", _HELPER, root, str(os.getpid()), str(plan_file), json.dumps(names),
                                   claims],
                                  env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log)
    except OSError:
        log.close()
        return None
    helper.log = log
    return helper


def _helper_main(argv) -> int:
    """A helper: ``CALLER_PID PLAN_FILE NAMES [CLAIMS]`` (a JSON list, and the folder of claims shared
    with the caller: :func:`compile_part`), compiled while the process that started it lives (an
    orphan stops at its next function)."""
    parent = int(argv[0])
    alive = lambda: os.getppid() == parent  # noqa: E731
    plan, names = compile_plan.load(argv[1]), json.loads(argv[2])
    if not alive():
        return 1
    if plan is None:
        print(f"the compile plan {argv[1]} is missing or unreadable", file=sys.stderr)
        return 1
    compile_part(names, plan, compile_plan.dispatchers(), alive, alive, claims=argv[3] if len(argv) > 3 else None)
    return 0


if __name__ == "__main__":  # python -m fuzzloc.engine.parallel_warm CALLER_PID PLAN_FILE NAMES [CLAIMS]
    sys.exit(_helper_main(sys.argv[1:]))
