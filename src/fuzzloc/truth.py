"""The ground truth of a group: its exact measurements, and whether cuts hold them.

The checks of every guarantee test: a cut *holds the truth* when the exact value lies in it
(an angle modulo 2π, within :data:`ANGLE_TOLERANCE` and 16 ulps of the magnitudes). Exact
values follow ``docs/conventions.md``: azimuth ``atan2(x_j - x_i, y_j - y_i)`` (clockwise
from north), bearing ``atan2(y_j - y_i, x_j - x_i) - θ_i`` in ``[-π, π)``, distance
``‖p_j - p_i‖``, 0 on the diagonal. A truth is anything with arrays ``x``, ``y`` and
optionally ``heading`` (a :class:`~fuzzloc.scenario.Truth`).
"""

from __future__ import annotations

import numpy as np

from .angles import ANGLE_SLACK, in_arc, wrap_once
from .names import MEASUREMENT_KEYS

__all__ = ["ANGLE_TOLERANCE", "exact_measurements", "exact_at", "truth_inside", "truth_contained"]

ANGLE_TOLERANCE = ANGLE_SLACK
"""Absolute slack of the angle test in :func:`truth_contained`, beside 16 ulps of the magnitudes (see there)."""


def exact_measurements(truth):
    """The exact azimuth, distance and bearing matrices of a configuration.

    Parameters
    ----------
    truth : Truth
        Positions ``x``, ``y`` (and headings ``heading``, for the bearings).

    Returns
    -------
    dict of str to numpy.ndarray
        ``"azimuth"``, ``"distance"`` and (if ``truth.heading`` is set) ``"bearing"``:
        float ``n x n`` arrays, entry ``[i, j]`` from robot ``i`` towards robot ``j``, with
        a zero diagonal. Azimuths are ``atan2(x_j - x_i, y_j - y_i)`` in ``[-pi, pi]``;
        bearings ``atan2(y_j - y_i, x_j - x_i) - theta_i`` wrapped into ``[-pi, pi)``.

    Examples
    --------
    >>> import numpy as np
    >>> from fuzzloc.scenario import Truth
    >>> m = exact_measurements(Truth(np.array([0.0, 0.0]), np.array([0.0, 1.0]), np.array([0.0, 0.0])))
    >>> float(m["azimuth"][0, 1]), float(m["bearing"][0, 1]) == np.pi / 2
    (0.0, True)
    """
    x = np.asarray(truth.x, dtype=np.float64)
    y = np.asarray(truth.y, dtype=np.float64)
    dx = x[None, :] - x[:, None]  # [i, j] = x_j - x_i
    dy = y[None, :] - y[:, None]
    diag = np.eye(x.size, dtype=bool)
    out = {
        "azimuth": np.where(diag, 0.0, np.arctan2(dx, dy)),
        "distance": np.where(diag, 0.0, np.hypot(dx, dy)),
    }
    if truth.heading is not None:
        theta = np.asarray(truth.heading, dtype=np.float64)
        out["bearing"] = np.where(diag, 0.0, wrap_once(np.arctan2(dy, dx) - theta[:, None]))
    return out


def exact_at(truth, i, j, names=MEASUREMENT_KEYS):
    """The exact measurements at the entries ``(i[k], j[k])`` only: arrays of the shape of ``i``.

    The same values, bit for bit, as the entries of :func:`exact_measurements` (0 on the
    diagonal), without its ``n x n`` arrays. ``"bearing"`` needs ``truth.heading``.
    """
    i, j = np.asarray(i, dtype=np.intp), np.asarray(j, dtype=np.intp)
    x = np.asarray(truth.x, dtype=np.float64)
    y = np.asarray(truth.y, dtype=np.float64)
    dx, dy = x[j] - x[i], y[j] - y[i]
    diag = i == j
    out = {}
    for name in names:
        if name == "azimuth":
            v = np.arctan2(dx, dy)
        elif name == "distance":
            v = np.hypot(dx, dy)
        elif name == "bearing":
            if truth.heading is None:
                continue
            v = wrap_once(np.arctan2(dy, dx) - np.asarray(truth.heading, dtype=np.float64)[i])
        else:
            raise ValueError(f"no exact values for {name!r}")
        out[name] = np.where(diag, 0.0, v)
    return out


def _exact_of(truth, pairs=None):
    if isinstance(truth, dict):
        out = {k: np.asarray(v, dtype=np.float64) for k, v in truth.items()}
        return out if pairs is None else {k: v[pairs.ei, pairs.ej] for k, v in out.items()}
    if pairs is None:
        return exact_measurements(truth)
    return exact_at(truth, pairs.ei, pairs.ej)


def truth_inside(truth, cuts, pairs=None):
    """Entry by entry, whether the exact value lies in its cut.

    Parameters
    ----------
    truth : Truth or dict
        The ground truth, or its exact measurements (as from :func:`exact_measurements`).
    cuts : dict of str to IntervalArray
        Cuts by matrix name (``"azimuth"``, ``"distance"``, ``"bearing"``), each of shape
        ``(L, n, n)`` (or ``(n, n)`` for one level). A :class:`~fuzzloc.fuzzy.FuzzyArray`
        (anything with a ``cuts`` attribute) is accepted too.
    pairs : Pairs, optional
        The cuts are in pair form over these pairs, shape ``(L, E)`` (as
        :attr:`fuzzloc.Result.matrices` of a sparse group, with ``result.pairs``); only
        the stored pairs are checked (the others are missing, hence hold any value).

    Returns
    -------
    dict of str to numpy.ndarray
        Boolean arrays of shape ``(L, n, n)``.

    Notes
    -----
    The diagonal's exact value is 0. A distance ``d`` is inside ``[lo, hi]`` iff
    ``lo <= d <= hi`` (no tolerance). An angle ``a`` is inside ``[lo, hi]`` iff some
    ``a + 2 k pi`` lies in it (:func:`fuzzloc.angles.in_arc`, the check of ``truth_kept`` too):
    any cut at least 2 pi wide (or unbounded) contains every angle; the slack,
    :func:`~fuzzloc.angles.angle_slack` of ``a``, ``lo``, ``hi``, covers the floating-point
    rounding of the shift and of ``pi``, and is applied only to angles. An empty cut (``nan``
    bounds) contains nothing.
    """
    exact = _exact_of(truth, pairs)
    out = {}
    for name, c in cuts.items():
        if name not in exact:
            raise ValueError(f"no exact values for {name!r} (have: {', '.join(exact)})")
        c = getattr(c, "cuts", c)
        lo, hi = np.asarray(c.lo, dtype=np.float64), np.asarray(c.hi, dtype=np.float64)
        e = exact[name]
        if lo.shape[lo.ndim - e.ndim:] != e.shape:
            raise ValueError(f"{name} cuts have shape {lo.shape}, expected (L, {', '.join(map(str, e.shape))})")
        if lo.ndim == e.ndim:
            lo, hi = lo[None], hi[None]
        if name == "distance":
            out[name] = (lo <= e) & (e <= hi)
            continue
        with np.errstate(invalid="ignore", over="ignore"):
            out[name] = in_arc(e, lo, hi)
    return out


def truth_contained(truth, cuts, levels=None, by_name=False, pairs=None):
    """Per level, whether every exact value lies in its cut.

    Parameters
    ----------
    truth : Truth or dict
        The ground truth, or its exact measurements.
    cuts : dict of str to IntervalArray
        Cuts of shape ``(L, n, n)`` by matrix name (see :func:`truth_inside`, which
        describes the exact test, modulo 2 pi with a ``1e-12`` slack for angles).
    levels : array_like, optional
        The L levels; only checked against the cuts' leading axis.
    by_name : bool
        Return one array per matrix instead of their conjunction.
    pairs : Pairs, optional
        The cuts are in pair form ``(L, E)`` over these pairs (see :func:`truth_inside`).

    Returns
    -------
    numpy.ndarray or dict of str to numpy.ndarray
        Boolean array of shape ``(L,)``: level ``l`` is true iff every entry (diagonal
        included, as 0) of every matrix contains its exact value at that level. With
        ``by_name``, a dict of such arrays.
    """
    inside = truth_inside(truth, cuts, pairs)
    per = {k: v.reshape(v.shape[0], -1).all(axis=1) for k, v in inside.items()}
    if levels is not None:
        L = np.asarray(levels).reshape(-1).size
        for k, v in per.items():
            if v.shape[0] != L:
                raise ValueError(f"{k} cuts have {v.shape[0]} levels, but {L} levels were given")
    if by_name:
        return per
    if not per:
        return np.ones(0 if levels is None else np.asarray(levels).reshape(-1).size, dtype=bool)
    return np.logical_and.reduce(list(per.values()))
