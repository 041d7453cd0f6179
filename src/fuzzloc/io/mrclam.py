"""The MRCLAM importer: a stretch of a UTIAS MRCLAM recording as a ``fuzzloc-motion/1`` object.

::

    from fuzzloc.io.mrclam import import_mrclam
    d = import_mrclam("MRCLAM_Dataset7", start=120.0, duration=60.0)   # a dict, parse_motion(d) reads it

Robots 0-4 are the dataset's robots 1-5, landmarks ``"L0"``-``"L14"`` its subjects 6-20 (at their
listed positions). Measurements carry a barcode, mapped to a subject through ``Barcodes.dat``;
those whose barcode is in no file, or is the measuring robot's own, are dropped and counted in
``meta``. Times stay in the dataset's own (Unix) time base; ``start`` counts seconds from the
dataset's first record. The fuzzy numbers come from a :class:`MrclamErrorModel` (defaults
calibrated on Datasets 6 and 7; ``docs/tracking.md``, "The MRCLAM error model").
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..scenario import ScenarioError
from .mrclam_files import FIRST_LANDMARK_SUBJECT, ROBOTS, MrclamDataset, read_dataset
from .mrclam_model import MrclamErrorModel, merge_odometry, range_params, trap_params
from .mrclam_spans import span_commands, span_times
from .mrclam_truth import poses_at

__all__ = ["import_mrclam", "MrclamErrorModel"]

FORMAT = "fuzzloc-motion/1"
LANDMARKS = 20 - FIRST_LANDMARK_SUBJECT + 1


def _positive(name, value, allow_zero):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value < 0 or (value == 0 and not allow_zero):
        raise ValueError(f"{name}: expected a finite number {'>=' if allow_zero else '>'} 0, got {value!r}")
    return float(value)


def import_mrclam(dataset_dir, start, duration, error_model: MrclamErrorModel | None = None,
                  truth_rate: float = 10.0) -> dict:
    """Read ``duration`` seconds of a MRCLAM dataset from ``start`` s after its first record.

    Parameters
    ----------
    dataset_dir : path or MrclamDataset
        A folder with the dataset's 17 files (``.dat`` or ``.dat.gz``), or the dataset already
        read by :func:`~fuzzloc.io.mrclam_files.read_dataset` (to import several windows).
    start, duration : float
        The window ``[t0 + start, t0 + start + duration]``, ``t0`` the dataset's first record (s).
    error_model : MrclamErrorModel, optional
        The fuzzy numbers' supports and cores (default: the calibrated one).
    truth_rate : float
        The ground truth is resampled (interpolated, headings unwrapped) at this rate (Hz).

    Returns
    -------
    dict
        A ``fuzzloc-motion/1`` object: ``landmarks``, ``odometry`` (merged over
        ``error_model.merge`` s), ``measurements`` (range as ``distance``, ``bearing``), ``truth``
        and ``meta`` (source, window, ``dt`` = the merge period, the error model, what was dropped).

    Raises
    ------
    ScenarioError
        A missing directory or file, or a table that is not the dataset's (naming the file).
    ValueError
        A bad number (``start``, ``duration``, ``truth_rate``), or a window outside the recording.
    """
    model = MrclamErrorModel() if error_model is None else error_model
    start, duration = _positive("start", start, True), _positive("duration", duration, False)
    truth_rate = _positive("truth_rate", truth_rate, False)
    ds = dataset_dir if isinstance(dataset_dir, MrclamDataset) else read_dataset(dataset_dir)
    where = ds.name if isinstance(dataset_dir, MrclamDataset) else os.fspath(dataset_dir)
    last = max(float(a[-1, 0]) for a in (*ds.truth, *ds.odometry) if len(a))
    if ds.t0 + start >= last:
        raise ScenarioError(where, "start", f"{start:g} s is after the end of the recording "
                            f"({last - ds.t0:.3f} s after its first record)")
    ws = round(ds.t0 + start, 6)
    we = round(ws + duration, 6)
    odometry, odo_count = _odometry(ds, ws, we, model)
    measurements, kept = _measurements(ds, ws, we, model)
    if not odometry and not measurements:
        raise ScenarioError(where, "start, duration", f"the window [{start:g}, {start + duration:g}] s "
                            "holds neither odometry nor measurements")
    if (we - ws) * truth_rate > MAX_TRUTH_ROWS:  # the grid is built whole: refuse it before, not as a MemoryError
        raise ScenarioError(where, "duration, truth_rate", f"{duration:g} s of truth at {truth_rate:g} Hz is "
                            f"{(we - ws) * truth_rate:.3g} rows, more than {MAX_TRUTH_ROWS:.0e}")
    truth, truth_dropped = _truth(ds, ws, we, truth_rate)
    out = {
        "format": FORMAT,
        "n": ROBOTS,
        "name": f"{ds.name} +{start:g} s, {duration:g} s",
        "meta": _meta(ds, start, duration, ws, we, model, kept, odo_count, truth_dropped, truth_rate),
        "landmarks": _landmarks(ds, model),
        "odometry": odometry,
        "measurements": measurements,
    }
    spans = _spans(ds, ws, we, model)
    if spans:
        out["spans"] = spans
    if truth is not None:
        out["truth"] = truth
    return out


def _odometry(ds: MrclamDataset, ws, we, model):
    """The merged samples of every robot, sorted by (robot, t), as file items."""
    items, raw = [], 0
    for r, odo in enumerate(ds.odometry):
        m = merge_odometry(odo, ws, we, model.merge, model.lag)
        raw += int(np.sum((odo[:, 0] >= ws) & (odo[:, 0] < we)))
        v = trap_params(model.v, *m["v"]).tolist()
        w = trap_params(model.omega, *m["omega"]).tolist()
        items += [{"t": t, "robot": r, "v": {"trap": a}, "omega": {"trap": b}} for t, a, b in zip(m["t"].tolist(), v, w)]
    return items, raw


def _spans(ds: MrclamDataset, ws, we, model):
    """The spans of every robot and span length of the model, starting every merge period (0.5 s
    without merging) from the window's start, as file items sorted by (robot, length, t0)."""
    items = []
    every = model.merge if model.merge > 0 else 0.5
    for r, odo in enumerate(ds.odometry):
        if not len(odo):
            continue
        for sp in model.spans:
            t0, t1 = span_times(ws, we, every, sp.length, float(odo[0, 0]), model.span_lag)
            if not len(t0):
                continue
            c = span_commands(odo, t0, t1, model.span_lag)
            turn = trap_params(sp.turn, c["turn"], c["turn"]).tolist()
            sweep = trap_params(sp.sweep, *c["sweep"]).tolist()
            adv = trap_params(sp.advance, c["distance"], c["distance"]).tolist()
            items += [{"robot": r, "t0": a, "t1": b, "turn": {"trap": p}, "sweep": {"trap": q}, "advance": {"trap": d}}
                      for a, b, p, q, d in zip(t0.tolist(), t1.tolist(), turn, sweep, adv)]
    return items


def _measurements(ds: MrclamDataset, ws, we, model):
    """Range (as ``distance``) and bearing of every measurement in the window, sorted by time."""
    m = ds.meas[(ds.meas[:, 0] >= ws) & (ds.meas[:, 0] <= we)]
    to = m[:, 2].astype(np.int64)
    lm = to >= ROBOTS
    dist = np.empty((len(m), 4))
    brg = np.empty((len(m), 4))
    for sel, prefix in ((~lm, ""), (lm, "landmark_")):
        dist[sel] = range_params(model, prefix, m[sel, 3], m[sel, 4])  # the range by the bearing read with it
        brg[sel] = trap_params(getattr(model, prefix + "bearing"), m[sel, 4], m[sel, 4])
    target = [j if j < ROBOTS else f"L{j - ROBOTS}" for j in to.tolist()]
    items = [{"t": t, "from": i, "to": j, "distance": {"trap": d}, "bearing": {"trap": b}}
             for t, i, j, d, b in zip(m[:, 0].tolist(), m[:, 1].astype(np.int64).tolist(), target, dist.tolist(), brg.tolist())]
    return items, {"robot": int(np.sum(~lm)), "landmark": int(np.sum(lm))}


def _landmarks(ds: MrclamDataset, model):
    """Each landmark at its listed position, ``tfn(p - k σ, p, p + k σ)`` (crisp when ``k σ = 0``)."""
    k = model.landmark_sigmas
    out = []
    for x, y, sx, sy in ds.landmarks.tolist():
        out.append({key: ({"tfn": [p - k * s, p, p + k * s]} if k * s > 0 else p) for key, p, s in (("x", x, sx), ("y", y, sy))})
    return out


#: the most rows of the resampled ground truth an import builds (5 robots, 3 numbers each)
MAX_TRUTH_ROWS = 10**7


def _truth(ds: MrclamDataset, ws, we, rate):
    """The Vicon poses on a grid of ``rate`` Hz over the window; times where a robot's pose is
    unknown (outside its recording, or inside a hole of its samples) are left out, because a
    motion file's truth row holds every robot."""
    steps = int(math.floor((we - ws) * rate + 1e-9))
    t = np.round(ws + np.arange(steps + 1) / rate, 6)
    poses = [poses_at(g, t) for g in ds.truth]
    x, y, h = (np.column_stack([p[k] for p in poses]) for k in range(3))
    known = np.isfinite(x).all(axis=1) & np.isfinite(y).all(axis=1) & np.isfinite(h).all(axis=1)
    if not known.any():
        return None, int(len(t))
    r6 = lambda a: np.round(a[known], 6).tolist()  # noqa: E731 -- Vicon gives 1e-7 m, 1e-4 rad
    return {"t": t[known].tolist(), "x": r6(x), "y": r6(y), "heading": r6(h)}, int(np.sum(~known))


def _meta(ds, start, duration, ws, we, model, kept, odo_count, truth_dropped, truth_rate):
    in_window = lambda times: int(np.sum((times >= ws) & (times <= we)))  # noqa: E731
    meta = {"dt": model.merge} if model.merge > 0 else {}  # the tracker's step: the samples' period
    return meta | {
        "source": f"UTIAS MRCLAM {ds.name} (Leung et al., IJRR 30(8) 2011)",
        "dataset_t0": ds.t0,
        "start": start,
        "duration": duration,
        "window": [ws, we],
        "robots": "robot i is the dataset's robot i + 1",
        "landmarks": "landmark Lk is the dataset's subject k + 6",
        "measurements_robot": kept["robot"],
        "measurements_landmark": kept["landmark"],
        "dropped_unknown_barcode": in_window(ds.misread_t),
        "dropped_own_barcode": in_window(ds.own_t),
        "odometry_raw_samples": odo_count,
        "truth_rate": truth_rate,
        "truth_times_dropped": truth_dropped,
        "error_model": model.to_dict(),
    }
