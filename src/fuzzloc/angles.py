"""Angles modulo 2π as intervals with an arbitrary representative.

An angle interval ``[a]`` stands for the arc ``{a + 2kπ : a in [a], k integer}``; any
representative may be used, and the contractors below never assume a branch. The
central operation is the contractor of ``α ~ β`` (α ≡ β mod 2π, the paper's eq. 32).

Why not eq. 33: ``sin(α - β) = 0`` holds for ``α ≡ β`` *and* for ``α ≡ β + π``; as a
constraint it keeps a spurious branch half a turn away, so it is not used here.
"""

from __future__ import annotations

import numpy as np

from . import intervals as I
from .intervals import PI_HI, TWO_PI_LO, IntervalArray, as_interval
from .reverse import hull_in_periodic

__all__ = ["TURN", "turn_around", "wrap", "wrap_once", "normalize", "same_angle", "contract_same_angle", "nearest_branch",
           "in_arc", "angle_slack", "beyond_two_turns", "ANGLE_MAX", "angle_too_large", "too_large_text"]

#: the whole turn ``[-π, π]``, outward: every angle has a representative in it (a missing
#: angle is that turn; unlike ``[-inf, inf]``, the periodic backward projections can narrow it)
TURN = IntervalArray(-PI_HI, PI_HI)


def turn_around(centre):
    """The whole turns ``[c - π, c + π]`` centred on the float angles ``centre``, one step outward
    on each side (``lo``, ``hi`` arrays): every angle has a representative in each, as in :data:`TURN`
    (the width is at least ``2 PI_HI >= 2π``), but an arc around ``c`` lies in it whole."""
    return np.nextafter(centre - PI_HI, -np.inf), np.nextafter(centre + PI_HI, np.inf)


def wrap(theta):
    """Float angles mapped into ``[-π, π)`` (plain floating point, for display and data)."""
    t = np.asarray(theta, dtype=float)
    return (t + np.pi) % (2 * np.pi) - np.pi


#: the absolute part of :func:`angle_slack` (rad)
ANGLE_SLACK = 1e-12
#: the largest magnitude of an angle read from a file (rad; 34 years of turning at 1 rad/s): beyond
#: it the compiled sines and cosines answer [-1, 1], and a check modulo 2π would be off by more than
#: its slack, 2^-18 rad (a truth heading of 1e308 read as inside every arc)
ANGLE_MAX = 2.0**30
#: two turns, beyond which an angle is likely given in degrees (:func:`beyond_two_turns`)
TWO_TURNS = 4 * np.pi


def angle_slack(*angles):
    """The slack of a check of computed angles against arcs: :data:`ANGLE_SLACK` and 16 ulps of the
    largest magnitude (the difference and the reduction by 2π round by ulps of it: 1.5e-11 rad
    for a heading 1e5 rad along); non-finite magnitudes count as 0."""
    size = np.zeros(np.broadcast_shapes(*(np.shape(a) for a in angles)))
    for a in angles:
        a = np.abs(np.asarray(a, dtype=float))
        size = np.maximum(size, np.where(np.isfinite(a), a, 0.0))
    return ANGLE_SLACK + 2.0**-48 * size


def in_arc(theta, lo, hi):
    """Whether the float angles ``theta`` lie in the arcs ``[lo, hi]`` modulo 2π (a check of a
    computed truth against a box, not a contractor), within :func:`angle_slack`. An arc a turn
    wide or wider holds every angle."""
    theta, lo, hi = (np.asarray(a, dtype=float) for a in (theta, lo, hi))
    with np.errstate(invalid="ignore"):
        w = hi - lo
        tol = angle_slack(theta, lo, hi)
        return (np.mod(theta - lo + tol, 2 * np.pi) <= w + 2.0 * tol) | (w >= 2 * np.pi)


def angle_too_large(lo, hi=None):
    """Where the cuts ``[lo, hi]`` (the angles ``lo`` without ``hi``) lie wholly beyond
    :data:`ANGLE_MAX` in magnitude, on one side of 0 (NaN: ``False``)."""
    return _beyond(lo, lo if hi is None else hi, ANGLE_MAX)


def too_large_text(value) -> str:
    """Why an angle beyond :data:`ANGLE_MAX` is refused, for an error message."""
    return (f"an angle of {value:g} rad, beyond 2^30 rad: its value modulo 2π is lost to rounding "
            "(angles are in radians)")


def beyond_two_turns(lo, hi):
    """Where a cut ``[lo, hi]`` lies beyond two turns on both ends (``min(|lo|, |hi|) > 4π``, one
    sign): an angle given in degrees, most likely (90 for a quarter turn), since unwrapped angles
    (a bearing ``atan2 - heading`` spans ``(-2π, 2π)``) stay within two turns. NaN: ``False``."""
    return _beyond(lo, hi, TWO_TURNS)


def _beyond(lo, hi, bound):
    """Where ``min(|lo|, |hi|) > bound`` with ``lo`` and ``hi`` of one sign (NaN: ``False``)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    with np.errstate(invalid="ignore"):
        return (np.minimum(np.abs(lo), np.abs(hi)) > bound) & (np.sign(lo) == np.sign(hi))


def wrap_once(theta):
    """Float angles in ``(-3π, 3π)`` mapped into ``[-π, π)`` by at most one shift of 2π.

    Values already in ``[-π, π)`` are returned unchanged (bit for bit), unlike a modulo:
    exact measurements keep the doubles atan2 gave them.
    """
    t = np.asarray(theta, dtype=np.float64)
    two_pi = 2.0 * np.pi
    t = np.where(t >= np.pi, t - two_pi, np.where(t < -np.pi, t + two_pi, t))
    # A shift can round onto the excluded end point π.
    return np.where(t >= np.pi, t - two_pi, t)


def nearest_branch(a, reference):
    """The representative ``a + 2kπ`` of each angle interval whose midpoint is nearest ``reference``.

    The shift by ``2kπ`` is done in interval arithmetic, so the result encloses the
    exactly shifted arc.
    """
    a = as_interval(a)
    ref = np.asarray(reference, dtype=float)
    with np.errstate(invalid="ignore"):
        k = np.round((I.midpoint(a) - ref) / TWO_PI_LO)
    k = np.where(np.isfinite(k), k, 0.0)
    out = a - as_interval(k) * I.TWO_PI
    return _where_zero_shift(k, a, out)


def normalize(a, center=0.0):
    """The representative of each arc whose midpoint lies within π of ``center``."""
    return nearest_branch(a, center)


def _where_zero_shift(k, a, shifted):
    # Keep the exact input where no shift was needed (avoids needless outward rounding).
    same = k == 0
    return IntervalArray.wrap(np.where(same, a.lo, shifted.lo), np.where(same, a.hi, shifted.hi), check=False)


def same_angle(a, b):
    """Contract ``α ~ β``: the hull of ``{α in A : ∃β in B, α ≡ β mod 2π}``.

    Minimal for arcs of width at most π (then ``A`` meets at most one translate
    ``B + 2kπ`` but for a single touching point), and valid for any width.
    """
    b = as_interval(b)
    return hull_in_periodic(a, b.lo, b.hi)


def contract_same_angle(a, b):
    """Contract both sides of ``α ~ β``; returns ``(A', B')``."""
    a2 = same_angle(a, b)
    return a2, same_angle(b, a2)
