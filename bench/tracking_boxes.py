"""Box sides on the whole MRCLAM Datasets 6 and 7, error model by error model (issue 12).

    python -m bench.tracking_boxes [6] [7] [--models NAME,...]

For each dataset (6, 7) and error model (:func:`models`: the model before issue 12's round, and
with its odometry merged over 1 s, spans, ranges by bearing, up to the default: all three; and the
default with every support at its exact fit, ``widened(0.8)``), the whole dataset
(``import_mrclam(dir, 0, 2000)``) tracked at levels 0 and 0.5, window 10, one thread: the larger side
of each position box and the width of each heading box at r = 0 and 0.5 (median, p90, over the
consistent steps), the share of the robot-steps (truth known) whose true pose is inside, the CPU
seconds of the tracking, and the guarantee's check: every robot-step outside its r = 0 box on a
consistent step must have a gross misread (the README's rule: bearing 0.2 rad or range 20 % off
the truth at its time) or a measurement no truth judges among the measurements its box depends on
(steps ``R_j .. min(max(j + W + 1, s_j + W), e_j - 1)``, ``e_j`` the next empty step, ``s_j`` the
last end step of the spans from ``t_j``: docs/tracking.md, "Restarts"). Prints one JSON line per run.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time

import numpy as np

from .mrclam_stretches import data_dir, missing_reason

LEVELS = (0.0, 0.5)
WINDOW = 10
#: the odometry terms of ``--merge 0.5`` (the defaults before issue 12's round)
OLD_V = (0.0143, 0.7813, 0.0736, 0.0, 0.0, 0.0126)
OLD_OMEGA = (0.3373, 0.0, 0.2242, 0.1063, 0.0, -0.1335)


def models():
    """``name -> MrclamErrorModel`` of the runs."""
    from fuzzloc.io.mrclam_model import MrclamErrorModel, Spread

    new = MrclamErrorModel()
    plain = dataclasses.replace(new, range_band=None, landmark_range_band=None)
    old = dataclasses.replace(plain, merge=0.5, v=Spread(*OLD_V), omega=Spread(*OLD_OMEGA))
    return {"before (merge 0.5, no spans, plain ranges)": dataclasses.replace(old, spans=()),
            "merge 1, no spans, plain ranges": dataclasses.replace(plain, spans=()),
            "merge 0.5, spans, plain ranges": old,
            "merge 1, spans, plain ranges": plain,
            "merge 1, no spans, ranges by bearing": dataclasses.replace(new, spans=()),
            "default (merge 1, spans, ranges by bearing)": new,
            # the bound of this model family: every support at its exact fit (the margin 1.25 taken
            # out), which still holds every calibration sample
            "default at the exact fits (widen 0.8)": new.widened(0.8)}


def unexplained(res, ds, window=WINDOW, spans=None) -> tuple[int, int]:
    """``(outside, unexplained)``: robot-steps (truth known, level 0 consistent) outside their box,
    and those with no gross misread nor measurement without truth among their box's data."""
    from fuzzloc.io.mrclam_truth import true_measurements, wrap

    m = ds.meas
    rng, brg = true_measurements(ds, m)
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(rng) | ~np.isfinite(brg) | (np.abs(wrap(brg - m[:, 4])) > 0.2) | (np.abs(rng - m[:, 3]) > 0.2 * rng)
    times, S = res.times, len(res.times)
    t = m[bad, 0]
    k = np.searchsorted(times, t[(t >= times[0]) & (t <= times[-1])], side="left")
    cum = np.r_[0, np.cumsum(np.bincount(k, minlength=S + window + 2))]
    status = res.status[0]
    last = np.maximum.accumulate(np.where(~status, np.arange(S), -1))
    first = np.r_[0, last[:-1] + 1]  # the step each run started from
    after = np.minimum.accumulate(np.where(~status, np.arange(S), S)[::-1])[::-1]  # e_j: the next empty step
    known = np.isfinite(res.truth.x) & np.isfinite(res.truth.heading)
    out = np.argwhere(status[:, None] & ~res.truth_inside()[0] & known)
    j = out[:, 0]
    # steps R_j .. min(max(j + W + 1, s_j + W), e_j - 1), s_j the last end step of the spans from t_j
    reach = j + window + 1
    if spans is not None and len(spans):
        s_end = np.full(S, -1, np.int64)
        np.maximum.at(s_end, np.minimum(np.searchsorted(times, spans.t0, side="left"), S - 1),
                      np.searchsorted(times, spans.t1, side="left"))
        reach = np.maximum(reach, s_end[j] + window)
    upto = np.minimum(np.minimum(reach, after[j] - 1) + 1, len(cum) - 1)
    held = cum[upto] - cum[first[j]]
    return int(len(out)), int(np.sum(held == 0))


def run_one(ds, name, model) -> dict:
    from fuzzloc.io.motion_read import parse_motion
    from fuzzloc.io.mrclam import import_mrclam
    from fuzzloc.track import track

    motion = parse_motion(import_mrclam(ds, 0.0, 2000.0, model))
    load = float(open("/proc/loadavg").read().split()[0])
    c0 = time.process_time()
    res = track(motion, levels=LEVELS, window=WINDOW, threads=1)
    cpu = time.process_time() - c0
    sides, heading = res.box_sides(), res.poses["heading"].hi - res.poses["heading"].lo
    known = np.isfinite(res.truth.x) & np.isfinite(res.truth.heading)
    q = lambda a: [round(float(np.quantile(a, p, method="inverted_cdf")), 3) for p in (0.5, 0.9)]  # noqa: E731
    out, lost = unexplained(res, ds, spans=motion.spans)
    row = {"dataset": ds.name, "model": name, "steps": len(res.times), "spans": len(motion.spans), "load": load,
           "track_cpu_s": round(cpu, 2), "contractions": res.info["contractions"],
           "inside": [round(float(res.truth_inside()[l][known].mean()), 5) for l in range(len(LEVELS))],
           "outside_r0": out, "outside_r0_unexplained": lost, "restarts": [len(r) for r in res.info["restarts"]]}
    for l, r in enumerate(LEVELS):
        ok = res.status[l]
        row[f"side_r{r:g}"], row[f"heading_r{r:g}"] = q(sides[l][ok].ravel()), q(heading[l][ok].ravel())
    return row


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    root = data_dir()
    if root is None:
        print(f"skipped: {missing_reason()}")
        return
    from fuzzloc.engine.warm import warm
    from fuzzloc.io.mrclam_files import read_dataset

    warm(verbose=False)
    chosen = models()
    if "--models" in argv:
        names = argv[argv.index("--models") + 1].split(",")
        chosen = {k: v for k, v in chosen.items() if any(k.startswith(n) for n in names)}
    sets = [a for a in argv if a in ("6", "7")] or ["7", "6"]
    for d in sets:
        ds = read_dataset(root / f"MRCLAM_Dataset{d}")
        for name, model in chosen.items():
            print(json.dumps(run_one(ds, name, model)), flush=True)


if __name__ == "__main__":
    main()
