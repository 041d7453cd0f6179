"""Time of the tracking figure and animation (``fuzzloc.plot_track``) on a long run.

    python -m bench.track_plot_speed [--repeat 3] [--json]

The case: a synthetic tracking result of 2000 steps (0.5 s apart), 5 robots, 5 levels, with
truth and 15 landmarks, the boxes 0.1-0.6 m wide (varying smoothly) around a random walk in an 8 m x 8 m arena, one
robot unbounded over its first 100 steps (built here, so that the time is the drawing's
alone). In one process, after a first untimed call (imports, font cache): the best wall
time over the repeats of ``track_figure(result, "track.png")`` and of
``track_animation(result, "track.gif")`` (default frame cap: one frame every 14 steps, 143
frames), with the CPU time of the same call.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import numpy as np

from .common import markdown_table

STEPS, ROBOTS, LEVELS = 2000, 5, 5


def synthetic_result(steps=STEPS, n=ROBOTS, levels=LEVELS, seed=0):
    """A ``TrackResult`` of a random walk with boxes around it (the truth inside every box)."""
    from fuzzloc.intervals import IntervalArray
    from fuzzloc.track_result import TrackResult, TrackTruth

    rng = np.random.default_rng(seed)
    times = 1.2e9 + 0.5 * np.arange(steps)
    heading = np.cumsum(rng.normal(0, 0.15, (steps, n)), axis=0)
    x = np.clip(np.cumsum(0.1 * np.cos(heading), axis=0) + rng.uniform(-2, 2, n), -4, 4)
    y = np.clip(np.cumsum(0.1 * np.sin(heading), axis=0) + rng.uniform(-2, 2, n), -4, 4)
    lv = np.linspace(0, 1, levels)
    # half sides varying smoothly (periods of 50-200 s), as measurements come and go
    period, phase = rng.uniform(50, 200, n), rng.uniform(0, 2 * np.pi, n)
    wave = 0.5 + 0.5 * np.sin(2 * np.pi * (times - times[0])[:, None] / period + phase)
    half = (0.05 + 0.25 * wave)[None] * (1 - 0.7 * lv)[:, None, None]
    poses = {}
    for k, v in (("x", x), ("y", y), ("heading", heading)):
        c = v[None] + 0.5 * half * rng.uniform(-1, 1, (1, steps, n))
        lo, hi = c - half, c + half
        if k != "heading":
            lo[:, :100, 1], hi[:, :100, 1] = -np.inf, np.inf
        poses[k] = IntervalArray(lo, hi)
    return TrackResult(times, lv, "world", poses, np.ones((levels, steps), bool), TrackTruth(times, x, y, heading),
                       "synthetic 2000 steps", rng.uniform(-4, 4, (15, 2)))


def _best(fn, repeat):
    """(best wall, CPU of that run) seconds."""
    runs = []
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        fn()
        runs.append((time.perf_counter() - w, time.process_time() - c))
    return min(runs)


def run(repeat=3) -> dict:
    import matplotlib

    matplotlib.use("Agg", force=True)
    from fuzzloc.plot_track import track_animation, track_figure

    res = synthetic_result()
    with tempfile.TemporaryDirectory() as tmp:
        png, gif = os.path.join(tmp, "track.png"), os.path.join(tmp, "track.gif")
        track_figure(res, png)  # untimed: imports, font cache
        fig_s, fig_cpu = _best(lambda: track_figure(res, png), repeat)
        frames = track_animation(res, gif)
        gif_s, gif_cpu = _best(lambda: track_animation(res, gif), repeat)
        sizes = os.path.getsize(png), os.path.getsize(gif)
    return {"steps": STEPS, "robots": ROBOTS, "levels": LEVELS, "figure_s": fig_s, "figure_cpu_s": fig_cpu,
            "png_bytes": sizes[0], "animation_s": gif_s, "animation_cpu_s": gif_cpu, "frames": frames,
            "gif_bytes": sizes[1]}


def render(d) -> str:
    """The markdown section of ``docs/benchmarks.md``."""
    rows = [["`track_figure` (PNG)", f"{d['figure_s']:.2f}", f"{d['figure_cpu_s']:.2f}", "", f"{d['png_bytes'] / 1e3:.0f}"],
            ["`track_animation` (GIF)", f"{d['animation_s']:.2f}", f"{d['animation_cpu_s']:.2f}",
             f"{d['frames']} ({1e3 * d['animation_cpu_s'] / d['frames']:.0f} ms CPU each)", f"{d['gif_bytes'] / 1e3:.0f}"]]
    table = markdown_table(["call", "best wall s", "CPU s", "frames", "kB"], rows, align="lrrrr")
    load = d.get("load")
    note = f" Load average before this section: {load:.2f}." if load is not None and load > 1 else ""
    return ("## Tracking figure and animation\n\n"
            "Command: `.venv/bin/python -m bench trackplot` (`bench/track_plot_speed.py`). "
            + " ".join(__doc__.split("\n\n")[2].split()) + note + "\n\n" + table)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    args = ap.parse_args(argv)
    res = run(args.repeat)
    print(json.dumps(res) if args.json else render(res))


if __name__ == "__main__":
    main()
