"""Two revisions of the engine timed in one process, their calls alternated.

Usage: ``python -m bench.ab_trees REV_A REV_B [N] [ROUNDS] [THREADS]`` (defaults 14, 20, 1);
``python -m bench.ab_trees REV_A REV_B --bounds``: whether both revisions give the same bounds, bit
for bit (40 ``localize`` and ``contract`` calls on small groups, azimuths or bearings, hashed);
``python -m bench.ab_trees REV_A REV_B --poses``: the same for 48 ``localize`` calls on every set of
measurements (bearings or azimuths alone, with distances, both), with and without missing entries:
the pose relations' cases that ``--bounds`` leaves out (``localize`` there meets azimuths only).

On a machine shared with other jobs, timings taken one after the other drift with the load; calls
of both revisions alternated in one process see the same load. Each revision's ``src/fuzzloc`` is
exported with ``git archive`` into a temporary folder as a package of its own name
(``fuzzloc_<k>``, absolute imports renamed), compiled into its own numba cache, and
``contract(simulate(N, seed=N, azimuths and distances), (az, dist, azdist), 10 levels)`` is timed:
thread CPU time with one thread, wall time with more. Prints the best and the median per revision.
"""

from __future__ import annotations

import hashlib
import importlib
import io
import os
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


def same_bounds(mods) -> str:
    """The bounds of each module's ``localize`` / ``contract`` on 40 small groups, hashed."""
    digests = [hashlib.sha256() for _ in mods]
    for seed in range(40):
        meas, cons = [(["azimuth", "distance"], ("az", "dist", "azdist")), (["bearing", "distance"], ("br", "dist", "brdist")),
                      (["azimuth"], ("az",)), (["bearing"], ("br",))][seed % 4]
        for m, h in zip(mods, digests):
            sc = importlib.import_module(f"{m.__name__}.simulate").simulate(3 + seed % 9, seed=seed, measure=meas,
                                                                             truth_level=0.5)
            kw = dict(levels=np.linspace(0.1, 1, 5))
            r = m.localize(sc, **kw) if seed % 2 == 0 else m.contract(sc, cons, **kw)
            for _, fa in sorted(r.matrices.items()) + sorted((r.poses or {}).items()):
                h.update(np.ascontiguousarray(fa.cuts.lo).tobytes())
                h.update(np.ascontiguousarray(fa.cuts.hi).tobytes())
    hexes = [h.hexdigest()[:16] for h in digests]
    return f"40 calls, digests {hexes}: " + ("the same bounds" if len(set(hexes)) == 1 else "DIFFERENT bounds")


def same_poses(mods) -> str:
    """The bounds of each module's ``localize`` on 48 small groups of every set of measurements, hashed."""
    digests = [hashlib.sha256() for _ in mods]
    sets = (["bearing"], ["azimuth"], ["bearing", "distance"], ["azimuth", "distance"], ["azimuth", "bearing"],
            ["azimuth", "bearing", "distance"])
    for seed in range(48):
        for m, h in zip(mods, digests):
            sim = importlib.import_module(f"{m.__name__}.simulate").simulate
            sc = sim(3 + seed % 7, seed=seed, measure=sets[seed % 6], truth_level=0.5, drop=0.3 if seed % 12 >= 6 else 0.0)
            r = m.localize(sc, levels=np.linspace(0.1, 1, 5))
            for _, fa in sorted(r.matrices.items()) + sorted(r.poses.items()):
                h.update(np.ascontiguousarray(fa.cuts.lo).tobytes())
                h.update(np.ascontiguousarray(fa.cuts.hi).tobytes())
    hexes = [h.hexdigest()[:16] for h in digests]
    return f"48 localize calls, digests {hexes}: " + ("the same bounds" if len(set(hexes)) == 1 else "DIFFERENT bounds")


def load(revs, root: Path) -> list:
    """The revisions' ``src/fuzzloc`` exported under ``root`` and imported, as ``fuzzloc_0``, ``fuzzloc_1``."""
    names = [f"fuzzloc_{k}" for k in range(len(revs))]
    for rev, name in zip(revs, names):
        export(rev, root, name)
    sys.path.insert(0, str(root))
    return [importlib.import_module(name) for name in names]


def timed_calls(mods, n, rounds, threads) -> list:
    """Seconds of ``rounds`` alternated ``contract`` calls per module (thread CPU with one thread, wall with more)."""
    sc = importlib.import_module(f"{mods[0].__name__}.simulate").simulate(n, seed=n, measure=["azimuth", "distance"],
                                                                        truth_level=0.5)
    call = dict(constraints=("az", "dist", "azdist"), levels=np.linspace(0.1, 1, 10), threads=threads, max_sweeps=200)
    clock = time.thread_time if threads == 1 else time.perf_counter
    for m in mods:  # compile or load each revision's engine first
        m.contract(sc, **call)
    times = [[] for _ in mods]
    for r in range(rounds):
        for k in ((0, 1) if r % 2 == 0 else (1, 0)):
            t0 = clock()
            mods[k].contract(sc, **call)
            times[k].append(clock() - t0)
    return times


def main(argv) -> int:
    if len(argv) < 2:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    revs = argv[:2]
    # No compile helpers: their program and the compile plan name the package "fuzzloc", so a helper
    # would compile the installed fuzzloc, not the exported revisions.
    os.environ["FUZZLOC_COMPILE_WORKERS"] = "1"
    with tempfile.TemporaryDirectory() as tmp:
        mods = load(revs, Path(tmp))
        if argv[2:] in (["--bounds"], ["--poses"]):
            print(f"{revs[0]} / {revs[1]}: " + (same_bounds if argv[2] == "--bounds" else same_poses)(mods))
            return 0
        n, rounds, threads = (int(a) for a in (argv[2:] + ["14", "20", "1"][len(argv) - 2:])[:3])
        times = timed_calls(mods, n, rounds, threads)
    load_avg = open("/proc/loadavg").read().split()[0] if Path("/proc/loadavg").exists() else "?"
    for rev, ts in zip(revs, times):
        print(f"{rev}: n = {n}, {threads} thread(s), best {1e3 * min(ts):.2f} ms, median "
              f"{1e3 * float(np.median(ts)):.2f} ms over {rounds} calls (load {load_avg})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
