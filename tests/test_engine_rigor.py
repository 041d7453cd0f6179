"""Rigor of the compiled scalar primitives of ``fuzzloc.engine`` (rounding, arith, reverse).

Every primitive is called from Python, one interval at a time (always with float
arguments: an int argument would compile another specialization). Its result must enclose
the exact real result: points of the input intervals (endpoints, their neighbours,
midpoints, random interior points, far points of unbounded intervals) are mapped exactly
(Fractions for ``+ - * /`` and ``sqr``, mpmath at 350 bits, 2400 when needed, otherwise)
and compared, as exact numbers, with the returned bounds. The reverse projections must
keep every sampled point that satisfies their constraint, return subsets of their
arguments and, where the exact hull is cheap to compute, be within rounding of it.
"""

from __future__ import annotations

import math
import struct
import zlib
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from fuzzloc.engine import arith as EA
from fuzzloc.engine import reverse as ER
from fuzzloc.engine import rounding as RO
from fuzzloc.jit_internal import python_entries  # noqa: E402

# the compiled primitives have no Python entry of their own (fuzzloc.jit_internal)
EA = python_entries(EA)
ER = python_entries(ER)
RO = python_entries(RO)

from _exact import periodic_hull, hull_of, points, ANGLES, generic_floats, unit_floats, INF, MAXF, MINNORM, MP, NAN, TINY, budget, hp, mpf, nudge, ordinal, rd, ru, ulps  # noqa: E402

# Example budgets (times FUZZLOC_RIGOR_SCALE, e.g. 10 for a deeper search): the file runs in
# about 15 s on 2 cores.
ENCLOSE = budget(45)
TIGHT = budget(40)
REVERSE = budget(50)
LIGHT = budget(30)

PI_LO, PI_HI = RO.PI_LO, RO.PI_HI
E = (NAN, NAN)
# Tightness allowances (in doubles, i.e. ordinal steps): each outward step of Rump et al.
# moves 1 or 2 doubles; libm results are faithful (1 ulp) and stepped LIBM_ULPS times.
ARITH_SLACK = 2
LIBM_SLACK = 2 * RO.LIBM_ULPS + 2
ATAN2_SLACK = 2 * RO.ATAN2_ULPS + 2


# ---------------------------------------------------------------- calling the compiled code


def call(fn, *args):
    """``fn`` on float arguments, its result as a tuple of Python floats."""
    out = fn(*(float(a) for a in args))
    return tuple(float(v) for v in out)


def is_empty(iv):
    return math.isnan(iv[0]) and math.isnan(iv[1])


def canonical(iv):
    lo, hi = iv
    if math.isnan(lo) or math.isnan(hi):
        return math.isnan(lo) and math.isnan(hi)
    return lo <= hi and lo != INF and hi != -INF


def inside(v, iv):
    return not is_empty(iv) and iv[0] <= v <= iv[1]


def check_encloses(res, v, what):
    assert not is_empty(res), f"{what}: empty result, but the exact value {mpmath.nstr(mpf(v), 20)} exists"
    assert res[0] <= v <= res[1], f"{what}: exact value {mpmath.nstr(mpf(v), 25)} outside [{res[0]!r}, {res[1]!r}]"


def check_subset(new, old, what):
    assert canonical(new), f"{what}: {new} is not canonical"
    if is_empty(new):
        return
    assert not is_empty(old), f"{what}: {new} out of the empty set"
    assert old[0] <= new[0] and new[1] <= old[1], f"{what}: {new} is not inside {old}"


def check_member(iv, v, what):
    assert not is_empty(iv), f"{what}: the point {mpmath.nstr(mpf(v), 20)} was removed (empty result)"
    assert iv[0] <= v <= iv[1], f"{what}: the point {mpmath.nstr(mpf(v), 20)} was removed: {iv}"


# ---------------------------------------------------------------- strategies


def _from_bits(b):
    return struct.unpack("<d", struct.pack("<Q", b))[0]


SPECIAL = [
    0.0, -0.0, TINY, -TINY, 3 * TINY, MINNORM, -MINNORM, nudge(MINNORM, -1), 1e-310, -1e-310, 1e-300, -1e-300,
    1e-150, 0.5, 1.0, -1.0, nudge(1.0, -1), nudge(-1.0, 1), 2.0, 3.0, 10.0, 1e300, -1e300, MAXF, -MAXF,
    1e154, 1e-154, math.pi, -math.pi, PI_HI, -PI_HI, math.pi / 2, -math.pi / 2, 2 * math.pi, 1e6, -1e6,
    2.0**30, -(2.0**30), 2.0**31, 2.0**52, 2.0**53 + 2, 2.0**40, 2.0**41,
]


angles = ANGLES
generic = generic_floats(SPECIAL)
unit = unit_floats(generic)
trig_args = st.one_of(angles, st.floats(-1e6, 1e6), st.floats(-8.0, 8.0), st.floats(2.0**29, 2.0**31), generic)
MODERATE = st.one_of(st.floats(-1e6, 1e6), st.sampled_from(SPECIAL[:36]), angles, st.floats(-10.0, 10.0))


def interval_strategy(f, empty=True, unbounded=True):
    """Intervals (lo, hi) of the float strategy f: degenerate, narrow, wide, touching or
    straddling 0 (both zeros), unbounded, empty."""
    pos = st.one_of(st.floats(0.0, 1e3), st.sampled_from([TINY, 1e-300, 1.0, 1e300, MAXF]))
    opts = [
        f.map(lambda a: (a, a)),
        st.tuples(f, st.integers(1, 6)).map(lambda t: (t[0], nudge(t[0], t[1]))),
        st.tuples(f, f).map(lambda t: (min(t), max(t))),
        st.tuples(f, st.floats(0.0, 8.0)).map(lambda t: (t[0], t[0] + t[1])),
        st.tuples(st.sampled_from([0.0, -0.0]), pos).map(lambda t: (t[0], t[1])),
        st.tuples(pos, st.sampled_from([0.0, -0.0])).map(lambda t: (-t[0], t[1])),
        st.tuples(pos, pos).map(lambda t: (-t[0], t[1])),
        st.sampled_from([(0.0, 0.0), (-0.0, -0.0), (-0.0, 0.0), (0.0, -0.0)]),
    ]
    if unbounded:
        opts += [f.map(lambda a: (-INF, a)), f.map(lambda a: (a, INF)), st.just((-INF, INF))]
    if empty:
        opts.append(st.just(E))
    out = st.one_of(opts)
    if not unbounded:
        out = out.filter(lambda iv: math.isnan(iv[0]) or (math.isfinite(iv[0]) and math.isfinite(iv[1])))
    return out


IV_GENERIC = interval_strategy(generic)
IV_UNIT = interval_strategy(unit)
_reach = st.one_of(st.just(0.0), st.integers(1, 3).map(lambda k: k * 2.0**-52), st.floats(0.0, 1e-6),
                   st.floats(0.0, 1e-3), st.floats(0.0, 0.5))
IV_CRITICAL = st.tuples(angles, _reach, _reach).map(lambda t: (t[0] - t[1], t[0] + t[2]))
IV_TRIG = st.one_of(interval_strategy(trig_args).map(tuple), IV_CRITICAL)
RANDOMS = st.randoms(use_true_random=False)


# ---------------------------------------------------------------- exact points


def critical_points(lo, hi, limit=12):
    """The multiples of pi/2 in [lo, hi] (as mpf), for finite moderate intervals."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or max(abs(lo), abs(hi)) > 1e7:
        return []
    k = int(MP.ceil(mpf(lo) / (MP.pi / 2)))
    out = []
    while k * MP.pi / 2 <= hi and len(out) < limit:
        out.append(k * MP.pi / 2)
        k += 1
    return out


def pairs(pa, pb, rnd, extra=6):
    out = [(a, b) for a in pa[:4] for b in pb[:4]]
    if pa and pb:
        out += [(rnd.choice(pa), rnd.choice(pb)) for _ in range(extra)]
    return out


# ---------------------------------------------------------------- 1. up / down


def _succ_count(x, y):
    """How many doubles y lies above x (ordinal distance, signed)."""
    return ordinal(y) - ordinal(x)


ALL_DOUBLES = st.one_of(
    st.integers(0, 2**64 - 1).map(_from_bits),  # every bit pattern: subnormals, infinities, nans
    st.floats(allow_nan=False),
    st.sampled_from(SPECIAL + [INF, -INF, NAN]),
    st.integers(-1074, 1023).map(lambda e: 2.0**e),  # powers of two: the gap changes there
    st.integers(-1074, 1023).map(lambda e: -(2.0**e)),
)


def _check_up_down(x):
    u, d = float(RO.up(x)), float(RO.down(x))
    if math.isnan(x):
        assert math.isnan(u) and math.isnan(d), (x, u, d)
        return
    if x == INF:
        assert u == INF
    else:
        assert u > x, f"up({x!r}) = {u!r} is not above"
        assert 1 <= _succ_count(x, u) <= 2, f"up({x!r}) = {u!r}: {_succ_count(x, u)} doubles above (Rump: 1 or 2)"
    if x == -INF:
        assert d == -INF
    else:
        assert d < x, f"down({x!r}) = {d!r} is not below"
        assert 1 <= _succ_count(d, x) <= 2, f"down({x!r}) = {d!r}: {_succ_count(d, x)} doubles below"


@budget(200)
@given(x=ALL_DOUBLES)
@example(x=-INF)
@example(x=INF)
@example(x=MAXF)
@example(x=-MAXF)
@example(x=0.0)
@example(x=-0.0)
@example(x=TINY)
@example(x=-TINY)
@example(x=MINNORM)
def test_up_down_step_one_or_two_doubles(x):
    _check_up_down(x)


def test_up_down_sweep():
    """Deterministic: the neighbours of every power of two (both signs), random bit patterns,
    the ends of the subnormal range and of the finite range."""
    xs = [INF, -INF, NAN, MAXF, -MAXF, nudge(MAXF, -1), 0.0, -0.0, TINY, -TINY, MINNORM, -MINNORM]
    for e in range(-1074, 1024):
        p = 2.0**e
        for v in (p, nudge(p, -1), nudge(p, 1)):
            xs += [v, -v]
    rng = np.random.default_rng(11)
    xs += [float(v) for v in rng.integers(0, 2**64 - 1, 20000, dtype=np.uint64, endpoint=True).view(np.float64)]
    xs += [float(v) for v in rng.uniform(-1e-307, 1e-307, 2000)]
    for x in xs:
        _check_up_down(x)
    # The exact steps at the ends of the range.
    assert float(RO.up(-INF)) == -MAXF and float(RO.down(INF)) == MAXF
    assert float(RO.up(MAXF)) == INF and float(RO.down(-MAXF)) == -INF
    assert float(RO.up(0.0)) == TINY and float(RO.up(-0.0)) == TINY
    assert float(RO.down(0.0)) == -TINY and float(RO.down(-0.0)) == -TINY


@LIGHT
@given(x=ALL_DOUBLES, n=st.integers(0, 6))
def test_up_n_down_n(x, n):
    u, d = float(RO.up_n(x, n)), float(RO.down_n(x, n))
    if math.isnan(x):
        assert math.isnan(u) and math.isnan(d)
        return
    if n == 0:
        assert u == x and d == x
        return
    # n steps: at least n doubles and at most 2n doubles outward (saturating at infinity).
    if x != INF:
        assert nudge(x, n) <= u <= nudge(x, 2 * n), (x, n, u)
    else:
        assert u == INF
    if x != -INF:
        assert nudge(x, -2 * n) <= d <= nudge(x, -n), (x, n, d)
    else:
        assert d == -INF


def test_up_n_down_n_at_binade_edges():
    """The one-step ``up_n`` near powers of two (where the spacing of doubles halves or doubles
    within the step), the subnormal boundary and the largest double: at least n, at most 2n."""
    xs = [0.0, -0.0, MAXF, -MAXF, MINNORM, -MINNORM]
    for e in (-1074, -1073, -1022, -1021, -1, 0, 1, 52, 53, 1023):
        p = math.ldexp(1.0, e)
        xs += [s * nudge(p, k) for s in (1.0, -1.0) for k in range(-14, 15)]
    for x in xs:
        for n in range(1, 7):
            u, d = float(RO.up_n(x, n)), float(RO.down_n(x, n))
            assert nudge(x, n) <= u <= nudge(x, 2 * n), (x, n, u)
            assert nudge(x, -2 * n) <= d <= nudge(x, -n), (x, n, d)


def test_rounding_constants():
    assert PI_LO < MP.pi < PI_HI and nudge(PI_LO, 1) == PI_HI
    assert RO.HALF_PI_LO < MP.pi / 2 < RO.HALF_PI_HI
    assert RO.TWO_PI_LO < 2 * MP.pi < RO.TWO_PI_HI
    assert RO.MAX_DOUBLE == MAXF
    assert RO.LIBM_ULPS >= 1 and RO.ATAN2_ULPS >= 1


# ---------------------------------------------------------------- 2. forward enclosure

UNARY = {  # name: (function, exact map, exact on Fractions, intervals)
    "sqr": (EA.sqr, lambda q: q * q, True, IV_GENERIC),
    "sqrt": (EA.sqrt, lambda p: MP.sqrt(p) if p >= 0 else None, False, IV_GENERIC),
    "sin": (EA.sin, MP.sin, False, IV_TRIG),
    "cos": (EA.cos, MP.cos, False, IV_TRIG),
    "tan": (EA.tan, MP.tan, False, IV_TRIG),
    "asin": (EA.asin, lambda p: MP.asin(p) if -1 <= p <= 1 else None, False, IV_UNIT),
    "acos": (EA.acos, lambda p: MP.acos(p) if -1 <= p <= 1 else None, False, IV_UNIT),
    "neg": (EA.neg, lambda q: -q, True, IV_GENERIC),
}


@pytest.mark.parametrize("name", sorted(UNARY))
@ENCLOSE
@given(data=st.data())
def test_unary_encloses_exact(name, data):
    fn, exact, on_fraction, ivs = UNARY[name]
    a, b = data.draw(ivs, label="A")
    rnd = data.draw(RANDOMS)
    res = call(fn, a, b)
    what = f"{name}([{a!r}, {b!r}]) = {res}"
    assert canonical(res), what + " is not canonical"
    if math.isnan(a):
        assert is_empty(res), what
        return
    pts = points(a, b, rnd)
    if not on_fraction:
        pts = [mpf(p) for p in pts] + (critical_points(a, b) if name in ("sin", "cos", "tan") else [])
    for p in pts:
        if name == "tan" and MP.cos(p) == 0:
            continue
        v = hp(lambda: exact(p))
        if v is not None:
            check_encloses(res, v, f"{what} at {mpmath.nstr(mpf(p), 20)}")


BINARY = {  # name: (function, exact map, exact on Fractions)
    "add": (EA.add, lambda a, b: a + b, True),
    "sub": (EA.sub, lambda a, b: a - b, True),
    "mul": (EA.mul, lambda a, b: a * b, True),
    "div": (EA.div, lambda a, b: a / b if b != 0 else None, True),
    "atan2": (EA.atan2, lambda y, x: None if (x == 0 and y == 0) else MP.atan2(mpf(y), mpf(x)), False),
}


@pytest.mark.parametrize("name", sorted(BINARY))
@ENCLOSE
@given(data=st.data())
def test_binary_encloses_exact(name, data):
    fn, exact, _ = BINARY[name]
    (a, b), (c, d) = data.draw(IV_GENERIC, label="A"), data.draw(IV_GENERIC, label="B")
    rnd = data.draw(RANDOMS)
    res = call(fn, a, b, c, d)
    what = f"{name}([{a!r}, {b!r}], [{c!r}, {d!r}]) = {res}"
    assert canonical(res), what + " is not canonical"
    if math.isnan(a) or math.isnan(c):
        assert is_empty(res), what
        return
    for p, q in pairs(points(a, b, rnd), points(c, d, rnd), rnd):
        v = hp(lambda: exact(p, q))
        if v is not None:
            check_encloses(res, v, f"{what} at ({p}, {q})")


@LIGHT
@given(c=generic, ab=IV_GENERIC, data=st.data())
def test_mul_scalar_encloses_exact(c, ab, data):
    a, b = ab
    res = call(EA.mul_scalar, c, a, b)
    assert canonical(res)
    if math.isnan(a):
        assert is_empty(res)
        return
    assert res == call(EA.mul, c, c, a, b)
    for p in points(a, b, data.draw(RANDOMS)):
        check_encloses(res, Fraction(c) * p, f"mul_scalar({c!r}, [{a!r}, {b!r}]) = {res}")


def _sweep_points(name, n=300):
    r = np.random.default_rng(zlib.crc32(name.encode()))
    if name in ("asin", "acos"):
        xs = [r.uniform(-1, 1, n), 1 - r.uniform(0, 1e-6, n // 4), -1 + r.uniform(0, 1e-6, n // 4)]
    elif name == "sqrt":
        xs = [np.exp(r.uniform(-740, 709, n)), r.uniform(0, 4, n // 4)]
    else:
        k = r.integers(-2000, 2000, n // 2)
        near = np.array([float(MP.mpf(int(j)) * MP.pi / 2) for j in k])
        near = np.nextafter(near, np.where(r.random(near.size) < 0.5, -INF, INF))
        xs = [r.uniform(-10, 10, n), r.uniform(-1e6, 1e6, n // 2), near, r.uniform(-(2.0**30), 2.0**30, n // 4),
              np.exp(r.uniform(-700, 0, n // 4))]
    return [float(v) for v in np.concatenate(xs)]


@pytest.mark.parametrize("name", ["sqrt", "sin", "cos", "tan", "asin", "acos", "atan2"])
def test_degenerate_sweep(name):
    """A deterministic sweep of degenerate intervals: the outward steps cover libm's error."""
    if name == "atan2":
        r = np.random.default_rng(5)
        ang = r.uniform(-math.pi, math.pi, 400)
        rad = np.exp(r.uniform(-50, 50, 400))
        ys, xs = rad * np.sin(ang), rad * np.cos(ang)
        ys[:20] = r.uniform(-1e-300, 1e-300, 20)
        xs[:20] = -1.0
        for y, x in zip(ys.tolist(), xs.tolist()):
            lo, hi = call(EA.atan2, y, y, x, x)
            v = hp(lambda: MP.atan2(mpf(y), mpf(x)))
            assert lo <= v <= hi, (y, x, lo, hi)
        return
    fn, exact = UNARY[name][0], UNARY[name][1]
    for x in _sweep_points(name):
        lo, hi = call(fn, x, x)
        v = hp(lambda: exact(mpf(x)))
        assert lo <= v <= hi, f"{name}({x!r}) = [{lo!r}, {hi!r}], exact {v}"


# ---------------------------------------------------------------- 3. exact set operations


def _ref_meet(p, q):
    if math.isnan(p[0]) or math.isnan(q[0]):
        return E
    lo, hi = max(p[0], q[0]), min(p[1], q[1])
    return E if lo > hi else (lo, hi)


def _ref_join(p, q):
    if math.isnan(p[0]):
        return q
    if math.isnan(q[0]):
        return p
    return min(p[0], q[0]), max(p[1], q[1])


def _same_set(r, want):
    return (is_empty(r) and is_empty(want)) or (r[0] == want[0] and r[1] == want[1])


@ENCLOSE
@given(p=IV_GENERIC, q=IV_GENERIC, t=generic)
def test_meet_join_neg_canon_exact(p, q, t):
    m, j = call(EA.meet, *p, *q), call(EA.join, *p, *q)
    assert canonical(m) and canonical(j)
    assert _same_set(m, _ref_meet(p, q)), (p, q, m)
    assert _same_set(j, _ref_join(p, q)), (p, q, j)
    in_p, in_q = inside(t, p), inside(t, q)
    assert inside(t, m) == (in_p and in_q), (p, q, t, m)
    if in_p or in_q:
        assert inside(t, j)
    n = call(EA.neg, *p)
    assert _same_set(n, E if math.isnan(p[0]) else (-p[1], -p[0]))
    assert bool(EA.is_empty(*p)) == math.isnan(p[0])
    assert _same_set(call(EA.canon, *p), p)


@pytest.mark.parametrize("lo, hi, want", [
    (1.0, 0.0, E), (INF, INF, E), (-INF, -INF, E), (NAN, 1.0, E), (1.0, NAN, E), (NAN, NAN, E),
    (0.0, -0.0, (0.0, -0.0)), (-INF, INF, (-INF, INF)), (2.0, 2.0, (2.0, 2.0)), (-INF, -MAXF, (-INF, -MAXF)),
])
def test_canon_cases(lo, hi, want):
    assert _same_set(call(EA.canon, lo, hi), want)


# ---------------------------------------------------------------- 4. structural cases, exactly


def _tight_mp(lo, hi):
    return (-INF if lo == -MP.inf else rd(lo)), (INF if hi == MP.inf else ru(hi))


def _atan2_hull(yl, yh, xl, xh):
    """The tightest doubles around the exact hull of atan2 over a box without the origin, for
    a box holding the origin at most on its boundary and not crossing the negative x axis:
    from its corners (but the origin) and the axes it crosses."""
    cs = [MP.atan2(mpf(y), mpf(x)) for y in (yl, yh) for x in (xl, xh) if not (x == 0 and y == 0)]
    if xl <= 0 <= xh:
        if yl > 0:
            cs.append(MP.pi / 2)
        if yh < 0:
            cs.append(-MP.pi / 2)
    if yl <= 0 <= yh and xl > 0:
        cs.append(mpf(0))
    return _tight_mp(min(cs), max(cs))


# (function, arguments, tightest hull or a function of the arguments giving it, doubles allowed beyond it)
STRUCTURAL = [
    ("div", (1, 2, -1, 1), (-INF, INF), 0),
    ("div", (1, 2, 0, 1), (1.0, INF), ARITH_SLACK),
    ("div", (1, 2, -0.0, 1), (1.0, INF), ARITH_SLACK),
    ("div", (-2, -1, 0, 1), (-INF, -1.0), ARITH_SLACK),
    ("div", (1, 2, -1, 0), (-INF, -1.0), ARITH_SLACK),
    ("div", (1, 2, -1, -0.0), (-INF, -1.0), ARITH_SLACK),
    ("div", (-2, -1, -1, 0), (1.0, INF), ARITH_SLACK),
    ("div", (-1, 1, 0, 1), (-INF, INF), 0),
    ("div", (0, 1, 0, 1), (0.0, INF), ARITH_SLACK),
    ("div", (0, 0, -1, 1), (0.0, 0.0), 0),
    ("div", (-0.0, 0, -INF, INF), (0.0, 0.0), 0),
    ("div", (1, 2, 0, 0), E, 0),
    ("div", (0, 0, 0, 0), E, 0),
    ("div", (-INF, INF, -0.0, 0.0), E, 0),
    ("div", (1, 2, 0, INF), (0.0, INF), ARITH_SLACK),
    ("div", (1, INF, 1, INF), (0.0, INF), ARITH_SLACK),
    ("div", (-INF, -1, 1, INF), (-INF, 0.0), ARITH_SLACK),
    ("div", (1, INF, -INF, -1), (-INF, 0.0), ARITH_SLACK),
    ("div", (-INF, INF, 1, 2), (-INF, INF), 0),
    ("div", (6, 6, 3, 3), (2.0, 2.0), ARITH_SLACK),
    ("div", (1e300, 1e300, 1e-300, 1e-300), (MAXF, INF), ARITH_SLACK),
    ("div", (TINY, TINY, 2, 2), (0.0, TINY), ARITH_SLACK),
    ("div", (1, 1, MAXF, MAXF), lambda *a: (rd(Fraction(1) / Fraction(MAXF)), ru(Fraction(1) / Fraction(MAXF))),
     ARITH_SLACK),
    ("mul", (0, 0, -INF, INF), (0.0, 0.0), 0),  # a zero factor: exact
    ("mul", (-INF, INF, -0.0, -0.0), (0.0, 0.0), 0),
    ("mul", (0, INF, -INF, 0), (-INF, 0.0), 0),
    ("mul", (0, 1, 1, INF), (0.0, INF), 0),
    ("mul", (-TINY, TINY, -TINY, TINY), (-TINY, TINY), ARITH_SLACK),  # underflow: not 0
    ("mul", (TINY, TINY, -0.5, -0.5), (-TINY, -0.0), ARITH_SLACK),
    ("mul", (-INF, -1, -INF, -1), (1.0, INF), ARITH_SLACK),
    ("mul", (-1, 2, -3, 4), (-6.0, 8.0), ARITH_SLACK),
    ("mul", (1e300, 1e300, 1e300, 1e300), (MAXF, INF), ARITH_SLACK),
    ("mul", (-1e300, -1e300, 1e300, 1e300), (-INF, -MAXF), ARITH_SLACK),
    ("mul", (TINY, TINY, 0.5, 0.5), (0.0, TINY), ARITH_SLACK),
    ("mul", (-INF, INF, -INF, INF), (-INF, INF), 0),
    ("add", (-INF, 1, 1, INF), (-INF, INF), 0),  # + and -: tight
    ("add", (MAXF, MAXF, MAXF, MAXF), (MAXF, INF), 0),
    ("add", (-MAXF, -MAXF, -MAXF, -MAXF), (-INF, -MAXF), 0),
    ("add", (MAXF, MAXF, nudge(MAXF, -1), MAXF), (MAXF, INF), 0),
    ("add", (TINY, TINY, -TINY, -TINY), (0.0, 0.0), 0),
    ("add", (-0.0, -0.0, -0.0, 0.0), (0.0, 0.0), 0),
    ("add", (1, 1, 2.0**-60, 2.0**-60), (1.0, nudge(1.0, 1)), 0),
    ("add", (-INF, -1, -1, 0), (-INF, -1.0), 0),
    ("sub", (1, 2, 1, 2), (-1.0, 1.0), 0),
    ("sub", (-INF, 0, -INF, 0), (-INF, INF), 0),
    ("sub", (1, INF, -INF, 1), (0.0, INF), 0),
    ("sub", (0.1, 0.1, 0.1, 0.1), (0.0, 0.0), 0),
    ("sqr", (-2, 3), (0.0, 9.0), ARITH_SLACK),
    ("sqr", (-0.0, -0.0), (0.0, 0.0), ARITH_SLACK),
    ("sqr", (-INF, -2), (4.0, INF), ARITH_SLACK),
    ("sqr", (-INF, INF), (0.0, INF), ARITH_SLACK),
    ("sqr", (1e200, 1e200), (MAXF, INF), ARITH_SLACK),
    ("sqr", (TINY, TINY), (0.0, TINY), ARITH_SLACK),
    ("sqrt", (-2, -1), E, 0),
    ("sqrt", (-INF, -TINY), E, 0),
    ("sqrt", (-1, 0), (0.0, 0.0), ARITH_SLACK),
    ("sqrt", (-1, -0.0), (0.0, 0.0), ARITH_SLACK),
    ("sqrt", (-1, 4), (0.0, 2.0), ARITH_SLACK),
    ("sqrt", (4, INF), (2.0, INF), ARITH_SLACK),
    ("sqrt", (-INF, INF), (0.0, INF), ARITH_SLACK),
    ("sqrt", (TINY, TINY), lambda a, b: _tight_mp(MP.sqrt(mpf(a)), MP.sqrt(mpf(b))), ARITH_SLACK),
    ("asin", (1.5, 2), E, 0),
    ("asin", (-INF, -1.5), E, 0),
    ("asin", (nudge(1.0, 1), INF), E, 0),
    ("acos", (-3, -1.5), E, 0),
    ("asin", (-2, 2), lambda a, b: _tight_mp(MP.asin(-1), MP.asin(1)), 1),
    ("asin", (-INF, INF), lambda a, b: _tight_mp(MP.asin(-1), MP.asin(1)), 1),
    ("asin", (-0.0, 0.0), (0.0, 0.0), 0),  # exact at 0
    ("acos", (-INF, INF), (0.0, PI_HI), 0),
    ("acos", (1, 2), (0.0, 0.0), LIBM_SLACK),
    ("acos", (-1, -1), (PI_LO, PI_HI), LIBM_SLACK),
    ("sin", (0, 2), (0.0, 1.0), LIBM_SLACK),
    ("sin", (-2, 0), (-1.0, 0.0), LIBM_SLACK),
    ("sin", (1e6, 1e6 + 7), (-1.0, 1.0), 0),
    ("sin", (-INF, 0), (-1.0, 1.0), 0),
    ("sin", (-INF, INF), (-1.0, 1.0), 0),
    ("sin", (1e-300, 1e-300), lambda a, b: _tight_mp(MP.sin(mpf(a)), MP.sin(mpf(b))), LIBM_SLACK),
    ("sin", (-TINY, TINY), (-TINY, TINY), LIBM_SLACK),
    ("sin", (-0.0, 0.0), (0.0, 0.0), 0),  # exact at 0
    ("sin", (0.0, 1.0), lambda a, b: (0.0, ru(MP.sin(1))), LIBM_SLACK),
    ("sin", (-1.0, -0.0), lambda a, b: (rd(MP.sin(-1)), 0.0), LIBM_SLACK),
    ("sin", (-4.0, 0.0), lambda a, b: (-1.0, ru(MP.sin(-4))), LIBM_SLACK),
    ("cos", (-1, 1), lambda a, b: _tight_mp(MP.cos(1), 1), LIBM_SLACK),
    ("cos", (3, 3.5), lambda a, b: _tight_mp(-1, MP.cos(3.5)), LIBM_SLACK),
    ("cos", (0, INF), (-1.0, 1.0), 0),
    ("cos", (-0.0, -0.0), (1.0, 1.0), LIBM_SLACK),
    ("tan", (1, 2), (-INF, INF), 0),
    ("tan", (-INF, INF), (-INF, INF), 0),
    ("tan", (-1, 1), lambda a, b: _tight_mp(MP.tan(a), MP.tan(b)), LIBM_SLACK),
    ("tan", (-0.0, 0.0), (0.0, 0.0), 0),  # exact at 0
    ("tan", (0.0, 1.0), lambda a, b: (0.0, ru(MP.tan(1))), LIBM_SLACK),
    ("tan", (PI_LO, PI_LO), lambda a, b: _tight_mp(MP.tan(mpf(a)), MP.tan(mpf(b))), LIBM_SLACK),
    ("atan2", (-1, 1, -1, 1), (-PI_HI, PI_HI), 0),  # holds the origin
    ("atan2", (-1, 1, -2, -1), (-PI_HI, PI_HI), 0),  # straddles the negative x axis
    ("atan2", (-1, 0, -2, -1), (-PI_HI, PI_HI), 0),  # touches it from below
    ("atan2", (-1, -0.0, -2, -1), (-PI_HI, PI_HI), 0),
    ("atan2", (-TINY, -TINY, -2, -1), lambda *box: _atan2_hull(*box), ATAN2_SLACK),
    ("atan2", (0, 0, -2, -1), (PI_LO, PI_HI), ATAN2_SLACK),  # on it: only pi
    ("atan2", (-0.0, -0.0, -2, -1), (PI_LO, PI_HI), ATAN2_SLACK),
    ("atan2", (-0.0, 0.0, -INF, -1), (PI_LO, PI_HI), ATAN2_SLACK),
    ("atan2", (0, 1, -2, -1), lambda *box: _atan2_hull(*box), ATAN2_SLACK),
    ("atan2", (-0.0, 1, -2, -1), lambda *box: _atan2_hull(*box), ATAN2_SLACK),
    ("atan2", (-1, 1, 1, 2), lambda *box: _atan2_hull(*box), ATAN2_SLACK),
    ("atan2", (1, 2, -1, 1), lambda *box: _atan2_hull(*box), ATAN2_SLACK),
    ("atan2", (-2, -1, -0.0, -0.0), lambda *box: _atan2_hull(*box), ATAN2_SLACK),
    ("atan2", (1, INF, 1, INF), lambda *box: _tight_mp(0, MP.pi / 2), ATAN2_SLACK),
    ("atan2", (0, 0, 0, INF), (0.0, 0.0), 0),  # the origin a corner: only the positive x axis
    ("atan2", (0, INF, 0, 0), lambda *box: _tight_mp(MP.pi / 2, MP.pi / 2), ATAN2_SLACK),
    ("atan2", (-INF, 0, 0, 0), lambda *box: _tight_mp(-MP.pi / 2, -MP.pi / 2), ATAN2_SLACK),
    ("atan2", (0, 0, -INF, 0), (PI_LO, PI_HI), ATAN2_SLACK),
    ("atan2", (0, 5, 0, 5), lambda *box: _tight_mp(0, MP.pi / 2), ATAN2_SLACK),
    ("atan2", (-5, 0, 0, 5), lambda *box: _tight_mp(-MP.pi / 2, 0), ATAN2_SLACK),
    ("atan2", (0, 5, -5, 0), lambda *box: _tight_mp(MP.pi / 2, MP.pi), ATAN2_SLACK),
    ("atan2", (-5, 0, -5, 0), (-PI_HI, PI_HI), 0),  # y = 0, x < 0 is pi; y < 0, x < 0 near -pi
    ("atan2", (0, 1, -1, 1), lambda *box: _tight_mp(0, MP.pi), ATAN2_SLACK),  # the origin on an edge
    ("atan2", (-1, 1, 0, 1), lambda *box: _tight_mp(-MP.pi / 2, MP.pi / 2), ATAN2_SLACK),
    ("atan2", (TINY, TINY, 1e300, 1e300), lambda *box: (0.0, ru(MP.atan2(mpf(TINY), mpf(1e300)))), ATAN2_SLACK),
    ("atan2", (-INF, -1, -INF, -1), lambda *box: _tight_mp(-MP.pi, -MP.pi / 2), ATAN2_SLACK),
    ("atan2", (-INF, INF, 1, INF), lambda *box: _tight_mp(-MP.pi / 2, MP.pi / 2), ATAN2_SLACK),
    ("atan2", (0, 0, 0, 0), E, 0),
    ("atan2", (-0.0, 0.0, -0.0, 0.0), E, 0),
]


@pytest.mark.parametrize("case", STRUCTURAL, ids=[f"{c[0]}{c[1]}" for c in STRUCTURAL])
def test_structural_cases(case):
    name, args, spec, slack = case
    args = tuple(float(v) for v in args)
    want = spec(*args) if callable(spec) else spec
    res = call(getattr(EA, name), *args)
    what = f"{name}{args} = [{res[0]!r}, {res[1]!r}]"
    if want == E:
        assert is_empty(res), what + ", expected empty"
        return
    wl, wh = want
    assert canonical(res), what
    assert res[0] <= wl and wh <= res[1], f"{what} does not enclose [{wl!r}, {wh!r}]"
    assert ulps(res[0], wl) <= slack and ulps(res[1], wh) <= slack, f"{what}, expected [{wl!r}, {wh!r}] within {slack}"


def test_empty_in_empty_out():
    others = [(1.0, 2.0), (-INF, INF), (0.0, 0.0), (-1.0, 1.0), E, (-INF, 0.0)]
    for name in ("sqr", "sqrt", "sin", "cos", "tan", "asin", "acos", "neg", "canon"):
        assert is_empty(call(getattr(EA, name), NAN, NAN)), name
    for name in ("add", "sub", "mul", "div", "atan2", "meet"):
        for o in others:
            assert is_empty(call(getattr(EA, name), NAN, NAN, *o)), (name, o)
            assert is_empty(call(getattr(EA, name), *o, NAN, NAN)), (name, o)
    assert call(EA.join, NAN, NAN, 1.0, 2.0) == (1.0, 2.0) and call(EA.join, 1.0, 2.0, NAN, NAN) == (1.0, 2.0)


def _has_point(a, b, phase, period):
    """Whether phase + k period lies in [a, b] for some integer k (a, b finite)."""
    mag = max(abs(a), abs(b), 1.0)
    with MP.workprec(350 + max(0, int(math.log2(mag)))):
        k = MP.ceil((mpf(a) - phase) / period)
        return phase + k * period <= mpf(b)


@pytest.mark.parametrize("name", ["sin", "cos"])
@TIGHT
@given(iv=st.one_of(interval_strategy(trig_args, empty=False, unbounded=False).map(tuple), IV_CRITICAL))
def test_trig_extremes_exact(name, iv):
    """hi is exactly 1 when a maximum point is inside, lo exactly -1 when a minimum is."""
    a, b = iv
    lo, hi = call(getattr(EA, name), a, b)
    top, bottom = (MP.pi / 2, -MP.pi / 2) if name == "sin" else (mpf(0), MP.pi)
    if _has_point(a, b, top, 2 * MP.pi):
        assert hi == 1.0, f"{name}([{a!r}, {b!r}]) hi = {hi!r} but a maximum is inside"
    if _has_point(a, b, bottom, 2 * MP.pi):
        assert lo == -1.0, f"{name}([{a!r}, {b!r}]) lo = {lo!r} but a minimum is inside"
    assert -1.0 <= lo <= hi <= 1.0


def test_trig_critical_grid():
    """Intervals holding k pi/2 and reaching a little past it: sin and cos reach exactly
    +-1 at their extrema, tan is the whole line around its poles, zeros are enclosed."""
    ks = list(range(-40, 41)) + [int(v) for v in np.random.default_rng(7).integers(-(10**6), 10**6, 40)]
    for k in ks:
        c = MP.mpf(k) * MP.pi / 2
        for d1 in (0.0, 2.0**-52, 1e-12, 1e-3, 1.0):
            for d2 in (0.0, 2.0**-52, 1e-12, 1e-3, 1.0):
                lo, hi = rd(c) - d1, ru(c) + d2
                (sl, sh), (cl, ch), (tl, th) = call(EA.sin, lo, hi), call(EA.cos, lo, hi), call(EA.tan, lo, hi)
                q = k % 4
                assert (q != 1 or sh == 1.0) and (q != 3 or sl == -1.0), (k, lo, hi, sl, sh)
                assert (q != 0 or ch == 1.0) and (q != 2 or cl == -1.0), (k, lo, hi, cl, ch)
                if q % 2 == 1:
                    assert (tl, th) == (-INF, INF), (k, lo, hi, tl, th)
                    assert cl <= 0 <= ch
                else:
                    assert sl <= 0 <= sh and tl <= 0 <= th
                assert -1 <= sl <= sh <= 1 and -1 <= cl <= ch <= 1


# ---------------------------------------------------------------- 5. tightness

FINITE_IV = interval_strategy(generic, empty=False, unbounded=False)


def _exact_hull_binary(name, a, b, c, d):
    A, B, C, D = (Fraction(v) for v in (a, b, c, d))
    if name == "add":
        return A + C, B + D
    if name == "sub":
        return A - D, B - C
    if name == "mul":
        ps = [A * C, A * D, B * C, B * D]
        return min(ps), max(ps)
    if c <= 0 <= d:
        return None
    qs = [A / C, A / D, B / C, B / D]
    return min(qs), max(qs)


@pytest.mark.parametrize("name", ["add", "sub", "mul", "div"])
@TIGHT
@given(ab=FINITE_IV, cd=FINITE_IV)
@example(ab=(MAXF, MAXF), cd=(MAXF, MAXF))
@example(ab=(-MAXF, MAXF), cd=(-MAXF, MAXF))
@example(ab=(1.0, 1.0), cd=(2.0**-60, 2.0**-60))
@example(ab=(TINY, 3 * TINY), cd=(-TINY, TINY))
@example(ab=(0.0, 0.0), cd=(-1e300, 1e300))
@example(ab=(-0.0, 1.0), cd=(-0.0, -0.0))
# a sum in [2^-1021, 2^-1020), where the branch-free step skipped a double (found by this test)
@example(ab=(5.263031660590257e-308, 5.263031660590257e-308), cd=(3.4652967125163667e-308, 3.465296712516367e-308))
def test_arithmetic_tightness(name, ab, cd):
    """+ and -: the tightest doubles (TwoSum tells the side of the exact sum); * and /: at
    most two doubles (one outward step of Rump et al.) beyond them; a zero product exact."""
    hull = _exact_hull_binary(name, *ab, *cd)
    if hull is None:
        return
    lo, hi = call(getattr(EA, name), *ab, *cd)
    tl, th = rd(hull[0]), ru(hull[1])
    assert lo <= tl and th <= hi, (name, ab, cd, (lo, hi), (tl, th))
    slack = 0 if name in ("add", "sub") else ARITH_SLACK
    assert ulps(lo, tl) <= slack and ulps(hi, th) <= slack, (name, ab, cd, (lo, hi), (tl, th))
    if name == "mul":
        if hull[0] == 0:
            assert lo == 0, f"mul({ab}, {cd}) = [{lo!r}, {hi!r}]: a zero lower bound is exact"
        if hull[1] == 0:
            assert hi == 0, f"mul({ab}, {cd}) = [{lo!r}, {hi!r}]: a zero upper bound is exact"


def _tight(fn):
    """The tightest doubles around the real interval fn() (recomputed at 2400 bits when a bound
    is exactly a double: 350 bits cannot tell sin(1e-200) from 1e-200)."""
    lo, hi = fn()

    def exact_double(v):
        return MP.isfinite(v) and mpf(float(v)) == v

    if exact_double(lo) or exact_double(hi):
        with MP.workprec(2400):
            lo, hi = fn()
            return _tight_mp(lo, hi)
    return _tight_mp(lo, hi)


def _exact_hull_unary(name, a, b):
    A, B = mpf(a), mpf(b)
    if name == "sqr":
        lo = mpf(0) if a <= 0 <= b else min(A * A, B * B)
        return lo, max(A * A, B * B)
    if name == "sqrt":
        return (MP.sqrt(max(A, 0)), MP.sqrt(B)) if b >= 0 else None
    if name == "asin":
        return None if b < -1 or a > 1 else (MP.asin(max(A, -1)), MP.asin(min(B, 1)))
    if name == "acos":
        return None if b < -1 or a > 1 else (MP.acos(min(B, 1)), MP.acos(max(A, -1)))
    if name in ("sin", "cos"):
        f = MP.sin if name == "sin" else MP.cos
        top, bottom = (MP.pi / 2, -MP.pi / 2) if name == "sin" else (mpf(0), MP.pi)
        vals = [f(A), f(B)]
        hi = mpf(1) if _has_point(a, b, top, 2 * MP.pi) else max(vals)
        lo = mpf(-1) if _has_point(a, b, bottom, 2 * MP.pi) else min(vals)
        return lo, hi
    if _has_point(a, b, MP.pi / 2, MP.pi):  # tan
        return -MP.inf, MP.inf
    return MP.tan(A), MP.tan(B)


TIGHT_IVS = {
    "sqr": FINITE_IV,
    "sqrt": FINITE_IV,
    "asin": interval_strategy(unit, empty=False, unbounded=False),
    "acos": interval_strategy(unit, empty=False, unbounded=False),
    "sin": st.one_of(interval_strategy(MODERATE, empty=False, unbounded=False).map(tuple), IV_CRITICAL),
    "cos": st.one_of(interval_strategy(MODERATE, empty=False, unbounded=False).map(tuple), IV_CRITICAL),
    "tan": st.one_of(interval_strategy(MODERATE, empty=False, unbounded=False).map(tuple), IV_CRITICAL),
}


@pytest.mark.parametrize("name", sorted(TIGHT_IVS))
@TIGHT
@given(data=st.data())
def test_unary_tightness(name, data):
    """sqr, sqrt: two doubles beyond the tightest; libm functions: 2 LIBM_ULPS + 2 (away
    from tan's poles, where a pole within the slack of the period test gives the line)."""
    a, b = data.draw(TIGHT_IVS[name], label="A")
    lo, hi = call(getattr(EA, name), a, b)
    if _exact_hull_unary(name, a, b) is None:
        assert is_empty((lo, hi)), (name, a, b, lo, hi)
        return
    tl, th = _tight(lambda: _exact_hull_unary(name, a, b))
    assert lo <= tl and th <= hi, (name, (a, b), (lo, hi), (tl, th))
    if name in ("sin", "cos", "tan") and max(abs(a), abs(b)) > 2e6:
        return  # far out the period test's slack (and beyond TRIG_SAFE_MAX the design) gives up tightness
    if name == "tan":
        for bound in (mpf(a), mpf(b)):
            r = (bound - MP.pi / 2) / MP.pi
            if abs(r - MP.nint(r)) * MP.pi < 1e-9 * max(1.0, abs(float(bound))):
                return
    slack = ARITH_SLACK if name in ("sqr", "sqrt") else LIBM_SLACK
    assert ulps(lo, tl) <= slack and ulps(hi, th) <= slack, (name, (a, b), (lo, hi), (tl, th))


ATAN2_BOX = interval_strategy(MODERATE, empty=False, unbounded=False)


@TIGHT
@given(yy=ATAN2_BOX, xx=ATAN2_BOX)
@example(yy=(0.0, 0.0), xx=(0.0, TINY))  # the origin as a corner: only the angle 0
@example(yy=(0.0, 1.0), xx=(-1.0, 0.0))
@example(yy=(-1.0, 0.0), xx=(0.0, 1.0))
@example(yy=(-0.0, 2.0), xx=(-0.0, 0.0))
@example(yy=(0.0, 0.0), xx=(-1.0, 1.0))
@example(yy=(1.5e-323, 1.5e-323), xx=(4.0, 4.0))  # a subnormal angle: the lower bound stops at 0
@example(yy=(-1.5e-323, -1.5e-323), xx=(4.0, 4.0))
def test_atan2_tightness(yy, xx):
    """Within 2 ATAN2_ULPS + 2 doubles of the exact hull of the box without the origin (the
    whole circle, [-PI_HI, PI_HI], when the origin is inside or the box crosses the cut)."""
    (yl, yh), (xl, xh) = yy, xx
    lo, hi = call(EA.atan2, yl, yh, xl, xh)
    if xl == xh == yl == yh == 0:
        assert is_empty((lo, hi))
        return
    if (xl < 0 < xh and yl < 0 < yh) or (xl < 0 and yl < 0 <= yh):
        want = (-PI_HI, PI_HI)
    else:
        want = _atan2_hull(yl, yh, xl, xh)
    assert lo <= want[0] and want[1] <= hi, (yy, xx, (lo, hi), want)
    assert ulps(lo, want[0]) <= ATAN2_SLACK and ulps(hi, want[1]) <= ATAN2_SLACK, (yy, xx, (lo, hi), want)
    # An angle 0 is exact where the box lies on that side of the x axis.
    if want[0] == 0 and yl >= 0:
        assert lo == 0, (yy, xx, lo)
    if want[1] == 0 and yh <= 0:
        assert hi == 0, (yy, xx, hi)


# ---------------------------------------------------------------- 6. reverse projections

REV_SPECIAL = [0.0, -0.0, TINY, -TINY, 1e-300, -1e-300, 0.5, 1.0, -1.0, 2.0, -3.0, 1e300, -1e300, MAXF, -MAXF,
               math.pi, -math.pi, 1e6, 700.0, -700.0]
rev_floats = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.floats(-10.0, 10.0),
    st.floats(-1e6, 1e6),
    st.sampled_from(REV_SPECIAL),
    st.floats(-1e-300, 1e-300),
)
WIDTHS = st.one_of(
    st.just(0.0),
    st.integers(1, 4).map(lambda k: -k),  # k doubles, marked negative
    st.floats(0.0, 1e-8),
    st.floats(0.0, 10.0),
    st.floats(0.0, 1e6),
    st.just(INF),
)


def _extend(v, w, down):
    if w < 0:
        return nudge(v, int(w) if down else -int(w))
    if w == INF:
        return -INF if down else INF
    return min(v, v - w) if down else max(v, v + w)


def around(v, wl, wh):
    """An interval of doubles containing the exact number v."""
    return _extend(rd(v), wl, True), _extend(ru(v), wh, False)


REV_INTERVALS = st.one_of(
    rev_floats.map(lambda a: (a, a)),
    st.tuples(rev_floats, rev_floats).map(lambda t: (min(t), max(t))),
    st.tuples(rev_floats, WIDTHS, WIDTHS).map(lambda t: around(t[0], t[1], t[2])),
    st.tuples(st.sampled_from([0.0, -0.0]), st.floats(0.0, 100.0)).map(lambda t: (t[0], t[1])),
    st.tuples(st.floats(0.0, 100.0), st.sampled_from([0.0, -0.0])).map(lambda t: (-t[0], t[1])),
    rev_floats.map(lambda a: (-INF, a)),
    rev_floats.map(lambda a: (a, INF)),
    st.just((-INF, INF)),
    st.just(E),
)


def z_around(data, v):
    """Z: the exact value v rounded outward and widened at random (or an independent interval)."""
    if data.draw(st.integers(0, 5), label="independent Z") == 0:
        return data.draw(REV_INTERVALS, label="Z")
    return around(v, data.draw(WIDTHS, label="wl"), data.draw(WIDTHS, label="wh"))


def _ext(v):
    return v if math.isinf(v) else Fraction(v)


def _hull_in(X, sets, rel=0.0, absolute=0.0):
    """The hull of X ∩ ⋃ sets (each widened by rel and absolute), None if empty."""
    if math.isnan(X[0]):
        return None
    parts = []
    for lo, hi in sets:
        if rel or absolute:
            lo = lo if isinstance(lo, float) else mpf(lo) - abs(mpf(lo)) * rel - absolute
            hi = hi if isinstance(hi, float) else mpf(hi) + abs(mpf(hi)) * rel + absolute
        a = X[0] if lo <= X[0] else lo
        b = X[1] if hi >= X[1] else hi
        if a <= b:
            parts.append((a, b))
    if not parts:
        return None

    def key(v):
        return v if isinstance(v, float) else mpf(v)

    return min((p[0] for p in parts), key=key), max((p[1] for p in parts), key=key)


def _as_double(v, down, extra):
    if isinstance(v, float):
        return v
    return nudge(rd(v), -extra) if down else nudge(ru(v), extra)


def check_tight(out, narrow, wide, what, extra=4):
    """narrow ⊆ out ⊆ wide (as doubles, give or take ``extra`` doubles)."""
    if narrow is not None:
        assert not is_empty(out), f"{what}: empty, but the exact hull is {narrow}"
        assert out[0] <= narrow[0] and narrow[1] <= out[1], f"{what}: misses part of the exact hull {narrow}"
    if wide is None:
        overflow = not is_empty(out) and (out[0] >= MAXF or out[1] <= -MAXF)
        assert is_empty(out) or overflow, f"{what}: not empty, but no x qualifies"
    elif not is_empty(out):
        lo, hi = _as_double(wide[0], True, extra), _as_double(wide[1], False, extra)
        assert lo <= out[0] and out[1] <= hi, f"{what}: wider than the exact hull {narrow}"


REV_BINARY = {
    "bwd_add": (lambda x, y: x + y, ER.bwd_add),
    "bwd_sub": (lambda x, y: x - y, ER.bwd_sub),
    "bwd_mul": (lambda x, y: x * y, ER.bwd_mul),
}


def _add_sub_hulls(name, Z, Y, X2):
    (zl, zh), (yl, yh) = (_ext(v) for v in Z), (_ext(v) for v in Y)
    if name == "bwd_add":  # x in Z - Y, then y in Z - X'
        xs = [(zl - yh, zh - yl)]
        ys = (lambda xl, xh: [(zl - xh, zh - xl)])
    else:  # x in Z + Y, then y in X' - Z
        xs = [(zl + yl, zh + yh)]
        ys = (lambda xl, xh: [(xl - zh, xh - zl)])
    return xs, (ys(*(_ext(v) for v in X2)) if not is_empty(X2) else [])


@pytest.mark.parametrize("name", sorted(REV_BINARY))
@REVERSE
@given(data=st.data())
def test_binary_projection_complete_and_contracting(name, data):
    f, bwd = REV_BINARY[name]
    rnd = data.draw(RANDOMS)
    X, Y = data.draw(REV_INTERVALS, label="X"), data.draw(REV_INTERVALS, label="Y")
    px, py = points(*X, rnd, 2), points(*Y, rnd, 2)
    chosen, Z = None, data.draw(REV_INTERVALS, label="Z")
    if px and py:
        chosen = (rnd.choice(px), rnd.choice(py))
        Z = z_around(data, f(*chosen))
    out = call(bwd, *Z, *X, *Y)
    x2, y2 = out[:2], out[2:]
    what = f"{name}(Z={Z}, X={X}, Y={Y}) = (x' {x2}, y' {y2})"
    check_subset(x2, X, what)
    check_subset(y2, Y, what)
    cands = ([chosen] if chosen else []) + pairs(px, py, rnd, extra=4)
    for x, y in cands:
        if inside(f(x, y), Z):
            check_member(x2, x, what + f" at x={x}, y={y}")
            check_member(y2, y, what + f" at x={x}, y={y}")
    if name != "bwd_mul" and not (is_empty(Z) or is_empty(Y)):
        xs, ys = _add_sub_hulls(name, Z, Y, x2)
        check_tight(x2, _hull_in(X, xs), _hull_in(X, xs, 2.0**-50, 1e-300), what + " (x)")
        if not is_empty(x2):
            check_tight(y2, _hull_in(Y, ys), _hull_in(Y, ys, 2.0**-50, 1e-300), what + " (y)")


@REVERSE
@given(data=st.data())
def test_mul_rev_complete_and_contracting(data):
    rnd = data.draw(RANDOMS)
    X, Y = data.draw(REV_INTERVALS, label="X"), data.draw(REV_INTERVALS, label="Y")
    px, py = points(*X, rnd), points(*Y, rnd)
    Z = data.draw(REV_INTERVALS, label="Z")
    if px and py:
        Z = z_around(data, rnd.choice(px) * rnd.choice(py))
    out = call(ER.mul_rev, *Y, *Z, *X)
    what = f"mul_rev(Y={Y}, Z={Z}, X={X}) = {out}"
    check_subset(out, X, what)
    for x in px:
        for y in py:
            if inside(x * y, Z):
                check_member(out, x, what + f" at x={x}, y={y}")


@pytest.mark.parametrize("case", [
    # (Y, Z, X, exact hull or None for empty)
    ((1.0, 1.0), (1.0, 2.0), (-INF, INF), (1.0, 2.0)),
    ((-1.0, 1.0), (1.0, 2.0), (-0.5, 0.5), None),  # the gap of Z / Y
    ((-1.0, 1.0), (-1.0, 1.0), (-5.0, 5.0), (-5.0, 5.0)),  # y = 0 fits every x
    ((-1.0, 1.0), (1.0, 2.0), (0.5, 5.0), (1.0, 5.0)),
    ((0.0, 0.0), (1.0, 2.0), (-INF, INF), None),
    ((0.0, 0.0), (-1.0, 0.0), (-INF, INF), (-INF, INF)),
    ((2.0, 4.0), (0.0, 0.0), (-INF, INF), (0.0, 0.0)),
    ((0.0, 2.0), (1.0, 2.0), (-INF, INF), (0.5, INF)),
    ((-2.0, -0.0), (1.0, 2.0), (-INF, INF), (-INF, -0.5)),
    ((1.0, INF), (1.0, 2.0), (-INF, INF), (0.0, 2.0)),
])
def test_mul_rev_known(case):
    Y, Z, X, want = case
    out = call(ER.mul_rev, *Y, *Z, *X)
    if want is None:
        assert is_empty(out), (case, out)
        return
    assert out[0] <= want[0] and want[1] <= out[1], (case, out)
    assert ulps(out[0], want[0]) <= ARITH_SLACK and ulps(out[1], want[1]) <= ARITH_SLACK, (case, out)


@REVERSE
@given(data=st.data())
def test_bwd_sqr_complete_and_tight(data):
    rnd = data.draw(RANDOMS)
    X = data.draw(REV_INTERVALS, label="X")
    px = points(*X, rnd)
    Z = data.draw(REV_INTERVALS, label="Z")
    if px:
        Z = z_around(data, rnd.choice(px) ** 2)
    out = call(ER.bwd_sqr, *Z, *X)
    what = f"bwd_sqr(Z={Z}, X={X}) = {out}"
    check_subset(out, X, what)
    for x in px:
        if inside(x * x, Z):
            check_member(out, x, what + f" at x={x}")
    if is_empty(Z) or Z[1] < 0:
        assert is_empty(out), what
        return
    zl0 = mpf(max(Z[0], 0.0))
    r_lo, r_hi = MP.sqrt(zl0), (MP.sqrt(mpf(Z[1])) if Z[1] != INF else INF)
    sets = [(r_lo, r_hi), (-r_hi, -r_lo)]
    check_tight(out, _hull_in(X, sets), _hull_in(X, sets, 2.0**-46, 1e-300), what)


# ---- periodic: hull_in_periodic, same_angle, bwd_sin, bwd_cos


def _periodic_hulls(X, branches):
    """(narrow, wide): the exact hull of X ∩ family, and of X ∩ (family widened by a few
    ulps of the magnitude, the outward rounding a projection may add)."""
    mag = max([8.0] + [abs(v) for v in X if math.isfinite(v)] + [abs(float(v)) for b in branches for v in b])
    tol = 64 * math.ulp(mag) + 1e-14
    narrow = hull_of([periodic_hull(X[0], X[1], p, q) for p, q in branches])
    wide = hull_of([periodic_hull(X[0], X[1], p - tol, q + tol) for p, q in branches])
    return narrow, wide


def _check_periodic_hull(out, X, hulls, what):
    narrow, wide = hulls
    check_subset(out, X, what)
    if narrow is not None:
        lo, hi = narrow
        assert not is_empty(out), f"{what}: empty, exact hull [{mpmath.nstr(lo, 17)}, {mpmath.nstr(hi, 17)}]"
        assert out[0] <= lo and hi <= out[1], (
            f"{what}: misses the exact hull [{mpmath.nstr(lo, 20)}, {mpmath.nstr(hi, 20)}]")
    if wide is None:
        assert is_empty(out), f"{what}: nonempty, but X does not meet the family"
    elif not is_empty(out):
        assert wide[0] <= out[0] and out[1] <= wide[1], f"{what}: not tight, exact hull {narrow}"


positions = st.one_of(st.floats(-1e4, 1e4), st.floats(-20.0, 20.0), st.sampled_from([0.0, -0.0, math.pi, -math.pi]))
periodic_widths = st.one_of(st.just(0.0), st.floats(0.0, 1e-6), st.floats(0.0, 50.0),
                            st.integers(1, 3).map(lambda k: -k))


def _build_x(t):
    lo, w = t
    return lo, (nudge(lo, -int(w)) if w < 0 else lo + w)


PERIODIC_X = st.one_of(
    st.tuples(positions, periodic_widths).map(_build_x),
    st.tuples(st.floats(-1e12, 1e12), periodic_widths).map(_build_x),
    positions.map(lambda a: (-INF, a)),
    positions.map(lambda a: (a, INF)),
    st.just((-INF, INF)),
    st.just(E),
    st.sampled_from([(2.0**41, 2.0**41 + 10), (-1e300, 1e300), (2.0**40 - 8, 2.0**40), (-(2.0**40), 2.0**40)]),
)
# The family's bounds: small, or far out (a representative of any size: same_angle's second argument).
FAMILY_P = st.one_of(st.floats(-4.0, 4.0), st.floats(-1e4, 1e4), st.floats(-1e15, 1e15),
                     st.sampled_from([1e20, -1e20, 3e299, 1e300, -1e300, MAXF / 2, 2.0**40, 2.0**41, 2.0**63]))


@REVERSE
@given(X=PERIODIC_X, p=FAMILY_P, w=st.one_of(st.floats(0.0, 7.0), st.just(0.0), st.floats(6.2, 6.3)), data=st.data())
def test_hull_in_periodic_and_same_angle(X, p, w, data):
    _check_hull_in_periodic(X, p, p + w, data)


_NEAR = st.one_of(st.just(0.0), st.integers(-3, 3).map(lambda k: k * 2.0**-50), st.floats(-1e-3, 1e-3),
                  st.floats(-0.5, 0.5))


@REVERSE
@given(p=st.floats(-4.0, 4.0), w=st.one_of(st.floats(0.0, 6.2), st.just(0.0)), k=st.integers(-3, 3),
       end=st.booleans(), d=_NEAR, width=st.one_of(st.just(0.0), st.floats(0.0, 1e-3), st.floats(0.0, 10.0)),
       upper=st.booleans())
def test_hull_in_periodic_bounds_near_period_ends(p, w, k, end, d, width, upper):
    """X with a bound next to an end of a period of the family (p + 2kπ or q + 2kπ): where
    the computed period index is most fragile."""
    q = p + w
    anchor = float((mpf(q) if end else mpf(p)) + k * 2 * MP.pi) + d
    X = (anchor - width, anchor) if upper else (anchor, anchor + width)
    _check_hull_in_periodic(X, p, q, None)


@pytest.mark.parametrize("X, p", [
    ((0.0, 6.3), 1e300),  # 1e300 mod 2 pi = 4.099...: inside X
    ((-1.0, 1.0), 3e299),  # 0.601...
    ((0.0, 6.3), 1e20),  # 5.58...
    ((5.0, 6.0), 1e20),
    ((0.0, 6.3), -MAXF / 2),
    ((0.0, 6.3), 2.0**63),
])
def test_hull_in_periodic_far_representative(X, p):
    """A family given by a representative far beyond 2**40 is never lost."""
    _check_hull_in_periodic(X, p, p, None)
    out = call(ER.same_angle, *X, p, p)
    assert not is_empty(out), (X, p, out)


def _check_hull_in_periodic(X, p, q, data):
    out = call(ER.hull_in_periodic, *X, p, q)
    assert out == call(ER.same_angle, *X, p, q) or (is_empty(out) and is_empty(call(ER.same_angle, *X, p, q)))
    what = f"hull_in_periodic(X={X}, p={p!r}, q={q!r}) = {out}"
    if math.isnan(X[0]):
        assert is_empty(out), what
        return
    mag = max([abs(v) for v in X + (p, q) if math.isfinite(v)] + [0.0])
    with MP.workprec(350 + max(0, int(math.log2(mag + 1.0)))):
        if mpf(q) - mpf(p) >= 2 * MP.pi:
            assert out == X, what
            return
        # A point of the family inside X is kept: the ones next to X's bounds and a random one.
        pts = []
        P, Q, two_pi = mpf(p), mpf(q), 2 * MP.pi
        for bound in (X[0], X[1], 0.0):
            if math.isfinite(bound):
                k = MP.floor((mpf(bound) - P) / two_pi)
                pts += [P + j * two_pi for j in (k, k + 1)] + [Q + j * two_pi for j in (k, k + 1)]
        if data is not None:
            t = data.draw(st.floats(0.0, 1.0))
            pts.append(P + (Q - P) * mpf(t) + data.draw(st.integers(-2000, 2000)) * two_pi)
        for t in pts:
            if X[0] <= t <= X[1]:
                check_member(out, t, what)
        if mag > 2.0**40:
            check_subset(out, X, what)  # beyond 2**40 only enclosure is promised, no contraction
            return
        _check_periodic_hull(out, X, _periodic_hulls(X, [(P, Q)]), what)
    assert is_empty(call(ER.hull_in_periodic, *X, NAN, q)) and is_empty(call(ER.hull_in_periodic, *X, p, NAN))
    if q > p:
        assert is_empty(call(ER.hull_in_periodic, *X, q, p))


def _sin_branches(zl, zh):
    zl, zh = max(mpf(zl), -1), min(mpf(zh), 1)
    return [(MP.asin(zl), MP.asin(zh)), (MP.pi - MP.asin(zh), MP.pi - MP.asin(zl))]


def _cos_branches(zl, zh):
    zl, zh = max(mpf(zl), -1), min(mpf(zh), 1)
    return [(MP.acos(zh), MP.acos(zl)), (-MP.acos(zl), -MP.acos(zh))]


PERIODIC = {"bwd_sin": (MP.sin, ER.bwd_sin, _sin_branches), "bwd_cos": (MP.cos, ER.bwd_cos, _cos_branches)}


@pytest.mark.parametrize("name", sorted(PERIODIC))
@REVERSE
@given(X=PERIODIC_X, data=st.data())
def test_bwd_sin_cos(name, X, data):
    f, bwd, branches = PERIODIC[name]
    rnd = data.draw(RANDOMS)
    pts = [mpf(t) for t in points(*X, rnd, 3)]
    if math.isfinite(X[0]) and math.isfinite(X[1]) and X[1] - X[0] < 100:
        pts += critical_points(*X)
    x0 = None
    if pts and data.draw(st.booleans(), label="Z around f(x)"):
        x0 = rnd.choice(pts)
        zl, zh = around(hp(lambda: f(x0)), data.draw(WIDTHS), data.draw(WIDTHS))
        zl, zh = max(zl, -1.5), min(zh, 1.5)
    else:
        zl, zh = data.draw(st.one_of(
            st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)).map(sorted),
            st.sampled_from([(-1.0, -1.0), (1.0, 1.0), (0.0, 0.0), (-0.0, 0.0), (-1.0, 1.0), (-INF, INF),
                             (nudge(1.0, -1), 1.0), (1.0, INF), (-INF, -1.0), (NAN, NAN)]),
        ))
    out = call(bwd, zl, zh, *X)
    what = f"{name}(Z=[{zl!r}, {zh!r}], X={X}) = {out}"
    check_subset(out, X, what)
    for x in pts:
        if inside(hp(lambda: f(x)), (zl, zh)):
            check_member(out, x, what + f" at x={mpmath.nstr(x, 20)}")
    if math.isnan(X[0]) or math.isnan(zl) or zh < -1 or zl > 1:
        assert is_empty(out), what
        return
    finite = [abs(v) for v in X if math.isfinite(v)]
    if finite and max(finite) > 2.0**40:
        return
    _check_periodic_hull(out, X, _periodic_hulls(X, branches(zl, zh)), what)


def test_bwd_sin_cos_known():
    out = call(ER.bwd_sin, 0.5, 0.6, -10.0, 10.0)
    exact_hi = MP.pi - MP.asin(0.5) + 2 * MP.pi
    assert out[0] == -10.0 and exact_hi <= out[1] <= exact_hi + 1e-12, out
    out = call(ER.bwd_cos, 1.0, 1.0, -1.0, 7.0)  # x in {0, 2 pi}
    assert out[0] <= 0 and 2 * MP.pi <= out[1] and out[0] > -1e-7 and out[1] < 2 * math.pi + 1e-7, out
    out = call(ER.bwd_sin, 0.0, 0.0, 0.5, 3.5)  # only pi
    assert out[0] <= MP.pi <= out[1] and out[1] - out[0] < 1e-12, out
    assert is_empty(call(ER.bwd_sin, 0.5, 0.6, -0.3, 0.3))
    assert is_empty(call(ER.bwd_cos, 1.5, 2.0, -10.0, 10.0))
    assert call(ER.bwd_sin, -1.0, 1.0, -3.0, 40.0) == (-3.0, 40.0)
    out = call(ER.bwd_cos, -1.0, -1.0, -INF, 1.0)
    assert out[0] == -INF and -MP.pi <= out[1] <= -MP.pi + 1e-12, out


# ---- atan2 and directions


AXIS_FLOATS = st.one_of(
    st.floats(-10.0, 10.0),
    st.sampled_from([0.0, -0.0, 1.0, -1.0, TINY, -TINY, 1e-300, -1e-300, 1e300, -1e300]),
    st.floats(-1e6, 1e6),
    st.floats(allow_nan=False, allow_infinity=False),
)
CUT_Y = st.sampled_from([0.0, -0.0, TINY, -TINY, 1e-300, -1e-300, 1e-17, -1e-17])


def _box_and_point(data, rnd):
    """(X, Y, point or None): a box around a drawn point (sometimes on or next to the cut of
    atan2, the negative x axis), or an independent box and one of its points."""
    if data.draw(st.booleans(), label="point first"):
        x, y = data.draw(AXIS_FLOATS, label="x"), data.draw(AXIS_FLOATS, label="y")
        if data.draw(st.integers(0, 3), label="near the cut") == 0:
            x, y = (-abs(x) or -1.0), data.draw(CUT_Y)
        if x == 0 and y == 0:
            y = 1e-3
        X = around(x, data.draw(WIDTHS), data.draw(WIDTHS))
        Y = around(y, data.draw(WIDTHS), data.draw(WIDTHS))
        return X, Y, (Fraction(x), Fraction(y))
    X, Y = data.draw(REV_INTERVALS, label="X"), data.draw(REV_INTERVALS, label="Y")
    px, py = points(*X, rnd), points(*Y, rnd)
    point = (rnd.choice(px), rnd.choice(py)) if px and py else None
    return X, Y, (None if point == (0, 0) else point)


def _angle(x, y):
    return hp(lambda: MP.atan2(mpf(y), mpf(x)))


@budget(80)
@given(data=st.data())
def test_bwd_atan2_complete_and_contracting(data):
    rnd = data.draw(RANDOMS)
    X, Y, point = _box_and_point(data, rnd)
    Z = data.draw(REV_INTERVALS, label="Z") if point is None else z_around(data, _angle(*point))
    out = call(ER.bwd_atan2, *Z, *Y, *X)
    y2, x2 = out[:2], out[2:]
    what = f"bwd_atan2(Z={Z}, Y={Y}, X={X}) = (y' {y2}, x' {x2})"
    check_subset(y2, Y, what)
    check_subset(x2, X, what)
    cands = ([point] if point else []) + pairs(points(*X, rnd, 1), points(*Y, rnd, 1), rnd, extra=3)
    for x, y in cands:
        if (x, y) != (0, 0) and inside(_angle(x, y), Z):
            check_member(y2, y, what + f" at (x, y) = ({x}, {y})")
            check_member(x2, x, what + f" at (x, y) = ({x}, {y})")


def test_bwd_atan2_known():
    q = float(MP.pi / 4)
    y2l, y2h, x2l, x2h = call(ER.bwd_atan2, nudge(q, -1), nudge(q, 1), 0.0, 10.0, 2.0, 3.0)  # y = x
    assert abs(y2l - 2) < 1e-12 and abs(y2h - 3) < 1e-12 and (x2l, x2h) == (2.0, 3.0)
    y2l, y2h, x2l, x2h = call(ER.bwd_atan2, PI_LO, PI_HI, -1.0, 1.0, -2.0, 2.0)  # y = 0, x < 0
    assert y2l <= 0 <= y2h and y2h - y2l < 1e-12 and x2l == -2.0 and 0 <= x2h < 1e-12
    y2l, y2h, x2l, x2h = call(ER.bwd_atan2, math.pi / 2 - 0.1, math.pi / 2 + 0.1, -1.0, 1.0, -1.0, 1.0)
    assert -1e-12 < y2l <= 0 and y2h == 1.0 and abs(x2h - math.tan(0.1)) < 1e-9 and abs(x2l + math.tan(0.1)) < 1e-9
    assert call(ER.bwd_atan2, -4.0, 4.0, -1.0, 2.0, -3.0, 5.0) == (-1.0, 2.0, -3.0, 5.0)
    assert all(math.isnan(v) for v in call(ER.bwd_atan2, 0.1, 0.2, 1.0, 2.0, -3.0, -1.0))


ARC_WIDTHS = st.one_of(WIDTHS, st.floats(3.0, 30.0), st.sampled_from([2 * math.pi, 4 * math.pi, 1e3]))


def test_bwd_direction_wide_and_far_arcs():
    """Arcs wider than the three turns around their midpoint, and far representatives."""
    # The whole plane and the arc [-10, 10] (more than three turns): every angle is reachable.
    out = call(ER.bwd_direction, -INF, INF, -INF, INF, -10.0, 10.0)
    assert out == (-INF, INF, -INF, INF, -10.0, 10.0), out
    # (f, s) = (sin, cos) of 9.5 - 4 pi: alpha = 9.5 must stay.
    f, s = Fraction(math.sin(9.5)), Fraction(math.cos(9.5))
    _check_direction((-1.0, 1.0), (-1.0, 1.0), (-10.0, 10.0), [(s, f)], "bwd_direction(9.5)", exact_turns=True)
    # f = 0, s = -1: atan2 = pi, alpha in {-3 pi, -pi, pi, 3 pi}.
    out = call(ER.bwd_direction, 0.0, 0.0, -1.0, -1.0, -10.0, 10.0)
    assert out[4] <= -3 * MP.pi and 3 * MP.pi <= out[5], out
    _check_direction((0.0, 0.0), (-1.0, -1.0), (-10.0, 10.0), [(Fraction(-1), Fraction(0))], "bwd_direction(pi)",
                     exact_turns=True)
    # A degenerate arc at a far representative, in a box holding every direction.
    for a in (1e300, 1e20, -3e299, 2.0**63, 1e15):
        out = call(ER.bwd_direction, -1e9, 1e9, -1e9, 1e9, a, a)
        assert out[4:] == (a, a) and not is_empty(out[0:2]) and not is_empty(out[2:4]), (a, out)


def test_bwd_direction_narrows_an_arc_across_the_cut():
    """A box across atan2's cut (s < 0, f of both signs) narrows an arc around ±π as its mirror image
    narrows the arc around 0 (its directions read from the opposite box), and keeps every solution."""
    F, S = (-0.1, 0.1), (-10.0, -9.0)
    spread = math.atan(0.1 / 9.0)
    for A in ((-3.3, -2.9), (2.9, 3.5), (-3.3 + 2 * math.pi, -2.9 + 2 * math.pi)):
        out = call(ER.bwd_direction, *F, *S, *A)
        centre = math.pi * round((A[0] + A[1]) / 2 / math.pi)
        assert centre - spread - 1e-9 <= out[4] and out[5] <= centre + spread + 1e-9, (A, out)
        assert out[5] - out[4] < 0.1 * (A[1] - A[0]), (A, out)
        rnd = np.random.default_rng(5)
        cands = [(Fraction(s), Fraction(f)) for s, f in zip(rnd.uniform(*S, 40), rnd.uniform(*F, 40))]
        cands += [(Fraction(s), Fraction(f)) for s in S for f in F]
        _check_direction(F, S, A, cands, f"bwd_direction across the cut, A={A}")
    # The mirror image: the arc around 0 narrowed alike.
    out = call(ER.bwd_direction, *F, 9.0, 10.0, -0.2, 0.3)
    assert -spread - 1e-9 <= out[4] and out[5] <= spread + 1e-9, out


@budget(80)
@given(data=st.data())
def test_bwd_direction_complete_and_contracting(data):
    """Every (f, s, α) of the box with α ≡ atan2(f, s) mod 2π is kept, for arcs of any width
    and any representative (the turns α may take are enumerated exactly)."""
    rnd = data.draw(RANDOMS)
    S, F, point = _box_and_point(data, rnd)  # atan2(f, s): f plays y, s plays x
    m = data.draw(st.one_of(st.integers(-3, 3), st.integers(-(10**6), 10**6)), label="turns")
    if point is not None and data.draw(st.integers(0, 4), label="independent A") > 0:
        alpha = _angle(*point) + 2 * m * MP.pi
        A = around(alpha, data.draw(ARC_WIDTHS, label="al"), data.draw(ARC_WIDTHS, label="ah"))
    else:
        A = data.draw(st.one_of(REV_INTERVALS, st.tuples(st.floats(-30.0, 30.0), ARC_WIDTHS).map(
            lambda t: (t[0], t[0] + t[1] if t[1] >= 0 else nudge(t[0], -t[1])))), label="A")
    cands = ([point] if point else []) + pairs(points(*S, rnd, 1), points(*F, rnd, 1), rnd, extra=3)
    _check_direction(F, S, A, cands, f"bwd_direction(F={F}, S={S}, A={A})")


def _check_direction(F, S, A, cands, what, exact_turns=False):
    out = call(ER.bwd_direction, *F, *S, *A)
    f2, s2, a2 = out[0:2], out[2:4], out[4:6]
    what += f" = (f' {f2}, s' {s2}, α' {a2})"
    check_subset(f2, F, what)
    check_subset(s2, S, what)
    check_subset(a2, A, what)
    if is_empty(A):
        return
    for s, f in cands:
        if (s, f) == (0, 0) or not (inside(f, F) and inside(s, S)):
            continue
        theta = _angle(s, f)
        mag = max([abs(v) for v in A if math.isfinite(v)] + [1.0])
        with MP.workprec(350 + int(math.log2(mag))):
            two_pi = 2 * MP.pi
            lo = MP.ceil((mpf(A[0]) - theta) / two_pi) if math.isfinite(A[0]) else None
            hi = MP.floor((mpf(A[1]) - theta) / two_pi) if math.isfinite(A[1]) else None
            if lo is None and hi is None:
                turns = [0, 7, -7]
            elif lo is None:
                turns = [hi, hi - 1, hi - 5]
            elif hi is None:
                turns = [lo, lo + 1, lo + 5]
            else:
                turns = sorted({lo, hi, MP.floor((lo + hi) / 2)}) if lo <= hi else []
            for k in turns:
                alpha = theta + k * two_pi
                if A[0] <= alpha <= A[1]:
                    at = what + f" at (s, f) = ({s}, {f}), α = {mpmath.nstr(alpha, 20)}"
                    check_member(f2, f, at)
                    check_member(s2, s, at)
                    check_member(a2, alpha, at)
            if exact_turns:
                assert turns, what



def test_sin_of_a_point_encloses_it():
    """``sin([x, x])`` and ``sin_point(x)`` take one libm call (the law of sines' skip test): they
    must still enclose ``sin x``, near the extrema and the branch of the fast path too."""
    rng = np.random.default_rng(11)
    xs = [0.0, -0.0, TINY, -TINY, 1e-300, RO.TRIG_SAFE_MAX]
    for c in (math.pi / 2, -math.pi / 2, math.pi, 3 * math.pi / 2, 2 * math.pi, 1e6):
        xs += [nudge(c, k) for k in range(-3, 4)]
    for x in xs + list(rng.uniform(-8, 8, 2000)):
        exact = MP.sin(mpf(float(x)))
        for lo, hi in (call(EA.sin, float(x), float(x)), call(EA.sin_point, float(x))):
            assert lo <= exact <= hi, (x, lo, hi)
            assert ulps(lo, rd(exact)) <= LIBM_SLACK and ulps(hi, ru(exact)) <= LIBM_SLACK, (x, lo, hi)
    for x in (math.inf, -math.inf, 2.0 * RO.TRIG_SAFE_MAX):
        assert call(EA.sin_point, x) == (-1.0, 1.0)
    assert is_empty(call(EA.sin_point, math.nan))


def test_sums_near_the_largest_double_are_tight():
    """TwoSum's ``s - a`` overflows for terms of opposite signs near the largest double: its error was
    nan there and the sum stepped one double outward (61 of 91 000 sums near MAX, a rounding hunt's
    find); the error is now taken on the halves. Each bound is the double next to the exact sum."""
    rng = np.random.default_rng(11)
    big = MAXF * rng.uniform(0.5, 1.0, 4000)
    other = -MAXF * rng.uniform(0.0, 1e-3, 4000) * rng.choice([1.0, 2.0 ** -20, 2.0 ** -40], 4000)
    pairs = [(-float.fromhex("0x1.38aa19e8cd860p+1017"), MAXF)] + list(zip(other.tolist(), big.tolist()))
    pairs += [(-b, -a) for a, b in pairs]
    for a, b in pairs:
        exact = Fraction(a) + Fraction(b)
        lo, hi = RO.add_down(a, b), RO.add_up(a, b)
        assert Fraction(lo) <= exact <= Fraction(hi), (a.hex(), b.hex())
        assert math.nextafter(lo, math.inf) > exact or Fraction(lo) == exact, ("add_down loose", a.hex(), b.hex())
        assert math.nextafter(hi, -math.inf) < exact or Fraction(hi) == exact, ("add_up loose", a.hex(), b.hex())
    assert RO.add_up(-float.fromhex("0x1.38aa19e8cd860p+1017"), MAXF) == float.fromhex("0x1.fb1d57985cc9ep+1023")
