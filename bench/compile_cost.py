"""What the compiled engine costs to compile (first use after an install) and to load (every later process).

Usage: ``python -m bench.compile_cost [--top K]`` prints one JSON line.

Each step runs in its own process with ``NUMBA_CACHE_DIR`` set to one fresh temporary
directory (numba then keeps its cache there, not beside the sources; the project's own cache
is not touched). Steps 1-4 compile in one process (``FUZZLOC_COMPILE_WORKERS=1``: each function
compiled by the call that needs it), to see where the time goes:

1. cold: ``fuzzloc.engine.warm.warm()`` (the engine of still groups, every relation) compiles
   into the empty cache;
2. tracking: the tiny ``fuzzloc.localize`` and ``fuzzloc.track`` that ``fuzzloc warm`` (run by
   ``make demo`` / ``make test``; ``cli_setup.warm_calls``) runs after it compile the passes around a fixed
   point (initial cuts, nesting, dense results) and the tracking kernels (motion, shaving,
   outlier variants) on top of the engine now cached;
3. warm: ``python -m fuzzloc.engine.warm`` again, which loads everything from that cache;
4. first calls: what a user's first calls compile after that warm-up (nothing, if it covers them):
   ``contract`` and ``localize`` with every relation set, ``track`` with and without outliers,
   as a smoother, without restarts or shaving.

Steps 5 and 6 compile as a user's first run does, shared among the cores by the compile plan
(``engine/parallel_warm.py``: one process per core, at most 4), each into another empty cache:

5. shared engine: ``fuzzloc.engine.warm.warm()`` (what ``python -m fuzzloc.engine.warm`` runs), the whole process;
6. shared package: ``fuzzloc warm`` (``cli_setup.warm_calls``: the engine, the tiny
   ``localize`` and ``track``), the whole process.

Their CPU seconds count the helper processes too.

Each reports the whole process's wall and CPU (user + system) seconds and the seconds that
``warm`` measured (the engine alone); ``package_cpu_s`` is the CPU of the two compiling steps
(the whole package's cold compile). The compiling steps also listen to numba's compile events
(``numba:compile``, nested: each function's own time, its callees' excluded) and to its LLVM
lock (``numba:llvm_lock``: optimisation and machine code, attributed to the function being
compiled), so that the JSON names the functions that cost the most, and the project's functions
compiled more than once (``specialised``: one machine code per signature). ``compiles`` counts
every compilation (one per function and signature), ``numba_compiles`` and ``numba_s`` those of
numba's own implementations (``np.empty``, ``min``, sorts, ...: one per signature, compiled for
the project's functions that call them) and their own seconds. ``phases_cpu_s`` splits the
compiling thread's CPU inside the compilations into numba's own passes in Python (``numba``:
typing, lowering, inlining) and LLVM's function passes, module passes and machine code (timed
around numba's code library methods of those names).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]

#: the child of a compiling step: listens to numba's compile events, runs ``BODY``, prints JSON
CHILD = """
import json, resource, time
from numba.core import event as ev
own, llvm, stack, out, times, numba_own = {}, {}, [], {}, {}, set()
class Compile(ev.Listener):
    def on_start(self, e):
        f = e.data["dispatcher"].py_func
        stack.append([f.__module__.rsplit(".", 1)[-1] + "." + f.__name__, time.perf_counter(), 0.0])
        times[stack[-1][0]] = times.get(stack[-1][0], 0) + 1
        if not f.__module__.startswith("fuzzloc"):
            numba_own.add(stack[-1][0])
    def on_end(self, e):
        name, t0, inner = stack.pop()
        dt = time.perf_counter() - t0
        own[name] = own.get(name, 0.0) + dt - inner
        if stack:
            stack[-1][2] += dt
class Llvm(ev.Listener):
    def on_start(self, e):
        self.t0 = time.perf_counter()
    def on_end(self, e):
        key = stack[-1][0] if stack else "(no function)"
        llvm[key] = llvm.get(key, 0.0) + time.perf_counter() - self.t0
ev.register("numba:compile", Compile())
ev.register("numba:llvm_lock", Llvm())
# LLVM's phases on the compiling thread's CPU clock, around the code library's own steps
from numba.core import codegen as cg
phases = {"compile": 0.0, "function passes": 0.0, "module passes": 0.0, "machine code": 0.0}
def timed(cls, meth, phase):
    orig = getattr(cls, meth)
    def run(self, *a, **k):
        c0 = time.thread_time()
        try:
            return orig(self, *a, **k)
        finally:
            phases[phase] += time.thread_time() - c0
    setattr(cls, meth, run)
timed(cg.CPUCodeLibrary, "_optimize_functions", "function passes")
timed(cg.CPUCodeLibrary, "_optimize_final_module", "module passes")
timed(cg.JITCodeLibrary, "_finalize_specific", "machine code")
class Outer(ev.Listener):  # the thread's CPU inside the outermost compilations
    def on_start(self, e):
        if len(stack) == 1:
            self.c0 = time.thread_time()
    def on_end(self, e):
        if not stack:
            phases["compile"] += time.thread_time() - self.c0
ev.register("numba:compile", Outer())
t0 = time.perf_counter()
BODY
out["step_s"] = time.perf_counter() - t0
ru = resource.getrusage(resource.RUSAGE_SELF)
out.update(cpu_s=ru.ru_utime + ru.ru_stime, compiled=len(own), compile_s=sum(own.values()), llvm_s=sum(llvm.values()),
           functions=sorted(([k, own[k], llvm.get(k, 0.0)] for k in own), key=lambda r: -r[1]),
           specialised={k: c for k, c in sorted(times.items()) if c > 1 and k not in numba_own},
           compiles=sum(times.values()), numba_compiles=sum(times[k] for k in numba_own),
           numba_s=sum(own[k] for k in numba_own))
llvm_cpu = phases["function passes"] + phases["module passes"] + phases["machine code"]
out["phases_cpu_s"] = dict(phases, numba=phases.pop("compile") - llvm_cpu)
print(json.dumps(out))
"""

ENGINE = "from fuzzloc.engine.warm import warm\nout['engine_s'] = warm(verbose=False)"
TRACK = "from fuzzloc.cli_setup import warm_calls\nwarm_calls()"  # the engine loaded, then the tiny localize and track
#: a user's first calls after the warm-up (they should compile nothing)
FIRST = """import fuzzloc
from fuzzloc.simulate import simulate
for cs, meas in ((("az", "dist", "azdist"), ["azimuth", "distance"]), (("br", "dist", "brdist"), ["bearing", "distance"]),
                 (("az", "azloop", "dist"), ["azimuth", "distance"]), (("br", "brcos", "dist"), ["bearing", "distance"])):
    sc = simulate(6, seed=2, measure=meas, truth_level=0.5)
    fuzzloc.localize(sc, cs, levels=(0.2, 0.6, 1.0))
    fuzzloc.contract(sc, cs, levels=(0.2, 0.6, 1.0))
m = fuzzloc.simulate_motion(4, 6, 0.5, landmarks=2, seed=3, family="gfn")
for q in (0, 1, 2):
    fuzzloc.track(m, levels=[0.2, 0.6], window=3, outliers=q)
fuzzloc.track(m, levels=[0.2], window=None, restart=False, shave=False)"""


def _run(cmd, env) -> tuple[float, str]:
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:3])} failed:\n{p.stderr}")
    return wall, p.stdout


def _compiling(body, env, top) -> dict:
    wall, out = _run([sys.executable, "-c", CHILD.replace("BODY", body)], env)
    res = json.loads(out.strip().splitlines()[-1])
    res["process_s"] = wall
    res["functions"] = [{"function": f, "own_s": round(s, 3), "llvm_s": round(l, 3)} for f, s, l in res["functions"][:top]]
    return res


def _warm(env) -> dict:
    code = ("import resource, runpy, time\nt0 = time.perf_counter()\nfrom fuzzloc.engine.warm import warm\ns = warm(verbose=False)\n"
            "ru = resource.getrusage(resource.RUSAGE_SELF)\nprint(s, ru.ru_utime + ru.ru_stime)")
    wall, out = _run([sys.executable, "-c", code], env)
    engine, cpu = map(float, out.split())
    return {"process_s": wall, "cpu_s": cpu, "engine_s": engine}


SHARED = ("import resource, time\nt0 = time.perf_counter()\nfrom fuzzloc.engine.parallel_warm import workers_available\n"
          "BODY\nself, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)\n"
          "print(time.perf_counter() - t0, self.ru_utime + self.ru_stime + kids.ru_utime + kids.ru_stime, workers_available())")


def _shared(body) -> dict:
    """A cold compile shared among the cores, into an empty cache of its own: the whole process."""
    with tempfile.TemporaryDirectory(prefix="numba-cache-") as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        env.pop("FUZZLOC_COMPILE_WORKERS", None)
        wall, out = _run([sys.executable, "-c", SHARED.replace("BODY", body)], env)
        inside, cpu, workers = out.split()[-3:]
        return {"process_s": wall, "inside_s": float(inside), "cpu_s": float(cpu), "workers": int(workers),
                "cache_files": _files(tmp)}


def _files(tmp) -> int:
    return sum(1 for _ in pathlib.Path(tmp).rglob("*.nbc"))


def run(top: int = 12) -> dict:
    with tempfile.TemporaryDirectory(prefix="numba-cache-") as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp, FUZZLOC_COMPILE_WORKERS="1")
        load = os.getloadavg()[0]
        cold = _compiling(ENGINE, env, top)
        cold["cache_files"] = _files(tmp)
        track = _compiling(TRACK, env, top)
        track["cache_files"] = _files(tmp) - cold["cache_files"]
        warm = _warm(env)
        first = _compiling(FIRST, env, top)
    shared_engine = _shared("from fuzzloc.engine.warm import warm\nwarm(verbose=False)")
    shared_package = _shared("from fuzzloc.cli_setup import warm_calls\nwarm_calls()")
    # kept under the names the tables read (cold_process_s, ...), the details beside them
    return {"cold_process_s": cold["process_s"], "cold_engine_s": cold["engine_s"], "warm_process_s": warm["process_s"],
            "warm_engine_s": warm["engine_s"], "cache_files": cold["cache_files"], "load_before": load,
            "package_cpu_s": cold["cpu_s"] + track["cpu_s"], "cold": cold, "track": track, "warm": warm,
            "first_calls": {k: first[k] for k in ("compiled", "compile_s", "cpu_s", "process_s", "functions")},
            "shared_engine": shared_engine, "shared_package": shared_package}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=12, help="functions listed per compiling step")
    print(json.dumps(run(ap.parse_args(argv).top)))


if __name__ == "__main__":
    main()
