"""Scalar backward (reverse) projections for compiled kernels, one small function each.

The compiled counterparts of :mod:`fuzzloc.reverse`, on bounds instead of arrays. Each
docstring states the set whose hull is returned; the hull is enclosed with the outward
steps of :mod:`fuzzloc.engine.arith` (a few ulps wider, never narrower).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..jit_internal import njit_internal
from . import arith as A
from .rounding import HALF_PI_HI, HALF_PI_LO, PI_HI, PI_LO, TWO_PI_LO, up

NAN = math.nan
INF = math.inf
_jit = njit_internal(error_model="numpy")
# Beyond this magnitude the period index of a bound is not computed reliably: no contraction.
_PERIODIC_SAFE_MAX = 2.0**40
# bwd_direction: a double below 3π (an arc inside (-3π, 3π) meets only the turns [-π, π] + 2kπ,
# k in {-1, 0, 1}), and the midpoints whose turn index is computed (an int64, exactly).
_THREE_TURNS = 9.42
_TURN_INDEX_MAX = 2.0**52


@_jit
def bwd_add(zl, zh, xl, xh, yl, yh):
    """Contract ``z = x + y``: the hulls of ``{x in X : ∃y in Y, x + y in Z}`` and
    ``{y in Y : ∃x in X', x + y in Z}``; returns ``(x', y')`` as four bounds."""
    tl, th = A.sub(zl, zh, yl, yh)
    xl, xh = A.meet(xl, xh, tl, th)
    tl, th = A.sub(zl, zh, xl, xh)
    yl, yh = A.meet(yl, yh, tl, th)
    return xl, xh, yl, yh


@_jit
def bwd_sub(zl, zh, xl, xh, yl, yh):
    """Contract ``z = x - y``: the hulls of ``{x in X : ∃y in Y, x - y in Z}`` and
    ``{y in Y : ∃x in X', x - y in Z}``; returns ``(x', y')``."""
    tl, th = A.add(zl, zh, yl, yh)
    xl, xh = A.meet(xl, xh, tl, th)
    tl, th = A.sub(xl, xh, zl, zh)
    yl, yh = A.meet(yl, yh, tl, th)
    return xl, xh, yl, yh


# the quotient of Y of one sign, inlined into mul_rev by numba (its common case: no call)
_div = njit(cache=True, error_model="numpy", inline="always")(A.div.py_func)


@_jit
def mul_rev(yl, yh, zl, zh, xl, xh):
    """The hull of ``{x in X : ∃y in Y, x y in Z}`` (Y split at 0 when it straddles 0)."""
    if xl != xl or yl != yl or zl != zl:
        return NAN, NAN
    if yl <= 0.0 <= yh and zl <= 0.0 <= zh:
        return xl, xh  # y = 0 with 0 in Z: every x is consistent
    if yl < 0.0 < yh:
        nl, nh = A.div(zl, zh, yl, 0.0)
        nl, nh = A.meet(xl, xh, nl, nh)
        pl, ph = A.div(zl, zh, 0.0, yh)
        pl, ph = A.meet(xl, xh, pl, ph)
        return A.join(nl, nh, pl, ph)
    ql, qh = _div(zl, zh, yl, yh)
    return A.meet(xl, xh, ql, qh)


@_jit
def bwd_mul(zl, zh, xl, xh, yl, yh):
    """Contract ``z = x y``: the hulls of ``{x in X : ∃y in Y, x y in Z}`` and
    ``{y in Y : ∃x in X', x y in Z}``; returns ``(x', y')``."""
    xl, xh = mul_rev(yl, yh, zl, zh, xl, xh)
    yl, yh = mul_rev(xl, xh, zl, zh, yl, yh)
    return xl, xh, yl, yh


@_jit
def bwd_sqr(zl, zh, xl, xh):
    """Contract ``z = x²``: the hull of ``{x in X : x² in Z}``."""
    rl, rh = A.sqrt(zl, zh)
    pl, ph = A.meet(xl, xh, rl, rh)
    nl, nh = A.meet(xl, xh, -rh, -rl)
    return A.join(pl, ph, nl, nh)


@_jit
def _first_member(xl, p_lo, q_hi):
    """The smallest point >= ``xl`` of ``⋃_k [p_lo + 2kπ, q_hi + 2kπ]`` (outward), for finite
    arguments. The periods are taken with ``TWO_PI_LO`` and widened by a slack that covers
    ``2π - TWO_PI_LO`` and the rounding of every sum and product below."""
    if p_lo <= xl <= q_hi:
        return xl  # in the period of k = 0 already
    if up(q_hi - TWO_PI_LO) < xl < p_lo:
        return p_lo  # past the end of the period before (q - 2π < q_hi - TWO_PI_LO): its start
    k0 = np.floor((xl - p_lo) / TWO_PI_LO)
    slack = ((abs(k0) + 2.0) * TWO_PI_LO + abs(p_lo) + abs(q_hi) + 1e-300) * 2.0**-50
    # k0 may be off by one near a period boundary: the first period reaching xl is among
    # k0 - 1, ..., k0 + 2 (ends increase with k: count the ones that fall short).
    k = k0 - 1.0
    for c in (-1.0, 0.0, 1.0):
        if (q_hi + (k0 + c) * TWO_PI_LO) + slack < xl:
            k += 1.0
    return max(xl, (p_lo + k * TWO_PI_LO) - slack)


@_jit
def hull_in_periodic(xl, xh, p_lo, q_hi):
    """The hull of ``X ∩ ⋃_k [p + 2kπ, q + 2kπ]``, for bounds ``p_lo <= p`` and ``q_hi >= q``
    (nan bounds: an empty family)."""
    if xl != xl or p_lo != p_lo or q_hi != q_hi or p_lo > q_hi:
        return NAN, NAN
    if q_hi - p_lo >= TWO_PI_LO:
        return xl, xh  # the family covers the whole turn
    if not (abs(p_lo) <= _PERIODIC_SAFE_MAX and abs(q_hi) <= _PERIODIC_SAFE_MAX):
        return xl, xh  # (also infinite bounds) the period index of X's bounds would be unreliable
    lo, hi = xl, xh
    if -INF < xl and abs(xl) <= _PERIODIC_SAFE_MAX:
        lo = _first_member(xl, p_lo, q_hi)
    if xh < INF and abs(xh) <= _PERIODIC_SAFE_MAX:
        hi = -_first_member(-xh, -q_hi, -p_lo)
    return A.canon(max(lo, xl), min(hi, xh))


@_jit
def same_angle(al, ah, bl, bh):
    """Contract ``α ~ β``: the hull of ``{α in A : ∃β in B, α ≡ β mod 2π}``."""
    return hull_in_periodic(al, ah, bl, bh)


@_jit
def bwd_sin(zl, zh, xl, xh):
    """Contract ``z = sin x``: the hull of ``{x in X : sin x in Z}``, over every period."""
    zl, zh = A.meet(zl, zh, -1.0, 1.0)
    if zl != zl:
        return NAN, NAN
    # sin x in Z <=> x in [asin zl, asin zh] + 2kπ or x in [π - asin zh, π - asin zl] + 2kπ.
    al, ah = A.asin(zl, zh)
    sl, sh = A.sub(PI_LO, PI_HI, al, ah)
    l1, h1 = hull_in_periodic(xl, xh, al, ah)
    l2, h2 = hull_in_periodic(xl, xh, sl, sh)
    return A.join(l1, h1, l2, h2)


@_jit
def bwd_cos(zl, zh, xl, xh):
    """Contract ``z = cos x``: the hull of ``{x in X : cos x in Z}``, over every period."""
    zl, zh = A.meet(zl, zh, -1.0, 1.0)
    if zl != zl:
        return NAN, NAN
    # cos x in Z <=> x in [acos zh, acos zl] + 2kπ or x in [-acos zl, -acos zh] + 2kπ.
    cl, ch = A.acos(zl, zh)
    l1, h1 = hull_in_periodic(xl, xh, cl, ch)
    l2, h2 = hull_in_periodic(xl, xh, -ch, -cl)
    return A.join(l1, h1, l2, h2)


# Sector bounds of atan2, rounded outward so that the sectors overlap and cover [-π, π].
_Q = math.pi / 4
_E_LO, _E_HI = math.nextafter(-_Q, -INF), math.nextafter(_Q, INF)
_N_LO, _N_HI = math.nextafter(_Q, -INF), math.nextafter(3 * _Q, INF)
_S_LO, _S_HI = math.nextafter(-3 * _Q, -INF), math.nextafter(-_Q, INF)
_W1_LO, _W1_HI = math.nextafter(3 * _Q, -INF), PI_HI
_W2_LO, _W2_HI = -PI_HI, math.nextafter(-3 * _Q, INF)


@_jit
def _slope_piece(tl, th, fl, fh, bl, bh):
    """Project ``bound = free * t`` over ``free``'s box: ``(free', bound')``, both empty if either is."""
    pl, ph = A.mul(fl, fh, tl, th)
    bl, bh = A.meet(bl, bh, pl, ph)
    fl, fh = mul_rev(tl, th, bl, bh, fl, fh)
    if fl != fl or bl != bl:
        return NAN, NAN, NAN, NAN
    return fl, fh, bl, bh


@_jit
def bwd_atan2(zl, zh, yl, yh, xl, xh):
    """Contract ``z = atan2(y, x)``: the hulls of ``{y in Y : ∃x in X, atan2(y, x) in Z}`` and
    ``{x in X : ∃y in Y, atan2(y, x) in Z}``, ``Z`` read within ``[-π, π]``; returns ``(y', x')``.

    The origin (where atan2 is undefined: any angle of ``[-π, π]``) is kept whenever the box
    holds it and ``Z`` meets ``[-π, π]``. The angle range is cut into the sectors
    around the four half-axes; in each the constraint is ``y = x tan θ`` (east, west) or
    ``x = y cot θ`` (north, south) with a fixed sign of ``x`` or ``y``.
    """
    oyl, oyh, oxl, oxh = NAN, NAN, NAN, NAN
    if zl != zl or yl != yl or xl != xl:
        return oyl, oyh, oxl, oxh
    xpl, xph = A.meet(xl, xh, 0.0, INF)
    xnl, xnh = A.meet(xl, xh, -INF, 0.0)
    ypl, yph = A.meet(yl, yh, 0.0, INF)
    ynl, ynh = A.meet(yl, yh, -INF, 0.0)
    for s in range(5):
        if s == 0:
            sl, sh, fl, fh = _E_LO, _E_HI, xpl, xph
        elif s == 1:
            sl, sh, fl, fh = _W1_LO, _W1_HI, xnl, xnh
        elif s == 2:
            sl, sh, fl, fh = _W2_LO, _W2_HI, xnl, xnh
        elif s == 3:
            sl, sh, fl, fh = _N_LO, _N_HI, ypl, yph
        else:
            sl, sh, fl, fh = _S_LO, _S_HI, ynl, ynh
        tl, th = A.meet(zl, zh, sl, sh)
        if tl != tl or fl != fl:
            continue
        if s < 3:  # y = x tan θ, x of fixed sign
            if yl != yl:
                continue
            ql, qh = A.tan(tl, th)
            pxl, pxh, pyl, pyh = _slope_piece(ql, qh, fl, fh, yl, yh)
        else:  # x = y cot θ, cot θ = tan(π/2 - θ), y of fixed sign
            cl, ch = A.sub(HALF_PI_LO, HALF_PI_HI, tl, th)
            ql, qh = A.tan(cl, ch)
            pyl, pyh, pxl, pxh = _slope_piece(ql, qh, fl, fh, xl, xh)
        oyl, oyh = A.join(oyl, oyh, pyl, pyh)
        oxl, oxh = A.join(oxl, oxh, pxl, pxh)
    return oyl, oyh, oxl, oxh


@_jit
def _direction_in(zl, zh, fl, fh, sl, sh):
    """The hull of ``{α in Z : α ≡ atan2(f, s) mod 2π}`` over the box (``Z`` within ``[-π, π]``).

    A box across the cut of atan2 (``s < 0``, ``f`` of both signs) has every angle of ``[-π, π]``
    as its hull, which would not narrow ``Z``: its directions are then read from the opposite box,
    ``atan2(f, s) ≡ atan2(-f, -s) + π``, whose directions lie around 0."""
    gl, gh = A.atan2(fl, fh, sl, sh)
    if not (gl == -PI_HI and gh == PI_HI):
        return A.meet(zl, zh, gl, gh)
    rl, rh = A.atan2(-fh, -fl, -sh, -sl)
    rl, rh = A.add(rl, rh, PI_LO, PI_HI)
    return hull_in_periodic(zl, zh, rl, rh)


@_jit
def bwd_direction(fl, fh, sl, sh, al, ah):
    """Contract ``α ~ atan2(f, s)`` for an angle ``α`` of any representative: the hulls of
    ``{f, s, α : α ≡ atan2(f, s) mod 2π}`` over the box; returns ``(f', s', α')``.

    The arc is moved to the branch whose midpoint is nearest 0, cut into the (at most
    three) turns it overlaps, each contracted within ``[-π, π]``, and joined back. An arc
    that the move does not bring inside ``(-3π, 3π)`` (wider than about 4π, unbounded, or
    too far out to be moved) may meet more turns: it keeps the box, and ``α'`` is the hull
    of ``A`` ∩ (the directions of the box + 2kπ).
    """
    if fl != fl or sl != sl or al != al:
        return NAN, NAN, NAN, NAN, NAN, NAN
    mid = 0.5 * al + 0.5 * ah
    k = math.floor(mid / (2 * math.pi) + 0.5) if -_TURN_INDEX_MAX < mid < _TURN_INDEX_MAX else 0.0
    shl, shh = A.mul(k, k, TWO_PI_LO, 2 * PI_HI)
    nl, nh = (al, ah) if k == 0.0 else A.sub(al, ah, shl, shh)
    if not (-_THREE_TURNS <= nl and nh <= _THREE_TURNS):
        gl, gh = A.atan2(fl, fh, sl, sh)
        oal, oah = hull_in_periodic(al, ah, gl, gh)
        return fl, fh, sl, sh, oal, oah
    ofl, ofh, osl, osh, oal, oah = NAN, NAN, NAN, NAN, NAN, NAN
    for turn in (0.0, 1.0, -1.0):
        if turn == 0.0:
            zl, zh = nl, nh
        else:
            tl, th = A.mul(turn, turn, TWO_PI_LO, 2 * PI_HI)
            zl, zh = A.sub(nl, nh, tl, th)
        zl, zh = A.meet(zl, zh, -PI_HI, PI_HI)
        if zl != zl:
            continue
        f2l, f2h, s2l, s2h = bwd_atan2(zl, zh, fl, fh, sl, sh)
        ofl, ofh = A.join(ofl, ofh, f2l, f2h)
        osl, osh = A.join(osl, osh, s2l, s2h)
        gl, gh = _direction_in(zl, zh, f2l, f2h, s2l, s2h)
        if turn != 0.0 and gl == gl:
            gl, gh = A.add(gl, gh, tl, th)
        oal, oah = A.join(oal, oah, gl, gh)
    if k != 0.0 and oal == oal:
        oal, oah = A.add(oal, oah, shl, shh)
    oal, oah = A.meet(al, ah, oal, oah)
    return ofl, ofh, osl, osh, oal, oah
