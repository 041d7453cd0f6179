"""The r-cuts of a table of Gaussian fuzzy numbers in one compiled call, the same doubles as
their interval expression (``GaussianFN.family_cut``, :mod:`fuzzloc.fuzzy.numbers`).

That expression is ``[min(a - s1 t, a), max(a + s2 t, a)]`` with ``t = sqrt(-2 ln r)``, each
operation enclosed by the interval backend: the ``crival`` backend rounds every bound to the
closest double outward, the ``numpy`` backend rounds to nearest and steps one ulp outward. Both
are reproduced here in round-to-nearest, exactly:

* a product's exact error (Dekker's two-product, with Veltkamp's split) and a sum's (Knuth's
  two-sum) tell on which side of the rounded result the exact one lies, hence the directed
  rounding (an exact zero sum is ``+0`` either way: crival keeps no signed zero);
* the ``numpy`` backend's step is :func:`numpy.nextafter` of the rounded result (here on the
  double's bits).

These are exact only where no product underflows and nothing overflows: the kernel first checks
that every entry lies in a safe range (finite peaks below ``2^1000``, spreads 0 or within
``2^±480``, levels in ``[0, 1]``, the factor ``t`` positive where a level is in ``(0, 1)``) and
otherwise declines (the caller then evaluates the interval expression). Inside that range the
clipping ``min(., a)`` never meets a tie (``a - s1 t < a`` for ``s1 t > 0``), so no rule for
signed zeros of numpy's ``minimum`` matters.
"""

from __future__ import annotations

import numpy as np
from numba.core import types
from numba.extending import intrinsic

from .. import jit_cache  # noqa: F401 (numba's cache stamped before the njit below)
from ..jit_internal import njit_entry, njit_internal

__all__ = ["gauss_cuts", "gauss_table_cuts"]

_SPLIT = 134217729.0  # 2^27 + 1, Veltkamp's splitting constant
_PEAK_MAX = 2.0**1000
_SPREAD_MIN, _SPREAD_MAX = 2.0**-480, 2.0**480
_FACTOR_MIN, _FACTOR_MAX = 2.0**-60, 64.0  # sqrt(-2 ln r) <= 38.6 for every double r > 0


@intrinsic
def _bits(typingctx, x):
    """The bits of a float64 as an int64 (a reinterpretation, no conversion)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.int64))
    return types.int64(types.float64), codegen


@intrinsic
def _float(typingctx, b):
    """The float64 of the bits ``b`` (the inverse of :func:`_bits`)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.float64))
    return types.float64(types.int64), codegen


@njit_internal(error_model="numpy")
def _next_up(x):
    """``numpy.nextafter(x, inf)`` of a finite ``x``, on its bits, without a branch: the bits of a
    double read as an int64 step up by one when it is positive, down when negative (``x + 0.0``
    makes ``-0`` the ``+0`` whose next double is the smallest subnormal)."""
    b = _bits(x + 0.0)
    return _float(b + ((b >> 63) | 1))


@njit_internal(error_model="numpy")
def _next_down(x):
    """``numpy.nextafter(x, -inf)`` of a finite ``x``."""
    return -_next_up(-x)


@njit_internal(error_model="numpy")
def _split(x):
    """Veltkamp's split ``x = h + l``, each half of 26 bits (no overflow)."""
    c = _SPLIT * x
    h = c - (c - x)
    return h, x - h


# The directed roundings below compute both candidates and select one: the sign of an exact error
# is data, and a branch on it mispredicts about every other entry (it doubled the kernel's time).


@njit_internal(error_model="numpy")
def _mul_up(x, xh, xl, y, yh, yl, tight):
    """The backend's upper bound of ``x y`` (``xh + xl``, ``yh + yl``: the splits of ``x``, ``y``):
    Dekker's exact error ``x y - p`` (no overflow, no underflow) tells whether to step."""
    p = x * y
    q = _next_up(p)
    if not tight:
        return q
    return p if ((xh * yh - p) + xh * yl + xl * yh) + xl * yl <= 0.0 else q


@njit_internal(error_model="numpy")
def _sum_error(a, b, s):
    """``a + b - s`` exactly, ``s`` the rounded sum (Knuth; no overflow)."""
    bb = s - a
    return (a - (s - bb)) + (b - bb)


@njit_internal(error_model="numpy")
def _add_down(a, b, tight):
    s = a + b
    d = _next_down(s)
    if not tight:
        return d
    r = d if _sum_error(a, b, s) < 0.0 else s
    return r if s != 0.0 else 0.0  # an exact zero (no underflow in a sum): +0, as crival gives every zero


@njit_internal(error_model="numpy")
def _add_up(a, b, tight):
    s = a + b
    u = _next_up(s)
    if not tight:
        return u
    r = u if _sum_error(a, b, s) > 0.0 else s
    return r if s != 0.0 else 0.0


@njit_internal(error_model="numpy")
def in_range(a, s1, s2, r, t_hi):
    """Whether every entry and level lies where the rounding above is exact (module docstring)."""
    for lv in range(r.shape[0]):
        if not 0.0 <= r[lv] <= 1.0:
            return False
        if 0.0 < r[lv] < 1.0 and not _FACTOR_MIN <= t_hi[lv] <= _FACTOR_MAX:
            return False
    for m in range(a.shape[0]):
        if not abs(a[m]) <= _PEAK_MAX:
            return False
        for s in (s1[m], s2[m]):
            if s != 0.0 and not _SPREAD_MIN <= s <= _SPREAD_MAX:
                return False
    return True


@njit_internal(error_model="numpy")
def level_splits(t_hi):
    """Veltkamp's splits ``(high, low)`` of the factor ``t`` of every level, ``(L,)`` each."""
    L = t_hi.shape[0]
    th, tl = np.empty(L), np.empty(L)
    for lv in range(L):
        th[lv], tl[lv] = _split(t_hi[lv])
    return th, tl


@njit_internal(error_model="numpy")
def entry_cut(a, s1, s2, rl, t, th, tl, tight):
    """The cut ``(lo, hi)`` of ``gfn(a, s1, s2)`` at the level ``rl`` (``t``: the upper bound of its
    factor, ``th``, ``tl``: the factor's split), inside the range :func:`in_range` checks."""
    if s1 == 0.0 or rl == 1.0:
        lo = a
    elif rl > 0.0:
        s1h, s1l = _split(s1)
        lo = min(_add_down(a, -_mul_up(s1, s1h, s1l, t, th, tl, tight), tight), a)
    else:
        lo = -np.inf
    if s2 == 0.0 or rl == 1.0:
        hi = a
    elif rl > 0.0:
        s2h, s2l = _split(s2)
        hi = max(_add_up(a, _mul_up(s2, s2h, s2l, t, th, tl, tight), tight), a)
    else:
        hi = np.inf
    return lo, hi


@njit_entry(error_model="numpy")
def _gauss_table(a_, s1_, s2_, r, t_hi, tight, lo, hi):
    """Fill ``lo``, ``hi`` ``(L, M)`` with the cuts of the entries ``(a_[m], s1_[m], s2_[m])`` at the
    levels ``r`` (``t_hi``: the upper bound of ``t`` per level); False, untouched, out of range."""
    if not in_range(a_, s1_, s2_, r, t_hi):
        return False
    th, tl = level_splits(t_hi)
    for m in range(a_.shape[0]):
        for lv in range(r.shape[0]):
            lo[lv, m], hi[lv, m] = entry_cut(a_[m], s1_[m], s2_[m], r[lv], t_hi[lv], th[lv], tl[lv], tight)
    return True


def gauss_cuts(a, s1, s2, r, t_hi, backend: str):
    """The cuts ``(lo, hi)``, each ``(L, M)``, of the numbers ``gfn(a[m], s1[m], s2[m])`` (1-D
    arrays) at the levels ``r`` ``(L,)``, as the ``backend``'s interval expression gives them;
    None where the kernel declines (out of its range, or a backend it does not know).

    ``t_hi`` ``(L,)``: the upper bound of ``sqrt(-2 ln r)``, as the backend encloses it.
    """
    if backend not in ("crival", "numpy"):
        return None
    a, s1, s2, r, t_hi = (np.ascontiguousarray(v, dtype=np.float64) for v in (a, s1, s2, r, t_hi))
    lo, hi = np.empty((r.shape[0], a.shape[0])), np.empty((r.shape[0], a.shape[0]))
    if not _gauss_table(a, s1, s2, r, t_hi, backend == "crival", lo, hi):
        return None
    return lo, hi


@njit_entry(error_model="numpy")
def _gauss_param_table(params, r, t_hi, tight, lo, hi):
    """:func:`_gauss_table` of the parameter table ``params`` ``(M, >= 3)`` (columns ``a, s1, s2``)."""
    return _gauss_table(params[:, 0], params[:, 1], params[:, 2], r, t_hi, tight, lo, hi)


def gauss_table_cuts(params, r, t_hi, backend: str):
    """:func:`gauss_cuts` of the numbers ``gfn(*params[m, :3])`` of a parameter table ``(M, 4)``
    (as :class:`~fuzzloc.entries.FuzzyEntries` holds them): one compiled call, no column copied."""
    if backend not in ("crival", "numpy"):
        return None
    params = np.ascontiguousarray(params, dtype=np.float64)
    r, t_hi = np.ascontiguousarray(r, dtype=np.float64), np.ascontiguousarray(t_hi, dtype=np.float64)
    lo, hi = np.empty((r.shape[0], params.shape[0])), np.empty((r.shape[0], params.shape[0]))
    if not _gauss_param_table(params, r, t_hi, backend == "crival", lo, hi):
        return None
    return lo, hi
