"""How much of a cold compile of the whole package is numba's IR inlining (``inline="always"``).

Usage: ``python -m bench.compile_inlining`` (about a minute: one process, an empty numba cache).

Runs the steps of ``fuzzloc warm`` (``cli_setup.warm_steps``) in this process into a new empty
``NUMBA_CACHE_DIR``, with the shared compile off (``FUZZLOC_COMPILE_WORKERS=1``), timing each call
of numba's ``InlineWorker.inline_ir`` (the copy of the callee's IR and its renaming), and prints
the total and the costliest call sites. A scratch measurement behind ``docs/engine.md``'s note on
where a cold compile goes; not a section of ``make bench``.
"""

from __future__ import annotations

import os
import tempfile
import time
from collections import defaultdict


def main() -> None:
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="fuzzloc-cold-")  # before numba is imported
    os.environ["FUZZLOC_COMPILE_WORKERS"] = "1"
    import numba.core.inline_closurecall as icc

    spent = defaultdict(float)
    inline_ir = icc.InlineWorker.inline_ir

    def timed(self, caller_ir, block, i, callee_ir, *rest, **kw):
        t = time.perf_counter()
        try:
            return inline_ir(self, caller_ir, block, i, callee_ir, *rest, **kw)
        finally:
            spent[(callee_ir.func_id.func_qualname, caller_ir.func_id.func_qualname)] += time.perf_counter() - t

    icc.InlineWorker.inline_ir = timed
    from fuzzloc.cli_setup import warm_steps

    t0 = time.perf_counter()
    for _, call in warm_steps():
        call()
    total = time.perf_counter() - t0
    print(f"cold compile of the whole package in one process: {total:.1f} s; numba's IR inlining {sum(spent.values()):.2f} s")
    for (callee, caller), s in sorted(spent.items(), key=lambda kv: -kv[1])[:8]:
        print(f"  {s:5.2f} s  {callee} into {caller}")


if __name__ == "__main__":
    main()
