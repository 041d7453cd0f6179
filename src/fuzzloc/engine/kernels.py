"""One compiled forward-backward routine per relation: each contracts one instance in place.

An instance is a row of variable indices ``args`` into the bounds ``lo``, ``hi`` of one
level (matrix entries in pair form and pose variables, numbered by
:mod:`fuzzloc.engine.problem`). A kernel reads its entries once, contracts them all through
the relation's expression tree, and writes each back intersected with what it was: it
never enlarges a domain. It returns False when some entry became empty (the level has no
solution). The trees are those of the numpy reference engine (``fuzzloc.constraints``,
``fuzzloc.poses``), so both engines contract each instance alike; the arithmetic is the
outward-rounded scalar arithmetic of :mod:`fuzzloc.engine.arith`.
"""

from __future__ import annotations

import math

from numba import njit

from . import arith as A
from . import reverse as R
from .rounding import HALF_PI_HI, HALF_PI_LO, PI_HI, PI_LO

INF = math.inf
_jit = njit(cache=True, error_model="numpy")

# Instance kinds (the order of the rows of the problem's tables).
SYM, AZ, DSYM, TRI, LOS, BR, LOOP, COS, POSE, MOTION = range(10)


@_jit
def put(lo, hi, v, l, h):
    """Intersect variable ``v`` with ``[l, h]``; False if it became empty."""
    nl, nh = A.meet(lo[v], hi[v], l, h)
    lo[v] = nl
    hi[v] = nh
    return nl == nl


@_jit
def _narrowed(zl, zh, fl, fh):
    """Whether ``Z`` is narrower than the image ``F`` it came from by more than rounding."""
    tol = 1e-12 + 1e-9 * (fh - fl)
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


@njit(cache=True, error_model="numpy")
def symmetric(lo, hi, a):
    """``s_ij = s_ji`` (eq. 28): both entries to their intersection (exact)."""
    l, h = A.meet(lo[a[0]], hi[a[0]], lo[a[1]], hi[a[1]])
    return put(lo, hi, a[0], l, h) and put(lo, hi, a[1], l, h)


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def distance_pair(lo, hi, a):
    """``d_ij = d_ji >= 0`` (eq. 35's pair part)."""
    l, h = A.meet(lo[a[0]], hi[a[0]], lo[a[1]], hi[a[1]])
    l, h = A.meet(l, h, 0.0, INF)
    return put(lo, hi, a[0], l, h) and put(lo, hi, a[1], l, h)


@njit(cache=True, error_model="numpy")
def triangle(lo, hi, a):
    """``d_ij <= d_ik + d_kj`` (eq. 35): an upper bound of ``d_ij``, lower bounds of ``d_ik``, ``d_kj``."""
    ij, ik, kj = a[0], a[1], a[2]
    ok = put(lo, hi, ij, -INF, A.up(hi[ik] + hi[kj]))
    ok = ok and put(lo, hi, ik, A.down(lo[ij] - hi[kj]), INF)
    return ok and put(lo, hi, kj, A.down(lo[ij] - hi[ik]), INF)


@njit(cache=True, error_model="numpy")
def law_of_sines(lo, hi, a):
    """``sin(α_ik − α_ij) d_ij = sin(α_kj − α_ki) d_kj`` (eqs. 37 and 40, corrected)."""
    aik, aij, akj, aki, dij, dkj = a[0], a[1], a[2], a[3], a[4], a[5]
    s1l, s1h = A.sub(lo[aik], hi[aik], lo[aij], hi[aij])
    s2l, s2h = A.sub(lo[akj], hi[akj], lo[aki], hi[aki])
    f1l, f1h = A.sin(s1l, s1h)
    f2l, f2h = A.sin(s2l, s2h)
    p1l, p1h = A.mul(f1l, f1h, lo[dij], hi[dij])
    p2l, p2h = A.mul(f2l, f2h, lo[dkj], hi[dkj])
    ql, qh = A.meet(p1l, p1h, p2l, p2h)
    if ql != ql:
        return False
    t1l, t1h, d1l, d1h = R.bwd_mul(ql, qh, f1l, f1h, lo[dij], hi[dij])
    t2l, t2h, d2l, d2h = R.bwd_mul(ql, qh, f2l, f2h, lo[dkj], hi[dkj])
    if not (put(lo, hi, dij, d1l, d1h) and put(lo, hi, dkj, d2l, d2h)):
        return False
    s1l, s1h = _bwd_sin_if(t1l, t1h, f1l, f1h, s1l, s1h)
    s2l, s2h = _bwd_sin_if(t2l, t2h, f2l, f2h, s2l, s2h)
    xl, xh, yl, yh = R.bwd_sub(s1l, s1h, lo[aik], hi[aik], lo[aij], hi[aij])
    if not (put(lo, hi, aik, xl, xh) and put(lo, hi, aij, yl, yh)):
        return False
    xl, xh, yl, yh = R.bwd_sub(s2l, s2h, lo[akj], hi[akj], lo[aki], hi[aki])
    return put(lo, hi, akj, xl, xh) and put(lo, hi, aki, yl, yh)


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def pose_pair(lo, hi, a):
    """The pair relations between poses and one measured pair (see :mod:`fuzzloc.poses`):
    ``(dx, dy) = d u``, the direction ``~ atan2``, ``dx² + dy² = d²`` and the compass link."""
    xi, xj, yi, yj, ti, va, vb, vd = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    dxl, dxh = A.sub(lo[xj], hi[xj], lo[xi], hi[xi])
    dyl, dyh = A.sub(lo[yj], hi[yj], lo[yi], hi[yi])
    dl, dh = (lo[vd], hi[vd]) if vd >= 0 else (0.0, INF)
    al, ah = 0.0, 0.0
    if va >= 0:
        dxl, dxh, dyl, dyh, al, ah = R.bwd_direction(dxl, dxh, dyl, dyh, lo[va], hi[va])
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
        dyl, dyh, dxl, dxh, pl, ph = R.bwd_direction(dyl, dyh, dxl, dxh, pl, ph)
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


@njit(cache=True, error_model="numpy")
def motion_step(lo, hi, a):
    """Eq. 1 over one step: every trajectory whose inputs stay in ``V`` and ``Ω`` at every instant
    of a duration ``h ∈ H`` (see :mod:`fuzzloc.motion`).

    ``θb − θa ∈ H Ω``; the headings on the way lie in ``Φ = (θa + [0, h] Ω) ∩ (θb − [0, h] Ω)``;
    ``xb − xa ∈ H V cos Φ`` and ``yb − ya ∈ H V sin Φ`` (the mean of the integrand lies in the hull
    of its values). Contracts both poses, forward (prediction) and backward (smoothing); the inputs
    and the duration are read only (an input cut holds the input at every instant, not one value).
    """
    xa, ya, ta, xb, yb, tb, v, w, h = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8]
    hl, hh = lo[h], hi[h]
    tl, th = A.mul(hl, hh, lo[w], hi[w])
    nl, nh = A.add(lo[ta], hi[ta], tl, th)
    if not put(lo, hi, tb, nl, nh):
        return False
    nl, nh = A.sub(lo[tb], hi[tb], tl, th)
    if not put(lo, hi, ta, nl, nh):
        return False
    sl, sh = A.mul(0.0, hh, lo[w], hi[w])  # [0, h] Ω
    pl, ph = A.add(lo[ta], hi[ta], sl, sh)
    ql, qh = A.sub(lo[tb], hi[tb], sl, sh)
    fl, fh = A.meet(pl, ph, ql, qh)
    if fl != fl:
        return False
    cl, ch = A.cos(fl, fh)
    snl, snh = A.sin(fl, fh)
    gl, gh = A.mul(hl, hh, lo[v], hi[v])
    dl, dh = A.mul(gl, gh, cl, ch)
    nl, nh = A.add(lo[xa], hi[xa], dl, dh)
    if not put(lo, hi, xb, nl, nh):
        return False
    nl, nh = A.sub(lo[xb], hi[xb], dl, dh)
    if not put(lo, hi, xa, nl, nh):
        return False
    dl, dh = A.mul(gl, gh, snl, snh)
    nl, nh = A.add(lo[ya], hi[ya], dl, dh)
    if not put(lo, hi, yb, nl, nh):
        return False
    nl, nh = A.sub(lo[yb], hi[yb], dl, dh)
    return put(lo, hi, ya, nl, nh)


@njit(cache=True, error_model="numpy")
def contract_instance(kind, lo, hi, a):
    """Dispatch one instance of relation ``kind`` (one of the kinds above)."""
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
    if kind == MOTION:
        return motion_step(lo, hi, a)
    return symmetric(lo, hi, a)
