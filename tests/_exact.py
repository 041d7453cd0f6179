"""Exact-arithmetic helpers shared by the rigor tests: directed rounding of exact reals to
doubles, ulp distances, high-precision evaluation, and the example budgets."""

from __future__ import annotations

import math
import os
import struct
import sys
from fractions import Fraction

import mpmath
import pytest
from hypothesis import settings
from hypothesis import strategies as st

from fuzzloc._kernels import crival_backend, numpy_backend

MP = mpmath.MPContext()
MP.prec = 350

INF = math.inf
NAN = math.nan
TINY = 5e-324
MAXF = sys.float_info.max
MINNORM = sys.float_info.min

KERNEL_BACKEND_PARAMS = [
    pytest.param(numpy_backend, id="numpy"),
    pytest.param(
        crival_backend,
        id="crival",
        marks=pytest.mark.skipif(crival_backend is None, reason="crival is not installed"),
    ),
]

# The whole suite runs in CI on 2 cores: budgets keep each rigor file near 30 s.
# FUZZLOC_RIGOR_SCALE=10 (say) runs ten times as many examples, for a deeper search.
_SCALE = float(os.environ.get("FUZZLOC_RIGOR_SCALE", "1"))


def budget(n):
    """Hypothesis settings for about ``n`` examples (times FUZZLOC_RIGOR_SCALE)."""
    return settings(max_examples=max(1, int(n * _SCALE)), deadline=None)


def nudge(x, k):
    """x moved by k ulps (k < 0: down)."""
    x = float(x)
    d = INF if k > 0 else -INF
    for _ in range(abs(k)):
        x = math.nextafter(x, d)
    return x


def ordinal(x):
    i = struct.unpack("<q", struct.pack("<d", float(x)))[0]
    return i if i >= 0 else -(i & 0x7FFFFFFFFFFFFFFF)


def ulps(a, b):
    return abs(ordinal(a) - ordinal(b))


def rd(v):
    """The largest double <= v (v: Fraction or mpf, a real number)."""
    if v > MAXF:
        return MAXF
    if v < -MAXF:
        return -INF
    f = float(v)
    while f > v:
        f = nudge(f, -1)
    while nudge(f, 1) <= v:
        f = nudge(f, 1)
    return f


def ru(v):
    """The smallest double >= v."""
    return -rd(-v)


def mpf(q):
    return MP.mpf(q)


def hp(fn):
    """fn() (an exact value: Fraction, or mpf at 350 bits), recomputed at 2400 bits when it
    comes out exactly a double: 350 bits cannot tell sin(1e-200) from 1e-200, 2400 can."""
    v = fn()
    if v is None or isinstance(v, Fraction) or not MP.isfinite(v) or MP.mpf(float(v)) != v:
        return v
    with MP.workprec(2400):
        return fn()


def _half_pi_multiple(k, u, off):
    return nudge(float(MP.mpf(k) * MP.pi / 2), u) + off


#: doubles near multiples of π/2 (the critical points of the trigonometric functions)
ANGLES = st.builds(
    _half_pi_multiple,
    st.one_of(st.integers(-16, 16), st.integers(-(10**6), 10**6)),
    st.integers(-3, 3),
    st.one_of(st.just(0.0), st.floats(-1e-9, 1e-9), st.floats(-0.2, 0.2)),
)


def generic_floats(special):
    """Finite doubles of every scale, the ``special`` ones, tiny and subnormal ones, and angles."""
    return st.one_of(
        st.floats(allow_nan=False, allow_infinity=False),
        st.floats(-10.0, 10.0),
        st.floats(-1e6, 1e6),
        st.sampled_from(special),
        st.floats(-1e-300, 1e-300),
        st.floats(-3 * MINNORM, 3 * MINNORM),
        ANGLES,
    )


def unit_floats(generic):
    """Doubles in and around [-1, 1] (the domain of asin and acos), then ``generic`` ones."""
    return st.one_of(
        st.floats(-1.25, 1.25),
        st.sampled_from([-1.0, 1.0, nudge(1.0, -1), nudge(-1.0, 1), nudge(1.0, 1), 0.0, -0.0, 0.5, -0.5]),
        generic,
    )


def points(lo, hi, rnd, n=3):
    """Exact real points of [lo, hi] as Fractions (none for the empty interval)."""
    if math.isnan(lo):
        return []
    pts = []
    fl, fh = math.isfinite(lo), math.isfinite(hi)
    if fl:
        pts.append(Fraction(lo))
        if nudge(lo, 1) <= hi and math.isfinite(nudge(lo, 1)):
            pts.append(Fraction(nudge(lo, 1)))
    if fh:
        pts.append(Fraction(hi))
        if nudge(hi, -1) >= lo and math.isfinite(nudge(hi, -1)):
            pts.append(Fraction(nudge(hi, -1)))
    if fl and fh:
        L, H = Fraction(lo), Fraction(hi)
        pts.append((L + H) / 2)
        for _ in range(n):
            pts.append(L + Fraction(rnd.getrandbits(64), 2**64) * (H - L))
    else:
        for _ in range(n):
            far = Fraction(2) ** rnd.randint(-60, 1100) * (1 + Fraction(rnd.getrandbits(20), 2**20))
            if fl:
                pts.append(Fraction(lo) + far)
            elif fh:
                pts.append(Fraction(hi) - far)
            else:
                pts.append(far if rnd.random() < 0.5 else -far)
        if not fl and not fh:
            pts.append(Fraction(0))
    return pts


def periodic_hull(xl, xh, p, q):
    """The exact hull of [xl, xh] ∩ ⋃_k [p + 2kπ, q + 2kπ] (p <= q: mpf), as mpf, or None."""
    two_pi = 2 * MP.pi
    XL = -MP.inf if xl == -INF else mpf(xl)
    XH = MP.inf if xh == INF else mpf(xh)
    if q - p >= two_pi:
        return XL, XH
    if XL == -MP.inf:
        lo = XL
    else:
        k = MP.floor((XL - p) / two_pi)
        lo = XL if XL <= q + k * two_pi else p + (k + 1) * two_pi
    if XH == MP.inf:
        hi = XH
    else:
        k = MP.floor((XH - p) / two_pi)
        hi = XH if XH <= q + k * two_pi else q + k * two_pi
    if lo > XH or hi < XL:
        return None
    return lo, hi


def hull_of(parts):
    """The hull of the non-None ``(lo, hi)`` parts, or None."""
    parts = [p for p in parts if p is not None]
    if not parts:
        return None
    return min(p[0] for p in parts), max(p[1] for p in parts)
