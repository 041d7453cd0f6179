"""The motion relation of eq. 1 over one step, as compiled kernels (one instance in place, as
:mod:`fuzzloc.engine.kernels`): headings on one branch (:func:`motion_step`) or seen modulo 2π
(:func:`motion_step_mod`)."""

from __future__ import annotations

import math


from ..jit_internal import njit_internal
from . import arith as A
from . import reverse as R
from .headings import angle_meet
from .kernels import put

__all__ = ["motion_step", "motion_step_mod"]

_jit = njit_internal(error_model="numpy")


@_jit
def _step_headings(lo, hi, ta, tb, w, hl, hh, modular):
    """Contract both headings of a step by ``θb − θa ∈ H Ω`` (``θb ~ θa + H Ω`` with ``modular``, by
    :func:`angle_meet`) and return ``Φ``, the headings on the way on a's branch (empty: no solution)."""
    tl, th = A.mul(hl, hh, lo[w], hi[w])
    nl, nh = A.add(lo[ta], hi[ta], tl, th)
    if modular:
        nl, nh = angle_meet(lo[tb], hi[tb], nl, nh)
    if not put(lo, hi, tb, nl, nh):
        return math.nan, math.nan
    nl, nh = A.sub(lo[tb], hi[tb], tl, th)
    if modular:
        nl, nh = angle_meet(lo[ta], hi[ta], nl, nh)
    if not put(lo, hi, ta, nl, nh):
        return math.nan, math.nan
    sl, sh = A.mul(0.0, hh, lo[w], hi[w])  # [0, h] Ω
    pl, ph = A.add(lo[ta], hi[ta], sl, sh)
    ql, qh = A.sub(lo[tb], hi[tb], sl, sh)
    if modular:  # the members of the first sweep congruent to members of the second
        return R.hull_in_periodic(pl, ph, ql, qh)
    return A.meet(pl, ph, ql, qh)


@_jit
def _motion(lo, hi, a, modular):
    """:func:`motion_step` (``modular`` False) or :func:`motion_step_mod` (True)."""
    xa, ya, ta, xb, yb, tb, v, w, h = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8]
    hl, hh = lo[h], hi[h]
    fl, fh = _step_headings(lo, hi, ta, tb, w, hl, hh, modular)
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


@njit_internal(error_model="numpy")
def motion_step(lo, hi, a):
    """Eq. 1 over one step: every trajectory whose inputs stay in ``V`` and ``Ω`` at every instant
    of a duration ``h ∈ H`` (see :mod:`fuzzloc.motion`).

    ``θb − θa ∈ H Ω``; the headings on the way lie in ``Φ = (θa + [0, h] Ω) ∩ (θb − [0, h] Ω)``;
    ``xb − xa ∈ H V cos Φ`` and ``yb − ya ∈ H V sin Φ`` (the mean of the integrand lies in the hull
    of its values). Contracts both poses, forward (prediction) and backward (smoothing); the inputs
    and the duration are read only (an input cut holds the input at every instant, not one value).
    Headings are real numbers on one branch (the lift of the true heading).
    """
    return _motion(lo, hi, a, False)


@njit_internal(error_model="numpy")
def motion_step_mod(lo, hi, a):
    """:func:`motion_step` with headings seen modulo 2π, as every other relation sees them:
    ``θb ~ θa + H Ω`` (:func:`angle_meet`), ``Φ`` the members of ``θa + [0, h] Ω`` congruent to
    members of ``θb − [0, h] Ω``. It keeps every solution up to a whole turn of each heading, so
    that a heading a turn wide can be narrowed to one branch (:func:`fuzzloc.engine.shaving.shave`, :func:`angle_meet`);
    a step never loses a solution modulo 2π, but the headings' lifts are not kept.
    """
    return _motion(lo, hi, a, True)
