"""The MRCLAM stretches the tracking benchmarks share: where the recordings are, which stretches,
their gross misreads, and what a tracking result says about the truth.

The recordings are read from ``$FUZZLOC_MRCLAM`` or ``../shared/data/real/mrclam`` (never copied
into the project); without them the sections that need them are skipped with that reason.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATASETS = ("MRCLAM_Dataset6", "MRCLAM_Dataset7")
#: 60 s stretches (seconds after the dataset's first record): every 200 s from 100 s, 300 s, and
#: those holding gross misreads (by the README's rule), so that what they do is seen. Dataset 6: one
#: robot->robot at 179.5 s, 4 landmark ones at 267.8-268.5 s, one landmark at 596.7 s then 4
#: robot->robot at 601.3-605.3 s, 4 landmark ones at 696.7-697.9 s (its robot 0's truth ends at
#: 772 s). Dataset 7: 3 landmark ones at 370.5-371.0 s, one at 463.0 s, 4 at 624.5-625.2 s
STARTS = {"MRCLAM_Dataset6": (100.0, 150.0, 250.0, 300.0, 500.0, 580.0, 680.0, 700.0),
          "MRCLAM_Dataset7": (100.0, 300.0, 340.0, 440.0, 500.0, 600.0, 700.0)}
DURATION = 60.0
#: the dataset README's rule for a gross outlier: bearing more than 0.2 rad off, or range 20 %
GROSS_BEARING, GROSS_RANGE = 0.2, 0.2


def data_dir():
    """The folder holding ``MRCLAM_Dataset6`` and ``MRCLAM_Dataset7``, or ``None`` when absent."""
    for p in (os.environ.get("FUZZLOC_MRCLAM"), ROOT.parent / "shared" / "data" / "real" / "mrclam"):
        if p and all((pathlib.Path(p) / d).is_dir() for d in DATASETS):
            return pathlib.Path(p)
    return None


def missing_reason() -> str:
    return ("the MRCLAM recordings are not at hand (set $FUZZLOC_MRCLAM or put Datasets 6 and 7 in "
            "../shared/data/real/mrclam; see docs/tracking.md, 'The MRCLAM error model')")


def gross_misreads(ds, start, duration):
    """``(robot->robot, robot->landmark)`` counts of the gross outliers in ``[t0 + start, + duration]``
    by the README's rule, against the Vicon truth at each measurement's own time."""
    from fuzzloc.io.mrclam_truth import true_measurements, wrap

    ws = ds.t0 + start
    m = ds.meas[(ds.meas[:, 0] >= ws) & (ds.meas[:, 0] <= ws + duration)]
    rng, brg = true_measurements(ds, m)
    with np.errstate(invalid="ignore"):
        gross = (np.abs(wrap(brg - m[:, 4])) > GROSS_BEARING) | (np.abs(rng - m[:, 3]) > GROSS_RANGE * rng)
    robot = m[:, 2] < len(ds.truth)
    return int(np.sum(gross & robot)), int(np.sum(gross & ~robot))


def quantile(a, q):
    """A quantile without interpolation (an unbounded side stays ``inf``); NaN of nothing."""
    a = a[~np.isnan(a)]
    return float(np.quantile(a, q, method="inverted_cdf")) if len(a) else float("nan")


def sides(res, level=0) -> np.ndarray:
    """The larger side of every position box at ``level`` over its consistent steps (flat)."""
    return res.box_sides()[level][res.status[level]].ravel()


def pooled(rows, all_sides) -> dict:
    """:func:`truth_report` columns over several stretches: shares weighted by robot steps,
    side quantiles over every box."""
    w = np.array([r["robot_steps"] for r in rows], float)
    s = np.concatenate(all_sides) if all_sides else np.empty(0)
    mean = lambda key: [float(np.dot(w, [r[key][l] for r in rows]) / w.sum()) for l in range(len(rows[0][key]))]  # noqa: E731
    return {"steps": sum(r["steps"] for r in rows), "robot_steps": int(w.sum()), "inside": mean("inside"),
            "all_inside_steps": mean("all_inside_steps"), "side_median": quantile(s, 0.5), "side_p90": quantile(s, 0.9),
            "unbounded": float(np.mean(~np.isfinite(s))) if s.size else float("nan"),
            "ok": [sum(r["ok"][l] for r in rows) for l in range(len(rows[0]["ok"]))],
            "stretches_empty": [sum(r["first_empty"][l] is not None for r in rows) for l in range(len(rows[0]["ok"]))],
            "restarts": [sum(r.get("restarts", [0] * len(r["ok"]))[l] for r in rows) for l in range(len(rows[0]["ok"]))],
            "seconds": sum(r["seconds"] for r in rows)}


def truth_report(res, side_level=0, origin=None) -> dict:
    """What a :class:`~fuzzloc.track_result.TrackResult` says about the truth.

    ``inside[l]``: the share of the (step, robot) whose true pose is known at the step time that
    lie inside their box at level ``l`` (position and heading; an empty level holds nothing);
    ``all_inside_steps[l]``: the share of the steps (all 5 known) with every robot inside;
    ``side_median``, ``side_p90``: the larger side of the position boxes at ``side_level`` over
    the (step, robot) of its consistent steps; ``ok[l]``: steps found consistent;
    ``first_empty[l]``: the first empty step's time in seconds after ``origin`` (the dataset's
    first record, as the stretches' starts; default the first step), ``None`` if none;
    ``restarts[l]``: the times the level was tracked again after an empty step.
    """
    origin = res.times[0] if origin is None else origin
    known = np.isfinite(res.truth.x) & np.isfinite(res.truth.y)
    ins = res.truth_inside()
    side = sides(res, side_level)
    first = [None if ok.all() else float(res.times[np.argmin(ok)] - origin) for ok in res.status]
    return {"steps": int(len(res.times)), "robot_steps": int(known.sum()),
            "inside": [float(ins[l][known].mean()) for l in range(len(res.levels))],
            "all_inside_steps": [float(ins[l].all(axis=1)[known.all(axis=1)].mean()) for l in range(len(res.levels))],
            "side_median": quantile(side, 0.5), "side_p90": quantile(side, 0.9),
            "unbounded": float(np.mean(~np.isfinite(side))) if side.size else float("nan"),
            "ok": [int(ok.sum()) for ok in res.status], "first_empty": first,
            "restarts": [len(r) for r in res.info.get("restarts") or [[] for _ in res.levels]]}


def section_main(doc, run, render, argv=None):
    """``python -m bench.MODULE [--json]``: measure a section, print its markdown (or one JSON line)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    args = ap.parse_args(argv)
    res = run()
    print(json.dumps(res) if args.json else render(res))
