"""Tracking the MRCLAM recordings: speed on a whole dataset, the truth and the box sides on 60 s
stretches, the same instants as snapshots, and Dataset 6 with outliers.

    python -m bench tracking           # measured, printed, kept in bench/results/raw.json
    python -m bench.tracking [--json]  # the same, in a process of its own

Speed: the whole of Dataset 7 (``import_mrclam(dir, 0, 2000)``: every record, about 900 s), 5 levels
(0, 0.25, 0.5, 0.75, 1), window 10, in-process with the compiled engine loaded first; the import
(reading the 17 files, building the motion object, parsing it) is timed apart. Real time is the
span of the step times. Tracked with restarts (the default: a level found empty at a step is
tracked again from the next one) and without (``restart=False``: empty to the end).

Stretches: 60 s of Datasets 6 and 7 from several starts, the default error model, levels 0 and 0.5,
window 10 (``fuzzloc.track``), with restarts ('tracked') and without ('no restart'). 'inside' is the share of the (step, robot) whose true pose (the
Vicon truth at the step time: position and heading) lies in its box at that level, over the robot
steps whose truth is known; an empty level holds nothing. Box sides: the larger side of each
position box at r = 0 over the steps and robots (median, p90). 'gross' counts the measurements of
the stretch that are gross outliers by the dataset README's rule (bearing 0.2 rad off or range
20 % off the truth at their own time): a cut that misses the truth, which nothing but ``outliers``
allows for.

Snapshots: the same stretches with the odometry replaced by bounds only (``|v| <= v_max``,
``|omega| <= omega_max``: the largest speed and turn rate of the dataset's ground truth over
0.1 s, times 1.25) and no spans, window 0: boxes that only the measurements of each step and a speed limit give.

Outliers: two stretches of Dataset 6, one with isolated gross robot->robot misreads (+150 s) and one
with a burst of 4 landmark misreads in 0.7 s (+250 s), also with window 2, without and with
``outliers=1`` (at most one wrong measurement in any 3 consecutive steps), and with ``outliers=1``
by episode (at most one wrong episode: one (from, to) pair's run of measurements less than 1 s
apart, left out whole).
"""

from __future__ import annotations

import time

import numpy as np

from .common import markdown_table, warm_tracking
from .mrclam_stretches import (DATASETS, DURATION, STARTS, data_dir, gross_misreads, missing_reason, pooled, section_main, sides,
                               truth_report)

SPEED_LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)
LEVELS = (0.0, 0.5)
WINDOW = 10
#: Dataset 6 with outliers: q = 1 over a window of this many steps (the variants cost C(m, q) per
#: step, about 150 s a stretch), on a stretch with one gross misread and one with a burst of 4
OUTLIER_WINDOW = 2
OUTLIER_STRETCHES = (("MRCLAM_Dataset6", 150.0), ("MRCLAM_Dataset6", 250.0))
BOUNDS_MARGIN = 1.25


def speed(root, duration=2000.0, restart=True) -> dict:
    """The whole of Dataset 7 (``duration`` s from its start), 5 levels, window 10: import and
    tracking seconds, real-time ratio."""
    from fuzzloc.io.motion_read import parse_motion
    from fuzzloc.io.mrclam import import_mrclam
    from fuzzloc.io.mrclam_files import read_dataset
    from fuzzloc.track import track

    warm_tracking()
    t0 = time.perf_counter()
    ds = read_dataset(root / "MRCLAM_Dataset7")
    t1 = time.perf_counter()
    d = import_mrclam(ds, 0.0, duration)
    t2 = time.perf_counter()
    motion = parse_motion(d)
    t3 = time.perf_counter()
    rounds = []
    res = track(motion, levels=SPEED_LEVELS, window=WINDOW, restart=restart,
                progress=lambda k, _: rounds.append((k, time.perf_counter())))
    t4 = time.perf_counter()
    span = float(res.times[-1] - res.times[0])
    rep = truth_report(res, origin=ds.t0)
    # the steps where some level is consistent, and the time up to the end of the progress round
    # holding the last of them (rounds of 200 steps): once every level is empty, steps cost nothing
    live = int(res.status.any(axis=0).sum())
    live_s = next((t for k, t in rounds if k >= live), t4) - t3
    dt = float(res.times[1] - res.times[0])
    return {"dataset": "MRCLAM_Dataset7", "levels": list(SPEED_LEVELS), "window": WINDOW, "restart": restart, "read_s": t1 - t0,
            "import_s": t2 - t1, "parse_s": t3 - t2, "track_s": t4 - t3, "real_s": span, "ratio": span / (t4 - t3),
            "live_steps": live, "live_real_s": live * dt, "live_track_s": live_s, "live_ratio": live * dt / live_s,
            "round_steps": rounds[0][0] if rounds else None, "odometry": int(len(motion.odo_t)),
            "measurements": int(len(motion.meas_t)), "contractions": res.info.get("contractions"),
            "level_seconds": res.info.get("level_seconds"), "level_contractions": res.info.get("level_contractions"),
            "nodes": res.info.get("nodes"), **rep}


def truth_bounds(ds, rate=10.0, margin=BOUNDS_MARGIN):
    """``(v_max, omega_max)``: the ground truth's largest speed and turn rate over ``1 / rate`` s
    (every robot), times ``margin``."""
    from fuzzloc.io.mrclam_truth import poses_at

    v = w = 0.0
    for gt in ds.truth:
        x, y, th = poses_at(gt, np.arange(gt[0, 0], gt[-1, 0], 1.0 / rate))
        v = max(v, float(np.nanmax(np.hypot(np.diff(x), np.diff(y)))) * rate)
        w = max(w, float(np.nanmax(np.abs(np.diff(th)))) * rate)
    return margin * v, margin * w


def bounds_only(d: dict, v_max: float, omega_max: float):
    """A motion object whose odometry says only ``|v| <= v_max`` and ``|omega| <= omega_max``
    (the samples' times kept, the spans dropped), through ``motion_to_dict`` and ``parse_motion``."""
    from fuzzloc.io.motion import motion_to_dict
    from fuzzloc.io.motion_read import parse_motion

    out = motion_to_dict(parse_motion(d))
    v, w = {"interval": [-v_max, v_max]}, {"interval": [-omega_max, omega_max]}
    out["odometry"] = [{**o, "v": v, "omega": w} for o in out["odometry"]]
    out.pop("spans", None)  # what the odometry says over seconds is odometry too
    return parse_motion(out, "bounds only")


def _tracked(motion, pool, origin, window, outliers=0, restart=True, unit="measurement"):
    """One tracking run's report (times after ``origin``); its r = 0 box sides go to ``pool``."""
    from fuzzloc.track import track

    t0 = time.perf_counter()
    res = track(motion, levels=LEVELS, window=window, outliers=outliers, restart=restart, outlier_unit=unit)
    seconds = time.perf_counter() - t0
    pool.append(sides(res))
    return {"seconds": seconds, "window": window, "outliers": outliers, "restart": restart, "outlier_unit": unit,
            **truth_report(res, origin=origin)}


def _runs(name, start):
    """The runs of a stretch: ``name -> (bounds only?, options of _tracked)``."""
    runs = {"tracked": (False, {"window": WINDOW}), "no restart": (False, {"window": WINDOW, "restart": False}),
            "snapshots": (True, {"window": 0})}
    if (name, start) in OUTLIER_STRETCHES:
        w = OUTLIER_WINDOW
        runs |= {f"window {w}": (False, {"window": w}),
                 f"outliers 1, window {w}": (False, {"window": w, "outliers": 1}),
                 f"outliers 1, window {w}, no restart": (False, {"window": w, "outliers": 1, "restart": False}),
                 f"outliers 1 episode, window {w}": (False, {"window": w, "outliers": 1, "unit": "episode"})}
    return runs


def stretch(ds, start, bounds, pools):
    """One 60 s stretch: tracked, as snapshots, and (Dataset 6) with outliers."""
    from fuzzloc.io.motion_read import parse_motion
    from fuzzloc.io.mrclam import import_mrclam

    d = import_mrclam(ds, start, DURATION)
    motion = parse_motion(d)
    snap = bounds_only(d, *bounds)
    robot, landmark = gross_misreads(ds, start, DURATION)
    row = {"dataset": ds.name, "start": start, "measurements": int(len(motion.meas_t)), "gross_robot": robot,
           "gross_landmark": landmark, "runs": {}}
    for run_name, (only, opts) in _runs(ds.name, start).items():
        row["runs"][run_name] = _tracked(snap if only else motion, pools.setdefault((ds.name, run_name), []), ds.t0, **opts)
    return row


def run(starts=None) -> dict:
    """Every measurement of this section (``{"skipped": reason}`` without the recordings)."""
    root = data_dir()
    if root is None:
        return {"skipped": missing_reason()}
    from fuzzloc.io.mrclam_files import read_dataset

    out = {"speed": speed(root), "speed_no_restart": speed(root, restart=False), "stretches": [], "bounds": {},
           "pooled": []}
    pools = {}
    for name in DATASETS:
        ds = read_dataset(root / name)
        b = truth_bounds(ds)
        out["bounds"][name] = {"v_max": b[0], "omega_max": b[1]}
        for s in (starts or STARTS)[name]:
            print(f"  {name} +{s:g} s ...", flush=True)
            out["stretches"].append(stretch(ds, s, b, pools))
    for (name, run_name), pool in pools.items():
        rows = [r["runs"][run_name] for r in out["stretches"] if r["dataset"] == name and run_name in r["runs"]]
        out["pooled"].append({"dataset": name, "run": run_name, "stretches": len(rows), **pooled(rows, pool)})
    return out


# ---------------------------------------------------------------- markdown

def _pct(x) -> str:
    return f"{100 * x:.1f} %" if x == x else ""


def _m(x) -> str:
    return "unbounded" if x == float("inf") else (f"{x:.2f}" if x == x else "")


def _short(name) -> str:
    return "D" + name[-1]


def _speed_table(runs) -> str:
    head = ["dataset", "levels", "window", "restarts", "real time s", "tracking s", "faster than real time",
            "steps with a level ok", "their real time s", "tracking them s", "faster", "import s (read files, build, parse)",
            "nodes", "contractions", "tracking s (by level, each on whichever thread)", "first empty at s (by level)",
            "steps ok (by level)", "restarts (by level)"]
    rows, inside = [], []
    for s in runs:
        first = " / ".join("-" if f is None else f"{f:.1f}" for f in s["first_empty"])
        on = "yes" if s.get("restart", False) else "no"
        rows.append([_short(s["dataset"]), len(s["levels"]), s["window"], on, f"{s['real_s']:.0f}", f"{s['track_s']:.1f}",
                     f"{s['ratio']:.0f}x", f"{s['live_steps']} of {s['steps']}", f"{s['live_real_s']:.0f}",
                     f"{s['live_track_s']:.1f}", f"{s['live_ratio']:.0f}x",
                     f"{s['read_s'] + s['import_s'] + s['parse_s']:.1f} ({s['read_s']:.1f}, {s['import_s']:.1f}, "
                     f"{s['parse_s']:.1f})", s["nodes"], f"{s['contractions']:.3g}",
                     " / ".join(f"{t:.1f}" for t in s.get("level_seconds") or []), first,
                     " / ".join(str(k) for k in s["ok"]), " / ".join(str(k) for k in s.get("restarts", []))])
        inside.append([on] + [_pct(x) for x in s["inside"]])
    inside = markdown_table(["restarts"] + [f"inside r = {l:g}" for l in runs[0]["levels"]], inside)
    return markdown_table(head, rows, align="lrrlrrrrrrrrrrllll") + "\n\nThe truth inside its box on those runs:\n\n" + inside


def target_rows(d) -> list:
    """The row of the speed targets table (``bench/__main__.py``): the whole of Dataset 7 tracked."""
    if d.get("speed") is None:
        return []
    s = {**d["speed"], "load": d.get("load")}
    ok = s["live_ratio"] >= 100
    per = 1e6 * s["track_s"] / s["contractions"] if s.get("contractions") else float("nan")
    parts = [f"{100 / s['live_ratio']:.2f}x short" + (f" (load average {s['load']:.1f} on 2 cores)" if (s.get("load") or 0) > 1 else "")]
    if s["live_ratio"] < 0.9 * s["ratio"]:  # many steps with every level empty (no restarts)
        parts.append(f"steps where every level is empty cost nothing, so the whole run's {s['ratio']:.0f}x overstates the "
                     f"speed; over the {s['live_steps']} steps where a level is consistent ({s['live_real_s']:.0f} s): "
                     f"{s['live_ratio']:.0f}x")
    if s.get("restarts") and max(s["restarts"]):
        parts.append("restarts after empty steps (by level " + " / ".join(str(k) for k in s["restarts"]) + "): each level "
                     "is tracked to the end, the levels whose cuts miss the truth restarting again and again")
    parts.append(f"{s['contractions']:.3g} contractions over {s['nodes']} pose nodes, {per:.1f} us each on average "
                 "(the tracking time over the contractions)")
    return [[f"9. the whole of MRCLAM Dataset 7 ({s['real_s']:.0f} s, 5 robots), {len(s['levels'])} levels, window "
             f"{s['window']}, at least 100x faster than real time (in-process, warm)",
             f"{s['ratio']:.0f}x ({s['track_s']:.1f} s); {s['live_ratio']:.0f}x over the steps where a level is consistent",
             _yes(ok), "" if ok else "; ".join(parts)]]


def _yes(ok) -> str:
    return "yes" if ok else "no"


def _cells(r) -> list:
    if "first_empty" in r:
        first = " / ".join("-" if f is None else f"{f:.1f}" for f in r["first_empty"])
    else:  # pooled: the stretches where the level was found empty
        first = " / ".join(str(k) for k in r["stretches_empty"]) + " stretches"
    restarts = " / ".join(str(k) for k in r.get("restarts", []))
    return [_pct(r["inside"][0]), _pct(r["inside"][1]), _pct(r["all_inside_steps"][0]), _m(r["side_median"]), _m(r["side_p90"]),
            _pct(r["unbounded"]), f"{r['ok'][0]} / {r['ok'][1]} of {r['steps']}", first, restarts, f"{r['seconds']:.1f}"]


_HEAD = ["inside r = 0", "inside r = 0.5", "steps all 5 inside r = 0", "side r = 0 median m", "p90 m", "unbounded",
         "steps ok r = 0 / 0.5", "first empty at s (r = 0 / 0.5)", "restarts r = 0 / 0.5", "seconds"]


def render(d) -> str:
    """The markdown section of ``docs/benchmarks.md`` (and of ``docs/tracking.md``)."""
    head = "## Tracking the MRCLAM recordings\n\n"
    if "skipped" in d:
        return head + f"Skipped: {d['skipped']}."
    bounds = "; ".join(f"{_short(k)} v_max {v['v_max']:.3f} m/s, omega_max {v['omega_max']:.3f} rad/s"
                       for k, v in d["bounds"].items())
    starts = "; ".join(f"{_short(k)} {', '.join(f'{s:g}' for s in v)} s" for k, v in STARTS.items())
    per = markdown_table(["stretch", "measurements", "gross (robot, landmark)", "run"] + _HEAD, [
        [f"{_short(r['dataset'])} +{r['start']:g} s", r["measurements"], f"{r['gross_robot']}, {r['gross_landmark']}", k]
        + _cells(v) for r in d["stretches"] for k, v in r["runs"].items()])
    pool = markdown_table(["dataset", "run", "stretches"] + _HEAD,
                          [[_short(p["dataset"]), p["run"], p["stretches"]] + _cells(p) for p in d["pooled"]])
    load = d.get("load")
    note = f" Load average before this section: {load:.2f} (2 cores, shared)." if load is not None and load > 1 else ""
    doc = " ".join(__doc__.split("\n\n", 2)[2].split())
    return (head + f"Command: `.venv/bin/python -m bench tracking` (`bench/tracking.py`). {doc} Bounds: {bounds}. "
            f"Starts: {starts}.{note}\n\n" + _speed_table([d["speed"]] + ([d["speed_no_restart"]] if "speed_no_restart" in d else []))
            + "\n\nPooled over the stretches (the seconds "
            "summed):\n\n" + pool + "\n\nPer stretch:\n\n" + per)


def csv_rows(d) -> list:
    """One flat row per (stretch, run) and per pooled run, for ``bench/results/tracking_mrclam.csv``."""
    if "skipped" in d:
        return []
    rows = [{"dataset": r["dataset"], "start": r["start"], "measurements": r["measurements"], "gross_robot": r["gross_robot"],
             "gross_landmark": r["gross_landmark"], "run": k, **v} for r in d["stretches"] for k, v in r["runs"].items()]
    speeds = [{"run": "speed", **d["speed"]}] + ([{"run": "speed, no restart", **d["speed_no_restart"]}]
                                                 if "speed_no_restart" in d else [])
    return rows + [{"start": "pooled", **p} for p in d["pooled"]] + speeds


def main(argv=None):
    section_main(__doc__, run, render, argv)


if __name__ == "__main__":
    main()
