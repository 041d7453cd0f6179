"""Rigor of the interval kernels (both backends) and of the IntervalArray layer.

Every kernel result must enclose the exact real result: points of the input intervals
(endpoints, midpoints, random interior points, as exact Fractions or 350-bit mpmath
numbers, and far points of unbounded intervals) are mapped exactly (Fraction for
``+ - * /``, mpmath at 350 bits otherwise) and compared, as exact numbers, with the bounds.
"""

from __future__ import annotations

import math
import zlib
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import mutually_broadcastable_shapes

from fuzzloc import _kernels
from fuzzloc import intervals as I
from fuzzloc._kernels import PI_HI, PI_LO, crival_backend, numpy_backend

from _exact import (  # noqa: E402  (tests/ is on sys.path)
    ANGLES, generic_floats, unit_floats, points,
    INF, KERNEL_BACKEND_PARAMS, MAXF, MINNORM, MP, NAN, TINY, budget, hp, mpf, nudge, rd, ru, ulps,
)

BACKENDS = KERNEL_BACKEND_PARAMS
needs_crival = pytest.mark.skipif(crival_backend is None, reason="crival is not installed")

FAST = budget(150)
MEDIUM = budget(250)
MODEST = budget(100)
LIGHT = budget(40)  # plumbing already covered by the kernel tests

# ---------------------------------------------------------------- float helpers


def is_empty(lo, hi):
    return math.isnan(lo) and math.isnan(hi)


def canonical(lo, hi):
    """A kernel result is either [nan, nan] or lo <= hi with lo < inf and hi > -inf."""
    if math.isnan(lo) or math.isnan(hi):
        return math.isnan(lo) and math.isnan(hi)
    return lo <= hi and lo != INF and hi != -INF


# ---------------------------------------------------------------- strategies

SPECIAL = [
    0.0, -0.0, TINY, -TINY, 3 * TINY, MINNORM, -MINNORM, nudge(MINNORM, -1), 1e-310, -1e-310,
    1e-300, -1e-300, 1e-150, 0.5, 1.0, -1.0, nudge(1.0, -1), nudge(-1.0, 1), 2.0, 3.0, 10.0,
    1e300, -1e300, MAXF, -MAXF, 1e154, 1e-154, math.pi, -math.pi, PI_HI, -PI_HI, math.pi / 2,
    -math.pi / 2, 2 * math.pi, 1e6, -1e6, 2.0**30, -(2.0**30), 2.0**31, 709.78, 710.0, -745.13,
    -746.0, 2.0**52, 2.0**53 + 2,
]


angles = ANGLES
generic = generic_floats(SPECIAL)
unit = unit_floats(generic)
exp_args = st.one_of(st.floats(-800.0, 800.0), st.sampled_from([709.782712893384, -745.1332191019411, -708.4]), generic)
trig_args = st.one_of(angles, st.floats(-1e6, 1e6), st.floats(-8.0, 8.0), st.floats(2.0**29, 2.0**31), generic)


def interval_strategy(f, empty=True, unbounded=True):
    """Intervals (lo, hi) as float pairs built from the float strategy f."""
    pos = st.one_of(st.floats(0.0, 1e3), st.sampled_from([TINY, 1e-300, 1.0, 1e300, MAXF]))
    opts = [
        f.map(lambda a: (a, a)),  # degenerate
        st.tuples(f, st.integers(1, 6)).map(lambda t: (t[0], nudge(t[0], t[1]))),  # narrow
        st.tuples(f, f).map(lambda t: (min(t), max(t))),  # wide
        st.tuples(f, st.floats(0.0, 8.0)).map(lambda t: (t[0], t[0] + t[1])),
        st.tuples(st.sampled_from([0.0, -0.0]), pos).map(lambda t: (t[0], t[1])),  # touching 0
        st.tuples(pos, st.sampled_from([0.0, -0.0])).map(lambda t: (-t[0], t[1])),
        st.tuples(pos, pos).map(lambda t: (-t[0], t[1])),  # containing 0
        st.sampled_from([(0.0, 0.0), (-0.0, -0.0), (-0.0, 0.0)]),
    ]
    if unbounded:
        opts += [
            f.map(lambda a: (-INF, a)),
            f.map(lambda a: (a, INF)),
            st.just((-INF, INF)),
        ]
    if empty:
        opts.append(st.just((NAN, NAN)))
    out = st.one_of(opts)
    if not unbounded:  # a + w and nudge may still overflow
        out = out.filter(lambda iv: math.isnan(iv[0]) or (math.isfinite(iv[0]) and math.isfinite(iv[1])))
    return out


IV_GENERIC = interval_strategy(generic)
IV_UNIT = interval_strategy(unit)
IV_EXP = interval_strategy(exp_args)
# Intervals around a multiple of pi/2 (an extremum or a pole), reaching just past it or not.
_reach = st.one_of(st.just(0.0), st.integers(1, 3).map(lambda k: k * 2.0**-52), st.floats(0.0, 1e-6),
                   st.floats(0.0, 1e-3), st.floats(0.0, 0.5))
IV_CRITICAL = st.tuples(angles, _reach, _reach).map(lambda t: (t[0] - t[1], t[0] + t[2]))
# (.map(tuple) keeps one_of from flattening the alternatives: half of the draws are critical)
IV_TRIG = st.one_of(interval_strategy(trig_args).map(tuple), IV_CRITICAL)


def batches(iv, max_size=3):
    return st.lists(iv, min_size=1, max_size=max_size)


RANDOMS = st.randoms(use_true_random=False)


# ---------------------------------------------------------------- exact points


def mp_points(lo, hi, rnd, n=3):
    """The same points as 350-bit mpmath numbers (still inside [lo, hi]: rounding is monotone)."""
    return [mpf(q) for q in points(lo, hi, rnd, n)]


def critical_points(lo, hi, limit=12):
    """The multiples of pi/2 in [lo, hi] (extrema of sin and cos, poles' neighbours of tan)."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or max(abs(lo), abs(hi)) > 1e7:
        return []
    half_pi = MP.pi / 2
    k = int(MP.ceil(mpf(lo) / half_pi))
    out = []
    while k * half_pi <= hi and len(out) < limit:
        out.append(min(max(k * half_pi, mpf(lo)), mpf(hi)))
        k += 1
    return out


def pairs(pa, pb, rnd, extra=6):
    out = [(a, b) for a in pa[:4] for b in pb[:4]]
    if pa and pb:
        out += [(rnd.choice(pa), rnd.choice(pb)) for _ in range(extra)]
    return out


# ---------------------------------------------------------------- exact functions


def _dom(cond, f):
    return lambda p: f(p) if cond(p) else None


EXACT_UNARY = {
    "sqr": lambda q: q * q,  # on Fractions (exact)
    "sqrt": _dom(lambda p: p >= 0, MP.sqrt),
    "exp": MP.exp,
    "log": _dom(lambda p: p > 0, MP.log),
    "sin": MP.sin,
    "cos": MP.cos,
    "tan": MP.tan,
    "asin": _dom(lambda p: -1 <= p <= 1, MP.asin),
    "acos": _dom(lambda p: -1 <= p <= 1, MP.acos),
}
UNARY_FRACTION = {"sqr"}
UNARY_IVS = {
    "sqr": IV_GENERIC,
    "sqrt": IV_GENERIC,
    "exp": IV_EXP,
    "log": IV_GENERIC,
    "sin": IV_TRIG,
    "cos": IV_TRIG,
    "tan": IV_TRIG,
    "asin": IV_UNIT,
    "acos": IV_UNIT,
}

EXACT_BINARY = {
    "add": lambda a, b: a + b,
    "sub": lambda a, b: a - b,
    "mul": lambda a, b: a * b,
    "div": lambda a, b: a / b if b != 0 else None,
    "atan2": lambda y, x: None if (x == 0 and y == 0) else MP.atan2(mpf(y), mpf(x)),
}


def _run_unary(backend, name, ivs):
    lo = np.array([a for a, _ in ivs], dtype=float)
    hi = np.array([b for _, b in ivs], dtype=float)
    rl, rh = getattr(backend, name)(lo, hi)
    rl, rh = np.asarray(rl), np.asarray(rh)
    assert rl.shape == lo.shape and rh.shape == lo.shape
    return [(float(a), float(b)) for a, b in zip(rl, rh)]


def _run_binary(backend, name, ivs_a, ivs_b):
    al = np.array([a for a, _ in ivs_a], dtype=float)
    ah = np.array([b for _, b in ivs_a], dtype=float)
    bl = np.array([a for a, _ in ivs_b], dtype=float)
    bh = np.array([b for _, b in ivs_b], dtype=float)
    rl, rh = getattr(backend, name)(al, ah, bl, bh)
    rl, rh = np.asarray(rl), np.asarray(rh)
    assert rl.shape == al.shape and rh.shape == al.shape
    return [(float(a), float(b)) for a, b in zip(rl, rh)]


def _assert_encloses(res, v, what):
    lo, hi = res
    assert not math.isnan(lo), f"{what}: empty result, but the exact value {mpmath.nstr(mpf(v), 20)} exists"
    assert lo <= v <= hi, f"{what}: exact value {mpmath.nstr(mpf(v), 25)} outside [{lo!r}, {hi!r}]"


# ---------------------------------------------------------------- 1. enclosure, every kernel, both backends


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", sorted(EXACT_UNARY))
@FAST
@given(data=st.data())
def test_unary_kernel_encloses_exact(backend, name, data):
    ivs = data.draw(batches(UNARY_IVS[name]), label="intervals")
    rnd = data.draw(RANDOMS)
    results = _run_unary(backend, name, ivs)
    exact = EXACT_UNARY[name]
    for (a, b), res in zip(ivs, results):
        assert canonical(*res), f"{name}([{a!r}, {b!r}]) = {res} is not canonical"
        if math.isnan(a):
            assert is_empty(*res), f"{name}(empty) = {res}"
            continue
        if name in UNARY_FRACTION:
            pts = points(a, b, rnd)
        else:
            pts = mp_points(a, b, rnd)
        if name in ("sin", "cos"):
            pts += critical_points(a, b)
        for p in pts:
            v = hp(lambda: exact(p))
            if v is not None:
                _assert_encloses(res, v, f"{backend.name}.{name}([{a!r}, {b!r}]) at {p}")


BINARY_IVS = {
    "add": (IV_GENERIC, IV_GENERIC),
    "sub": (IV_GENERIC, IV_GENERIC),
    "mul": (IV_GENERIC, IV_GENERIC),
    "div": (IV_GENERIC, IV_GENERIC),
    "atan2": (IV_GENERIC, IV_GENERIC),
}


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", sorted(EXACT_BINARY))
@FAST
@given(data=st.data())
def test_binary_kernel_encloses_exact(backend, name, data):
    n = data.draw(st.integers(1, 3))
    sa, sb = BINARY_IVS[name]
    ivs_a = data.draw(st.lists(sa, min_size=n, max_size=n), label="A")
    ivs_b = data.draw(st.lists(sb, min_size=n, max_size=n), label="B")
    rnd = data.draw(RANDOMS)
    results = _run_binary(backend, name, ivs_a, ivs_b)
    exact = EXACT_BINARY[name]
    for (a, b), (c, d), res in zip(ivs_a, ivs_b, results):
        what = f"{backend.name}.{name}([{a!r}, {b!r}], [{c!r}, {d!r}]) = {res}"
        assert canonical(*res), what + " is not canonical"
        if math.isnan(a) or math.isnan(c):
            assert is_empty(*res), what
            continue
        for p, q in pairs(points(a, b, rnd), points(c, d, rnd), rnd):
            v = hp(lambda: exact(p, q))
            if v is not None:
                _assert_encloses(res, v, f"{what} at ({p}, {q})")


# A dense deterministic sweep of degenerate intervals: the outward rounding of every libm
# call must cover the libm error (the numpy backend trusts LIBM_ULPS / ATAN2_ULPS).


def _sweep_rng(name):
    return np.random.default_rng(zlib.crc32(name.encode()))


def _sweep_points(name, n=600):
    r = _sweep_rng(name)
    if name in ("asin", "acos"):
        xs = [r.uniform(-1, 1, n), 1 - r.uniform(0, 1e-6, n // 4), -1 + r.uniform(0, 1e-6, n // 4)]
    elif name == "exp":
        xs = [r.uniform(-745, 709.7, n), r.uniform(-1, 1, n // 4)]
    elif name == "log":
        xs = [np.exp(r.uniform(-740, 709, n)), 1 + r.uniform(-1e-3, 1e-3, n // 4)]
    elif name == "sqrt":
        xs = [np.exp(r.uniform(-740, 709, n))]
    else:  # trig
        k = r.integers(-2000, 2000, n // 2)
        near = np.array([float(MP.mpf(int(j)) * MP.pi / 2) for j in k])
        near = np.nextafter(near, np.where(r.random(near.size) < 0.5, -INF, INF))
        xs = [r.uniform(-10, 10, n), r.uniform(-1e6, 1e6, n // 2), near, r.uniform(-2.0**30, 2.0**30, n // 4)]
    return np.concatenate(xs)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", ["sqrt", "exp", "log", "sin", "cos", "tan", "asin", "acos", "atan2"])
def test_kernel_sweep_degenerate(backend, name):
    if name == "atan2":
        r = _sweep_rng(name)
        ang = r.uniform(-math.pi, math.pi, 800)
        rad = np.exp(r.uniform(-50, 50, 800))
        ys, xs = rad * np.sin(ang), rad * np.cos(ang)
        ys[:20] = r.uniform(-1e-300, 1e-300, 20)
        xs[:20] = -1.0
        rl, rh = backend.atan2(ys, ys, xs, xs)
        for y, x, lo, hi in zip(ys, xs, rl, rh):
            v = hp(lambda: MP.atan2(mpf(float(y)), mpf(float(x))))
            assert float(lo) <= v <= float(hi), (y, x, lo, hi)
        return
    xs = _sweep_points(name)
    rl, rh = getattr(backend, name)(xs, xs)
    f = EXACT_UNARY[name]
    for x, lo, hi in zip(xs, rl, rh):
        v = hp(lambda: f(mpf(float(x))))
        assert float(lo) <= v <= float(hi), f"{backend.name}.{name}({float(x)!r}) = [{lo!r}, {hi!r}], exact {v}"


# ---------------------------------------------------------------- structural cases, exactly

E = (NAN, NAN)
ALL_KERNELS_1 = ["sqr", "sqrt", "exp", "log", "sin", "cos", "tan", "asin", "acos"]
ALL_KERNELS_2 = ["add", "sub", "mul", "div", "atan2"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_empty_in_empty_out(backend):
    others = [(1.0, 2.0), (-INF, INF), (0.0, 0.0), (-1.0, 1.0), E, (-INF, 0.0)]
    lo = np.full(len(others), NAN)
    for name in ALL_KERNELS_1:
        rl, rh = getattr(backend, name)(lo, lo)
        assert np.isnan(rl).all() and np.isnan(rh).all(), name
    ol = np.array([a for a, _ in others])
    oh = np.array([b for _, b in others])
    for name in ALL_KERNELS_2:
        for args in ((lo, lo, ol, oh), (ol, oh, lo, lo)):
            rl, rh = getattr(backend, name)(*args)
            assert np.isnan(rl).all() and np.isnan(rh).all(), (name, rl, rh)


# (kernel, arguments, exact hull, ulps allowed to the numpy backend (None: must be exact too))
PI_EXACT = (PI_LO, PI_HI)
STRUCTURAL = [
    ("div", (1, 2, -1, 1), (-INF, INF), None),
    ("div", (1, 2, 0, 1), (1.0, INF), 1),
    ("div", (1, 2, -0.0, 1), (1.0, INF), 1),
    ("div", (-2, -1, 0, 1), (-INF, -1.0), 1),
    ("div", (1, 2, -1, 0), (-INF, -1.0), 1),
    ("div", (1, 2, -1, -0.0), (-INF, -1.0), 1),
    ("div", (-2, -1, -1, 0), (1.0, INF), 1),
    ("div", (-1, 1, 0, 1), (-INF, INF), None),
    ("div", (0, 1, 0, 1), (0.0, INF), 1),
    ("div", (0, 0, -1, 1), (0.0, 0.0), None),
    ("div", (0, 0, -INF, INF), (0.0, 0.0), None),
    ("div", (1, 2, 0, 0), E, None),
    ("div", (0, 0, 0, 0), E, None),
    ("div", (-INF, INF, -0.0, 0.0), E, None),
    ("div", (1, 2, 0, INF), (0.0, INF), 1),
    ("div", (1, INF, 1, INF), (0.0, INF), 1),
    ("div", (-INF, -1, 1, INF), (-INF, 0.0), 1),
    ("div", (6, 6, 3, 3), (2.0, 2.0), 1),
    ("mul", (0, 0, -INF, INF), (0.0, 0.0), 1),
    ("mul", (-INF, INF, 0, 0), (0.0, 0.0), 1),
    ("mul", (0, INF, -INF, 0), (-INF, 0.0), 1),
    ("mul", (0, 1, 1, INF), (0.0, INF), 1),
    ("mul", (-1, 2, -3, 4), (-6.0, 8.0), 1),
    ("mul", (1e300, 1e300, 1e300, 1e300), (MAXF, INF), 1),
    ("mul", (TINY, TINY, 0.5, 0.5), (0.0, TINY), 1),
    ("add", (-INF, 1, 1, INF), (-INF, INF), None),
    ("add", (MAXF, MAXF, MAXF, MAXF), (MAXF, INF), 1),
    ("sub", (1, 2, 1, 2), (-1.0, 1.0), 1),
    ("sqr", (-2, 3), (0.0, 9.0), 1),
    ("sqr", (-0.0, -0.0), (0.0, 0.0), 1),
    ("sqr", (-INF, -2), (4.0, INF), 1),
    ("sqrt", (-2, -1), E, None),
    ("sqrt", (-INF, -TINY), E, None),
    ("sqrt", (-1, 0), (0.0, 0.0), 1),
    ("sqrt", (-1, 4), (0.0, 2.0), 1),
    ("sqrt", (4, INF), (2.0, INF), 1),
    ("log", (-2, -1), E, None),
    ("log", (-1, 0), E, None),
    ("log", (-0.0, 0.0), E, None),
    ("log", (0, 1), (-INF, 0.0), 3),
    ("log", (-1, 1), (-INF, 0.0), 3),
    ("log", (1, INF), (0.0, INF), 3),
    ("exp", (-INF, INF), (0.0, INF), None),
    ("exp", (-INF, 0), (0.0, 1.0), 3),
    ("exp", (1000, 2000), (MAXF, INF), 3),
    ("asin", (1.5, 2), E, None),
    ("asin", (-INF, -1.5), E, None),
    ("acos", (-3, -1.5), E, None),
    ("asin", (-2, 2), lambda a, b: (rd(MP.asin(-1)), ru(MP.asin(1))), 3),
    ("acos", (-INF, INF), (0.0, PI_HI), 3),
    ("acos", (1, 2), (0.0, 0.0), 3),
    ("sin", (0, 2), (0.0, 1.0), 3),
    ("sin", (-2, 0), (-1.0, 0.0), 3),
    ("sin", (1e6, 1e6 + 7), (-1.0, 1.0), None),
    ("sin", (-INF, 0), (-1.0, 1.0), None),
    ("sin", (-INF, INF), (-1.0, 1.0), None),
    ("cos", (-1, 1), lambda a, b: (rd(MP.cos(1)), 1.0), 3),
    ("cos", (3, 3.5), lambda a, b: (-1.0, ru(MP.cos(3.5))), 3),
    ("cos", (0, INF), (-1.0, 1.0), None),
    ("tan", (1, 2), (-INF, INF), None),
    ("tan", (-INF, INF), (-INF, INF), None),
    ("tan", (-1, 1), lambda a, b: (rd(MP.tan(a)), ru(MP.tan(b))), 3),
    ("atan2", (-1, 1, -1, 1), (-PI_HI, PI_HI), None),  # contains the origin
    ("atan2", (-1, 1, -2, -1), (-PI_HI, PI_HI), None),  # straddles the negative x axis
    ("atan2", (-1, 0, -2, -1), (-PI_HI, PI_HI), None),  # touches it from below
    ("atan2", (-1, -0.0, -2, -1), (-PI_HI, PI_HI), None),
    ("atan2", (0, 0, -2, -1), PI_EXACT, 5),  # on it: only pi
    ("atan2", (-0.0, -0.0, -2, -1), PI_EXACT, 5),
    ("atan2", (-0.0, 0.0, -INF, -1), PI_EXACT, 5),
    ("atan2", (0, 1, -2, -1), lambda *box: _atan2_hull(*box), 5),
    ("atan2", (-0.0, 1, -2, -1), lambda *box: _atan2_hull(*box), 5),
    ("atan2", (-1, 1, 1, 2), lambda *box: _atan2_hull(*box), 5),  # straddles the positive x axis
    ("atan2", (1, 2, -1, 1), lambda *box: _atan2_hull(*box), 5),  # straddles the positive y axis
    ("atan2", (0, 0, 0, 0), E, None),
    ("atan2", (-0.0, 0.0, -0.0, 0.0), E, None),
]


def _expected_value(spec, args):
    """The exact hull of a STRUCTURAL case as the tightest doubles (lo, hi), or E."""
    return spec(*args) if callable(spec) else spec


def _atan2_hull_mp(yl, yh, xl, xh):
    """Exact hull of atan2 over a finite box not meeting the origin nor the cut, from its corners."""
    cs = [MP.atan2(mpf(y), mpf(x)) for y in (yl, yh) for x in (xl, xh)]
    if xl <= 0 <= xh:  # straddles the y axis: +-pi/2 along it
        if yl > 0:
            cs.append(MP.pi / 2)
        if yh < 0:
            cs.append(-MP.pi / 2)
    if yl <= 0 <= yh and xl > 0:
        cs.append(mpf(0))
    return min(cs), max(cs)


def _atan2_hull(yl, yh, xl, xh):
    return tight(lambda: _atan2_hull_mp(yl, yh, xl, xh))


def _exact_double(v):
    return MP.isfinite(v) and mpf(float(v)) == v


def tight(fn):
    """The tightest doubles (RD lo, RU hi) around the real interval fn() = (lo, hi) (mpf).

    350 bits cannot tell sin(1e-200) from 1e-200: when a bound comes out exactly a double,
    it is recomputed at 2400 bits (enough to resolve f(x) - x for every double x).
    """
    lo, hi = fn()
    if not (_exact_double(lo) or _exact_double(hi)):
        return _rd_mp(lo), _ru_mp(hi)
    with MP.workprec(2400):  # (ru negates: also at 2400 bits)
        lo, hi = fn()
        return _rd_mp(lo), _ru_mp(hi)


def _rd_mp(v):
    return -INF if v == -MP.inf else rd(v)


def _ru_mp(v):
    return INF if v == MP.inf else ru(v)


def _tight(backend, name):
    """Whether ``backend`` gives the tightest doubles for kernel ``name`` (crival's correctly rounded
    functions; its atan2 is libm's widened, as the numpy backend's)."""
    return backend.name == "crival" and name not in _kernels.WIDENED_IN_CRIVAL


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("case", STRUCTURAL, ids=[f"{c[0]}{c[1]}" for c in STRUCTURAL])
def test_structural_cases(backend, case):
    name, args, spec, np_ulps = case
    args = tuple(float(v) for v in args)
    want = _expected_value(spec, args)
    arrs = [np.array([v]) for v in args]
    lo, hi = (float(np.asarray(r).reshape(-1)[0]) for r in getattr(backend, name)(*arrs))
    if want == E:
        assert is_empty(lo, hi), f"{backend.name}.{name}{args} = [{lo}, {hi}], expected empty"
        return
    wl, wh = want
    assert canonical(lo, hi)
    assert lo <= wl and wh <= hi, f"{backend.name}.{name}{args} = [{lo!r}, {hi!r}] does not enclose [{wl!r}, {wh!r}]"
    if _tight(backend, name) or np_ulps is None:
        assert (lo, hi) == (wl, wh), f"{backend.name}.{name}{args} = [{lo!r}, {hi!r}], expected [{wl!r}, {wh!r}]"
    else:
        assert ulps(lo, wl) <= np_ulps and ulps(hi, wh) <= np_ulps, (
            f"{backend.name}.{name}{args} = [{lo!r}, {hi!r}], expected [{wl!r}, {wh!r}] within {np_ulps} ulps"
        )


def _has_point(a, b, phase, period):
    """Whether phase + k period lies in [a, b] for some integer k (a, b finite doubles)."""
    mag = max(abs(a), abs(b), 1.0)
    with MP.workprec(350 + max(0, int(math.log2(mag)))):
        A, B = mpf(a), mpf(b)
        k = MP.ceil((A - phase) / period)
        return phase + k * period <= B


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", ["sin", "cos"])
@MEDIUM
@given(iv=st.one_of(interval_strategy(trig_args, empty=False, unbounded=False).map(tuple), IV_CRITICAL))
def test_trig_extremes_exact(backend, name, iv):
    """hi is exactly 1 when a maximum point is inside, lo exactly -1 when a minimum is."""
    a, b = iv
    lo, hi = _run_unary(backend, name, [iv])[0]
    two_pi = 2 * MP.pi
    top, bottom = (MP.pi / 2, -MP.pi / 2) if name == "sin" else (mpf(0), MP.pi)
    if _has_point(a, b, top, two_pi):
        assert hi == 1.0, f"{backend.name}.{name}([{a!r}, {b!r}]) hi = {hi!r} but a maximum is inside"
    if _has_point(a, b, bottom, two_pi):
        assert lo == -1.0, f"{backend.name}.{name}([{a!r}, {b!r}]) lo = {lo!r} but a minimum is inside"
    assert -1.0 <= lo <= hi <= 1.0


_GRID_K = np.concatenate([np.arange(-40, 41), np.random.default_rng(7).integers(-(10**6), 10**6, 60)])
_GRID_REACH = [0.0, 2.0**-52, 1e-12, 1e-6, 1e-3, 0.1, 1.0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_trig_critical_grid(backend):
    """Intervals holding k pi/2 and reaching a little past it on either side: sin and cos
    reach exactly +-1 at their extrema, tan is the line around its poles."""
    lo, hi, ks = [], [], []
    for k in _GRID_K:
        c = MP.mpf(int(k)) * MP.pi / 2
        for d1 in _GRID_REACH:
            for d2 in _GRID_REACH:
                lo.append(rd(c) - d1)
                hi.append(ru(c) + d2)
                ks.append(int(k) % 4)
    lo, hi, ks = np.array(lo), np.array(hi), np.array(ks)
    sl, sh = backend.sin(lo, hi)
    cl, ch = backend.cos(lo, hi)
    tl, th = backend.tan(lo, hi)
    assert (sh[ks == 1] == 1.0).all() and (sl[ks == 3] == -1.0).all()
    assert (ch[ks == 0] == 1.0).all() and (cl[ks == 2] == -1.0).all()
    odd = ks % 2 == 1
    assert (tl[odd] == -INF).all() and (th[odd] == INF).all()
    # ... and sin(k pi) = 0, cos(k pi + pi/2) = 0, tan(k pi) = 0 are enclosed.
    even = ~odd
    assert (sl[even] <= 0).all() and (sh[even] >= 0).all() and (cl[odd] <= 0).all() and (ch[odd] >= 0).all()
    assert (tl[even] <= 0).all() and (th[even] >= 0).all()
    assert ((-1 <= sl) & (sl <= sh) & (sh <= 1) & (-1 <= cl) & (cl <= ch) & (ch <= 1)).all()


# ---------------------------------------------------------------- tightness

FINITE_IV = interval_strategy(generic, empty=False, unbounded=False)
MODERATE = st.one_of(st.floats(-1e6, 1e6), st.sampled_from(SPECIAL[:40]), angles, st.floats(-10.0, 10.0))


def _exact_hull_binary(name, a, b, c, d):
    """Exact hull of a finite-operand + - * / (None when the divisor meets 0)."""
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


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", ["add", "sub", "mul", "div"])
@FAST
@given(ab=FINITE_IV, cd=FINITE_IV)
def test_arithmetic_tightness(backend, name, ab, cd):
    """crival: the tightest doubles; numpy: at most 1 ulp outside them."""
    hull = _exact_hull_binary(name, *ab, *cd)
    if hull is None:
        return
    lo, hi = _run_binary(backend, name, [ab], [cd])[0]
    tl, th = rd(hull[0]), ru(hull[1])
    assert lo <= tl and th <= hi, (name, ab, cd, lo, hi, tl, th)
    allowed = 0 if backend.name == "crival" else 1
    assert ulps(lo, tl) <= allowed and ulps(hi, th) <= allowed, (name, ab, cd, (lo, hi), (tl, th))


def _exact_hull_unary(name, a, b):
    A, B = mpf(a), mpf(b)
    if name == "exp":
        return MP.exp(A), MP.exp(B)
    if name == "sqrt":
        return (MP.sqrt(max(A, 0)), MP.sqrt(B)) if b >= 0 else None
    if name == "log":
        if b <= 0:
            return None
        return (MP.log(A) if a > 0 else -MP.inf), MP.log(B)
    if name == "asin":
        if b < -1 or a > 1:
            return None
        return MP.asin(max(A, -1)), MP.asin(min(B, 1))
    if name == "acos":
        if b < -1 or a > 1:
            return None
        return MP.acos(min(B, 1)), MP.acos(max(A, -1))
    if name in ("sin", "cos"):
        f = MP.sin if name == "sin" else MP.cos
        top, bottom = (MP.pi / 2, -MP.pi / 2) if name == "sin" else (mpf(0), MP.pi)
        vals = [f(A), f(B)]
        hi = mpf(1) if _has_point(a, b, top, 2 * MP.pi) else max(vals)
        lo = mpf(-1) if _has_point(a, b, bottom, 2 * MP.pi) else min(vals)
        return lo, hi
    if name == "tan":
        if _has_point(a, b, MP.pi / 2, MP.pi):
            return -MP.inf, MP.inf
        return MP.tan(A), MP.tan(B)
    raise AssertionError(name)


TIGHT_IVS = {
    "exp": interval_strategy(exp_args, empty=False, unbounded=False),
    "sqrt": FINITE_IV,
    "log": FINITE_IV,
    "asin": interval_strategy(unit, empty=False, unbounded=False),
    "acos": interval_strategy(unit, empty=False, unbounded=False),
    "sin": st.one_of(interval_strategy(MODERATE, empty=False, unbounded=False).map(tuple), IV_CRITICAL),
    "cos": st.one_of(interval_strategy(MODERATE, empty=False, unbounded=False).map(tuple), IV_CRITICAL),
    "tan": st.one_of(interval_strategy(MODERATE, empty=False, unbounded=False).map(tuple), IV_CRITICAL),
}


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", sorted(TIGHT_IVS))
@FAST
@given(data=st.data())
def test_libm_tightness(backend, name, data):
    """crival: the tightest doubles around the exact hull. numpy: within LIBM_ULPS + 1 ulps
    (monotone functions; for sin, cos and tan only away from extrema and poles)."""
    a, b = data.draw(TIGHT_IVS[name], label="interval")
    hull = _exact_hull_unary(name, a, b)
    lo, hi = _run_unary(backend, name, [(a, b)])[0]
    if hull is None:
        assert is_empty(lo, hi)
        return
    tl, th = tight(lambda: _exact_hull_unary(name, a, b))
    assert lo <= tl and th <= hi, (name, (a, b), (lo, hi), (tl, th))
    if backend.name == "crival":
        assert (lo, hi) == (tl, th), (name, (a, b), (lo, hi), (tl, th))
        return
    if name in ("sin", "cos", "tan") and max(abs(a), abs(b)) > _kernels.TRIG_SAFE_MAX:
        return
    if name == "tan":
        # The numpy backend takes a pole within its slack (2**-40 periods, more far out) as inside.
        for bound in (mpf(a), mpf(b)):
            r = (bound - MP.pi / 2) / MP.pi
            if abs(r - MP.nint(r)) * MP.pi < 1e-9 * max(1.0, abs(float(bound))):
                return
    allowed = _kernels.LIBM_ULPS + 1
    assert ulps(lo, tl) <= allowed and ulps(hi, th) <= allowed, (name, (a, b), (lo, hi), (tl, th))


ATAN2_BOX = interval_strategy(MODERATE, empty=False, unbounded=False)


@pytest.mark.parametrize("backend", BACKENDS)
@FAST
@given(yy=ATAN2_BOX, xx=ATAN2_BOX)
def test_atan2_tightness(backend, yy, xx):
    (yl, yh), (xl, xh) = yy, xx
    if xl <= 0 <= xh and yl <= 0 <= yh:
        return  # the origin: the numpy backend gives [-pi, pi] by design
    lo, hi = _run_binary(backend, "atan2", [yy], [xx])[0]
    if xl < 0 and yl < 0 <= yh:
        want = (-PI_HI, PI_HI)
    else:
        want = _atan2_hull(yl, yh, xl, xh)
    assert lo <= want[0] and want[1] <= hi, (yy, xx, (lo, hi), want)
    allowed = 0 if _tight(backend, "atan2") else _kernels.ATAN2_ULPS + 1
    assert ulps(lo, want[0]) <= allowed and ulps(hi, want[1]) <= allowed, (yy, xx, (lo, hi), want)


@needs_crival
@pytest.mark.parametrize("name", ALL_KERNELS_1 + ALL_KERNELS_2)
@MODEST
@given(data=st.data())
def test_crival_at_least_as_tight_as_numpy(name, data):
    if name in ALL_KERNELS_2:
        n = data.draw(st.integers(1, 3))
        a = data.draw(st.lists(IV_GENERIC, min_size=n, max_size=n))
        b = data.draw(st.lists(IV_GENERIC, min_size=n, max_size=n))
        rc = _run_binary(crival_backend, name, a, b)
        rn = _run_binary(numpy_backend, name, a, b)
    else:
        a = data.draw(batches(UNARY_IVS[name]))
        rc = _run_unary(crival_backend, name, a)
        rn = _run_unary(numpy_backend, name, a)
    for (cl, ch), (nl, nh), arg in zip(rc, rn, a):
        if is_empty(cl, ch):
            continue  # crival found no point (the enclosure tests check there is none)
        assert not is_empty(nl, nh), (name, arg, (cl, ch), (nl, nh))
        assert nl <= cl and ch <= nh, f"{name}{arg}: crival [{cl!r}, {ch!r}] not inside numpy [{nl!r}, {nh!r}]"


# ---------------------------------------------------------------- 2. the IntervalArray layer


def _ia(ivs, shape):
    lo = np.array([a for a, _ in ivs], dtype=float).reshape(shape)
    hi = np.array([b for _, b in ivs], dtype=float).reshape(shape)
    return I.IntervalArray(lo, hi)


def _ia_of_shape(shape, iv=IV_GENERIC):
    n = int(np.prod(shape)) if shape else 1
    return st.lists(iv, min_size=n, max_size=n).map(lambda ivs: _ia(ivs, shape))


def _elem(x, idx):
    return float(x.lo[idx]), float(x.hi[idx])


OPS = {
    "+": (lambda a, b: a + b, lambda p, q: p + q),
    "-": (lambda a, b: a - b, lambda p, q: p - q),
    "*": (lambda a, b: a * b, lambda p, q: p * q),
    "/": (lambda a, b: a / b, lambda p, q: p / q if q != 0 else None),
}


@pytest.mark.parametrize("op", sorted(OPS))
@MODEST
@given(data=st.data())
def test_interval_array_arithmetic_broadcasts_and_encloses(interval_backend, op, data):
    shapes = data.draw(mutually_broadcastable_shapes(num_shapes=2, max_dims=3, max_side=3))
    s1, s2 = shapes.input_shapes
    A = data.draw(_ia_of_shape(s1), label="A")
    kind = data.draw(st.sampled_from(["interval", "float", "ndarray", "np.float64", "0-d interval"]))
    if kind == "interval":
        B = data.draw(_ia_of_shape(s2), label="B")
    elif kind == "ndarray":
        B = np.array(data.draw(st.lists(generic, min_size=int(np.prod(s2)), max_size=int(np.prod(s2))))).reshape(s2)
    elif kind == "0-d interval":
        B = data.draw(_ia_of_shape(()))
    else:
        B = data.draw(generic)
        B = np.float64(B) if kind == "np.float64" else B
    swap = data.draw(st.booleans())
    f, exact = OPS[op]
    L, R = (B, A) if swap else (A, B)
    res = f(L, R)
    assert isinstance(res, I.IntervalArray), type(res)
    Li, Ri = I.as_interval(L), I.as_interval(R)
    shape = np.broadcast_shapes(Li.shape, Ri.shape)
    assert res.shape == shape and res.lo.shape == res.hi.shape == shape
    rnd = data.draw(RANDOMS)
    Lb, Rb = Li.broadcast_to(shape), Ri.broadcast_to(shape)
    for idx in np.ndindex(*shape):
        (a, b), (c, d), r = _elem(Lb, idx), _elem(Rb, idx), _elem(res, idx)
        assert canonical(*r)
        if math.isnan(a) or math.isnan(c):
            assert is_empty(*r)
            continue
        for p, q in pairs(points(a, b, rnd, 1), points(c, d, rnd, 1), rnd, extra=2):
            v = exact(p, q)
            if v is not None:
                _assert_encloses(r, v, f"[{a}, {b}] {op} [{c}, {d}] = {r}")


@pytest.mark.parametrize("name", sorted(EXACT_UNARY))
@LIGHT
@given(data=st.data())
def test_interval_array_functions_go_through_the_kernels(interval_backend, name, data):
    ivs = data.draw(batches(UNARY_IVS[name], max_size=4))
    rnd = data.draw(RANDOMS)
    x = _ia(ivs, (len(ivs),))
    res = getattr(I, name)(x)
    direct = _run_unary(interval_backend, name, [_elem(x, i) for i in range(len(ivs))])
    for i in range(len(ivs)):
        r = _elem(res, i)
        assert (r == direct[i]) or (is_empty(*r) and is_empty(*direct[i]))
        a, b = _elem(x, i)
        pts = points(a, b, rnd, 1) if name in UNARY_FRACTION else mp_points(a, b, rnd, 1)
        for p in pts:
            v = EXACT_UNARY[name](p)
            if v is not None:
                _assert_encloses(r, v, f"I.{name}([{a}, {b}])")


def test_interval_array_atan2_argument_order(interval_backend):
    r = I.atan2(I.interval(1.0), I.interval(0.0))  # y = 1, x = 0
    assert r.lo <= MP.pi / 2 <= r.hi and r.hi - r.lo < 1e-14
    r = I.atan2(I.interval([0.0, -1.0]), I.interval([-1.0, 0.0]))
    assert r.lo[0] <= MP.pi <= r.hi[0] and r.lo[1] <= -MP.pi / 2 <= r.hi[1] and (r.hi - r.lo < 1e-14).all()


def test_interval_array_division_by_zero_scalar_and_straddle(interval_backend):
    x = I.interval([1.0, -1.0, 0.0], [2.0, 1.0, 0.0])
    r = x / 0.0
    assert r.is_empty().all()
    r = I.interval(1.0, 2.0) / I.interval([-1.0, 0.0, -1.0], [1.0, 1.0, 0.0])
    assert (r.lo[0], r.hi[0]) == (-INF, INF)
    assert r.hi[1] == INF and 0.99 < r.lo[1] <= 1.0
    assert r.lo[2] == -INF and -1.0 <= r.hi[2] < -0.99
    z = I.interval(0.0) * I.entire()
    assert z.lo <= 0 <= z.hi and z.hi - z.lo <= 2 * TINY


@FAST
@given(data=st.data())
def test_construct_canonical_and_broadcast(data):
    shapes = data.draw(mutually_broadcastable_shapes(num_shapes=2, max_dims=3, max_side=3))
    s1, s2 = shapes.input_shapes
    anyf = st.one_of(generic, st.sampled_from([INF, -INF, NAN]))
    lo = np.array(data.draw(st.lists(anyf, min_size=int(np.prod(s1)), max_size=int(np.prod(s1))))).reshape(s1)
    hi = np.array(data.draw(st.lists(anyf, min_size=int(np.prod(s2)), max_size=int(np.prod(s2))))).reshape(s2)
    x = I.IntervalArray(lo, hi)
    shape = np.broadcast_shapes(s1, s2)
    assert x.shape == shape and x.hi.shape == shape
    lo_b, hi_b = np.broadcast_to(lo, shape), np.broadcast_to(hi, shape)
    for idx in np.ndindex(*shape):
        a, b = float(lo_b[idx]), float(hi_b[idx])
        r = _elem(x, idx)
        if math.isnan(a) or math.isnan(b) or a > b or a == INF or b == -INF:
            assert is_empty(*r), ((a, b), r)
        else:
            assert r == (a, b)
    # The bounds are copies: writing them does not write the caller's arrays.
    saved_lo, saved_hi = lo.copy(), hi.copy()
    x.lo[...] = 7.0
    x.hi[...] = 8.0
    assert np.array_equal(lo, saved_lo, equal_nan=True) and np.array_equal(hi, saved_hi, equal_nan=True)
    assert I.IntervalArray(3.0).lo == 3.0 and I.IntervalArray(3.0).hi == 3.0
    assert I.IntervalArray(2.0, 1.0).is_empty()


def _ref_intersect(p, q):
    if math.isnan(p[0]) or math.isnan(q[0]):
        return E
    lo, hi = max(p[0], q[0]), min(p[1], q[1])
    return E if lo > hi else (lo, hi)


def _ref_hull(p, q):
    if math.isnan(p[0]):
        return q
    if math.isnan(q[0]):
        return p
    return min(p[0], q[0]), max(p[1], q[1])


def _ref_min(p, q):
    if math.isnan(p[0]) or math.isnan(q[0]):
        return E
    return min(p[0], q[0]), min(p[1], q[1])


def _ref_max(p, q):
    if math.isnan(p[0]) or math.isnan(q[0]):
        return E
    return max(p[0], q[0]), max(p[1], q[1])


def _same_set(r, want):
    return (is_empty(*r) and is_empty(*want)) or r == tuple(want)


SET_OPS = {
    "intersect": (I.intersect, _ref_intersect),
    "&": (lambda a, b: a & b, _ref_intersect),
    "hull": (I.hull, _ref_hull),
    "|": (lambda a, b: a | b, _ref_hull),
    "minimum": (I.minimum, _ref_min),
    "maximum": (I.maximum, _ref_max),
}


@pytest.mark.parametrize("name", sorted(SET_OPS))
@MODEST
@given(data=st.data())
def test_exact_binary_set_operations(name, data):
    shapes = data.draw(mutually_broadcastable_shapes(num_shapes=2, max_dims=2, max_side=3))
    s1, s2 = shapes.input_shapes
    A, B = data.draw(_ia_of_shape(s1)), data.draw(_ia_of_shape(s2))
    f, ref = SET_OPS[name]
    res = f(A, B)
    shape = np.broadcast_shapes(s1, s2)
    assert res.shape == shape
    Ab, Bb = A.broadcast_to(shape), B.broadcast_to(shape)
    rnd = data.draw(RANDOMS)
    for idx in np.ndindex(*shape):
        p, q, r = _elem(Ab, idx), _elem(Bb, idx), _elem(res, idx)
        want = ref(p, q)
        assert _same_set(r, want), f"{name}({p}, {q}) = {r}, expected {want}"
        if name in ("intersect", "&"):  # membership: x in A & B iff x in A and x in B
            for t in points(*p, rnd, 1) + points(*q, rnd, 1):
                inside = p[0] <= t <= p[1] and q[0] <= t <= q[1]
                assert inside == (not math.isnan(r[0]) and r[0] <= t <= r[1])
    # A scalar on either side.
    s = data.draw(generic)
    for res, (p_of, q_of) in ((f(A, s), (A, None)), (f(s, A), (None, A))):
        for idx in np.ndindex(*A.shape):
            p = _elem(A, idx) if p_of is not None else (s, s)
            q = _elem(A, idx) if q_of is not None else (s, s)
            assert _same_set(_elem(res, idx), ref(p, q))


@FAST
@given(x=_ia_of_shape((4,)))
def test_abs_and_negation_exact(x):
    a, n = I.abs(x), -x
    b = abs(x)
    for i in range(4):
        lo, hi = _elem(x, i)
        if math.isnan(lo):
            assert is_empty(*_elem(a, i)) and is_empty(*_elem(n, i)) and is_empty(*_elem(b, i))
            continue
        want = (lo, hi) if lo >= 0 else ((-hi, -lo) if hi <= 0 else (0.0, max(-lo, hi)))
        assert _elem(a, i) == want and _elem(b, i) == want
        assert _elem(n, i) == (-hi, -lo)


@FAST
@given(x=_ia_of_shape((5,)))
def test_width(x):
    w = I.width(x)
    assert np.array_equal(w, x.width, equal_nan=True)
    for i in range(5):
        lo, hi = _elem(x, i)
        wi = float(w[i])
        if math.isnan(lo):
            assert math.isnan(wi)
        elif not (math.isfinite(lo) and math.isfinite(hi)):
            assert wi == INF
        else:
            exact = Fraction(hi) - Fraction(lo)
            assert wi == ru(exact), f"width([{lo!r}, {hi!r}]) = {wi!r}, exact {exact}"
            if lo == hi:
                assert wi == 0.0
    assert float(I.width(I.interval(-MAXF, MAXF))) == INF
    assert float(I.width(I.interval(1.0, nudge(1.0, 1)))) == 2.0**-52


@FAST
@given(x=_ia_of_shape((5,)))
def test_midpoint(x):
    m = I.midpoint(x)
    assert np.array_equal(m, x.mid, equal_nan=True)
    for i in range(5):
        lo, hi = _elem(x, i)
        mi = float(m[i])
        if math.isnan(lo):
            assert math.isnan(mi)
        elif lo == -INF and hi == INF:
            assert mi == 0.0
        elif lo == -INF:
            assert mi == -MAXF
        elif hi == INF:
            assert mi == MAXF
        else:
            assert lo <= mi <= hi, f"midpoint([{lo!r}, {hi!r}]) = {mi!r} is outside"
            exact = (Fraction(lo) + Fraction(hi)) / 2
            assert abs(Fraction(mi) - exact) <= Fraction(hi) - Fraction(lo), (lo, hi, mi)
            assert ulps(mi, rd(exact)) <= 2 or abs(Fraction(mi) - exact) <= Fraction(TINY), (lo, hi, mi)


@FAST
@given(
    x=_ia_of_shape((4,)),
    vals=st.lists(st.one_of(generic, st.sampled_from([INF, -INF, NAN])), min_size=4, max_size=4),
)
def test_contains(x, vals):
    v = np.array(vals)
    c = I.contains(x, v)
    assert c.shape == (4,) and c.dtype == bool
    assert np.array_equal(c, x.contains(v))
    for i in range(4):
        lo, hi = _elem(x, i)
        t = vals[i]
        want = (not math.isnan(lo)) and math.isfinite(t) and lo <= t <= hi
        assert bool(c[i]) == want, ((lo, hi), t)
    # Broadcasting one value against every interval, and every value against one interval.
    c0 = I.contains(x, vals[0])
    assert [bool(t) for t in c0] == [bool(I.contains(x[i], vals[0])) for i in range(4)]
    assert not I.contains(I.entire(), INF) and not I.contains(I.entire(), -INF)
    assert I.contains(I.interval(-0.0, 0.0), 0.0) and I.contains(I.interval(0.0), -0.0)


@FAST
@given(a=_ia_of_shape((4,)), b=_ia_of_shape((4,)))
def test_is_subset(a, b):
    s = I.is_subset(a, b)
    for i in range(4):
        p, q = _elem(a, i), _elem(b, i)
        if math.isnan(p[0]):
            want = True
        elif math.isnan(q[0]):
            want = False
        else:
            want = q[0] <= p[0] and p[1] <= q[1]
        assert bool(s[i]) == want, (p, q)
    # Every interval is a subset of itself, of its hull with anything, and contains its intersections.
    assert I.is_subset(a, a).all()
    assert I.is_subset(a, I.hull(a, b)).all() and I.is_subset(b, a | b).all()
    assert I.is_subset(a & b, a).all() and I.is_subset(a & b, b).all()
    assert I.is_subset(I.empty(4), a).all()


def test_bounds_that_are_no_doubles_are_widened_outward():
    """``IntervalArray(Fraction(1, 3))`` was the nearest double alone, which does not hold 1/3: the
    constructor, ``as_interval`` and ``contains`` enclose exact numbers (fractions, decimals,
    integers beyond 2^53, long doubles), and keep doubles as they are."""
    from decimal import Decimal

    cases = [Fraction(1, 3), Fraction(-2, 7), 2**53 + 1, -(2**60) - 3, 2**70 + 1, Decimal("0.1"), 10**400, -(10**400),
             Fraction(1, 10**400)]
    for v in cases:
        for x in (I.IntervalArray(np.array([v], dtype=object)), I.as_interval(np.array([v], dtype=object))):
            exact, lo, hi = Fraction(v), float(x.lo[0]), float(x.hi[0])
            assert lo < hi == math.nextafter(lo, math.inf), (v, x)  # the two neighbours
            assert (lo == -np.inf or Fraction(lo) <= exact) and (hi == np.inf or exact <= Fraction(hi)), (v, x)
    ints = np.array([2**53 + 1, 2**53, -(2**62) - 1, 3], dtype=np.int64)
    x = I.IntervalArray(ints)
    assert all(Fraction(float(a)) <= int(v) <= Fraction(float(b)) for a, b, v in zip(x.lo, x.hi, ints)), x
    assert x.lo[1] == x.hi[1] == 2.0**53 and x.lo[3] == x.hi[3] == 3.0
    third = np.longdouble(1) / np.longdouble(3)
    if np.finfo(np.longdouble).nmant > 52:  # a real long double here
        x = I.IntervalArray(np.array([third]))
        assert x.lo[0] < x.hi[0] and np.longdouble(x.lo[0]) <= third <= np.longdouble(x.hi[0])
    for v in (0.1, np.float32(0.1), 7, -0.0):  # doubles (and what converts exactly) stay points
        x = I.IntervalArray(v)
        assert x.lo == x.hi == float(v)
    assert I.contains(I.IntervalArray(float(Fraction(1, 3)), float(np.nextafter(1 / 3, 1))), Fraction(1, 3))
    assert not I.contains(I.IntervalArray(float(Fraction(1, 3))), Fraction(1, 3))
    for bad in (1j, np.array([1 + 2j]), np.datetime64("2020-01-01"), np.array([1], dtype="m8[s]")):
        with pytest.raises(TypeError, match="interval bounds must be real numbers"):
            I.IntervalArray(bad)


def test_integers_beyond_2_53_mixed_with_floats_in_a_list_are_widened():
    """numpy reads ``[2**53 + 1, 0.5]`` as floats (2^53 + 1 rounded to 2^53) before the bounds are
    seen: the interval was the point 2^53 and missed the exact value (the hunt of session 16)."""
    import collections
    from fractions import Fraction

    n = 2**53 + 1
    for given in ([n, 0.5], (0.5, n), [[n], [0.25]], [np.int64(2**60 + 1), 0.5], collections.deque([n, 0.5])):
        a = I.interval(given)
        exact = [Fraction(int(x)) if isinstance(x, (int, np.integer)) else Fraction(x) for x in np.ravel(np.asarray(given, dtype=object))]
        assert all(Fraction(lo) <= x <= Fraction(hi) for lo, hi, x in zip(a.lo.ravel(), a.hi.ravel(), exact)), given
    assert I.contains(I.interval(2.0**53), [n, 0.5]).tolist() == [False, False]
    s = I.interval(2.0**53) + [n, 0.0]
    assert Fraction(s.lo[0]) <= 2**54 + 1 <= Fraction(s.hi[0])
    with pytest.raises(TypeError, match="interval bounds must be real numbers"):
        I.interval([True, 0.5])


@pytest.mark.parametrize("backend", BACKENDS)
def test_atan2_on_the_pair_that_ended_the_process(backend):
    """Regression (a random guarantee audit): CORE-MATH's atan2 in crival 0.2.1 printed "Unexpected
    worst-case found" and ended the process, exit status 1 and no exception, on this pair (a
    localize of 15 collinear robots with the reference engine died with it). Run in a process of
    its own: a relapse would end the test run."""
    import subprocess
    import sys

    code = ("import numpy as np; from fuzzloc import _kernels as K; "
            f"b = K.{'crival' if backend.name == 'crival' else 'numpy'}_backend; "
            "y = float.fromhex('0x1.8000000000003p-49'); x = float.fromhex('0x1.0000000000003p+2'); "
            "lo, hi = b.atan2(np.array([y]), np.array([y]), np.array([x]), np.array([x])); "
            "print(repr(float(lo[0])), repr(float(hi[0])))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    lo, hi = (float(v) for v in run.stdout.split())
    with mpmath.workdps(60):
        exact = mpmath.atan2(mpmath.mpf(float.fromhex("0x1.8000000000003p-49")), mpmath.mpf(float.fromhex("0x1.0000000000003p+2")))
        assert mpmath.mpf(lo) <= exact <= mpmath.mpf(hi) and hi - lo < 1e-29
