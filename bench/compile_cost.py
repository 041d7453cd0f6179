"""What the compiled engine costs to compile (first use after an install) and to load (every later process).

Usage: ``python -m bench.compile_cost`` prints one JSON line.

``python -m fuzzloc.engine.warm`` is run twice, each in its own process, with
``NUMBA_CACHE_DIR`` set to a fresh temporary directory (numba then keeps its cache there,
not beside the sources): the first run compiles every kernel into it (cold), the second
loads them (warm). Both the whole process (interpreter start to exit) and the seconds that
``warm`` prints (the engine alone) are reported. The project's own cache is not touched.
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _warm(env) -> tuple[float, float]:
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "fuzzloc.engine.warm"], capture_output=True, text=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"fuzzloc.engine.warm failed:\n{p.stderr}")
    m = re.search(r"ready in ([0-9.]+) s", p.stdout)
    return wall, float(m.group(1)) if m else float("nan")


def run() -> dict:
    with tempfile.TemporaryDirectory(prefix="numba-cache-") as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        cold_wall, cold_engine = _warm(env)
        files = sum(1 for _ in pathlib.Path(tmp).rglob("*.nbc"))
        warm_wall, warm_engine = _warm(env)
    return {"cold_process_s": cold_wall, "cold_engine_s": cold_engine, "warm_process_s": warm_wall,
            "warm_engine_s": warm_engine, "cache_files": files}


if __name__ == "__main__":
    print(json.dumps(run()))
