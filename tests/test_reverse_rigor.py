"""Rigor of the backward projections of fuzzloc.reverse, under both kernel backends.

For every projection of ``z = f(x, y)``:

* completeness: exact points x in X, y in Y (Fractions, 350-bit mpmath numbers, or floats)
  with f(x, y) in Z are kept in the contracted X', Y' (Z is either built around the exactly
  computed f(x, y), rounded outward and widened at random, or drawn independently);
* contraction: X' ⊆ X and Y' ⊆ Y;
* tightness where the exact answer is known.

The ``interval_backend`` fixture (conftest.py) runs each test once per kernel backend.
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fuzzloc import intervals as I
from fuzzloc import reverse as R
from fuzzloc._kernels import PI_HI, PI_LO

from _exact import periodic_hull, hull_of, INF, MAXF, MP, NAN, TINY, budget, hp, mpf, nudge, rd, ru  # noqa: E402

SETTINGS = budget(200)
PROJ = budget(150)
FEW = budget(120)

pytestmark = pytest.mark.usefixtures("interval_backend")


# ---------------------------------------------------------------- helpers


def ia(ivs):
    return I.IntervalArray(np.array([a for a, _ in ivs], dtype=float), np.array([b for _, b in ivs], dtype=float))


def elem(x, i):
    return float(np.ravel(x.lo)[i]), float(np.ravel(x.hi)[i])


def empty(iv):
    return math.isnan(iv[0]) and math.isnan(iv[1])


def check_canonical(iv, what):
    lo, hi = iv
    if math.isnan(lo) or math.isnan(hi):
        assert math.isnan(lo) and math.isnan(hi), f"{what}: half-empty {iv}"
    else:
        assert lo <= hi and lo != INF and hi != -INF, f"{what}: not an interval {iv}"


def check_subset(new, old, what):
    check_canonical(new, what)
    if empty(new):
        return
    assert not empty(old), f"{what}: {new} out of the empty set"
    assert old[0] <= new[0] and new[1] <= old[1], f"{what}: {new} is not inside {old}"


def check_member(iv, v, what):
    assert not empty(iv), f"{what}: the point {v} was removed (empty result)"
    assert iv[0] <= v <= iv[1], f"{what}: the point {mpmath.nstr(mpf(v), 20)} was removed: {iv}"


def inside(v, iv):
    return not empty(iv) and iv[0] <= v <= iv[1]


# ---------------------------------------------------------------- strategies

SPECIAL = [0.0, -0.0, TINY, -TINY, 1e-300, -1e-300, 0.5, 1.0, -1.0, 2.0, -3.0, 1e300, -1e300, MAXF, -MAXF,
           math.pi, -math.pi, 1e6, 700.0, -700.0]

floats = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.floats(-10.0, 10.0),
    st.floats(-1e6, 1e6),
    st.sampled_from(SPECIAL),
    st.floats(-1e-300, 1e-300),
)


def widths():
    return st.one_of(
        st.just(0.0),
        st.integers(1, 4).map(lambda k: -k),  # k ulps, marked negative
        st.floats(0.0, 1e-8),
        st.floats(0.0, 10.0),
        st.floats(0.0, 1e6),
        st.just(INF),
    )


def _extend(v, w, down):
    """A double beyond v (v a double) by w (w < 0: -w ulps), outward."""
    if w < 0:
        return nudge(v, int(w) if down else -int(w))
    if w == INF:
        return -INF if down else INF
    return min(v, v - w) if down else max(v, v + w)  # rounding to nearest is monotone


def around(v, wl, wh):
    """An interval of doubles containing the exact number v (float, Fraction or mpf)."""
    return _extend(rd(v), wl, True), _extend(ru(v), wh, False)


def intervals(f=floats):
    return st.one_of(
        f.map(lambda a: (a, a)),
        st.tuples(f, f).map(lambda t: (min(t), max(t))),
        st.tuples(f, widths(), widths()).map(lambda t: around(t[0], t[1], t[2])),
        st.tuples(st.sampled_from([0.0, -0.0]), st.floats(0.0, 100.0)).map(lambda t: (t[0], t[1])),
        st.tuples(st.floats(0.0, 100.0), st.sampled_from([0.0, -0.0])).map(lambda t: (-t[0], t[1])),
        f.map(lambda a: (-INF, a)),
        f.map(lambda a: (a, INF)),
        st.just((-INF, INF)),
        st.just((NAN, NAN)),
    )


INTERVALS = intervals()
WIDTHS = widths()
RANDOMS = st.randoms(use_true_random=False)


def points(lo, hi, rnd, n=2):
    """Exact points of [lo, hi] as Fractions."""
    if math.isnan(lo):
        return []
    pts = []
    if math.isfinite(lo):
        pts.append(Fraction(lo))
    if math.isfinite(hi):
        pts.append(Fraction(hi))
    if math.isfinite(lo) and math.isfinite(hi):
        L, H = Fraction(lo), Fraction(hi)
        pts.append((L + H) / 2)
        pts += [L + Fraction(rnd.getrandbits(53), 2**53) * (H - L) for _ in range(n)]
    else:
        for _ in range(n):
            far = Fraction(2) ** rnd.randint(-30, 1030) * (1 + Fraction(rnd.getrandbits(10), 2**10))
            if math.isfinite(lo):
                pts.append(Fraction(lo) + far)
            elif math.isfinite(hi):
                pts.append(Fraction(hi) - far)
            else:
                pts.append(far if rnd.random() < 0.5 else -far)
    return pts


def z_around(data, v):
    """Z: the exact value v rounded outward, widened at random (or an independent interval)."""
    if data.draw(st.integers(0, 5), label="independent Z") == 0:
        return data.draw(INTERVALS, label="Z")
    return around(v, data.draw(WIDTHS, label="wl"), data.draw(WIDTHS, label="wh"))


# ---------------------------------------------------------------- exact maps

BINARY = {
    "bwd_add": (lambda x, y: x + y, R.bwd_add),
    "bwd_sub": (lambda x, y: x - y, R.bwd_sub),
    "bwd_mul": (lambda x, y: x * y, R.bwd_mul),
    "bwd_div": (lambda x, y: x / y if y != 0 else None, R.bwd_div),
    "bwd_minimum": (lambda x, y: min(x, y), R.bwd_minimum),
    "bwd_maximum": (lambda x, y: max(x, y), R.bwd_maximum),
}

UNARY = {
    "bwd_neg": (lambda x: -x, R.bwd_neg, False),
    "bwd_sqr": (lambda x: x * x, R.bwd_sqr, False),
    "bwd_abs": (lambda x: abs(x), R.bwd_abs, False),
    "bwd_sqrt": (lambda p: MP.sqrt(p) if p >= 0 else None, R.bwd_sqrt, True),
    "bwd_exp": (lambda p: MP.exp(p), R.bwd_exp, True),
    "bwd_log": (lambda p: MP.log(p) if p > 0 else None, R.bwd_log, True),
}


# ---------------------------------------------------------------- exact hulls, for tightness


def _ext(v):
    """A double as an exact extended real: Fraction, or the float +-inf."""
    return v if math.isinf(v) else Fraction(v)


def _mp_ext(v):
    return v if isinstance(v, float) else mpf(v)


def _preimage(name, zl, zh):
    """{x : f(x) in [zl, zh]} as a list of closed intervals (bounds: Fraction, mpf or +-inf)."""
    if math.isnan(zl):
        return []
    if name == "bwd_neg":
        return [(-_ext(zh), -_ext(zl))]
    if name in ("bwd_abs", "bwd_sqr", "bwd_sqrt") and zh < 0:
        return []
    zl0 = max(_ext(zl), Fraction(0))
    if name == "bwd_abs":
        return [(zl0, _ext(zh)), (-_ext(zh), -zl0)]
    if name == "bwd_sqrt":
        return [(zl0 * zl0, _ext(zh) * _ext(zh) if zh != INF else INF)]
    if name == "bwd_sqr":
        r_lo, r_hi = MP.sqrt(mpf(zl0)), (MP.sqrt(mpf(zh)) if zh != INF else INF)
        return [(r_lo, r_hi), (-r_hi, -r_lo)]
    if name == "bwd_exp":
        if zh <= 0:
            return []
        return [(MP.log(mpf(zl)) if zl > 0 else -INF, MP.log(mpf(zh)) if zh != INF else INF)]
    if name == "bwd_log":
        return [(MP.exp(mpf(zl)) if zl != -INF else Fraction(0), MP.exp(mpf(zh)) if zh != INF else INF)]
    raise AssertionError(name)


def _hull_in(X, sets, rel=0.0, absolute=0.0):
    """The hull of X ∩ ⋃ sets, each set widened by rel (relative) and absolute; None if empty."""
    if math.isnan(X[0]):
        return None
    parts = []
    for lo, hi in sets:
        if rel or absolute:
            lo = lo if isinstance(lo, float) else mpf(lo) - abs(mpf(lo)) * rel - absolute
            hi = hi if isinstance(hi, float) else mpf(hi) + abs(mpf(hi)) * rel + absolute
        a = X[0] if lo <= X[0] else lo  # max(X.lo, lo), exactly
        b = X[1] if hi >= X[1] else hi
        if a <= b:
            parts.append((a, b))
    if not parts:
        return None
    return min((p[0] for p in parts), key=_mp_ext), max((p[1] for p in parts), key=_mp_ext)


def _as_double(v, down, ulps):
    """v rounded outward to a double, then moved ulps further (past MAXF: to infinity)."""
    if isinstance(v, float):
        return v
    return nudge(rd(v), -ulps) if down else nudge(ru(v), ulps)


def check_tight(out, narrow, wide, what, ulps=4):
    """narrow ⊆ out ⊆ wide (as doubles, give or take ulps): out holds the exact hull and
    exceeds it by rounding at most."""
    if narrow is not None:
        assert not empty(out), f"{what}: empty, but the exact hull is {narrow}"
        assert out[0] <= narrow[0] and narrow[1] <= out[1], f"{what}: misses part of the exact hull {narrow}"
    if wide is None:
        # Past the largest double the tightest enclosure of a real is [MAXF, inf] (or
        # [-inf, -MAXF]): a result there is as tight as doubles allow.
        overflow = not empty(out) and (out[0] >= MAXF or out[1] <= -MAXF)
        assert empty(out) or overflow, f"{what}: not empty, but no x qualifies"
    elif not empty(out):
        lo, hi = _as_double(wide[0], True, ulps), _as_double(wide[1], False, ulps)
        assert lo <= out[0] and out[1] <= hi, f"{what}: wider than the exact hull {narrow}"


_REL = 2.0**-46  # 64 ulps: the outward rounding of a few elementary operations
_ABS = 1e-300  # numpy's outward steps below the smallest normal


def _add_sub_hulls(name, Z, X, Y, X2):
    """Exact (X', Y') hulls of bwd_add / bwd_sub, Y' computed from the returned X2."""
    (zl, zh), (yl, yh) = (_ext(v) for v in Z), (_ext(v) for v in Y)

    def s(a, b):  # a + b on extended reals (never inf - inf here)
        return a + b

    if name == "bwd_add":  # x in Z - Y, then y in Z - X'
        xs = [(s(zl, -yh), s(zh, -yl))]
        ys = lambda xl, xh: [(s(zl, -xh), s(zh, -xl))]  # noqa: E731
    else:  # z = x - y: x in Z + Y, then y in X' - Z
        xs = [(s(zl, yl), s(zh, yh))]
        ys = lambda xl, xh: [(s(xl, -zh), s(xh, -zl))]  # noqa: E731
    return xs, (ys(*(_ext(v) for v in X2)) if not empty(X2) else [])


@pytest.mark.parametrize("name", sorted(BINARY))
@PROJ
@given(data=st.data())
def test_binary_projection_complete_and_contracting(name, data):
    f, bwd = BINARY[name]
    n = data.draw(st.integers(1, 3), label="n")
    rnd = data.draw(RANDOMS)
    X, Y, Z, chosen = [], [], [], []
    for _ in range(n):
        xi, yi = data.draw(INTERVALS, label="X"), data.draw(INTERVALS, label="Y")
        px, py = points(*xi, rnd), points(*yi, rnd)
        point, zi = None, data.draw(INTERVALS, label="Z")
        if px and py:
            x, y = rnd.choice(px), rnd.choice(py)
            z = f(x, y)
            if z is not None:
                point, zi = (x, y), z_around(data, z)
        X.append(xi)
        Y.append(yi)
        Z.append(zi)
        chosen.append(point)
    x2, y2 = bwd(ia(Z), ia(X), ia(Y))
    assert x2.shape == (n,) and y2.shape == (n,)
    for i in range(n):
        what = f"{name}(Z={Z[i]}, X={X[i]}, Y={Y[i]}) = ({elem(x2, i)}, {elem(y2, i)})"
        check_subset(elem(x2, i), X[i], what)
        check_subset(elem(y2, i), Y[i], what)
        cands = [chosen[i]] if chosen[i] else []
        cands += [(p, q) for p in points(*X[i], rnd, 1) for q in points(*Y[i], rnd, 1)]
        for x, y in cands:
            z = f(x, y)
            if z is not None and inside(z, Z[i]):
                check_member(elem(x2, i), x, what + f" at x={x}, y={y}")
                check_member(elem(y2, i), y, what + f" at x={x}, y={y}")
        if name in ("bwd_add", "bwd_sub") and not (empty(Z[i]) or empty(Y[i])):
            xs, ys = _add_sub_hulls(name, Z[i], X[i], Y[i], elem(x2, i))
            check_tight(elem(x2, i), _hull_in(X[i], xs), _hull_in(X[i], xs, 2.0**-50, _ABS), what + " (x)")
            if not empty(elem(x2, i)):
                check_tight(elem(y2, i), _hull_in(Y[i], ys), _hull_in(Y[i], ys, 2.0**-50, _ABS), what + " (y)")


@pytest.mark.parametrize("name", sorted(UNARY))
@PROJ
@given(data=st.data())
def test_unary_projection_complete_and_contracting(name, data):
    f, bwd, on_mp = UNARY[name]
    n = data.draw(st.integers(1, 3), label="n")
    rnd = data.draw(RANDOMS)
    X, Z, chosen = [], [], []
    for _ in range(n):
        xi = data.draw(INTERVALS, label="X")
        px = [mpf(p) for p in points(*xi, rnd)] if on_mp else points(*xi, rnd)
        point, zi = None, data.draw(INTERVALS, label="Z")
        if px:
            x = rnd.choice(px)
            z = hp(lambda: f(x))
            if z is not None:
                point, zi = x, z_around(data, z)
        X.append(xi)
        Z.append(zi)
        chosen.append(point)
    x2 = bwd(ia(Z), ia(X))
    assert x2.shape == (n,)
    for i in range(n):
        what = f"{name}(Z={Z[i]}, X={X[i]}) = {elem(x2, i)}"
        check_subset(elem(x2, i), X[i], what)
        cands = [chosen[i]] if chosen[i] is not None else []
        cands += [mpf(p) if on_mp else p for p in points(*X[i], rnd, 1)]
        for x in cands:
            z = hp(lambda: f(x))
            if z is not None and inside(z, Z[i]):
                check_member(elem(x2, i), x, what + f" at x={x}")
        sets = _preimage(name, *Z[i])
        exact_op = name in ("bwd_neg", "bwd_abs")  # exact in floating point: no widening
        rel, absolute = (0.0, 0.0) if exact_op else (_REL, _ABS)
        check_tight(elem(x2, i), _hull_in(X[i], sets), _hull_in(X[i], sets, rel, absolute), what,
                    ulps=0 if exact_op else 4)


@SETTINGS
@given(data=st.data())
def test_mul_rev_complete_and_contracting(data):
    rnd = data.draw(RANDOMS)
    X, Y = data.draw(INTERVALS, label="X"), data.draw(INTERVALS, label="Y")
    px, py = points(*X, rnd), points(*Y, rnd)
    Z = data.draw(INTERVALS, label="Z")
    if px and py:
        x0, y0 = rnd.choice(px), rnd.choice(py)
        Z = z_around(data, x0 * y0)
    out = elem(R.mul_rev(ia([Y]), ia([Z]), ia([X])), 0)
    what = f"mul_rev(Y={Y}, Z={Z}, X={X}) = {out}"
    check_subset(out, X, what)
    for x in px:
        for y in py:
            if inside(x * y, Z):
                check_member(out, x, what + f" at x={x}, y={y}")


# ---------------------------------------------------------------- periodic: hull_in_periodic, bwd_sin, bwd_cos


def _tol(xl, xh):
    mag = max([8.0] + [abs(v) for v in (xl, xh) if math.isfinite(v)])
    return 64 * math.ulp(mag) + 1e-14


def _periodic_hulls(X, branches):
    """(narrow, wide): the exact hull of X ∩ family, and the one of X ∩ (family widened by a
    few ulps of the magnitude: the outward rounding the projections may add)."""
    tol = _tol(*X)
    narrow = hull_of([periodic_hull(X[0], X[1], p, q) for p, q in branches])
    wide = hull_of([periodic_hull(X[0], X[1], p - tol, q + tol) for p, q in branches])
    return narrow, wide


def _check_periodic_hull(out, X, hulls, what):
    """narrow ⊆ out ⊆ wide (and out ⊆ X)."""
    narrow, wide = hulls
    check_subset(out, X, what)
    if narrow is not None:
        lo, hi = narrow
        assert not empty(out), f"{what}: empty, exact hull [{mpmath.nstr(lo, 17)}, {mpmath.nstr(hi, 17)}]"
        assert out[0] <= lo and hi <= out[1], (
            f"{what}: misses the exact hull [{mpmath.nstr(lo, 20)}, {mpmath.nstr(hi, 20)}]"
        )
    if wide is None:
        assert empty(out), f"{what}: nonempty, but X does not meet the family"
    elif not empty(out):
        lo, hi = wide
        assert lo <= out[0] and out[1] <= hi, (
            f"{what}: not tight, the exact hull is [{mpmath.nstr(narrow[0], 20)}, {mpmath.nstr(narrow[1], 20)}]"
            if narrow is not None
            else f"{what}: not tight, X hardly meets the family"
        )


positions = st.one_of(st.floats(-1e4, 1e4), st.floats(-20.0, 20.0), st.sampled_from([0.0, -0.0, math.pi, -math.pi]))
periodic_widths = st.one_of(
    st.just(0.0), st.floats(0.0, 1e-6), st.floats(0.0, 50.0), st.integers(1, 3).map(lambda k: -k)
)


def periodic_x():
    def build(t):
        lo, w = t
        hi = nudge(lo, -int(w)) if w < 0 else lo + w
        return lo, hi

    return st.one_of(
        st.tuples(positions, periodic_widths).map(build),
        st.tuples(st.floats(-1e12, 1e12), periodic_widths).map(build),
        positions.map(lambda a: (-INF, a)),
        positions.map(lambda a: (a, INF)),
        st.just((-INF, INF)),
        st.just((NAN, NAN)),
        st.sampled_from([(2.0**41, 2.0**41 + 10), (-1e300, 1e300)]),
    )


@FEW
@given(X=periodic_x(), p=st.floats(-4.0, 4.0), w=st.one_of(st.floats(0.0, 7.0), st.just(0.0), st.floats(6.2, 6.3)),
       data=st.data())
def test_hull_in_periodic(X, p, w, data):
    q = p + w
    out = elem(R.hull_in_periodic(ia([X]), np.array([p]), np.array([q])), 0)
    what = f"hull_in_periodic(X={X}, p={p!r}, q={q!r}) = {out}"
    if math.isnan(X[0]):
        assert empty(out), what
        return
    if mpf(q) - mpf(p) >= 2 * MP.pi:
        assert out == X, what  # the family covers the line
        return
    if max([abs(v) for v in X if math.isfinite(v)] + [0.0]) > 2.0**40:
        check_subset(out, X, what)  # beyond 2**40 no contraction is promised, only enclosure
        return
    _check_periodic_hull(out, X, _periodic_hulls(X, [(mpf(p), mpf(q))]), what)
    # A point of the family inside X is kept.
    k = data.draw(st.integers(-2000, 2000))
    t = mpf(p) + (mpf(q) - mpf(p)) * mpf(data.draw(st.floats(0.0, 1.0))) + k * 2 * MP.pi
    if X[0] <= t <= X[1]:
        check_member(out, t, what)
    # An empty family, and p > q, give the empty set.
    assert empty(elem(R.hull_in_periodic(ia([X]), np.array([NAN]), np.array([q])), 0))
    if q > p:
        assert empty(elem(R.hull_in_periodic(ia([X]), np.array([q]), np.array([p])), 0))


def _sin_branches(zl, zh):
    zl, zh = max(mpf(zl), -1), min(mpf(zh), 1)
    return [(MP.asin(zl), MP.asin(zh)), (MP.pi - MP.asin(zh), MP.pi - MP.asin(zl))]


def _cos_branches(zl, zh):
    zl, zh = max(mpf(zl), -1), min(mpf(zh), 1)
    return [(MP.acos(zh), MP.acos(zl)), (-MP.acos(zl), -MP.acos(zh))]


PERIODIC = {
    "bwd_sin": (MP.sin, R.bwd_sin, _sin_branches),
    "bwd_cos": (MP.cos, R.bwd_cos, _cos_branches),
}


@pytest.mark.parametrize("name", sorted(PERIODIC))
@SETTINGS
@given(X=periodic_x(), data=st.data())
def test_bwd_sin_cos(name, X, data):
    f, bwd, branches = PERIODIC[name]
    rnd = data.draw(RANDOMS)
    pts = [mpf(t) for t in points(*X, rnd, 3)]
    x0 = None
    if pts and data.draw(st.booleans(), label="Z around f(x)"):
        x0 = rnd.choice(pts)
        zl, zh = around(hp(lambda: f(x0)), data.draw(WIDTHS), data.draw(WIDTHS))
        zl, zh = max(zl, -1.5), min(zh, 1.5)
    else:
        zl, zh = sorted((data.draw(st.floats(-1.5, 1.5)), data.draw(st.floats(-1.5, 1.5))))
    out = elem(bwd(ia([(zl, zh)]), ia([X])), 0)
    what = f"{name}(Z=[{zl!r}, {zh!r}], X={X}) = {out}"
    check_subset(out, X, what)
    for x in ([x0] if x0 is not None else []) + pts:
        if zl <= hp(lambda: f(x)) <= zh:
            check_member(out, x, what + f" at x={mpmath.nstr(x, 20)}")
    if math.isnan(X[0]) or zh < -1 or zl > 1:
        assert empty(out), what
        return
    finite = [abs(v) for v in X if math.isfinite(v)]
    if finite and max(finite) > 2.0**40:
        return
    _check_periodic_hull(out, X, _periodic_hulls(X, branches(zl, zh)), what)


def test_bwd_sin_cos_known_hulls():
    # sin x in [0.5, 0.6] on [-10, 10]: from -10 (the branch [pi - asin 0.6, pi - asin 0.5] - 4 pi
    # holds it) to 3 pi - asin(0.5) = 17 pi / 6.
    out = elem(R.bwd_sin(I.interval(0.5, 0.6), I.interval(-10.0, 10.0)), 0)
    assert out[0] == -10.0
    exact_hi = MP.pi - MP.asin(0.5) + 2 * MP.pi
    assert exact_hi <= out[1] <= exact_hi + 1e-12, out
    assert abs(out[1] - 8.901179185171081) < 1e-12
    # cos x = 1 on [-1, 7]: x in {0, 2 pi}.
    out = elem(R.bwd_cos(I.interval(1.0), I.interval(-1.0, 7.0)), 0)
    assert out[0] <= 0 and 2 * MP.pi <= out[1] and out[0] > -1e-7 and out[1] < 2 * math.pi + 1e-7, out
    # sin x = 0 on [0.5, 3.5]: only pi.
    out = elem(R.bwd_sin(I.interval(0.0), I.interval(0.5, 3.5)), 0)
    assert out[0] <= MP.pi <= out[1] and out[1] - out[0] < 1e-12, out
    # No solution: sin x in [0.5, 0.6] on [-0.3, 0.3]; |sin| > 1.
    assert empty(elem(R.bwd_sin(I.interval(0.5, 0.6), I.interval(-0.3, 0.3)), 0))
    assert empty(elem(R.bwd_cos(I.interval(1.5, 2.0), I.interval(-10.0, 10.0)), 0))
    # Z covering [-1, 1]: X unchanged; unbounded X stays unbounded on the side of no bound.
    assert elem(R.bwd_sin(I.interval(-1.0, 1.0), I.interval(-3.0, 40.0)), 0) == (-3.0, 40.0)
    out = elem(R.bwd_cos(I.interval(-1.0, -1.0), I.interval(-INF, 1.0)), 0)
    assert out[0] == -INF and -MP.pi <= out[1] <= -MP.pi + 1e-12, out


# ---------------------------------------------------------------- atan2


def _axis_float():
    return st.one_of(
        st.floats(-10.0, 10.0),
        st.sampled_from([0.0, -0.0, 1.0, -1.0, TINY, -TINY, 1e-300, -1e-300, 1e300, -1e300]),
        st.floats(-1e6, 1e6),
        st.floats(allow_nan=False, allow_infinity=False),
    )


AXIS_FLOATS = _axis_float()


@SETTINGS
@given(data=st.data())
def test_bwd_atan2_complete_and_contracting(data):
    rnd = data.draw(RANDOMS)
    n = data.draw(st.integers(1, 3), label="n")
    Y, X, Z, chosen = [], [], [], []
    for _ in range(n):
        point = None
        if data.draw(st.booleans(), label="point first"):
            x, y = data.draw(AXIS_FLOATS, label="x"), data.draw(AXIS_FLOATS, label="y")
            if data.draw(st.integers(0, 3), label="near the cut") == 0:
                # On or just around the negative x axis: angles near +-pi.
                x = -abs(x) or -1.0
                y = data.draw(st.sampled_from([0.0, -0.0, TINY, -TINY, 1e-300, -1e-300, 1e-17, -1e-17]))
            if x == 0 and y == 0:
                y = 1e-3
            xi = around(x, data.draw(WIDTHS), data.draw(WIDTHS))
            yi = around(y, data.draw(WIDTHS), data.draw(WIDTHS))
            point = (Fraction(x), Fraction(y))
        else:
            xi, yi = data.draw(INTERVALS, label="X"), data.draw(INTERVALS, label="Y")
            px, py = points(*xi, rnd), points(*yi, rnd)
            if px and py:
                point = (rnd.choice(px), rnd.choice(py))
                if point == (0, 0):
                    point = None
        if point is None:
            zi = data.draw(INTERVALS, label="Z")
        else:
            zi = z_around(data, hp(lambda: MP.atan2(mpf(point[1]), mpf(point[0]))))
        X.append(xi)
        Y.append(yi)
        Z.append(zi)
        chosen.append(point)
    y2, x2 = R.bwd_atan2(ia(Z), ia(Y), ia(X))
    assert y2.shape == (n,) and x2.shape == (n,)
    for i in range(n):
        what = f"bwd_atan2(Z={Z[i]}, Y={Y[i]}, X={X[i]}) = (y' {elem(y2, i)}, x' {elem(x2, i)})"
        check_subset(elem(y2, i), Y[i], what)
        check_subset(elem(x2, i), X[i], what)
        cands = [chosen[i]] if chosen[i] else []
        cands += [(p, q) for p in points(*X[i], rnd, 1) for q in points(*Y[i], rnd, 1)]
        for x, y in cands:
            if x == 0 and y == 0:
                continue
            if inside(hp(lambda: MP.atan2(mpf(y), mpf(x))), Z[i]):
                check_member(elem(y2, i), y, what + f" at (x, y) = ({x}, {y})")
                check_member(elem(x2, i), x, what + f" at (x, y) = ({x}, {y})")


def test_bwd_atan2_known_cases():
    q = float(MP.pi / 4)
    # Angle pi/4 on the box [2, 3] x [0, 10]: y = x.
    y2, x2 = R.bwd_atan2(I.interval(nudge(q, -1), nudge(q, 1)), I.interval(0.0, 10.0), I.interval(2.0, 3.0))
    assert abs(float(y2.lo) - 2) < 1e-12 and abs(float(y2.hi) - 3) < 1e-12, (y2, x2)
    assert (float(x2.lo), float(x2.hi)) == (2.0, 3.0)
    # Angle pi (the negative x axis) on a box crossing it: y = 0, x < 0.
    y2, x2 = R.bwd_atan2(I.interval(PI_LO, PI_HI), I.interval(-1.0, 1.0), I.interval(-2.0, 2.0))
    assert float(y2.lo) <= 0 <= float(y2.hi) and float(y2.hi) - float(y2.lo) < 1e-12, y2
    assert float(x2.lo) == -2.0 and float(x2.hi) >= 0 and float(x2.hi) < 1e-12, x2
    # Angles in [pi/2 - 0.1, pi/2 + 0.1] need y > 0: Y = [-1, 1] becomes [0, 1].
    y2, x2 = R.bwd_atan2(I.interval(math.pi / 2 - 0.1, math.pi / 2 + 0.1), I.interval(-1.0, 1.0), I.interval(-1.0, 1.0))
    assert float(y2.lo) <= 0 and float(y2.lo) > -1e-12 and float(y2.hi) == 1.0, y2
    assert abs(float(x2.hi) - math.tan(0.1)) < 1e-9 and abs(float(x2.lo) + math.tan(0.1)) < 1e-9, x2
    # The whole circle keeps the box; no angle in Z keeps nothing.
    y2, x2 = R.bwd_atan2(I.interval(-4.0, 4.0), I.interval(-1.0, 2.0), I.interval(-3.0, 5.0))
    assert (float(y2.lo), float(y2.hi), float(x2.lo), float(x2.hi)) == (-1.0, 2.0, -3.0, 5.0)
    y2, x2 = R.bwd_atan2(I.interval(0.1, 0.2), I.interval(1.0, 2.0), I.interval(-3.0, -1.0))
    assert y2.is_empty() and x2.is_empty()


# ---------------------------------------------------------------- exact answers


def test_known_projections():
    def pair(r):
        return [(float(a.lo), float(a.hi)) for a in r]

    # z = x + y with degenerate z and x: y = 2 (within 1 ulp).
    x2, y2 = R.bwd_add(I.interval(3.0), I.interval(1.0), I.entire())
    assert (float(x2.lo), float(x2.hi)) == (1.0, 1.0)
    assert float(y2.lo) <= 2.0 <= float(y2.hi) and float(y2.hi) - float(y2.lo) <= 2 * math.ulp(2.0)
    x2, y2 = R.bwd_sub(I.interval(3.0), I.entire(), I.interval(1.0))
    assert float(x2.lo) <= 4.0 <= float(x2.hi) and float(x2.hi) - float(x2.lo) <= 2 * math.ulp(4.0)
    x2, y2 = R.bwd_add(I.interval(0.0, 1.0), I.interval(5.0, 6.0), I.interval(-10.0, 10.0))
    assert (float(x2.lo), float(x2.hi)) == (5.0, 6.0)
    assert -6.0 - 1e-12 <= float(y2.lo) <= -6.0 and -4.0 <= float(y2.hi) <= -4.0 + 1e-12
    # z = x y: y = 1 gives x in Z; y straddling 0 with 0 in Z keeps X; the gap of Z / Y is dropped.
    x2, _ = R.bwd_mul(I.interval(1.0, 2.0), I.entire(), I.interval(1.0))
    assert 1.0 - 1e-15 <= float(x2.lo) <= 1.0 and 2.0 <= float(x2.hi) <= 2.0 + 1e-15
    x2, _ = R.bwd_mul(I.interval(-1.0, 1.0), I.interval(-5.0, 5.0), I.interval(-1.0, 1.0))
    assert (float(x2.lo), float(x2.hi)) == (-5.0, 5.0)
    x2, _ = R.bwd_mul(I.interval(1.0, 2.0), I.interval(0.5, 5.0), I.interval(-1.0, 1.0))
    assert 1.0 - 1e-15 <= float(x2.lo) <= 1.0 and float(x2.hi) == 5.0, x2
    # [0.5, 5] ∩ ([1, 2] / [-1, 1]): [1, 5] (the negative branch is empty in X).
    assert mul_rev_pair(I.interval(-1.0, 1.0), I.interval(1.0, 2.0), I.interval(-0.5, 0.5)) is None
    # z = x / y
    x2, y2 = R.bwd_div(I.interval(2.0), I.interval(-INF, INF), I.interval(3.0))
    assert float(x2.lo) <= 6.0 <= float(x2.hi) and float(x2.hi) - float(x2.lo) < 1e-14
    # z = x**2, sqrt, exp, log, abs, neg
    for x, want in (((-10.0, 10.0), (-3.0, 3.0)), ((0.0, 10.0), (2.0, 3.0)), ((-10.0, -2.5), (-3.0, -2.5)),
                    ((-1.0, 1.0), None)):
        r = R.bwd_sqr(I.interval(4.0, 9.0), I.interval(*x))
        if want is None:
            assert r.is_empty()
        else:
            assert float(r.lo) <= want[0] and want[1] <= float(r.hi)
            assert abs(float(r.lo) - want[0]) < 1e-14 and abs(float(r.hi) - want[1]) < 1e-14
    r = R.bwd_sqrt(I.interval(2.0, 3.0), I.entire())
    assert float(r.lo) <= 4.0 and 9.0 <= float(r.hi) and float(r.lo) > 4 - 1e-14 and float(r.hi) < 9 + 1e-14
    assert R.bwd_sqrt(I.interval(-2.0, -1.0), I.entire()).is_empty()
    r = R.bwd_exp(I.interval(1.0, math.e), I.entire())
    assert float(r.lo) <= 0 and 1 <= float(r.hi) and float(r.lo) > -1e-14 and float(r.hi) < 1 + 1e-14
    assert R.bwd_exp(I.interval(-2.0, 0.0), I.entire()).is_empty()
    r = R.bwd_log(I.interval(0.0, 1.0), I.entire())
    assert float(r.lo) <= 1 and math.e <= float(r.hi) and float(r.lo) > 1 - 1e-14 and float(r.hi) < math.e + 1e-14
    r = R.bwd_abs(I.interval(1.0, 2.0), I.interval(-5.0, 1.5))
    assert (float(r.lo), float(r.hi)) == (-2.0, 1.5)
    assert R.bwd_abs(I.interval(-2.0, -1.0), I.entire()).is_empty()
    r = R.bwd_neg(I.interval(1.0, 2.0), I.interval(-1.5, 7.0))
    assert (float(r.lo), float(r.hi)) == (-1.5, -1.0)
    # z = min(x, y): y above Z forces x into Z; max symmetrically.
    x2, y2 = R.bwd_minimum(I.interval(1.0, 2.0), I.interval(0.0, 5.0), I.interval(3.0, 4.0))
    assert pair((x2, y2)) == [(1.0, 2.0), (3.0, 4.0)]
    x2, y2 = R.bwd_maximum(I.interval(1.0, 2.0), I.interval(0.0, 5.0), I.interval(-4.0, -3.0))
    assert pair((x2, y2)) == [(1.0, 2.0), (-4.0, -3.0)]
    x2, y2 = R.bwd_minimum(I.interval(1.0, 2.0), I.interval(0.0, 5.0), I.interval(0.0, 5.0))
    assert pair((x2, y2)) == [(1.0, 5.0), (1.0, 5.0)]


def mul_rev_pair(y, z, x):
    r = R.mul_rev(y, z, x)
    return None if bool(r.is_empty()) else (float(r.lo), float(r.hi))


def test_broadcasting_of_projections():
    z = I.interval(np.array([[1.0], [2.0]]), np.array([[2.0], [3.0]]))  # (2, 1)
    x = I.interval(np.array([0.0, -1.0, 0.5]), np.array([3.0, 4.0, 0.7]))  # (3,)
    y = I.interval(0.5, 1.0)  # ()
    for bwd in (R.bwd_add, R.bwd_sub, R.bwd_mul, R.bwd_div, R.bwd_minimum, R.bwd_maximum):
        a, b = bwd(z, x, y)
        # (a projection may return an argument of a smaller shape that broadcasts)
        a, b = a.broadcast_to((2, 3)), b.broadcast_to((2, 3))
        # Each element is the projection of its own scalars.
        for i in range(2):
            for j in range(3):
                a1, b1 = bwd(z[i, 0], x[j], y)
                assert (a1 == a[i, j]) and (b1 == b[i, j]), bwd.__name__
    yy, xx = R.bwd_atan2(z, x, y)
    assert yy.shape == (2, 3) and xx.shape == (2, 3)
    assert R.bwd_sin(z * 0.25, x).shape == (2, 3) and R.bwd_cos(z * 0.25, x).shape == (2, 3)
