"""Where numba's own time goes in a cold compile of the still engine: its passes and its wrappers.

Usage: ``NUMBA_CACHE_DIR=$(mktemp -d) FUZZLOC_COMPILE_WORKERS=1 python -m bench.compile_passes``
(an empty cache, one process). Prints the compiling thread's CPU seconds of
``fuzzloc.engine.warm.warm()``, each numba pass's own CPU (the compilations it set off, of the
callees, counted in theirs), and inside the lowering: the CPython and C-function wrappers
numba makes for every function, and LLVM's function passes, module passes and machine code.
"""

from __future__ import annotations

import time


def _timed(cls, name, acc, key=None):
    orig = getattr(cls, name)

    def run(self, *a, **k):
        t0 = time.thread_time()
        try:
            return orig(self, *a, **k)
        finally:
            acc[key or name] = acc.get(key or name, 0.0) + time.thread_time() - t0

    setattr(cls, name, run)


def main():
    from numba.core import codegen, compiler_machinery, lowering

    passes, inside, stack = {}, {}, []
    run_pass = compiler_machinery.PassManager._runPass

    def own(self, index, pss, state):  # each pass's own time: the nested compilations subtracted
        stack.append([time.thread_time(), 0.0])
        try:
            return run_pass(self, index, pss, state)
        finally:
            t0, nested = stack.pop()
            spent = time.thread_time() - t0
            passes[pss.name()] = passes.get(pss.name(), 0.0) + spent - nested
            if stack:
                stack[-1][1] += spent

    compiler_machinery.PassManager._runPass = own
    for name in ("create_cpython_wrapper", "create_cfunc_wrapper"):
        _timed(lowering.Lower, name, inside)
    _timed(codegen.CPUCodeLibrary, "_optimize_functions", inside, "LLVM function passes")
    _timed(codegen.CPUCodeLibrary, "_optimize_final_module", inside, "LLVM module passes")
    _timed(codegen.JITCodeLibrary, "_finalize_specific", inside, "LLVM machine code")
    from fuzzloc.engine.warm import warm

    t0 = time.thread_time()
    warm(verbose=False)
    print(f"warm(): {time.thread_time() - t0:.2f} s of the thread's CPU")
    for name, s in sorted(passes.items(), key=lambda kv: -kv[1])[:8]:
        print(f"  pass {name}: {s:.2f} s")
    for name, s in inside.items():
        print(f"  {name}: {s:.2f} s")


if __name__ == "__main__":
    main()
