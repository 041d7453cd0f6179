"""Headings seen modulo 2π, as every relation of a moving group sees them: a copy of an angle
inside a domain, and the meet ``θ ~ A`` (compiled, outward-rounded: :mod:`fuzzloc.engine.arith`)."""

from __future__ import annotations

import math


from ..jit_internal import njit_internal
from . import arith as A
from . import reverse as R
from .rounding import TWO_PI_HI, TWO_PI_LO

__all__ = ["turns", "copy_inside", "angle_meet"]

INF = math.inf
_jit = njit_internal(error_model="numpy")


@_jit
def turns(k, al, ah):
    """``A + 2kπ`` (outward) for a whole number ``k``."""
    sl, sh = A.mul(k, k, TWO_PI_LO, TWO_PI_HI)
    return A.add(al, ah, sl, sh)


@_jit
def copy_inside(xl, xh, al, ah):
    """A copy ``A + 2kπ`` inside ``X`` (``A`` itself if it is, else the one nearest ``X``'s middle),
    empty if none is. For a heading every relation sees modulo 2π, ``X ∩ (A + 2πℤ)`` may be
    replaced by it: each solution has a representative there."""
    if al != al or xl != xl:
        return math.nan, math.nan
    if xl <= al and ah <= xh:
        return al, ah
    if not (ah - al < TWO_PI_LO and xh - xl < INF and ah - al <= xh - xl):
        return math.nan, math.nan
    k0 = math.floor(((0.5 * xl + 0.5 * xh) - (0.5 * al + 0.5 * ah)) / TWO_PI_LO + 0.5)
    for dk in (0.0, -1.0, 1.0):
        cl, ch = turns(k0 + dk, al, ah)
        if xl <= cl and ch <= xh:
            return cl, ch
    return math.nan, math.nan


@_jit
def angle_meet(xl, xh, al, ah):
    """Contract a heading ``θ in X`` by ``θ ~ A`` (headings are seen modulo 2π by every relation):
    a copy of ``A`` inside ``X`` if there is one (:func:`copy_inside`), else the hull of the
    members of ``X`` congruent to members of ``A``."""
    cl, ch = copy_inside(xl, xh, al, ah)
    if cl == cl:
        return cl, ch
    return R.hull_in_periodic(xl, xh, al, ah)
