"""Scalar interval arithmetic for compiled kernels: each function takes and returns bounds.

An interval is a pair of doubles ``(lo, hi)``; the empty interval is ``(nan, nan)``, and
bounds may be infinite (never containing infinity itself), as in :mod:`fuzzloc.intervals`.
Every function returns an enclosure of the exact real result set (its hull), with the
outward steps of :mod:`fuzzloc.engine.rounding`; ``meet`` (intersection), ``join`` (hull),
negation, ``min`` and ``max`` are exact. They are compiled functions for compiled callers
(:func:`fuzzloc.jit_internal.njit_internal`: no Python entry of their own), inlined into the
relation kernels; from Python, ``python_entries(arith).mul(...)`` calls them one interval at a
time (the tests do). Their bounds are floats: given Python integers, numba would compile a
version for machine integers, whose arithmetic wraps around without a word
(``mul(2**62, 2**62, 4, 4)`` is 0); the package passes floats only.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit_internal import njit_internal
from .rounding import (ATAN2_ULPS, HALF_PI_HI, HALF_PI_LO, LIBM_ULPS, PI_HI, PI_LO, TRIG_SAFE_MAX, TWO_PI_LO,
                       add_down, add_up, down, down_n, up, up_n)

NAN = math.nan
INF = math.inf

_jit = njit_internal(error_model="numpy")


@_jit
def is_empty(lo, hi):
    return lo != lo


@_jit
def canon(lo, hi):
    """``(lo, hi)`` in canonical form: empty when crossed or nan."""
    if lo <= hi and lo != INF and hi != -INF:
        return lo, hi
    return NAN, NAN


@_jit
def meet(al, ah, bl, bh):
    """``A ∩ B``."""
    lo = al if al >= bl else bl  # nan compares false: handled by canon
    hi = ah if ah <= bh else bh
    if al != al or bl != bl:
        return NAN, NAN
    return canon(lo, hi)


@_jit
def join(al, ah, bl, bh):
    """The hull of ``A ∪ B``."""
    if al != al:
        return bl, bh
    if bl != bl:
        return al, ah
    return min(al, bl), max(ah, bh)


@_jit
def neg(al, ah):
    return -ah, -al


@_jit
def add(al, ah, bl, bh):
    """``A + B`` (each bound the directed rounding of the exact sum: tight)."""
    return add_down(al, bl), add_up(ah, bh)


@_jit
def sub(al, ah, bl, bh):
    """``A - B`` (tight)."""
    return add_down(al, -bh), add_up(ah, -bl)


@_jit
def _prod(a, b):
    """``a b`` rounded to nearest, 0 only when exact (a zero factor: 0 * inf is 0 for sets)."""
    if a == 0.0 or b == 0.0:
        return 0.0
    p = a * b
    if p == 0.0:  # underflow: the smallest subnormal of the product's sign, stepped outward below
        return math.copysign(5e-324, a) * (1.0 if b > 0.0 else -1.0)
    return p


@_jit
def _mul_down(p):
    return p if p == 0.0 else down(p)  # a zero product is exact


@_jit
def _mul_up(p):
    return p if p == 0.0 else up(p)


@_jit
def mul(al, ah, bl, bh):
    """``A * B``."""
    if al != al or bl != bl:
        return NAN, NAN
    if bl >= 0.0:  # B >= 0 (a distance): the two products that are the extremes, by A's sign
        if al >= 0.0:
            return _mul_down(_prod(al, bl)), _mul_up(_prod(ah, bh))
        if ah <= 0.0:
            return _mul_down(_prod(al, bh)), _mul_up(_prod(ah, bl))
        return _mul_down(_prod(al, bh)), _mul_up(_prod(ah, bh))
    p1, p2, p3, p4 = _prod(al, bl), _prod(al, bh), _prod(ah, bl), _prod(ah, bh)
    return _mul_down(min(min(p1, p2), min(p3, p4))), _mul_up(max(max(p1, p2), max(p3, p4)))


@_jit
def mul_scalar(c, al, ah):
    """``c * A`` for a double ``c`` (taken exactly)."""
    return mul(c, c, al, ah)


@_jit
def div(al, ah, bl, bh):
    """The hull of ``{a / b : a in A, b in B, b != 0}``."""
    if al != al or bl != bl or (bl == 0.0 and bh == 0.0):
        return NAN, NAN
    if al == 0.0 and ah == 0.0:
        return 0.0, 0.0
    if bl < 0.0 < bh:
        return -INF, INF
    if bl == 0.0:  # B = [0, bh], bh > 0
        lo = down(al / bh) if al >= 0.0 else -INF
        hi = up(ah / bh) if ah <= 0.0 else INF
        return lo, hi
    if bh == 0.0:  # B = [bl, 0], bl < 0
        lo = down(ah / bl) if ah <= 0.0 else -INF
        hi = up(al / bl) if al >= 0.0 else INF
        return lo, hi
    if bl > 0.0:  # B > 0: the two quotients that are the extremes, by A's sign (no inf / inf here)
        if al >= 0.0:
            return down(al / bh), up(ah / bl)
        if ah <= 0.0:
            return down(al / bl), up(ah / bh)
        return down(al / bl), up(ah / bl)
    # B < 0: the cases above leave no other
    if al >= 0.0:
        return down(ah / bh), up(al / bl)
    if ah <= 0.0:
        return down(ah / bl), up(al / bh)
    return down(ah / bh), up(al / bh)


@_jit
def sqr(al, ah):
    """``{a² : a in A}``."""
    if al != al:
        return NAN, NAN
    a2, b2 = al * al, ah * ah
    if al <= 0.0 <= ah:
        return 0.0, up(max(a2, b2))
    return max(down(min(a2, b2)), 0.0), up(max(a2, b2))


@_jit
def sqrt(al, ah):
    """``{√a : a in A, a >= 0}``."""
    if al != al or ah < 0.0:
        return NAN, NAN
    return max(down(math.sqrt(max(al, 0.0))), 0.0), up(math.sqrt(ah))


@_jit
def _lib_down(f, x):
    """A lower bound of ``g(x)`` from its libm value ``f``, for ``g`` in sin, tan, asin: exact at 0."""
    return f if x == 0.0 else down_n(f, LIBM_ULPS)


@_jit
def _lib_up(f, x):
    return f if x == 0.0 else up_n(f, LIBM_ULPS)


_INV_TWO_PI = 1.0 / TWO_PI_LO
#: a double below 3π/2 (3 HALF_PI_LO is within an ulp of it; the margin makes the side certain)
_THREE_HALF_PI_LO = 3.0 * HALF_PI_LO - 1e-12


@_jit
def _may_contain(al, ah, phase):
    """Whether ``[al, ah]`` may contain a point ``phase + 2kπ`` (never a false 'no').

    The period indices are computed with a product by ``1 / TWO_PI_LO`` (a few ulps off,
    and ``TWO_PI_LO`` below 2π), and the slack covers both by far.
    """
    mag = max(abs(al), abs(ah))
    slack = 2.0**-40 + 2.0**-50 * mag
    k_first = np.ceil((al - phase) * _INV_TWO_PI - slack)
    k_last = np.floor((ah - phase) * _INV_TWO_PI + slack)
    return k_last >= k_first


@_jit
def _trig_wide(al, ah, width):
    return not (-INF < al and ah < INF) or ah - al >= width or max(abs(al), abs(ah)) > TRIG_SAFE_MAX


@_jit
def sin(al, ah):
    """``{sin a : a in A}``."""
    if al != al:
        return NAN, NAN
    if _trig_wide(al, ah, TWO_PI_LO):
        return -1.0, 1.0
    fa = math.sin(al)
    fb = fa if ah == al else math.sin(ah)  # a point (the law of sines' skip test): one libm call
    if -HALF_PI_LO < al and ah < HALF_PI_LO:  # increasing there: no extremum inside
        return max(_lib_down(fa, al), -1.0), min(_lib_up(fb, ah), 1.0)
    if (HALF_PI_HI < al and ah < _THREE_HALF_PI_LO) or (-_THREE_HALF_PI_LO < al and ah < -HALF_PI_HI):
        return max(down_n(fb, LIBM_ULPS), -1.0), min(up_n(fa, LIBM_ULPS), 1.0)  # decreasing
    lo = -1.0 if _may_contain(al, ah, -HALF_PI_LO) else max(min(_lib_down(fa, al), _lib_down(fb, ah)), -1.0)
    hi = 1.0 if _may_contain(al, ah, HALF_PI_LO) else min(max(_lib_up(fa, al), _lib_up(fb, ah)), 1.0)
    return lo, hi


@_jit
def sin_point(x):
    """``sin x`` enclosed (a point has no extremum inside: no region to tell apart)."""
    if not (-TRIG_SAFE_MAX <= x <= TRIG_SAFE_MAX):
        return (NAN, NAN) if x != x else (-1.0, 1.0)
    f = math.sin(x)
    return max(_lib_down(f, x), -1.0), min(_lib_up(f, x), 1.0)


@_jit
def cos(al, ah):
    """``{cos a : a in A}``."""
    if al != al:
        return NAN, NAN
    if _trig_wide(al, ah, TWO_PI_LO):
        return -1.0, 1.0
    fa, fb = math.cos(al), math.cos(ah)
    if 0.0 < al and ah < PI_LO:  # decreasing there
        return max(down_n(fb, LIBM_ULPS), -1.0), min(up_n(fa, LIBM_ULPS), 1.0)
    if -PI_LO < al and ah < 0.0:  # increasing
        return max(down_n(fa, LIBM_ULPS), -1.0), min(up_n(fb, LIBM_ULPS), 1.0)
    lo = -1.0 if _may_contain(al, ah, PI_LO) else max(down_n(min(fa, fb), LIBM_ULPS), -1.0)
    hi = 1.0 if _may_contain(al, ah, 0.0) else min(up_n(max(fa, fb), LIBM_ULPS), 1.0)
    return lo, hi


@_jit
def tan(al, ah):
    """``{tan a : a in A}`` (the whole line when A may hold a pole)."""
    if al != al:
        return NAN, NAN
    if _trig_wide(al, ah, PI_LO) or _may_contain(al, ah, HALF_PI_LO) or _may_contain(al, ah, -HALF_PI_LO):
        return -INF, INF
    return _lib_down(math.tan(al), al), _lib_up(math.tan(ah), ah)


@_jit
def asin(al, ah):
    """``{asin a : a in A ∩ [-1, 1]}``."""
    if al != al or ah < -1.0 or al > 1.0:
        return NAN, NAN
    a, b = max(al, -1.0), min(ah, 1.0)
    lo = max(_lib_down(math.asin(a), a), -HALF_PI_HI)
    hi = min(_lib_up(math.asin(b), b), HALF_PI_HI)
    return lo, hi


@_jit
def acos(al, ah):
    """``{acos a : a in A ∩ [-1, 1]}``."""
    if al != al or ah < -1.0 or al > 1.0:
        return NAN, NAN
    lo = max(down_n(math.acos(min(ah, 1.0)), LIBM_ULPS), 0.0)
    hi = min(up_n(math.acos(max(al, -1.0)), LIBM_ULPS), PI_HI)
    return lo, hi


@_jit
def _corner(y, x):
    """atan2 of a box corner, ``nan`` for the origin (excluded from atan2's domain)."""
    return math.nan if (x == 0.0 and y == 0.0) else math.atan2(y + 0.0, x)


@_jit
def atan2(yl, yh, xl, xh):
    """The hull of ``{atan2(y, x) : y in Y, x in X, (x, y) != (0, 0)}``, within ``[-π, π]``."""
    if yl != yl or xl != xl or (xl == 0.0 and xh == 0.0 and yl == 0.0 and yh == 0.0):
        return NAN, NAN
    if (xl < 0.0 < xh and yl < 0.0 < yh) or (xl < 0.0 and yl < 0.0 <= yh):
        return -PI_HI, PI_HI  # the origin inside, or both sides of the cut on the negative x axis
    # The box without the origin spans the angles of its other corners (-0.0 + 0.0 is +0.0:
    # a bound y = 0 of either sign has the angle +π on the cut, as the box then lies in y >= 0).
    lo, hi = INF, -INF
    for c in (_corner(yl, xl), _corner(yl, xh), _corner(yh, xl), _corner(yh, xh)):
        if c == c:
            lo, hi = min(lo, c), max(hi, c)
    # The box in y >= 0 has every angle in [0, π]; in y <= 0 with no corner on the cut (its
    # largest angle <= 0), every angle in [-π, 0]: the outward steps stop at 0 there (a tiny angle
    # of a subnormal y would otherwise step below 0).
    lo = max(down_n(lo, ATAN2_ULPS), 0.0 if yl >= 0.0 else -PI_HI)
    hi = min(up_n(hi, ATAN2_ULPS), 0.0 if (yh <= 0.0 and hi <= 0.0) else PI_HI)
    return lo, hi
