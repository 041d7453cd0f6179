"""Outward rounding inside compiled code: the guarantee of every compiled kernel.

The hardware stays in round-to-nearest (the process's rounding mode is never touched) and
no kernel is compiled with ``fastmath``. Each elementary operation is computed in
round-to-nearest and its bound is then stepped outward:

* ``+ - * /`` and ``sqrt`` are correctly rounded (IEEE 754): the exact result lies within
  one ulp of the computed one, so one step (:func:`up` / :func:`down`) encloses it;
* ``sin cos tan asin acos atan2`` come from the platform's libm through LLVM, which is
  faithful but not correctly rounded: the bound is stepped by :data:`LIBM_ULPS` (3), and
  :data:`ATAN2_ULPS` (4) for ``atan2``, above glibc's documented maximal errors (1-2 ulps
  on x86-64 and aarch64); the trigonometric functions return ``[-1, 1]`` beyond
  :data:`TRIG_SAFE_MAX`, where argument reduction is least trusted.

The step is branch-free (Rump, Zimmermann, Boldo and Melquiond, *Computing predecessor
and successor in rounding to nearest*, BIT 2009): ``c + (φ|c| + η)`` with ``φ = 2^-53 (1 +
2^-52)`` and ``η = 2^-1074`` is, in round-to-nearest, the successor of ``c`` or the one
after it: never ``c`` itself. The only select handles ``-inf`` (``-inf + inf``).
"""

from __future__ import annotations

import numpy as np
from ..jit_internal import njit_internal

__all__ = ["up", "down", "up_n", "down_n", "LIBM_ULPS", "ATAN2_ULPS", "TRIG_SAFE_MAX",
           "PI_LO", "PI_HI", "HALF_PI_LO", "HALF_PI_HI", "TWO_PI_LO", "TWO_PI_HI", "MAX_DOUBLE"]

LIBM_ULPS = 3
ATAN2_ULPS = 4
TRIG_SAFE_MAX = 2.0**30

_PHI = 2.0**-53 * (1.0 + 2.0**-52)
_ETA = 2.0**-1074
MAX_DOUBLE = float(np.finfo(np.float64).max)

PI_LO = 3.141592653589793  # the double just below pi
PI_HI = float(np.nextafter(PI_LO, np.inf))
HALF_PI_LO = PI_LO / 2  # exact halvings and doublings
HALF_PI_HI = PI_HI / 2
TWO_PI_LO = 2 * PI_LO
TWO_PI_HI = 2 * PI_HI


@njit_internal(error_model="numpy")
def up(x):
    """A double strictly above ``x`` (its successor or the next one); ``+inf`` and nan stay."""
    r = x + (_PHI * abs(x) + _ETA)
    # -inf + inf is nan: the successor of -inf is -MAX_DOUBLE (nan stays nan: x != x).
    return r if r == r else (x if x != x else -MAX_DOUBLE)


@njit_internal(error_model="numpy")
def down(x):
    """A double strictly below ``x`` (its predecessor or the one before); ``-inf`` and nan stay."""
    return -up(-x)


@njit_internal(error_model="numpy")
def up_n(x, n):
    """A double at least ``n`` doubles above ``x`` (at most about ``2 n + 1``), in one step;
    ``+inf`` and nan stay.

    For a normal ``x``, ``2 n φ |x|`` (rounded to nearest, monotone) is at least ``n`` ulps of
    ``x``, the double ``n 2^(e-52)`` (an ulp is at most ``2^-52 |x|``, and at most ``2 n`` of
    them at the top of a binade); for a subnormal one, ``n η`` is ``n`` of its ulps. The sum
    is at least ``x`` plus ``n`` ulps, a double when it stays in the binade, and rounding to
    nearest cannot fall below it; a step into the next binade up is at least ``n`` of its
    (doubled) ulps.
    """
    if n <= 0 or not x < np.inf:  # nan and +inf stay
        return x
    if x == -np.inf:  # the first double above -inf is -MAX_DOUBLE, then n - 1 steps (no η term that far out)
        return -MAX_DOUBLE + 2.0 * (n - 1) * _PHI * MAX_DOUBLE
    # n is the caller's constant on this path, so n η is folded: a subnormal product computed at run
    # time takes the hardware's microcode (tens of nanoseconds) at every call
    return x + max(2.0 * n * _PHI * abs(x), n * _ETA)


@njit_internal(error_model="numpy")
def down_n(x, n):
    """A double at least ``n`` doubles below ``x`` (at most about ``2 n + 1``), in one step."""
    return -up_n(-x, n)


#: below this magnitude (to 2^-1022) η is a quarter of an ulp or more, and :func:`down` may step
#: two doubles; everywhere else (subnormals included) it steps exactly one
_ONE_STEP_MIN = 2.0**-1020


@njit_internal(error_model="numpy")
def add_down(a, b):
    """The largest double ``<= a + b`` (exact): TwoSum's error tells the side of the exact sum."""
    s = a + b
    bb = s - a
    err = (a - (s - bb)) + (b - bb)  # a + b - s exactly (Knuth), nan when an infinity is involved
    if err != err and abs(s) < np.inf and a == a and b == b:
        # s - a overflowed (opposite signs near the largest double): the same TwoSum on the halves,
        # exact there, gives the error's sign ((a + b) / 2 rounds to s / 2)
        a2, b2 = 0.5 * a, 0.5 * b
        s2 = a2 + b2
        bb = s2 - a2
        err = (a2 - (s2 - bb)) + (b2 - bb)
    if err < 0.0 or (err != err and s == s):
        # the predecessor of s: the branch-free step, exact but for |s| in [2^-1022, 2^-1020)
        return down(s) if not abs(s) < _ONE_STEP_MIN else np.nextafter(s, -np.inf)
    return s


@njit_internal(error_model="numpy")
def add_up(a, b):
    """The smallest double ``>= a + b`` (exact)."""
    return -add_down(-a, -b)
