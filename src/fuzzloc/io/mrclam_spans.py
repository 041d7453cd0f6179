"""What the MRCLAM commands say over spans of seconds: turn, sweep and distance from their integrals.

Over a span ``[ta, tb]`` of one robot the commands (lagged by ``lag`` s: the robots follow them with
a delay) are integrated exactly (they are piecewise constant): ``C(t)`` the commanded heading
change since ``ta``, ``S(t)`` the commanded distance. The span's commanded values are

- **turn** ``C(tb)``, for ``θ(tb) − θ(ta)``;
- **sweep** the hull of ``0``, every ``C(s)`` and every ``C(tb) − C(s)`` (``s`` in the span), for the
  heading changes from ``ta`` to any instant of the span and from it to ``tb``;
- **distance** ``S(tb)``, for the path length ``∫ v``.

The commands' errors (lag, rounding of speed) largely cancel over a span, so these bound the true
values far more tightly than the per-sample supports chained (``docs/tracking.md``, "Spans").
Everything is vectorized over spans; :func:`span_commands` is shared by the importer and
``tools/calibrate_mrclam.py``.
"""

from __future__ import annotations

import numpy as np

from .mrclam_model import _range_extrema

__all__ = ["integrals", "span_commands", "span_times"]

#: the most spans of one length per robot (0.01 s apart over the 894 s of Dataset 7 make 89 400)
MAX_SPANS = 10**6


def integrals(odo, times):
    """``(∫v, ∫ω)`` of one robot's piecewise-constant commands from its first command to each of
    ``times`` (0 before it: the robot stands still until its first command)."""
    t = np.asarray(times, dtype=np.float64)
    tt = odo[:, 0]
    j = np.searchsorted(tt, t, side="right") - 1
    jc = np.maximum(j, 0)
    out = []
    for c in (1, 2):
        cum = np.r_[0.0, np.cumsum(np.diff(tt) * odo[:-1, c])]
        out.append(np.where(j >= 0, cum[jc] + odo[jc, c] * (t - tt[jc]), 0.0))
    return out


def span_commands(odo, ta, tb, lag: float):
    """The commanded turn, sweep and distance of every span ``[ta[k], tb[k]]`` of one robot.

    Parameters
    ----------
    odo : ndarray
        ``(K, 3)`` rows ``t, v, omega`` sorted by time (the whole file).
    ta, tb : ndarray
        The spans' ends (``ta < tb``).
    lag : float
        The commands in force at ``t − lag`` drive the robot at ``t``.

    Returns
    -------
    dict
        ``turn`` (S,), ``sweep`` ``(lo, hi)``, ``distance`` (S,).
    """
    ta, tb = np.asarray(ta, dtype=np.float64), np.asarray(tb, dtype=np.float64)
    va, wa = integrals(odo, ta - lag)
    vb, wb = integrals(odo, tb - lag)
    # the extrema of the piecewise-linear ∫ω over a span are at its ends or at command times inside it
    knots = odo[:, 0]
    _, wk = integrals(odo, knots)
    i = np.searchsorted(knots, ta - lag, side="right")
    k = np.searchsorted(knots, tb - lag, side="left") - 1
    inner = k >= i
    ic = np.minimum(i, len(wk) - 1)
    lo_in, hi_in = _range_extrema(wk, ic, np.where(inner, np.minimum(k, len(wk) - 1), ic))
    lo_c = np.minimum(np.where(inner, lo_in, np.inf), np.minimum(wa, wb))
    hi_c = np.maximum(np.where(inner, hi_in, -np.inf), np.maximum(wa, wb))
    turn = wb - wa
    # prefix increments C(s) - C(ta) in [lo_c - wa, hi_c - wa]; suffix C(tb) - C(s) in [wb - hi_c, wb - lo_c]
    lo = np.minimum(0.0, np.minimum(lo_c - wa, wb - hi_c))
    hi = np.maximum(0.0, np.maximum(hi_c - wa, wb - lo_c))
    return {"turn": turn, "sweep": (lo, hi), "distance": vb - va}


def span_times(start: float, end: float, every: float, length: float, first_command: float, lag: float):
    """``(t0, t1)`` of the spans of ``length`` s starting at ``start + k every`` inside ``[start, end]``,
    whose commands (lagged) begin after the robot's first command. Where ``length`` is a whole number
    of ``every``, ``t1`` is computed as ``start + (k + m) every``, the very double of a later start (and
    of the tracker's step time there: no node a rounding error away from another)."""
    if not (every > 0 and length > 0):
        return np.empty(0), np.empty(0)
    count = np.floor((end - length - start) / every + 1e-9) + 1
    if not count <= MAX_SPANS:
        raise ValueError(f"spans of {length:g} s starting every {every:g} s over {end - start:g} s would be {count:.3g} "
                         f"per robot, more than {MAX_SPANS:,}: give a longer merge period (--merge) or no spans (--spans none)")
    k = np.arange(max(int(count), 0))
    m = float(round(length / every))  # a float: the same doubles below 2**53, no overflow beyond
    t0 = start + k * every
    t1 = start + (k + m) * every if abs(m * every - length) < 1e-9 * length else t0 + length
    keep = (t0 - lag >= first_command) & (t1 <= end)
    return t0[keep], t1[keep]
