"""Two revisions of the engine timed in one process, their calls alternated.

Usage: ``python -m bench.ab_trees REV_A REV_B [N] [ROUNDS] [THREADS]`` (defaults 14, 20, 1).

On a machine shared with other jobs, timings taken one after the other drift with the load; calls
of both revisions alternated in one process see the same load. Each revision's ``src/fuzzloc`` is
exported with ``git archive`` into a temporary folder as a package of its own name
(``fuzzloc_<k>``, absolute imports renamed), compiled into its own numba cache, and
``contract(simulate(N, seed=N, azimuths and distances), (az, dist, azdist), 10 levels)`` is timed:
thread CPU time with one thread, wall time with more. Prints the best and the median per revision.
"""

from __future__ import annotations

import importlib
import io
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np


def export(rev: str, root: Path, name: str) -> None:
    """``src/fuzzloc`` of ``rev`` as the package ``root/name``."""
    tar = subprocess.run(["git", "archive", rev, "src/fuzzloc"], check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(tar)) as t:
        t.extractall(root / "tmp", filter="data")
    (root / "tmp" / "src" / "fuzzloc").rename(root / name)
    for f in (root / name).rglob("*.py"):
        text = re.sub(r"\bfrom fuzzloc([. ])", rf"from {name}\1", f.read_text())
        f.write_text(re.sub(r"\bimport fuzzloc\b", f"import {name} as fuzzloc", text))


def main(argv) -> int:
    if len(argv) < 2:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    revs = argv[:2]
    n, rounds, threads = (int(a) for a in (argv[2:] + ["14", "20", "1"][len(argv) - 2:])[:3])
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        names = [f"fuzzloc_{k}" for k in range(2)]
        for rev, name in zip(revs, names):
            export(rev, root, name)
        sys.path.insert(0, str(root))
        mods = [importlib.import_module(name) for name in names]
        sc = importlib.import_module(f"{names[0]}.simulate").simulate(n, seed=n, measure=["azimuth", "distance"],
                                                                      truth_level=0.5)
        call = dict(constraints=("az", "dist", "azdist"), levels=np.linspace(0.1, 1, 10), threads=threads,
                    max_sweeps=200)
        clock = time.thread_time if threads == 1 else time.perf_counter
        for m in mods:  # compile or load each revision's engine first
            m.contract(sc, **call)
        times = [[], []]
        for r in range(rounds):
            for k in ((0, 1) if r % 2 == 0 else (1, 0)):
                t0 = clock()
                mods[k].contract(sc, **call)
                times[k].append(clock() - t0)
    load = open("/proc/loadavg").read().split()[0] if Path("/proc/loadavg").exists() else "?"
    for rev, ts in zip(revs, times):
        print(f"{rev}: n = {n}, {threads} thread(s), best {1e3 * min(ts):.2f} ms, median "
              f"{1e3 * float(np.median(ts)):.2f} ms over {rounds} calls (load {load})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
