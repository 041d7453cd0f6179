"""What the MRCLAM ground truth (Vicon) says: poses at any time, true motion, true measurements.

Used by the importer (the ``truth`` of a motion file), by ``tools/calibrate_mrclam.py`` (the
error model's statistics) and by the tests. Everything is vectorized over times or measurements.
"""

from __future__ import annotations

import numpy as np

__all__ = ["MAX_GAP", "poses_at", "true_motion", "true_measurements", "wrap"]

#: a ground-truth hole longer than this (s) is not interpolated across: poses inside it are unknown
MAX_GAP = 0.25


def wrap(a):
    """Angles to ``[-pi, pi)``."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def poses_at(gt, times, max_gap: float = MAX_GAP):
    """One robot's pose at ``times``, linearly interpolated between its Vicon samples.

    Parameters
    ----------
    gt : ndarray
        ``(T, 4)`` rows ``t, x, y, heading`` sorted by time.
    times : array_like
        The times (s, the dataset's time base).
    max_gap : float
        Times outside the samples' span or inside a hole longer than this are ``NaN``.

    Returns
    -------
    x, y, heading : ndarray
        The heading is interpolated on the unwrapped sequence (continuous over time).
    """
    t = np.asarray(times, dtype=np.float64)
    th = np.unwrap(gt[:, 3])
    out = [np.interp(t, gt[:, 0], gt[:, k]) for k in (1, 2)] + [np.interp(t, gt[:, 0], th)]
    j = np.searchsorted(gt[:, 0], t, side="right")  # gt[j - 1, 0] <= t < gt[j, 0]
    inside = (j > 0) & (t <= gt[-1, 0])
    jc = np.clip(j, 1, len(gt) - 1)
    hole = (gt[jc, 0] - gt[jc - 1, 0] > max_gap) & (t > gt[jc - 1, 0])
    unknown = ~inside | hole
    for a in out:
        a[unknown] = np.nan
    return tuple(out)


def true_motion(gt, ta, tb, max_gap: float = MAX_GAP):
    """Speed and turn rate over each interval ``[ta, tb]`` that eq. 1 with constant inputs gives.

    The arc from the pose at ``ta`` to the pose at ``tb`` with a constant turn rate ``w = dθ / h``
    has the chord ``2 (v / w) sin(dθ / 2)`` along the mean heading ``θ_a + dθ / 2``; hence
    ``v = (projection of the displacement on the mean heading) / h · (dθ / 2) / sin(dθ / 2)``.
    An estimate of the true inputs (the real ones vary within the interval): margins cover that.

    Returns
    -------
    v, omega : ndarray
        ``NaN`` where either end's pose is unknown (see :func:`poses_at`).
    """
    xa, ya, tha = poses_at(gt, ta, max_gap)
    xb, yb, thb = poses_at(gt, tb, max_gap)
    h = np.asarray(tb, dtype=np.float64) - np.asarray(ta, dtype=np.float64)
    dth = thb - tha
    mid = tha + 0.5 * dth
    half = 0.5 * dth
    small = np.abs(half) < 1e-9
    arc = np.where(small, 1.0, half / np.sin(np.where(small, 1.0, half)))
    with np.errstate(invalid="ignore", divide="ignore"):
        v = ((xb - xa) * np.cos(mid) + (yb - ya) * np.sin(mid)) * arc / h
        return v, dth / h


def true_measurements(ds, meas, max_gap: float = MAX_GAP):
    """The true range and bearing of measurement rows ``t, from, to, ...`` of a dataset.

    ``to`` is a subject (0-4 a robot, 5 + k landmark k); the bearing is
    ``atan2(yj - yi, xj - xi) - θ_i`` (as in ``docs/conventions.md``), wrapped to ``[-pi, pi)``;
    the range is centre to centre (robot) or centre to landmark. ``NaN`` where a pose is unknown.

    Parameters
    ----------
    ds : MrclamDataset
    meas : ndarray
        ``(M, >= 3)`` rows ``t, from, to``.
    """
    t, i, j = meas[:, 0], meas[:, 1].astype(np.int64), meas[:, 2].astype(np.int64)
    xi, yi, thi, xj, yj = (np.full(len(t), np.nan) for _ in range(5))
    for r, gt in enumerate(ds.truth):
        s = i == r
        xi[s], yi[s], thi[s] = poses_at(gt, t[s], max_gap)
        s = j == r
        xj[s], yj[s], _ = poses_at(gt, t[s], max_gap)
    lm = j >= len(ds.truth)
    xj[lm] = ds.landmarks[j[lm] - len(ds.truth), 0]
    yj[lm] = ds.landmarks[j[lm] - len(ds.truth), 1]
    dx, dy = xj - xi, yj - yi
    return np.hypot(dx, dy), wrap(np.arctan2(dy, dx) - thi)
