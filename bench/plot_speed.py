"""Whole-process time of ``fuzzloc localize SCENARIO --plot FIG`` (the figure with its pavings).

Each command runs in its own process, as a user would run it; the time printed is the best
wall time over the repeats, with the CPU time (user + system) of that run, and the same
command without ``--plot`` for reference (what the figure adds is the difference).

    python -m bench.plot_speed [--repeat 3] [--json]

Cases: the paper's example 4 (14 robots, azimuths and distances, default constraints) and a
simulated 10-robot group of bearings and distances (``--constraints br,dist,brdist``).
Where the time of a whole process goes is told by the same best-of runs of smaller
processes: the interpreter alone (``python -c pass``), importing the CLI
(``import fuzzloc.cli``), loading the compiled engine from numba's cache
(``python -m fuzzloc.engine.warm``, imports included) and importing what the figure draws
with (``matplotlib.figure`` and its Agg canvas; no pyplot). The figure's own phases are
timed inside one process per repeat, after ``localize`` of the paper's example 4 (best of
the repeats): importing matplotlib, the pavings of every consistent level at the CLI's
default depth and with the figure's passes (``fuzzloc.plot.region_boxes``: the regions
of ``fuzzloc.regions.pavings``, ``passes=1``), the figure's frame (axes, labels, colour
bar: ``localization_frame``), its regions and legend (``add_regions``) and saving it
(``savefig``, PNG at 130 dpi and zlib level 1, as the CLI does).
With ``--plot`` the CLI draws the figure in a process of its own (``fuzzloc.figure_process``,
a fork on Linux), started before the fixed point: its import of matplotlib runs beside the
engine's load and fixed point; once the result is sent, the process builds the frame (and
lays its texts out while it waits) while the CLI computes the pavings, then adds them and
saves the figure. The timeline is one
such command (the run of the repeats that ended first) with a time stamp at each of these
points in both processes: seconds since the command started, and the CPU seconds of the
process that stamped (the figure's process counts from its fork).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import resource
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _fuzzloc():
    exe = pathlib.Path(sys.executable).with_name("fuzzloc")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "fuzzloc.cli"]


def timed(cmd) -> tuple[float, float]:
    """(wall, user + system CPU) seconds of one run of ``cmd`` (its exit status 0 or 1)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode not in (0, 1):  # 1: some level is empty, a normal outcome
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def best(cmd, repeat):
    return min(timed(cmd) for _ in range(repeat))


#: what the localization figure imports (fuzzloc.plot: a Figure on its own Agg canvas)
MPL_IMPORT = "import matplotlib.figure, matplotlib.backends.backend_agg, matplotlib.collections"

STEPS = [
    ("interpreter alone", [sys.executable, "-c", "pass"]),
    ("import fuzzloc.cli", [sys.executable, "-c", "import fuzzloc.cli"]),
    ("load the compiled engine (with its imports)", [sys.executable, "-m", "fuzzloc.engine.warm"]),
    ("import matplotlib.figure and its Agg canvas", [sys.executable, "-c", MPL_IMPORT]),
]

#: the CLI's default --paving-depth
PAVING_DEPTH = 6
#: one process: localize, then the figure's phases, timed; prints them as JSON
PHASES = f"""
import json, sys, time
import numpy as np
import fuzzloc
import fuzzloc.plot as P
res = fuzzloc.localize(fuzzloc.load_scenario("examples/paper-example-4.json"), levels=(0.2, 0.4, 0.6, 0.8, 1.0))
t = {{}}
t0 = time.perf_counter()
{MPL_IMPORT}
t["import matplotlib"] = time.perf_counter() - t0
t0 = time.perf_counter()
boxes = P.region_boxes(res, None, {PAVING_DEPTH})
t["pavings"] = time.perf_counter() - t0
t0 = time.perf_counter()
frame = P.localization_frame(res)
t["the figure's frame"] = time.perf_counter() - t0
t0 = time.perf_counter()
fig = P.add_regions(frame, boxes)
t["its regions and legend"] = time.perf_counter() - t0
t0 = time.perf_counter()
assert P.write_figure(fig, sys.argv[1]) is None
t["savefig (draw, PNG)"] = time.perf_counter() - t0
t["boxes"] = len(boxes[0])
print(json.dumps(t))
"""

#: ``fuzzloc localize ARGS`` in this process, with time stamps in it and in its figure's
#: process (appended to the file ``argv[1]`` as JSON lines: process, event, wall, cpu)
TIMELINE = """
import json, os, sys, time
T0, LOG = time.time(), sys.argv[1]
def stamp(who, what):
    with open(LOG, "a") as f:
        f.write(json.dumps([who, what, time.time() - T0, time.process_time()]) + "\\n")
import fuzzloc.cli as cli
import fuzzloc.plot as P
from fuzzloc import figure_process as fp
stamp("command", "CLI imported")
def wrap(owner, name, who, before, after):
    f = getattr(owner, name)
    def g(*a, **k):
        if before: stamp(who, before)
        r = f(*a, **k)
        stamp(who, after)
        return r
    setattr(owner, name, g)
wrap(fp.FigureProcess, "__init__", "command", None, "figure process started")
wrap(fp, "_prepare", "figure", "forked", "matplotlib imported")
wrap(P, "localization_frame", "figure", "result received", "frame built")
wrap(P, "lay_out", "figure", None, "texts laid out (waiting for the boxes)")
wrap(P, "add_regions", "figure", "boxes received", "regions added")
wrap(P, "write_figure", "figure", None, "figure saved")
wrap(P, "region_boxes", "command", "result sent, pavings start", "pavings end")
wrap(fp.FigureProcess, "_finish", "command", None, "figure process ended")
import fuzzloc.solve as S
wrap(S, "localize", "command", "localize start", "localize end")
try:
    cli.main(sys.argv[2:], standalone_mode=False)
except SystemExit:
    pass
stamp("command", "done")
"""


def timeline(repeat, fig) -> list:
    """The stamps of :data:`TIMELINE` for the paper's example 4 (the run that ended first)."""
    best = None
    for _ in range(repeat):
        with tempfile.NamedTemporaryFile("r", suffix=".jsonl") as log:
            subprocess.run([sys.executable, "-c", TIMELINE, log.name, "localize", "examples/paper-example-4.json", "-q",
                            "--plot", fig], cwd=ROOT, capture_output=True, text=True, check=False)
            rows = [json.loads(line) for line in log.read().splitlines()]
        rows.sort(key=lambda r: r[2])
        if rows and (best is None or rows[-1][2] < best[-1][2]):
            best = rows
    return [{"process": w, "event": e, "wall_s": t, "cpu_s": c} for w, e, t, c in best or []]


def phases(repeat, fig) -> dict:
    """The best seconds of each phase of the figure over ``repeat`` processes (:data:`PHASES`)."""
    runs = []
    for _ in range(repeat):
        p = subprocess.run([sys.executable, "-c", PHASES, fig], cwd=ROOT, capture_output=True, text=True, check=True)
        runs.append(json.loads(p.stdout.strip().splitlines()[-1]))
    return {k: min(r[k] for r in runs) for k in runs[0]}


def run(repeat=3) -> dict:
    """Best whole-process wall and CPU seconds of each case with and without ``--plot``, and of :data:`STEPS`."""
    fz = _fuzzloc()
    out = {"cases": [], "steps": [], "load_before": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory() as tmp:
        group = os.path.join(tmp, "group.json")
        subprocess.run(fz + ["simulate", "--robots", "10", "--seed", "1", "--measure", "bearing,distance", "--out", group],
                       cwd=ROOT, check=True, capture_output=True)
        cases = [
            ("paper-example-4 (14 robots)", ["examples/paper-example-4.json"]),
            ("simulated 10 robots, bearings", [group, "--constraints", "br,dist,brdist"]),
        ]
        fig = os.path.join(tmp, "g.png")
        for name, scenario in cases:
            base = fz + ["localize", *scenario, "-q"]
            w_plot, c_plot = best(base + ["--plot", fig], repeat)
            w_bare, c_bare = best(base, repeat)
            out["cases"].append({"case": name, "plot_s": w_plot, "plot_cpu_s": c_plot, "bare_s": w_bare, "bare_cpu_s": c_bare})
        out["phases"] = phases(repeat, fig)
        out["timeline"] = timeline(repeat, fig)
    for name, cmd in STEPS:
        w, c = best(cmd, repeat)
        out["steps"].append({"step": name, "wall_s": w, "cpu_s": c})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    args = ap.parse_args(argv)
    res = run(args.repeat)
    if args.json:
        print(json.dumps(res))
        return
    print(f"load average before: {res['load_before']:.2f}")
    print(f"{'case':32s} {'with --plot':>22s} {'without':>22s}")
    for r in res["cases"]:
        print(f"{r['case']:32s} {r['plot_s']:8.2f} s (cpu {r['plot_cpu_s']:5.2f}) {r['bare_s']:8.2f} s (cpu {r['bare_cpu_s']:5.2f})")
    for r in res["steps"]:
        print(f"{r['step']:48s} {r['wall_s']:6.2f} s (cpu {r['cpu_s']:5.2f})")
    print("the figure's phases in one process (paper example 4, best of the repeats):")
    for k, v in res["phases"].items():
        print(f"  {k:46s} {v:6.0f}" if k == "boxes" else f"  {k:46s} {v:6.3f} s")
    print("timeline of localize --plot (paper example 4; wall since the start, CPU of the process):")
    for r in res["timeline"]:
        print(f"  {r['wall_s']:6.3f} s  cpu {r['cpu_s']:6.3f}  {r['process']:8s} {r['event']}")


if __name__ == "__main__":
    main()
