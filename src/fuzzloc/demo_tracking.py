"""The tracking sections of ``make demo``: a simulated moving group, and a stretch of MRCLAM Dataset 7.

Each section tracks a group with :func:`fuzzloc.track`, draws its trajectories with their boxes
(:mod:`fuzzloc.plot_track`) and reports, per level, whether the truth stayed inside every box.
The recordings are not part of fuzzloc: the MRCLAM section runs where they are at hand
(``fuzzloc demo --mrclam DIR``, ``$FUZZLOC_MRCLAM``, or ``../shared/data/real/mrclam`` beside a
source checkout) and is skipped with a one-line note otherwise.
"""

from __future__ import annotations

import json
import os
import pathlib

import numpy as np

__all__ = ["moving_group", "mrclam_stretch", "find_mrclam"]

MRCLAM_START, MRCLAM_DURATION = 100.0, 60.0


def find_mrclam(given=None) -> pathlib.Path | None:
    """The folder holding ``MRCLAM_Dataset7`` (given, ``$FUZZLOC_MRCLAM``, or the checkout's ``../shared``)."""
    here = pathlib.Path(__file__).resolve()
    candidates = [given, os.environ.get("FUZZLOC_MRCLAM")] + [p / "shared" / "data" / "real" / "mrclam"
                                                              for p in here.parents[2:4]]
    for c in candidates:
        if c and (pathlib.Path(c) / "MRCLAM_Dataset7").is_dir():
            return pathlib.Path(c)
    return None


def _summary(res) -> str:
    """Per level: steps ok, box sides, the share of robot-steps whose truth is inside."""
    inside, known = res.truth_inside(), res.truth_known()
    sides = res.box_sides()
    lines = []
    for l, r in enumerate(res.levels):
        s = sides[l][res.status[l]]
        fin = s[np.isfinite(s)]
        line = f"r = {r:g}: {int(res.status[l].sum())}/{res.status.shape[1]} steps ok"
        if len(fin):
            line += f", box side median {np.median(fin):.3g} m, p90 {np.percentile(fin, 90):.3g} m"
        if inside is not None and known.any():
            frac = float(inside[l][known].mean())
            line += f", truth inside in {100 * frac:.1f} % of robot-steps"
        lines.append(line)
    return "\n".join(lines)


def _section(out, stem, motion, res, title, caption, truth_level):
    from .plot_track import track_animation, track_figure

    png, gif = f"{stem}.png", f"{stem}.gif"
    track_figure(res, out / png)
    track_animation(res, out / gif)
    (out / f"{stem}.json").write_text(json.dumps(res.to_dict()))
    text = _summary(res)
    inside, known = res.truth_inside(), res.truth_known()
    upto = res.levels <= truth_level
    if inside is not None and not (inside[upto] | ~known).all():
        raise SystemExit(f"{title}: the truth left a box at a level up to {truth_level:g}; this is a bug, please report it")
    return {"title": title, "caption": caption, "text": f"{motion.name}: {motion.n} robots, {len(res.times)} steps\n{text}",
            "images": [(png, "trajectories with their boxes per level, and box sides over time"),
                       (gif, "the group over time")],
            "files": [png, gif, f"{stem}.json"]}


def moving_group(out: pathlib.Path) -> dict:
    """A simulated group of 5 robots over 60 s with 4 landmarks: the truth inside every box up to its level."""
    from .simulate_motion import simulate_motion
    from .track import track

    motion = simulate_motion(5, 120, 0.5, seed=7, landmarks=4, rate=2.0, family="tfn", truth_level=0.6,
                             speed_spread=0.03, turn_spread=0.03, angle_spread=0.02, distance_spread=0.02)
    res = track(motion, levels=(0.0, 0.3, 0.6), window=10)
    return _section(out, "track_simulated", motion, res, "Tracking a simulated moving group (eq. 1)",
                    "5 robots driving by eq. 1 with inputs inside their fuzzy odometry, measuring bearings and "
                    "distances to each other and to 4 landmarks at their own times; window of 10 steps. Every cut "
                    "up to r = 0.6 holds the truth, and so must every box.", 0.6)


def mrclam_stretch(out: pathlib.Path, folder=None) -> dict | None:
    """60 s of MRCLAM Dataset 7 (real recordings), or None where they are not at hand."""
    base = find_mrclam(folder)
    if base is None:
        print("MRCLAM recordings not found (fuzzloc demo --mrclam DIR, or $FUZZLOC_MRCLAM): real-data section skipped")
        return None
    from .io.motion_read import parse_motion
    from .io.mrclam import import_mrclam
    from .track import track

    motion = parse_motion(import_mrclam(base / "MRCLAM_Dataset7", MRCLAM_START, MRCLAM_DURATION))
    res = track(motion, levels=(0.0, 0.5), window=10)
    return _section(out, "track_mrclam7", motion, res, "Tracking 5 real robots: MRCLAM Dataset 7, 60 s",
                    f"UTIAS MRCLAM Dataset 7 from {MRCLAM_START:g} s for {MRCLAM_DURATION:g} s: commanded odometry and "
                    "camera range/bearing to each other and to 15 landmarks, with the default error model of "
                    "fuzzloc import mrclam (docs/tracking.md); Vicon ground truth drawn. r = 0 is the calibrated "
                    "support: the truth must stay inside.", 0.0)
