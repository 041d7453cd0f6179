"""Backward (reverse) projections of the elementary operations, for forward-backward contraction.

Each function contracts the arguments of one primitive constraint ``z = f(x, y)`` and
returns the contracted arguments. Its docstring states the set whose hull it returns;
the hull is enclosed with outward rounding (it may be a few ulps wider, never narrower).
All functions act elementwise on broadcastable :class:`~fuzzloc.intervals.IntervalArray`
operands; none loops over elements.
"""

from __future__ import annotations

import numpy as np

from . import intervals as I
from .intervals import PI_HI, TWO_PI_LO, IntervalArray, as_interval

__all__ = [
    "bwd_where_narrowed",
    "bwd_add",
    "bwd_sub",
    "bwd_mul",
    "bwd_div",
    "bwd_neg",
    "bwd_sqr",
    "bwd_sqrt",
    "bwd_exp",
    "bwd_log",
    "bwd_abs",
    "bwd_sin",
    "bwd_cos",
    "bwd_atan2",
    "bwd_minimum",
    "bwd_maximum",
    "mul_rev",
    "hull_in_periodic",
]

_NONNEG = IntervalArray.wrap(np.asarray(0.0), np.asarray(np.inf), check=False)
_NONPOS = IntervalArray.wrap(np.asarray(-np.inf), np.asarray(0.0), check=False)
# Beyond this magnitude the period index of a bound is not computed reliably: no contraction.
_PERIODIC_SAFE_MAX = 2.0**40


def bwd_add(z, x, y):
    """Contract ``z = x + y``: the hulls of ``{x in X : ∃y in Y, x + y in Z}`` and of
    ``{y in Y : ∃x in X', x + y in Z}``."""
    x = I.intersect(x, as_interval(z) - y)
    y = I.intersect(y, as_interval(z) - x)
    return x, y


def bwd_sub(z, x, y):
    """Contract ``z = x - y``: the hulls of ``{x in X : ∃y in Y, x - y in Z}`` and of
    ``{y in Y : ∃x in X', x - y in Z}``."""
    x = I.intersect(x, as_interval(z) + y)
    y = I.intersect(y, as_interval(x) - z)
    return x, y


def bwd_neg(z, x):
    """Contract ``z = -x``: ``{x in X : -x in Z}``."""
    return I.intersect(x, -as_interval(z))


def mul_rev(y, z, x):
    """The hull of ``{x in X : ∃y in Y, x * y in Z}``.

    Division by a ``Y`` that straddles 0 splits into the two half-intervals, so that the
    gap between the two branches of ``Z / Y`` is not kept.
    """
    x, y, z = as_interval(x), as_interval(y), as_interval(z)
    with np.errstate(invalid="ignore"):
        straddles = (y.lo < 0) & (y.hi > 0)
    if not straddles.any():
        # One piece: Z / Y is already the hull over y != 0 (and its empty halves are slow to divide).
        out = I.intersect(x, z / y)
    else:
        neg = I.intersect(x, z / I.intersect(y, _NONPOS))
        pos = I.intersect(x, z / I.intersect(y, _NONNEG))
        out = I.hull(neg, pos)
    # y = 0 is allowed when 0 is in Z: then every x is consistent.
    free = I.contains(y, 0.0) & I.contains(z, 0.0)
    if free.any():
        out = _where(free, x, out)
    return out


def bwd_mul(z, x, y):
    """Contract ``z = x * y``: the hulls of ``{x in X : ∃y in Y, x y in Z}`` and of
    ``{y in Y : ∃x in X', x y in Z}``."""
    x = mul_rev(y, z, x)
    y = mul_rev(x, z, y)
    return x, y


def bwd_div(z, x, y):
    """Contract ``z = x / y`` (``y != 0``): the hulls of ``{x in X : ∃y in Y, x / y in Z}``
    and of ``{y in Y : ∃x in X', x / y in Z}``."""
    x = I.intersect(x, as_interval(z) * y)
    y = mul_rev(z, x, y)  # x = z * y
    return x, y


def bwd_sqr(z, x):
    """Contract ``z = x**2``: the hull of ``{x in X : x**2 in Z}``."""
    r = I.sqrt(z)
    return I.hull(I.intersect(x, r), I.intersect(x, -r))


def bwd_sqrt(z, x):
    """Contract ``z = sqrt(x)``: the hull of ``{x in X : x >= 0, sqrt(x) in Z}``."""
    return I.intersect(x, I.sqr(I.intersect(z, _NONNEG)))


def bwd_exp(z, x):
    """Contract ``z = exp(x)``: ``{x in X : exp(x) in Z}``."""
    return I.intersect(x, I.log(z))


def bwd_log(z, x):
    """Contract ``z = log(x)``: ``{x in X : x > 0, log(x) in Z}``."""
    return I.intersect(x, I.exp(z))


def bwd_abs(z, x):
    """Contract ``z = |x|``: the hull of ``{x in X : |x| in Z}``."""
    zp = I.intersect(z, _NONNEG)
    return I.hull(I.intersect(x, zp), I.intersect(x, -zp))


def bwd_minimum(z, x, y):
    """Contract ``z = min(x, y)``: the hulls of ``{x in X : ∃y in Y, min(x, y) in Z}`` and
    of ``{y in Y : ∃x in X', min(x, y) in Z}``."""
    x, y, z = as_interval(x), as_interval(y), as_interval(z)
    x = _bwd_min_one(z, x, y)
    y = _bwd_min_one(z, y, x)
    return x, y


def _bwd_min_one(z, x, y):
    # min(x, y) >= z.lo forces x >= z.lo; if y cannot reach down to Z, x is the minimum.
    # [z.lo, inf], kept canonical: empty (not [nan, inf]) when Z is empty.
    x = I.intersect(x, IntervalArray.wrap(z.lo, np.where(np.isnan(z.lo), np.nan, np.inf), check=False))
    forced = y.lo > z.hi
    return _where(forced, I.intersect(x, z), x) if forced.any() else x


def bwd_maximum(z, x, y):
    """Contract ``z = max(x, y)``: the hulls of ``{x in X : ∃y in Y, max(x, y) in Z}`` and
    of ``{y in Y : ∃x in X', max(x, y) in Z}``."""
    x, y = bwd_minimum(-as_interval(z), -as_interval(x), -as_interval(y))
    return -x, -y


# ---------------------------------------------------------------- periodic functions


def hull_in_periodic(x, p_lo, q_hi):
    """The hull of ``X ∩ ⋃_k [p + 2kπ, q + 2kπ]``, for bounds ``p_lo <= p`` and ``q_hi >= q``.

    The family is taken as ``[p_lo + 2kπ, q_hi + 2kπ]`` with outward rounding, which only
    enlarges it: the result always contains the exact hull. nan bounds mean an empty family.
    """
    x = as_interval(x)
    p_lo, q_hi = np.broadcast_arrays(np.asarray(p_lo, float), np.asarray(q_hi, float))
    shape = np.broadcast_shapes(x.shape, p_lo.shape)
    xl, xh = np.broadcast_to(x.lo, shape), np.broadcast_to(x.hi, shape)
    p_lo, q_hi = np.broadcast_to(p_lo, shape), np.broadcast_to(q_hi, shape)
    with np.errstate(invalid="ignore", over="ignore"):
        no_family = np.isnan(p_lo) | np.isnan(q_hi) | (p_lo > q_hi)
        covers = (q_hi - p_lo) >= TWO_PI_LO
        # Each bound on its own: an unbounded (or huge) end does not stop the other's contraction.
        huge_lo = np.isfinite(xl) & (np.abs(xl) > _PERIODIC_SAFE_MAX)
        huge_hi = np.isfinite(xh) & (np.abs(xh) > _PERIODIC_SAFE_MAX)
        # The periodic search only where it can contract: not for a family covering the
        # whole turn (a missing angle), nor for an empty x.
        work = ~covers & ~no_family & ~np.isnan(xl)
        if work.all():
            new_lo = _first_member(xl, p_lo, q_hi)
            new_hi = -_first_member(-xh, -q_hi, -p_lo)
        else:
            new_lo, new_hi = xl.copy(), xh.copy()
            if work.any():
                new_lo[work] = _first_member(xl[work], p_lo[work], q_hi[work])
                new_hi[work] = -_first_member(-xh[work], -q_hi[work], -p_lo[work])
        new_lo = np.where(covers | (huge_lo & ~no_family), xl, new_lo)
        new_hi = np.where(covers | (huge_hi & ~no_family), xh, new_hi)
        new_lo = np.maximum(new_lo, xl)
        new_hi = np.minimum(new_hi, xh)
        bad = no_family | ~(new_lo <= new_hi)
    return IntervalArray.wrap(np.where(bad, np.nan, new_lo), np.where(bad, np.nan, new_hi), check=False)


def _first_member(xl, p_lo, q_hi):
    """The smallest point >= xl of ⋃_k [p_lo + 2kπ, q_hi + 2kπ] (outward), or -inf if xl is.

    It is ``max(xl, start_k)`` for the first period ``k`` whose end reaches ``xl``; the
    periods are shifted by ``TWO_PI_LO`` and widened by a slack that covers both
    ``2π - TWO_PI_LO`` and the rounding of every sum and product below.
    """
    finite = np.isfinite(xl) & np.isfinite(p_lo)
    p = np.where(finite, p_lo, 0.0)
    q = np.where(finite, q_hi, 0.0)
    x = np.where(finite, xl, 0.0)
    k0 = np.floor((x - p) / TWO_PI_LO)
    # Rigorous slack, in plain floats: |2π - TWO_PI_LO| < 2.5e-16 (4e-17 relative) and each
    # product and sum rounds by half an ulp (2^-53 relative): 2^-50 of the magnitudes bounds all.
    slack = ((np.abs(k0) + 2.0) * TWO_PI_LO + np.abs(p) + np.abs(q) + 1e-300) * 2.0**-50
    # k0 may be off by one near a period boundary: the first period reaching xl is among
    # k0 - 1, ..., k0 + 2 (ends increase with k, so count the ones that fall short).
    k = k0 - 1.0
    for c in (-1.0, 0.0, 1.0):
        k += (q + (k0 + c) * TWO_PI_LO) + slack < x
    first = np.maximum(x, (p + k * TWO_PI_LO) - slack)
    return np.where(np.isneginf(xl), -np.inf, first)


def bwd_sin(z, x):
    """Contract ``z = sin(x)``: the hull of ``{x in X : sin(x) in Z}``, over every period."""
    z = I.intersect(z, IntervalArray.wrap(np.asarray(-1.0), np.asarray(1.0), check=False))
    # sin x in Z  <=>  x in [asin zl, asin zh] + 2kπ  or  x in [π - asin zh, π - asin zl] + 2kπ;
    # asin is increasing, so asin(Z) has exactly the outward bounds of both families.
    a = I.asin(z)
    second = I.PI - a
    return I.hull(hull_in_periodic(x, a.lo, a.hi), hull_in_periodic(x, second.lo, second.hi))


def bwd_cos(z, x):
    """Contract ``z = cos(x)``: the hull of ``{x in X : cos(x) in Z}``, over every period."""
    z = I.intersect(z, IntervalArray.wrap(np.asarray(-1.0), np.asarray(1.0), check=False))
    # cos x in Z  <=>  x in [acos zh, acos zl] + 2kπ  or  x in [-acos zl, -acos zh] + 2kπ;
    # acos is decreasing, so acos(Z) has exactly the outward bounds of both families.
    c = I.acos(z)
    return I.hull(hull_in_periodic(x, c.lo, c.hi), hull_in_periodic(x, -c.hi, -c.lo))


def bwd_where_narrowed(bwd, z, forward, x):
    """``bwd(z, x)``, computed only where ``z`` is narrower than ``forward``, the image of ``x``.

    Where ``z`` still equals the image ``f(X)``, ``{x in X : f(x) in f(X)} = X``: nothing to
    contract, and for the periodic functions the projection is the costly step. A narrowing
    below ``1e-12 + 1e-9 * width`` (rounding, mostly) is skipped too, which keeps a
    (slightly) larger set and so never loses a solution.
    """
    with np.errstate(invalid="ignore"):
        tol = 1e-12 + 1e-9 * (forward.hi - forward.lo)
        changed = ((z.lo - forward.lo) > tol) | ((forward.hi - z.hi) > tol) | (np.isnan(z.lo) & ~np.isnan(forward.lo))
    if not changed.any():
        return x
    x = x.broadcast_to(changed.shape).copy()
    x[changed] = bwd(z[changed], x[changed])
    return x


# ---------------------------------------------------------------- atan2

_Q = np.pi / 4
# Sector bounds, rounded outward so that the sectors overlap and cover [-π, π].
_E = (np.nextafter(-_Q, -np.inf), np.nextafter(_Q, np.inf))
_N = (np.nextafter(_Q, -np.inf), np.nextafter(3 * _Q, np.inf))
_S = (np.nextafter(-3 * _Q, -np.inf), np.nextafter(-_Q, np.inf))
_W1 = (np.nextafter(3 * _Q, -np.inf), PI_HI)
_W2 = (-PI_HI, np.nextafter(-3 * _Q, np.inf))


def _sector(z, bounds):
    return I.intersect(z, IntervalArray.wrap(np.asarray(bounds[0]), np.asarray(bounds[1]), check=False))


def _slope_piece(t, free, bound):
    """Project ``bound = free * t`` over ``free``'s sign-restricted box: (free', bound')."""
    bound = I.intersect(bound, free * t)
    free = mul_rev(t, bound, free)
    dead = I.is_empty(free) | I.is_empty(bound)
    return _where(dead, I.empty(), free), _where(dead, I.empty(), bound)


def bwd_atan2(z, y, x):
    """Contract ``z = atan2(y, x)``: the hulls of ``{y in Y : ∃x in X, atan2(y, x) in Z}``
    and of ``{x in X : ∃y in Y, atan2(y, x) in Z}``. Returns ``(y', x')``.

    ``Z`` is read within ``[-π, π]``. The origin, where atan2 is undefined (any angle of
    ``[-π, π]``), is kept whenever the box holds it and ``Z`` meets ``[-π, π]``. The angle range is cut into the sectors around the four
    half-axes; in each the constraint is ``y = x tan θ`` (east, west) or ``x = y cot θ``
    (north, south) with a fixed sign of ``x`` or ``y``, whose projections are exact.
    """
    z, y, x = as_interval(z), as_interval(y), as_interval(x)
    shape = np.broadcast_shapes(z.shape, y.shape, x.shape)
    flat = (int(np.prod(shape)),)  # 1-d, so that masks index it even for a 0-d input
    z, y, x = (IntervalArray.wrap(np.broadcast_to(v.lo, shape).reshape(flat), np.broadcast_to(v.hi, shape).reshape(flat), check=False) for v in (z, y, x))
    x_pos, x_neg = I.intersect(x, _NONNEG), I.intersect(x, _NONPOS)
    y_pos, y_neg = I.intersect(y, _NONNEG), I.intersect(y, _NONPOS)
    half_pi = I.HALF_PI
    out_y, out_x = I.empty(flat), I.empty(flat)
    for bounds, use_tan, free_x, free_y in (
        (_E, True, x_pos, y),
        (_W1, True, x_neg, y),
        (_W2, True, x_neg, y),
        (_N, False, x, y_pos),
        (_S, False, x, y_neg),
    ):
        theta = _sector(z, bounds)
        # Only where the sector meets Z and both boxes: the others give empty pieces.
        live = ~(np.isnan(theta.lo) | np.isnan(free_x.lo) | np.isnan(free_y.lo))
        if not live.any():
            continue
        part = slice(None) if live.all() else live
        theta, fx_in, fy_in = theta[part], free_x[part], free_y[part]
        if use_tan:  # y = x tan θ
            fx, fy = _slope_piece(I.tan(theta), fx_in, fy_in)
        else:  # x = y cot θ, cot θ = tan(π/2 - θ)
            fy, fx = _slope_piece(I.tan(half_pi - theta), fy_in, fx_in)
        out_y[part], out_x[part] = I.hull(out_y[part], fy), I.hull(out_x[part], fx)
    return out_y.reshape(shape), out_x.reshape(shape)


def _where(mask, a, b):
    a, b = as_interval(a), as_interval(b)
    return IntervalArray.wrap(np.where(mask, a.lo, b.lo), np.where(mask, a.hi, b.hi), check=False)
