"""One compiled forward-backward routine per relation: each contracts one instance in place.

An instance is a row of variable indices ``args`` into the bounds ``lo``, ``hi`` of one
level (matrix entries in pair form and pose variables, numbered by
:mod:`fuzzloc.engine.problem`). A kernel reads its entries once, contracts them all through
the relation's expression tree, and writes each back intersected with what it was: it
never enlarges a domain. It returns False when some entry became empty (the level has no
solution). The trees are those of the numpy reference engine (``fuzzloc.constraints``,
``fuzzloc.poses``), so both engines contract each instance alike; the arithmetic is the
outward-rounded scalar arithmetic of :mod:`fuzzloc.engine.arith`.

Here: the relations of a group standing still, and :func:`put`, the write-back every kernel
uses. The motion relation of eq. 1 is in :mod:`fuzzloc.engine.motion_kernels`, the shaving of
a pose node in :mod:`fuzzloc.engine.shaving`, and the headings seen modulo 2π they share in
:mod:`fuzzloc.engine.headings`.
"""

from __future__ import annotations

import math

from numba import njit

from ..jit_internal import njit_internal
from . import arith as A
from . import reverse as R
from .rounding import HALF_PI_HI, HALF_PI_LO, PI_HI, PI_LO

INF = math.inf
_jit = njit_internal(error_model="numpy")

# Instance kinds (the order of the rows of the problem's tables).
SYM, AZ, DSYM, TRI, LOS, BR, LOOP, COS, POSE, MOTION, SHAVE, MOTION_MOD = range(12)


@_jit
def put(lo, hi, v, l, h):
    """Intersect variable ``v`` with ``[l, h]``; False if it became empty."""
    nl, nh = A.meet(lo[v], hi[v], l, h)
    lo[v] = nl
    hi[v] = nh
    return nl == nl


@_jit
def _narrowed(zl, zh, fl, fh):
    """Whether ``Z`` is narrower than the image ``F`` it came from by more than rounding on some
    side (``F`` may be unbounded: then any finite bound of ``Z`` where ``F`` has none counts)."""
    w = fh - fl
    tol = 1e-12 + 1e-9 * w if w < INF else 0.0
    return (zl - fl) > tol or (fh - zh) > tol or (zl != zl and fl == fl)


@_jit
def _bwd_sin_if(zl, zh, fl, fh, xl, xh):
    if _narrowed(zl, zh, fl, fh):
        return R.bwd_sin(zl, zh, xl, xh)
    return xl, xh


@_jit
def _bwd_cos_if(zl, zh, fl, fh, xl, xh):
    if _narrowed(zl, zh, fl, fh):
        return R.bwd_cos(zl, zh, xl, xh)
    return xl, xh


@njit_internal(error_model="numpy")
def symmetric(lo, hi, a):
    """``s_ij = s_ji`` (eq. 28): both entries to their intersection (exact)."""
    l, h = A.meet(lo[a[0]], hi[a[0]], lo[a[1]], hi[a[1]])
    return put(lo, hi, a[0], l, h) and put(lo, hi, a[1], l, h)


@njit_internal(error_model="numpy")
def antipodal(lo, hi, a):
    """``α_ji ~ α_ij + π`` (eq. 31): ``α_ij`` to the hull of ``{α_ij : ∃α_ji, α_ij ≡ α_ji + π}``, then ``α_ji``."""
    ij, ji = a[0], a[1]
    tl, th = A.add(lo[ji], hi[ji], PI_LO, PI_HI)
    l, h = R.same_angle(lo[ij], hi[ij], tl, th)
    if not put(lo, hi, ij, l, h):
        return False
    tl, th = A.add(lo[ij], hi[ij], PI_LO, PI_HI)
    l, h = R.same_angle(lo[ji], hi[ji], tl, th)
    return put(lo, hi, ji, l, h)


@njit_internal(error_model="numpy")
def distance_pair(lo, hi, a):
    """``d_ij = d_ji >= 0`` (eq. 35's pair part)."""
    l, h = A.meet(lo[a[0]], hi[a[0]], lo[a[1]], hi[a[1]])
    l, h = A.meet(l, h, 0.0, INF)
    return put(lo, hi, a[0], l, h) and put(lo, hi, a[1], l, h)


# inlined into its callers' code by numba (the triangle, and the propagation's test of an idle one)
@njit(cache=True, error_model="numpy", inline="always")
def triangle_bounds(lo, hi, ij, ik, kj):
    """What ``d_ij <= d_ik + d_kj`` projects: an upper bound of ``d_ij``, lower bounds of ``d_ik``,
    ``d_kj``. Each projection reads bounds the others do not write (``hi(d_ij)`` is not read, nor
    the lower bounds of ``d_ik`` and ``d_kj``), so all three come from the bounds before any."""
    return A.up(hi[ik] + hi[kj]), A.down(lo[ij] - hi[kj]), A.down(lo[ij] - hi[ik])


@njit_internal(error_model="numpy")
def triangle(lo, hi, a):
    """``d_ij <= d_ik + d_kj`` (eq. 35): an upper bound of ``d_ij``, lower bounds of ``d_ik``, ``d_kj``."""
    ij, ik, kj = a[0], a[1], a[2]
    u, l1, l2 = triangle_bounds(lo, hi, ij, ik, kj)
    return put(lo, hi, ij, -INF, u) and put(lo, hi, ik, l1, INF) and put(lo, hi, kj, l2, INF)


# The law of sines' arithmetic, inlined into it by numba (the same functions, one more copy each:
# the calls' convention costs more than their work at the fixed point, where most contractions end)
_inline = njit(cache=True, error_model="numpy", inline="always")
_sin = _inline(A.sin.py_func)
_mul = _inline(A.mul.py_func)
_sub = _inline(A.sub.py_func)
_sin_point = _inline(A.sin_point.py_func)
_mul_rev = _inline(R.mul_rev.py_func)


@_inline
def _sin_keeps_difference(tl, th, sl, sh, al, ah, bl, bh):
    """Whether ``sin s in T`` cannot narrow ``A`` or ``B`` through ``S = A − B`` (so that the
    inverse sine need not be evaluated): ``A − B`` projected back from ``S' ⊆ S`` narrows one of
    them only if ``S'`` lost more than ``m = min(w(A), w(B))`` on a side; and ``S'``, the hull of
    ``{s in S : sin s in T}``, loses less when the points ``S.lo + m'`` and ``S.hi − m'``
    (``m' < m`` by a margin over rounding) satisfy the relation."""
    mag = max(abs(sl), abs(sh))
    m = min(ah - al, bh - bl) * (1.0 - 2.0**-30) - 2.0**-50 * mag
    if not m > 0.0 or not mag < INF:
        return False
    pl, ph = _sin_point(sl + m)
    ql, qh = _sin_point(sh - m)
    return tl <= pl and ph <= th and tl <= ql and qh <= th


@_jit
def _los_side(lo, hi, ql, qh, fl, fh, sl, sh, va, vb, vd):
    """One side ``sin(α_va − α_vb) d_vd`` of the law of sines projected back from ``Q``: ``d``, then
    ``α_va``, ``α_vb`` through the sine (``F``, ``S``: the sine and difference it was evaluated at).
    Most of the time the sine's narrowing cannot reach the azimuths (:func:`_sin_keeps_difference`),
    and the inverse sine is skipped."""
    tl, th = _mul_rev(lo[vd], hi[vd], ql, qh, fl, fh)  # R.bwd_mul's two projections
    dl, dh = _mul_rev(tl, th, ql, qh, lo[vd], hi[vd])
    if not put(lo, hi, vd, dl, dh):
        return False
    if not _narrowed(tl, th, fl, fh) or _sin_keeps_difference(tl, th, sl, sh, lo[va], hi[va], lo[vb], hi[vb]):
        return True
    sl, sh = R.bwd_sin(tl, th, sl, sh)
    xl, xh, yl, yh = R.bwd_sub(sl, sh, lo[va], hi[va], lo[vb], hi[vb])
    return put(lo, hi, va, xl, xh) and put(lo, hi, vb, yl, yh)


@njit_internal(error_model="numpy")
def law_of_sines(lo, hi, a):
    """``sin(α_ik − α_ij) d_ij = sin(α_kj − α_ki) d_kj`` (eqs. 37 and 40, corrected).

    A side whose image is not narrowed by the other's (beyond rounding: :func:`_narrowed`) is not
    projected back: the hull of ``{(x, y) : x y in X Y}`` is ``X × Y`` itself, so its projection
    could only give back the same bounds (most wake-ups end there, after the forward pass).
    """
    aik, aij, akj, aki, dij, dkj = a[0], a[1], a[2], a[3], a[4], a[5]
    s1l, s1h = _sub(lo[aik], hi[aik], lo[aij], hi[aij])
    s2l, s2h = _sub(lo[akj], hi[akj], lo[aki], hi[aki])
    f1l, f1h = _sin(s1l, s1h)
    f2l, f2h = _sin(s2l, s2h)
    p1l, p1h = _mul(f1l, f1h, lo[dij], hi[dij])
    p2l, p2h = _mul(f2l, f2h, lo[dkj], hi[dkj])
    ql, qh = A.meet(p1l, p1h, p2l, p2h)
    if ql != ql:
        return False
    if _narrowed(ql, qh, p1l, p1h) and not _los_side(lo, hi, ql, qh, f1l, f1h, s1l, s1h, aik, aij, dij):
        return False
    return not _narrowed(ql, qh, p2l, p2h) or _los_side(lo, hi, ql, qh, f2l, f2h, s2l, s2h, akj, aki, dkj)


@njit_internal(error_model="numpy")
def angle_sum(lo, hi, a):
    """``(β_ij − β_ik) + (β_jk − β_ji) + (β_ki − β_kj) ~ π`` (eq. 39, line 1)."""
    e1l, e1h = A.sub(lo[a[0]], hi[a[0]], lo[a[1]], hi[a[1]])
    e2l, e2h = A.sub(lo[a[2]], hi[a[2]], lo[a[3]], hi[a[3]])
    e3l, e3h = A.sub(lo[a[4]], hi[a[4]], lo[a[5]], hi[a[5]])
    el, eh = A.add(e1l, e1h, e2l, e2h)
    tl, th = A.add(el, eh, e3l, e3h)
    sl, sh = R.same_angle(tl, th, PI_LO, PI_HI)
    el, eh, e3l, e3h = R.bwd_add(sl, sh, el, eh, e3l, e3h)
    e1l, e1h, e2l, e2h = R.bwd_add(el, eh, e1l, e1h, e2l, e2h)
    if e1l != e1l or e2l != e2l or e3l != e3l:
        return False
    xl, xh, yl, yh = R.bwd_sub(e1l, e1h, lo[a[0]], hi[a[0]], lo[a[1]], hi[a[1]])
    if not (put(lo, hi, a[0], xl, xh) and put(lo, hi, a[1], yl, yh)):
        return False
    xl, xh, yl, yh = R.bwd_sub(e2l, e2h, lo[a[2]], hi[a[2]], lo[a[3]], hi[a[3]])
    if not (put(lo, hi, a[2], xl, xh) and put(lo, hi, a[3], yl, yh)):
        return False
    xl, xh, yl, yh = R.bwd_sub(e3l, e3h, lo[a[4]], hi[a[4]], lo[a[5]], hi[a[5]])
    return put(lo, hi, a[4], xl, xh) and put(lo, hi, a[5], yl, yh)


@_jit
def _sum_zero(al, ah, bl, bh, cl, ch):
    """Contract ``a + b + c = 0``: each term to the hull of minus the sum of the other two."""
    tl, th = A.add(bl, bh, cl, ch)
    al, ah = A.meet(al, ah, -th, -tl)
    tl, th = A.add(al, ah, cl, ch)
    bl, bh = A.meet(bl, bh, -th, -tl)
    tl, th = A.add(al, ah, bl, bh)
    cl, ch = A.meet(cl, ch, -th, -tl)
    return al, ah, bl, bh, cl, ch


@njit_internal(error_model="numpy")
def loop_closure(lo, hi, a):
    """``d_ij u(α_ij) + d_jk u(α_jk) + d_ki u(α_ki) = 0``, ``u(α) = (sin α, cos α)`` (azloop)."""
    s0l, s0h = A.sin(lo[a[0]], hi[a[0]])
    s1l, s1h = A.sin(lo[a[1]], hi[a[1]])
    s2l, s2h = A.sin(lo[a[2]], hi[a[2]])
    c0l, c0h = A.cos(lo[a[0]], hi[a[0]])
    c1l, c1h = A.cos(lo[a[1]], hi[a[1]])
    c2l, c2h = A.cos(lo[a[2]], hi[a[2]])
    x0l, x0h = A.mul(lo[a[3]], hi[a[3]], s0l, s0h)
    x1l, x1h = A.mul(lo[a[4]], hi[a[4]], s1l, s1h)
    x2l, x2h = A.mul(lo[a[5]], hi[a[5]], s2l, s2h)
    y0l, y0h = A.mul(lo[a[3]], hi[a[3]], c0l, c0h)
    y1l, y1h = A.mul(lo[a[4]], hi[a[4]], c1l, c1h)
    y2l, y2h = A.mul(lo[a[5]], hi[a[5]], c2l, c2h)
    x0l, x0h, x1l, x1h, x2l, x2h = _sum_zero(x0l, x0h, x1l, x1h, x2l, x2h)
    y0l, y0h, y1l, y1h, y2l, y2h = _sum_zero(y0l, y0h, y1l, y1h, y2l, y2h)
    ok = _loop_term(lo, hi, a[0], a[3], x0l, x0h, y0l, y0h, s0l, s0h, c0l, c0h)
    ok = ok and _loop_term(lo, hi, a[1], a[4], x1l, x1h, y1l, y1h, s1l, s1h, c1l, c1h)
    return ok and _loop_term(lo, hi, a[2], a[5], x2l, x2h, y2l, y2h, s2l, s2h, c2l, c2h)


@_jit
def _loop_term(lo, hi, va, vd, exl, exh, nyl, nyh, sl, sh, cl, ch):
    """One side of the closed triangle: ``east = d sin α``, ``north = d cos α`` backwards."""
    dl, dh, sl, sh = R.bwd_mul(exl, exh, lo[vd], hi[vd], sl, sh)
    dl, dh, cl, ch = R.bwd_mul(nyl, nyh, dl, dh, cl, ch)
    al, ah = R.bwd_sin(sl, sh, lo[va], hi[va])
    bl, bh = R.bwd_cos(cl, ch, lo[va], hi[va])
    al, ah = A.meet(al, ah, bl, bh)
    return put(lo, hi, va, al, ah) and put(lo, hi, vd, dl, dh)


@njit_internal(error_model="numpy")
def law_of_cosines(lo, hi, a):
    """``d_jk² = d_ij² + d_ik² − 2 d_ij d_ik cos(β_ik − β_ij)`` at robot i (brcos)."""
    dij, dik, djk, bik, bij = a[0], a[1], a[2], a[3], a[4]
    tl, th = A.sub(lo[bik], hi[bik], lo[bij], hi[bij])
    csl, csh = A.cos(tl, th)
    Al, Ah = A.sqr(lo[dij], hi[dij])
    Bl, Bh = A.sqr(lo[dik], hi[dik])
    Pl, Ph = A.mul(lo[dij], hi[dij], lo[dik], hi[dik])
    P2l, P2h = A.mul_scalar(2.0, Pl, Ph)
    Ql, Qh = A.mul(P2l, P2h, csl, csh)
    ABl, ABh = A.add(Al, Ah, Bl, Bh)
    Rl, Rh = A.sub(ABl, ABh, Ql, Qh)
    Sl, Sh = A.sqr(lo[djk], hi[djk])
    Rl, Rh = A.meet(Rl, Rh, Sl, Sh)
    if Rl != Rl:
        return False
    l, h = R.bwd_sqr(Rl, Rh, lo[djk], hi[djk])
    if not put(lo, hi, djk, l, h):
        return False
    ABl, ABh, Ql, Qh = R.bwd_sub(Rl, Rh, ABl, ABh, Ql, Qh)
    Al, Ah, Bl, Bh = R.bwd_add(ABl, ABh, Al, Ah, Bl, Bh)
    P2l, P2h, csl, csh = R.bwd_mul(Ql, Qh, P2l, P2h, csl, csh)
    hl, hh = A.mul_scalar(0.5, P2l, P2h)
    Pl, Ph = A.meet(Pl, Ph, hl, hh)
    xl, xh, yl, yh = R.bwd_mul(Pl, Ph, lo[dij], hi[dij], lo[dik], hi[dik])
    ul, uh = R.bwd_sqr(Al, Ah, xl, xh)
    vl, vh = R.bwd_sqr(Bl, Bh, yl, yh)
    if not (put(lo, hi, dij, ul, uh) and put(lo, hi, dik, vl, vh)):
        return False
    tl, th = R.bwd_cos(csl, csh, tl, th)
    xl, xh, yl, yh = R.bwd_sub(tl, th, lo[bik], hi[bik], lo[bij], hi[bij])
    return put(lo, hi, bik, xl, xh) and put(lo, hi, bij, yl, yh)


@_jit
def _polar(dxl, dxh, dyl, dyh, dl, dh, fl, fh, sl, sh):
    """Contract ``dx = d * first`` and ``dy = d * second``."""
    tl, th = A.mul(dl, dh, fl, fh)
    dxl, dxh = A.meet(dxl, dxh, tl, th)
    tl, th = A.mul(dl, dh, sl, sh)
    dyl, dyh = A.meet(dyl, dyh, tl, th)
    dl, dh, fl, fh = R.bwd_mul(dxl, dxh, dl, dh, fl, fh)
    dl, dh, sl, sh = R.bwd_mul(dyl, dyh, dl, dh, sl, sh)
    return dxl, dxh, dyl, dyh, dl, dh, fl, fh, sl, sh


@_jit
def _direction(fl, fh, sl, sh, al, ah, origin):
    """``α ~ atan2(f, s)``, or with ``origin`` (the pair's distance may be 0) the robots at one place:
    ``(0, 0)`` with every ``α`` (coincident robots have no direction to bind ``α`` to). Where the box
    holds the origin, the hull of both: the other points' contraction (perhaps empty: their
    directions may all miss ``α``) joined with ``(0, 0)``, and ``α`` as it is."""
    if origin and fl <= 0.0 <= fh and sl <= 0.0 <= sh:
        f2l, f2h, s2l, s2h, _, _ = R.bwd_direction(fl, fh, sl, sh, al, ah)
        f2l, f2h = A.join(f2l, f2h, 0.0, 0.0)
        s2l, s2h = A.join(s2l, s2h, 0.0, 0.0)
        return f2l, f2h, s2l, s2h, al, ah
    return R.bwd_direction(fl, fh, sl, sh, al, ah)


@njit_internal(error_model="numpy")
def pose_pair(lo, hi, a):
    """The pair relations between poses and one measured pair (see :mod:`fuzzloc.poses`):
    ``(dx, dy) = d u``, the direction ``~ atan2`` (unless the robots coincide: :func:`_direction`),
    ``dx² + dy² = d²`` and the compass link."""
    xi, xj, yi, yj, ti, va, vb, vd = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    dxl, dxh = A.sub(lo[xj], hi[xj], lo[xi], hi[xi])
    dyl, dyh = A.sub(lo[yj], hi[yj], lo[yi], hi[yi])
    dl, dh = (lo[vd], hi[vd]) if vd >= 0 else (0.0, INF)
    origin = dl <= 0.0  # the robots may coincide
    al, ah = 0.0, 0.0
    if va >= 0:
        dxl, dxh, dyl, dyh, al, ah = _direction(dxl, dxh, dyl, dyh, lo[va], hi[va], origin)
        s0l, s0h = A.sin(al, ah)
        c0l, c0h = A.cos(al, ah)
        dxl, dxh, dyl, dyh, dl, dh, sl, sh, cl, ch = _polar(dxl, dxh, dyl, dyh, dl, dh, s0l, s0h, c0l, c0h)
        bl, bh = _bwd_sin_if(sl, sh, s0l, s0h, al, ah)
        gl, gh = _bwd_cos_if(cl, ch, c0l, c0h, al, ah)
        al, ah = A.meet(bl, bh, gl, gh)
        if al != al:
            return False
    if vb >= 0:
        pl, ph = A.add(lo[vb], hi[vb], lo[ti], hi[ti])
        dyl, dyh, dxl, dxh, pl, ph = _direction(dyl, dyh, dxl, dxh, pl, ph, origin)
        s0l, s0h = A.sin(pl, ph)
        c0l, c0h = A.cos(pl, ph)
        dxl, dxh, dyl, dyh, dl, dh, cl, ch, sl, sh = _polar(dxl, dxh, dyl, dyh, dl, dh, c0l, c0h, s0l, s0h)
        bl, bh = _bwd_sin_if(sl, sh, s0l, s0h, pl, ph)
        gl, gh = _bwd_cos_if(cl, ch, c0l, c0h, pl, ph)
        pl, ph = A.meet(bl, bh, gl, gh)
        if va >= 0 and pl == pl:
            # β_ij + θ_i ~ π/2 − α_ij: the compass links headings to the azimuths.
            zl, zh = A.sub(HALF_PI_LO, HALF_PI_HI, al, ah)
            pl, ph = R.same_angle(pl, ph, zl, zh)
            zl, zh = R.same_angle(zl, zh, pl, ph)
            zl, zh = A.sub(HALF_PI_LO, HALF_PI_HI, zl, zh)
            al, ah = A.meet(al, ah, zl, zh)
        if pl != pl:
            return False
        bl, bh, tl, th = R.bwd_add(pl, ph, lo[vb], hi[vb], lo[ti], hi[ti])
        if not (put(lo, hi, vb, bl, bh) and put(lo, hi, ti, tl, th)):
            return False
    if va >= 0 and not put(lo, hi, va, al, ah):
        return False
    if vd >= 0:
        sxl, sxh = A.sqr(dxl, dxh)
        syl, syh = A.sqr(dyl, dyh)
        s2l, s2h = A.sqr(dl, dh)
        tl, th = A.add(sxl, sxh, syl, syh)
        tl, th = A.meet(tl, th, s2l, s2h)
        sxl, sxh, syl, syh = R.bwd_add(tl, th, sxl, sxh, syl, syh)
        dl, dh = R.bwd_sqr(tl, th, dl, dh)
        dxl, dxh = R.bwd_sqr(sxl, sxh, dxl, dxh)
        dyl, dyh = R.bwd_sqr(syl, syh, dyl, dyh)
        if not put(lo, hi, vd, dl, dh):
            return False
    # Back to the positions: x_j - x_i = dx, y_j - y_i = dy.
    pl, ph, ql, qh = R.bwd_sub(dxl, dxh, lo[xj], hi[xj], lo[xi], hi[xi])
    if not (put(lo, hi, xj, pl, ph) and put(lo, hi, xi, ql, qh)):
        return False
    pl, ph, ql, qh = R.bwd_sub(dyl, dyh, lo[yj], hi[yj], lo[yi], hi[yi])
    return put(lo, hi, yj, pl, ph) and put(lo, hi, yi, ql, qh)


# inlined into its callers' code by numba (no dispatcher of its own to compile and cache: docs/engine.md, Compile cost)
@njit(cache=True, error_model="numpy", inline="always")
def contract_still(kind, lo, hi, a):
    """Dispatch one instance of a relation of a group standing still (kinds SYM to POSE)."""
    if kind == LOS:
        return law_of_sines(lo, hi, a)
    if kind == TRI:
        return triangle(lo, hi, a)
    if kind == POSE:
        return pose_pair(lo, hi, a)
    if kind == AZ:
        return antipodal(lo, hi, a)
    if kind == DSYM:
        return distance_pair(lo, hi, a)
    if kind == BR:
        return angle_sum(lo, hi, a)
    if kind == LOOP:
        return loop_closure(lo, hi, a)
    if kind == COS:
        return law_of_cosines(lo, hi, a)
    return symmetric(lo, hi, a)
