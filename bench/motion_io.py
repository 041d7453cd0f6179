"""Reading and writing motion files (``fuzzloc-motion/1``) of the size of a whole recording.

    python -m bench.motion_io [--samples 300000] [--repeat 3] [--json]

The file: a simulated group of 5 robots with 15 landmarks, odometry every 15 ms per robot
(``--samples`` samples in all, MRCLAM's rate: 300 000 samples are 900 s), one measurement
event per robot and second (bearing and distance to every robot and landmark), gfn numbers.
Timed, best of the repeats (wall and CPU seconds): ``json.loads`` of the file alone (the standard library's decoder,
a floor for any reader of the format), ``load_motion`` (decoding, validation, the numbers
parsed in bulk per family), ``save_motion``, and the cuts at 5 levels of every odometry
sample.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import tempfile
import time

import numpy as np

from fuzzloc.io.motion import save_motion

from fuzzloc.io.motion_read import load_motion
from fuzzloc.simulate_motion import simulate_motion

ROBOTS, LANDMARKS, PERIOD = 5, 15, 0.015


def best(fn, repeat):
    """The best (wall, CPU) seconds of ``repeat`` calls, and the last call's value: on a
    machine shared with other jobs the CPU time is the steadier measure."""
    times, value = [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        value = fn()
        times.append((time.perf_counter() - t0, time.process_time() - c0))
    return min(times), value


def run(samples=300_000, repeat=3) -> dict:
    steps = max(1, samples // ROBOTS - 1)  # samples at 0, every step, and at the end
    motion = simulate_motion(ROBOTS, steps=steps, dt=PERIOD, seed=1, landmarks=LANDMARKS, silent=0.0, family="gfn")
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "motion.json"
        save_s, _ = best(lambda: save_motion(motion, path), repeat)
        decode_s, _ = best(lambda: json.loads(path.read_text()), repeat)
        load_s, back = best(lambda: load_motion(path), repeat)
        size_mb = os.path.getsize(path) / 1e6
    cuts_s, _ = best(lambda: back.odometry_cuts(np.linspace(0.1, 0.9, 5)), repeat)
    return {"odometry_samples": len(back.odo_t), "measurements": len(back.meas_t), "truth_rows": len(back.truth.t),
            "file_mb": round(size_mb, 1), "json_decode_s": decode_s, "load_motion_s": load_s, "save_motion_s": save_s,
            "odometry_cuts_5_levels_s": cuts_s, "load": os.getloadavg()[0]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=300_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    args = ap.parse_args(argv)
    r = run(args.samples, args.repeat)
    if args.json:
        print(json.dumps(r))
        return
    print(f"{r['odometry_samples']} odometry samples, {r['measurements']} measurements, {r['truth_rows']} truth rows: "
          f"{r['file_mb']} MB (load average {r['load']:.2f})")
    for key in ("json_decode_s", "load_motion_s", "save_motion_s", "odometry_cuts_5_levels_s"):
        wall, cpu = r[key]
        print(f"  {key[:-2].replace('_', ' '):28s} {wall:6.2f} s wall, {cpu:6.2f} s CPU")


if __name__ == "__main__":
    sys.exit(main())
