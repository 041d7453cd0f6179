"""Tests of fuzzloc.fuzzy: fuzzy numbers, their r-cuts (paper Section 2), fuzzy arrays."""

import math
import pickle
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from fuzzloc import intervals as iv
from fuzzloc.fuzzy import (
    INCLUSION_LEVELS,
    CutsFN,
    FuzzyArray,
    FuzzyIntersection,
    FuzzyNumberError,
    FuzzyUnion,
    GaussianFN,
    LevelError,
    TriangularFN,
    crisp,
    from_cuts,
    gfn,
    hypograph,
    hypograph_polygon,
    includes,
    interval_fn,
    intersection,
    is_included,
    is_subset,
    tfn,
    trap,
    union,
)
from fuzzloc.intervals import IntervalArray

mpmath.iv.prec = 200
SETTINGS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# ---------------------------------------------------------------- strategies

coord = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
spread = st.one_of(st.just(0.0), st.floats(1e-6, 1e4))
# Levels in [0, 1] with the edge cases drawn often.
level01 = st.one_of(st.sampled_from([0.0, 1.0, 0.2, 0.5, 1 - 2**-53, 2**-1074]), st.floats(0, 1))
level_pos = st.one_of(
    st.sampled_from([1.0, 1e-12, 2**-1074, 1e-300, 1 - 2**-53, 0.2]), st.floats(1e-300, 1.0)
)


@st.composite
def sorted_coords(draw, n):
    xs = sorted(draw(st.lists(coord, min_size=n, max_size=n)))
    # Vertical sides (equal parameters) on purpose, now and then.
    if draw(st.booleans()):
        i = draw(st.integers(0, n - 2))
        xs[i + 1] = xs[i]
    return xs


@st.composite
def cuts_numbers(draw):
    """A random valid from_cuts number: nested cuts at increasing levels ending at 1."""
    k = draw(st.integers(1, 6))
    inner = sorted(set(draw(st.lists(st.floats(0.01, 0.99), min_size=k - 1, max_size=k - 1))))
    levels = inner + [1.0]
    c = draw(coord)
    lo_steps = draw(st.lists(st.floats(0, 10), min_size=len(levels), max_size=len(levels)))
    hi_steps = draw(st.lists(st.floats(0, 10), min_size=len(levels), max_size=len(levels)))
    lo = c - np.cumsum(lo_steps)[::-1]  # non-decreasing, <= c
    hi = c + np.cumsum(hi_steps)[::-1]  # non-increasing, >= c
    return from_cuts(levels, lo, hi)


def numbers_any():
    return st.one_of(
        sorted_coords(3).map(lambda p: tfn(*p)),
        sorted_coords(4).map(lambda p: trap(*p)),
        st.tuples(coord, spread, spread).map(lambda p: gfn(*p)),
        coord.map(crisp),
        sorted_coords(2).map(lambda p: interval_fn(*p)),
        cuts_numbers(),
    )


width = st.one_of(st.just(0.0), st.floats(1e-3, 1e3))
centre = st.floats(-1e3, 1e3)


def conditioned_numbers():
    """Numbers whose slopes are at most 1e3 and bounds at most ~1e4, where float memberships
    at the cut bounds are within 1e-8 of the exact ones."""
    return st.one_of(
        st.tuples(centre, width, width).map(lambda p: tfn(p[0] - p[1], p[0], p[0] + p[2])),
        st.tuples(centre, width, width, width).map(lambda p: trap(p[0] - p[1], p[0], p[0] + p[2], p[0] + p[2] + p[3])),
        st.tuples(centre, width, width).map(lambda p: gfn(*p)),
        centre.map(crisp),
        cuts_numbers(),
    )


def level_grid(number, draw_levels):
    lv = np.array(draw_levels, dtype=float)
    if number.min_level is None:
        lv = lv[lv > 0]
    return np.unique(np.concatenate([lv, [1.0]]))


def encloses(cut, exact_lo, exact_hi):
    """Whether the float interval `cut` contains [exact_lo, exact_hi] (exact rationals)."""
    return Fraction(float(cut.lo)) <= exact_lo and exact_hi <= Fraction(float(cut.hi))


def tight(cut, lo, hi, tol=1e-12):
    """`cut` contains [lo, hi] and is within `tol` of it (any kernel backend)."""
    return bool(cut.lo <= lo and hi <= cut.hi and lo - cut.lo <= tol and cut.hi - hi <= tol)


# ---------------------------------------------------------------- validation


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: tfn(3, 2, 5), "tfn(a, b, c) needs a <= b <= c, got a=3, b=2, c=5"),
        (lambda: tfn(0, 2, 1.5), "tfn(a, b, c) needs a <= b <= c, got a=0, b=2, c=1.5"),
        (lambda: trap(0, 2, 1, 3), "trap(a, b, c, d) needs a <= b <= c <= d, got a=0, b=2, c=1, d=3"),
        (lambda: gfn(0, -1, 2), "gfn(a, s1, s2) needs spreads s1 >= 0 and s2 >= 0, got s1=-1, s2=2"),
        (lambda: tfn(0, math.nan, 1), "tfn(a, b, c) needs finite real numbers, got b=nan"),
        (lambda: tfn(-math.inf, 0, 1), "tfn(a, b, c) needs finite real numbers, got a=-inf"),
        (lambda: gfn(0, math.inf, 1), "gfn(a, s1, s2) needs finite real numbers, got s1=inf"),
        (lambda: crisp(math.nan), "crisp(v) needs finite real numbers, got v=nan"),
        (lambda: tfn("0", 1, 2), "tfn(a, b, c) needs real numbers, got a='0'"),
        (lambda: tfn(np.array([0.0, 1.0]), 1, 2), "tfn(a, b, c) needs real numbers"),
        (lambda: interval_fn(2, 1), "interval_fn(lo, hi) needs lo <= hi"),
        (lambda: interval_fn(math.nan, 1), "interval_fn(lo, hi) needs real numbers (not nan), got lo=nan"),
        (lambda: interval_fn(math.inf, math.inf), "interval_fn(lo, hi) needs lo <= hi, lo < inf and hi > -inf"),
        (lambda: from_cuts([0.5, 0.9], [0, 1], [3, 2]), "levels in (0, 1] ending at 1"),
        (lambda: from_cuts([0.0, 1.0], [0, 1], [3, 2]), "levels in (0, 1] ending at 1, got levels[0]=0"),
        (lambda: from_cuts([0.5, 0.5, 1], [0, 0, 1], [3, 3, 2]), "strictly increasing levels, violated at index 1"),
        (lambda: from_cuts([0.5, 1], [1, 0], [3, 2]), "lo non-decreasing"),
        (lambda: from_cuts([0.5, 1], [0, 1], [2, 3]), "hi non-increasing"),
        (lambda: from_cuts([0.5, 1], [0, 3], [3, 2]), "lo <= hi, got lo=3 > hi=2 at index 1"),
        (lambda: from_cuts([0.5, 1], [0, math.nan], [3, 2]), "not nan, violated at index 1"),
        (lambda: from_cuts([0.5, 1], [0, 1], [3]), "three 1-D arrays of one length"),
    ],
)
def test_validation_messages(make, message):
    with pytest.raises(FuzzyNumberError) as err:
        make()
    assert message in str(err.value)
    assert isinstance(err.value, ValueError)


def test_valid_edge_parameters():
    assert tight(tfn(1, 1, 2).cut(0.5), 1.0, 1.5)  # vertical left side: lo is exactly a
    assert tfn(1, 1, 2).cut(0.5).lo == 1.0 and tfn(1, 2, 2).cut(0.5).hi == 2.0
    assert tight(tfn(1, 2, 2).cut(0.5), 1.5, 2.0)
    assert tfn(2, 2, 2).cut(0.3) == IntervalArray(2.0, 2.0)
    assert gfn(1, 0, 0).cut(0.0) == IntervalArray(1.0, 1.0)  # bounded: level 0 accepted
    assert gfn(1, 0, 2).cut(0.5).lo == 1.0
    assert interval_fn(-math.inf, 3).cut(0.0) == IntervalArray(-np.inf, 3.0)
    assert tfn(np.float32(1), np.int64(2), 3.0).params == (1.0, 2.0, 3.0)


@pytest.mark.parametrize("r", [-0.1, 1.5, math.nan, [0.5, 2.0]])
def test_level_out_of_range(r):
    with pytest.raises(LevelError, match=r"tfn\(0, 1, 2\)\.cut: levels r must lie in \[0, 1\]"):
        tfn(0, 1, 2).cut(r)


@pytest.mark.parametrize("r", [0.0, [0.5, 0.0], -1e-300])
def test_unbounded_level_zero(r):
    with pytest.raises(ValueError, match=r"gfn\(0, 1, 2\)\.cut: levels r must lie in \(0, 1\]"):
        gfn(0, 1, 2).cut(r)
    with pytest.raises(ValueError, match="unbounded"):
        gfn(0, 0, 2).cut(r)


def test_level_not_a_number():
    with pytest.raises(LevelError, match="real numbers"):
        tfn(0, 1, 2).cut("x")


def test_immutable_hashable_picklable():
    a = tfn(-1, 3, 5)
    with pytest.raises(AttributeError):
        a.x = 1
    with pytest.raises(AttributeError):
        a._args = (0, 0, 0)
    assert a == tfn(-1.0, 3.0, 5.0) and hash(a) == hash(tfn(-1, 3, 5))
    assert a != trap(-1, 3, 3, 5)
    for n in [a, gfn(0, 1, 2), from_cuts([0.5, 1], [0, 1], [3, 2]), a & gfn(0, 1, 1), a | crisp(0)]:
        m = pickle.loads(pickle.dumps(n))
        assert repr(m) == repr(n)
        lv = np.array([0.25, 0.5, 1.0])
        assert np.all(m.cut(lv) == n.cut(lv))


def test_repr():
    assert repr(tfn(-1, 3, 5)) == "tfn(-1, 3, 5)"
    assert repr(gfn(0.5, 1, 2)) == "gfn(0.5, 1, 2)"
    assert repr(trap(0, 1, 2, 3)) == "trap(0, 1, 2, 3)"
    assert repr(crisp(2)) == "crisp(2)"
    assert repr(interval_fn(-math.inf, 1)) == "interval_fn(-inf, 1)"
    assert repr(from_cuts([0.5, 1], [0, 1], [3, 2])) == "from_cuts([0.5, 1], [0, 1], [3, 2])"
    assert repr(tfn(0, 1, 2) & gfn(0, 1, 1)) == "intersection(tfn(0, 1, 2), gfn(0, 1, 1))"


def test_properties():
    a = tfn(-1, 3, 5)
    assert a.support == IntervalArray(-1.0, 5.0) and a.core == IntervalArray(3.0, 3.0)
    assert a.peak == 3.0 and a.bounded and a.min_level == 0.0
    g = gfn(2, 1, 3)
    assert g.support == IntervalArray(-np.inf, np.inf) and g.core == IntervalArray(2.0, 2.0)
    assert g.peak == 2.0 and not g.bounded and g.min_level is None
    assert gfn(2, 0, 3).support == IntervalArray(2.0, np.inf)
    assert gfn(2, 0, 0).bounded and gfn(2, 0, 0).min_level == 0.0
    t = trap(0, 1, 3, 4)
    assert t.core == IntervalArray(1.0, 3.0) and t.peak == 2.0 and t.support == IntervalArray(0.0, 4.0)
    assert crisp(7).support == IntervalArray(7.0, 7.0) and crisp(7).peak == 7.0
    i = interval_fn(1, np.inf)
    assert not i.bounded and i.min_level == 0.0 and i.core == IntervalArray(1.0, np.inf)
    c = from_cuts([0.5, 1], [0, 1], [3, 2])
    assert c.support == IntervalArray(0.0, 3.0) and c.core == IntervalArray(1.0, 2.0) and c.peak == 1.5
    assert c.cut(np.zeros((2, 3))).shape == (2, 3)
    assert tfn(0, 1, 2).cut(0.5).shape == ()


# ---------------------------------------------------------------- memberships (eqs. 7-9)


@SETTINGS
@given(st.tuples(coord, coord, coord), st.lists(st.floats(-2e6, 2e6), min_size=1, max_size=20))
def test_tfn_membership_formula(p, xs):
    a, b, c = sorted(p)
    assume(b - a > 1e-3 and c - b > 1e-3)
    x = np.array(xs)
    expected = np.maximum(np.minimum((x - a) / (b - a), (c - x) / (c - b)), 0.0)  # eq. 8
    np.testing.assert_allclose(tfn(a, b, c).membership(x), expected, rtol=1e-12, atol=1e-12)


def test_tfn_membership_cases():
    a = tfn(-1, 3, 5)
    np.testing.assert_allclose(a.membership([-2, -1, 1, 3, 4, 5, 6]), [0, 0, 0.5, 1, 0.5, 0, 0])  # eq. 7
    assert tfn(1, 1, 3).membership(1.0) == 1.0 and tfn(1, 1, 3).membership(0.999) == 0.0
    assert tfn(1, 3, 3).membership(3.0) == 1.0 and tfn(1, 3, 3).membership(3.001) == 0.0
    assert crisp(2).membership(2.0) == 1.0 and crisp(2).membership(2.1) == 0.0
    np.testing.assert_array_equal(interval_fn(0, 1).membership([-1, 0, 0.5, 1, 2]), [0, 1, 1, 1, 0])
    np.testing.assert_allclose(trap(0, 1, 3, 4).membership([0.5, 2, 3.75, 5]), [0.5, 1, 0.25, 0])
    assert isinstance(a.membership(1.0), np.floating)


@SETTINGS
@given(coord, st.floats(1e-3, 1e3), st.floats(1e-3, 1e3), st.lists(st.floats(-1e4, 1e4), min_size=1, max_size=20))
def test_gfn_membership_formula(a, s1, s2, ds):
    x = a + np.array(ds)
    got = gfn(a, s1, s2).membership(x)
    for xi, gi in zip(x, got):
        s = s1 if xi < a else s2
        assert gi == pytest.approx(math.exp(-((xi - a) ** 2) / (2 * s * s)), rel=1e-9, abs=1e-300)  # eq. 9
    assert np.all((got >= 0) & (got <= 1))


def test_gfn_membership_edges():
    g = gfn(1, 0, 2)
    assert g.membership(0.999) == 0.0 and g.membership(1.0) == 1.0
    assert g.membership(1e308) == 0.0 and gfn(0, 1e-300, 1e-300).membership(1.0) == 0.0
    assert gfn(0, 0, 0).membership(0.0) == 1.0 and gfn(0, 0, 0).membership(1e-300) == 0.0


# ---------------------------------------------------------------- cuts against exact formulas
# Tests taking the `interval_backend` fixture (tests/conftest.py) run once per kernel backend.


# The rational parts are computed exactly with Fraction (doubles of very different
# magnitudes would need ~2100 bits); sqrt(-2 ln r) by mpmath's 200-bit interval arithmetic,
# whose endpoints are converted exactly. The exact cut lies inside the returned bounds.


def mp_linear(a, b, c, d, r):
    a, b, c, d, r = map(Fraction, (a, b, c, d, r))
    return a + (b - a) * r, d - (d - c) * r  # eq. 11 (a tfn has b == c)


def mp_sqrt_m2log(r):
    t = mpmath.iv.sqrt(-2 * mpmath.iv.log(mpmath.iv.mpf(r)))
    return tuple(Fraction(*mpmath.libmp.to_rational(v)) for v in t._mpi_)


def mp_gauss(a, s1, s2, r):
    """Bounds of eq. 12 that are outside the exact cut: [a - s1 t_hi, a + s2 t_hi]."""
    _, t_hi = mp_sqrt_m2log(r)
    a, s1, s2 = map(Fraction, (a, s1, s2))
    return a - s1 * t_hi, a + s2 * t_hi


def test_exact_helpers():
    t_lo, t_hi = mp_sqrt_m2log(0.5)
    assert t_lo <= Fraction(math.sqrt(2 * math.log(2))) * (1 + Fraction(1, 10**15)) and t_hi - t_lo < Fraction(1, 2**190)
    assert mp_sqrt_m2log(1.0) == (0, 0)
    assert mp_linear(-1, 3, 3, 5, Fraction(1, 5)) == (Fraction(-1, 5), Fraction(23, 5))


@SETTINGS
@given(sorted_coords(3), st.lists(level01, min_size=1, max_size=8))
def test_tfn_cut_encloses_exact(interval_backend, p, rs):
    a, b, c = p
    cut = tfn(a, b, c).cut(np.array(rs))
    for k, r in enumerate(rs):
        assert encloses(cut[k], *mp_linear(a, b, b, c, r)), (p, r)


@SETTINGS
@given(sorted_coords(4), st.lists(level01, min_size=1, max_size=8))
def test_trap_cut_encloses_exact(interval_backend, p, rs):
    cut = trap(*p).cut(np.array(rs))
    for k, r in enumerate(rs):
        assert encloses(cut[k], *mp_linear(*p, r)), (p, r)


@SETTINGS
@given(coord, spread, spread, st.lists(level_pos, min_size=1, max_size=8))
def test_gfn_cut_encloses_exact(interval_backend, a, s1, s2, rs):
    cut = gfn(a, s1, s2).cut(np.array(rs))
    for k, r in enumerate(rs):
        assert encloses(cut[k], *mp_gauss(a, s1, s2, r)), (a, s1, s2, r)


def test_exact_cuts_at_0_and_1(interval_backend):
    assert tfn(0.1, 0.7, 1.3).cut(1.0) == IntervalArray(0.7, 0.7)
    assert tfn(0.1, 0.7, 1.3).cut(0.0) == IntervalArray(0.1, 1.3)
    assert trap(0.1, 0.2, 0.7, 1.3).cut(1.0) == IntervalArray(0.2, 0.7)
    assert gfn(0.1, 0.3, 0.7).cut(1.0) == IntervalArray(0.1, 0.1)
    # A tiny level: the cut of a gfn is wide but finite.
    c = gfn(0, 1, 1).cut(1e-12)
    assert encloses(c, *mp_gauss(0, 1, 1, 1e-12)) and np.isfinite(c.lo) and c.width < 15


def test_example1_cuts(interval_backend):
    """Example 1, eq. 29 and Table 1: tfn(-1, 3, 5) has the cut [-1 + 4r, 5 - 2r].

    The level 0.2 is the double nearest 0.2 (a hair above it), so the exact cut of that
    level is a hair inside [-0.2, 4.6]; the enclosure contains it and agrees with the
    paper's decimals to 1e-15.
    """
    s21 = tfn(-1, 3, 5)
    c = s21.cut(0.2)
    assert encloses(c, *mp_linear(-1, 3, 3, 5, 0.2))
    assert c.lo == pytest.approx(-0.2, abs=1e-15) and c.hi == pytest.approx(4.6, abs=1e-15)
    table = {0.0: (-1, 5), 0.2: (-0.2, 4.6), 0.4: (0.6, 4.2), 0.6: (1.4, 3.8), 0.8: (2.2, 3.4), 1.0: (3, 3)}
    r = np.array(list(table))
    cuts = s21.cut(r)
    np.testing.assert_allclose(cuts.lo, [v[0] for v in table.values()], atol=1e-14)
    np.testing.assert_allclose(cuts.hi, [v[1] for v in table.values()], atol=1e-14)
    assert cuts[0] == IntervalArray(-1.0, 5.0) and cuts[-1] == IntervalArray(3.0, 3.0)
    # Table 1, third column: the contraction S21 ∩ S12 = tfn(1, 3, 4), cut [1 + 2r, 4 - r].
    contracted = (s21 & tfn(1, 3, 4)).cut(r[:-1])
    np.testing.assert_allclose(contracted.lo, [1, 1.4, 1.8, 2.2, 2.6], atol=1e-14)
    np.testing.assert_allclose(contracted.hi, [4, 3.8, 3.6, 3.4, 3.2], atol=1e-14)
    for k, rk in enumerate(r[:-1]):
        assert encloses(contracted[k], *mp_linear(1, 3, 3, 4, rk))


# ---------------------------------------------------------------- nestedness and consistency


@SETTINGS
@given(numbers_any(), st.lists(level01, min_size=1, max_size=30))
def test_cuts_are_nested(interval_backend, number, rs):
    lv = level_grid(number, rs)
    c = number.cut(lv)
    assert not np.any(c.is_empty())
    assert np.all(iv.is_subset(c[1:], c[:-1])), (number, lv)
    assert np.all(iv.is_subset(c, number.support))
    assert np.all(iv.contains(c, number.peak))


@SETTINGS
@given(conditioned_numbers(), st.lists(level01, min_size=1, max_size=30))
def test_membership_at_cut_bounds(interval_backend, number, rs):
    """mu(x) >= r at the (finite) bounds of the r-cut, up to the outward rounding."""
    lv = level_grid(number, rs)
    c = number.cut(lv)
    for bound in (c.lo, c.hi):
        finite = np.isfinite(bound)
        mu = number.membership(bound[finite])
        assert np.all(mu >= lv[finite] - 1e-8), (number, lv[finite], mu)
        assert np.all((mu >= 0) & (mu <= 1))


@SETTINGS
@given(cuts_numbers(), st.lists(level01, min_size=1, max_size=10), st.floats(-1e7, 1e7))
def test_from_cuts_reading(number, rs, x):
    lv, lo, hi = number.levels, number.lo, number.hi
    for r in rs:
        k = int(np.searchsorted(lv, r))  # the smallest given level >= r
        assert number.cut(r) == IntervalArray(lo[k], hi[k])
        j = int(np.searchsorted(lv, r, side="right")) - 1  # the largest given level <= r
        expect = IntervalArray(-np.inf, np.inf) if j < 0 else IntervalArray(lo[j], hi[j])
        assert number.outer_cut(r) == expect
    inside = (lo <= x) & (x <= hi)
    assert number.membership(x) == (lv[inside].max() if inside.any() else 0.0)
    # The cut of the staircase membership at r is {mu >= r}: check on the cut bounds.
    for r in rs:
        c = number.cut(r)
        assert number.membership(float(c.lo)) >= r and number.membership(float(c.hi)) >= r


# ---------------------------------------------------------------- intersection, union, inclusion


@SETTINGS
@given(numbers_any(), numbers_any(), st.lists(level01, min_size=1, max_size=10), st.lists(coord, min_size=1, max_size=10))
def test_intersection_and_union(a, b, rs, xs):
    i, u = intersection(a, b), union(a, b)
    assert isinstance(a & b, FuzzyIntersection) and isinstance(a | b, FuzzyUnion)
    x = np.array(xs)
    np.testing.assert_array_equal(i.membership(x), np.minimum(a.membership(x), b.membership(x)))
    np.testing.assert_array_equal(u.membership(x), np.maximum(a.membership(x), b.membership(x)))
    lv = np.array(rs)
    if a.min_level is None or b.min_level is None:
        lv = lv[lv > 0]
    lv = np.concatenate([lv, [1.0]])
    ca, cb = a.cut(lv), b.cut(lv)
    assert np.all(i.cut(lv) == iv.intersect(ca, cb))
    assert np.all(u.cut(lv) == iv.hull(ca, cb))
    assert np.all(iv.is_subset(ca, u.cut(lv))) and np.all(iv.is_subset(i.cut(lv), cb))


def test_intersection_not_normal():
    i = tfn(0, 1, 2) & tfn(1, 2, 3)
    assert i.membership(1.5) == 0.5 and i.membership(1.0) == 0.0
    assert i.cut(0.75).is_empty()
    c = i.cut(0.5)
    assert c.contains(1.5) and c.width < 1e-12
    np.testing.assert_array_equal(i.cut([0.25, 0.9]).is_empty(), [False, True])
    assert i.support == IntervalArray(1.0, 2.0) and i.bounded
    # With an unbounded operand, the intersection is bounded and accepts level 0.
    j = tfn(0, 1, 2) & gfn(1, 1, 1)
    assert j.min_level == 0.0 and j.cut(0.0) == IntervalArray(0.0, 2.0)
    with pytest.raises(LevelError):
        (gfn(0, 1, 1) & gfn(1, 1, 1)).cut(0.0)
    with pytest.raises(LevelError):
        (tfn(0, 1, 2) | gfn(1, 1, 1)).cut(0.0)
    with pytest.raises(TypeError):
        intersection(tfn(0, 1, 2), 3.0)


def test_union_is_hull():
    u = tfn(0, 1, 2) | tfn(3, 4, 5)
    assert tight(u.cut(0.5), 0.5, 4.5)  # the hull: an outer approximation of two pieces
    assert u.membership(2.5) == 0.0 and u.membership(4.0) == 1.0
    assert u.support == IntervalArray(0.0, 5.0)
    # A union with an empty cut keeps the other part (hull ignores empties).
    assert ((tfn(0, 1, 2) & tfn(1, 2, 3)) | tfn(5, 6, 7)).cut(0.9).lo > 5


def test_inclusion():
    small, big = tfn(1, 3, 4), tfn(-1, 3, 5)
    assert is_included(small, big) and is_subset(small, big) and includes(big, small)
    assert not is_included(big, small) and not includes(small, big)
    assert is_included(big, big)
    assert is_included(gfn(0, 1, 1), gfn(0, 2, 1)) and not is_included(gfn(0, 2, 1), gfn(0, 1, 1))
    # 1 - |d| <= exp(-d^2 / 2): the triangle lies under the bell, not the other way round.
    assert is_included(tfn(0, 1, 2), gfn(1, 1, 1)) is True
    assert is_included(gfn(1, 1, 1), tfn(0, 1, 2), levels=[0.5, 1.0]) is False
    assert is_included(crisp(3), big) and not is_included(crisp(6), big)
    assert is_included(tfn(1, 3, 4), big, levels=[0.0, 0.5, 1.0])
    assert is_included(tfn(0, 1, 2) & tfn(1, 2, 3), tfn(0, 1, 2))
    with pytest.raises(LevelError):
        is_included(tfn(0, 1, 2), gfn(1, 1, 1), levels=[0.0, 1.0])
    assert INCLUSION_LEVELS.size == 256 and INCLUSION_LEVELS[0] > 0 and INCLUSION_LEVELS[-1] == 1


def test_inclusion_misses_between_levels():
    # Memberships differ only between the checked levels: documented as a necessary test.
    a = from_cuts([0.5, 1.0], [0.0, 1.0], [3.0, 2.0])
    b = from_cuts([0.25, 0.75, 1.0], [0.0, 0.0, 1.0], [3.0, 3.0, 2.0])
    assert is_included(a, b, levels=[0.5, 1.0])
    assert not is_included(b, a)  # at r = 0.75 b is wider


# ---------------------------------------------------------------- hypograph (eq. 5)


def test_hypograph():
    a = tfn(-1, 3, 5)
    np.testing.assert_array_equal(
        hypograph(a, [1.0, 1.0, 1.0, 3.0, 6.0], [0.25, 0.5, 0.0, 0.999, 0.1]), [True, False, False, True, False]
    )
    grid = hypograph(a, np.linspace(-2, 6, 9)[:, None], np.linspace(0, 1, 5)[None, :])
    assert grid.shape == (9, 5) and not grid[:, 0].any()


def test_hypograph_polygon():
    xs, ys = hypograph_polygon(tfn(-1, 3, 5), [0, 0.5, 1])
    np.testing.assert_allclose(xs, [-1, 1, 3, 3, 4, 5], atol=1e-14)
    np.testing.assert_array_equal(ys, [0, 0.5, 1, 1, 0.5, 0])
    xs, ys = hypograph_polygon(gfn(0, 1, 2))
    assert ys[0] == 0 and ys[-1] == 0 and ys.max() == 1 and np.all(np.isfinite(xs))
    assert xs.shape == ys.shape
    xs, ys = hypograph_polygon(tfn(0, 1, 2) & tfn(1, 2, 3), [0.25, 0.5, 0.75, 1.0])
    assert ys.max() == 0.5  # the empty high cuts are dropped
    xs, ys = hypograph_polygon(tfn(0, 1, 2) & tfn(5, 6, 7), [0.5, 1.0])
    assert xs.size == 0 and ys.size == 0


# ---------------------------------------------------------------- FuzzyArray


LEVELS = np.linspace(0.0, 1.0, 11)


def test_fuzzy_array_basics():
    s = FuzzyArray.from_numbers([[tfn(-1, 2, 3), tfn(1, 3, 4)], [tfn(-1, 3, 5), tfn(-1, 2, 7)]], LEVELS)
    assert s.L == 11 and s.shape == (2, 2) and s.ndim == 2 and s.size == 4
    assert s.cuts.shape == (11, 2, 2) and repr(s) == "FuzzyArray(L=11, shape=(2, 2))"
    e = s[1, 0]
    assert e.shape == () and e.cuts.shape == (11,)
    assert np.all(e.cuts == tfn(-1, 3, 5).cut(LEVELS))
    assert s[:, 1].shape == (2,) and s[..., 0].shape == (2,) and s[np.array([True, False])].shape == (1, 2)
    np.testing.assert_allclose(s.cuts[2].lo, [[-0.4, 1.4], [-0.2, -0.4]], atol=1e-14)  # eq. 29 at r = 0.2
    assert np.all(s.is_nested())
    assert s.levels.flags.writeable is False


@pytest.mark.parametrize(
    "levels, cuts, message",
    [
        ([0.5, 0.2], iv.entire((2,)), "strictly increasing"),
        ([0.5, 1.5], iv.entire((2,)), r"levels must lie in \[0, 1\]"),
        ([math.nan], iv.entire((1,)), r"levels must lie in \[0, 1\]"),
        ([[0.5, 1.0]], iv.entire((2,)), "1-D"),
        ([0.5, 1.0], iv.entire((3, 2)), r"shape \(L, \.\.\.\) with L = 2"),
        ([0.5, 1.0], np.zeros((2, 2)), "IntervalArray"),
    ],
)
def test_fuzzy_array_validation(levels, cuts, message):
    with pytest.raises(FuzzyNumberError, match=message):
        FuzzyArray(levels, cuts)


def test_from_numbers_missing_and_families():
    lv = np.array([0.1, 0.5, 1.0])
    nums = [[tfn(0, 1, 2), None, gfn(0, 1, 2)], [trap(0, 1, 2, 3), crisp(4), interval_fn(-1, 1)]]
    f = FuzzyArray.from_numbers(nums, lv)
    assert f.shape == (2, 3)
    assert np.all(f.cuts[:, 0, 1] == iv.entire((3,)))
    for i, row in enumerate(nums):
        for j, n in enumerate(row):
            if n is not None:
                assert np.all(f.cuts[:, i, j] == n.cut(lv)), n
    g = FuzzyArray.from_numbers(nums, lv, missing=IntervalArray(-10.0, 10.0))
    assert np.all(g.cuts[:, 0, 1] == IntervalArray(-10.0, 10.0))
    h = FuzzyArray.from_numbers([None, None], lv, missing=IntervalArray([-3.0, -2.0, -1.0], [3.0, 2.0, 1.0]))
    np.testing.assert_array_equal(h.cuts.lo[:, 1], [-3, -2, -1])
    # Non-number FuzzySets (an intersection) and a single number (shape ()).
    k = FuzzyArray.from_numbers([tfn(0, 1, 2) & tfn(1, 2, 3)], lv)
    assert k.cuts[2, 0].is_empty() and FuzzyArray.from_numbers(tfn(0, 1, 2), lv).shape == ()


def test_from_numbers_errors():
    with pytest.raises(FuzzyNumberError, match=r"entry \(1,\) is gfn\(0, 1, 1\), whose support is unbounded"):
        FuzzyArray.from_numbers([tfn(0, 1, 2), gfn(0, 1, 1)], LEVELS)
    FuzzyArray.from_numbers([tfn(0, 1, 2), gfn(0, 0, 0)], LEVELS)  # bounded gfn: level 0 is fine
    with pytest.raises(FuzzyNumberError, match=r"entry \(0, 1\) is 3.0, not a fuzzy number"):
        FuzzyArray.from_numbers([[tfn(0, 1, 2), 3.0]], LEVELS)
    with pytest.raises(FuzzyNumberError, match="missing must broadcast"):
        FuzzyArray.from_numbers([None], LEVELS, missing=iv.entire((3,)))


@SETTINGS
@given(st.lists(st.one_of(st.none(), numbers_any()), min_size=1, max_size=8), st.lists(st.floats(1e-9, 1), min_size=1, max_size=6))
def test_from_numbers_matches_each_number(nums, rs):
    lv = np.unique(np.array(rs + [1.0]))
    f = FuzzyArray.from_numbers(nums, lv)
    for j, n in enumerate(nums):
        expected = iv.entire(lv.shape) if n is None else n.cut(lv)
        assert np.all(f.cuts[:, j] == expected), n
    assert np.all(f.is_nested())


def test_number_roundtrip_and_errors():
    f = FuzzyArray.from_numbers([[tfn(-1, 3, 5), gfn(0, 1, 1)]], np.linspace(0.2, 1, 5))
    n = f.number((0, 0))
    assert isinstance(n, CutsFN) and np.all(n.cut(f.levels) == tfn(-1, 3, 5).cut(f.levels))
    assert n.membership(3.0) == 1.0
    z = FuzzyArray.from_numbers([tfn(-1, 3, 5)], LEVELS).number(0)
    assert z.levels[0] == 0.1 and z.levels.size == 10  # level 0 dropped
    with pytest.raises(FuzzyNumberError, match="not one entry"):
        f.number(0)
    with pytest.raises(FuzzyNumberError, match="ending at 1"):
        FuzzyArray.from_numbers([tfn(0, 1, 2)], [0.2, 0.5]).number(0)
    bad = FuzzyArray([0.5, 1.0], IntervalArray([0.0, -1.0], [2.0, 3.0]))
    with pytest.raises(FuzzyNumberError, match="nested"):
        bad.number(())
    empty_top = FuzzyArray([0.5, 1.0], IntervalArray([0.0, np.nan], [2.0, np.nan]))
    with pytest.raises(FuzzyNumberError, match="empty cut at level 1"):
        empty_top.number(())


def test_crisp_array():
    f = FuzzyArray.crisp([[1.0, 2.0]], [0.0, 1.0])
    assert f.shape == (1, 2) and np.all(f.cuts == IntervalArray(np.array([[[1.0, 2.0]]] * 2)))
    np.testing.assert_array_equal(f.membership([[1.0, 2.5]]), [[1.0, 0.0]])
    with pytest.raises(FuzzyNumberError, match="finite"):
        FuzzyArray.crisp([np.nan], [1.0])


def test_membership_reconstruction():
    lv = np.linspace(0.1, 1.0, 10)
    nums = [tfn(-1, 3, 5), gfn(0, 1, 2), trap(0, 1, 2, 3)]
    f = FuzzyArray.from_numbers(nums, lv)
    x = np.linspace(-4, 6, 41)
    mu = f.membership(x[:, None])
    assert mu.shape == (41, 3)
    for j, n in enumerate(nums):
        exact = n.membership(x)
        # The staircase lies below mu and above it minus one level step (up to rounding).
        assert np.all(mu[:, j] <= exact + 1e-12) and np.all(mu[:, j] >= np.where(exact >= 0.1, exact - 0.1 - 1e-12, 0))
        np.testing.assert_array_equal(mu[:, j], f.number(j).membership(x))
    assert f.membership(3.0).shape == (3,) and f[0].membership(x).shape == x.shape


def test_is_nested_and_empty():
    cuts = IntervalArray(
        np.array([[0.0, 0.0, 0.0, np.nan], [1.0, -1.0, np.nan, 0.0]]),
        np.array([[3.0, 3.0, 3.0, np.nan], [2.0, 2.0, np.nan, 1.0]]),
    )
    f = FuzzyArray([0.5, 1.0], cuts)
    np.testing.assert_array_equal(f.is_nested(), [True, False, True, False])
    r = f.repair_nested()
    np.testing.assert_array_equal(r.is_nested(), [True] * 4)
    np.testing.assert_array_equal(r.cuts.lo[1], [1.0, 0.0, np.nan, np.nan])
    np.testing.assert_array_equal(r.cuts.hi[1], [2.0, 2.0, np.nan, np.nan])
    assert FuzzyArray([1.0], iv.empty((1, 2))).is_nested().all()


@st.composite
def raw_cuts(draw):
    L = draw(st.integers(1, 6))
    n = draw(st.integers(1, 5))
    vals = st.one_of(st.floats(-10, 10), st.sampled_from([-np.inf, np.inf, np.nan]))
    lo = np.array(draw(st.lists(vals, min_size=L * n, max_size=L * n))).reshape(L, n)
    hi = np.array(draw(st.lists(vals, min_size=L * n, max_size=L * n))).reshape(L, n)
    levels = np.unique(np.array(draw(st.lists(st.floats(0, 1), min_size=L, max_size=L))))
    assume(levels.size == L)
    return FuzzyArray(levels, IntervalArray(lo, hi))


@SETTINGS
@given(raw_cuts(), st.lists(st.floats(-12, 12), min_size=1, max_size=10))
def test_repair_nested_properties(f, xs):
    r = f.repair_nested()
    assert np.all(r.is_nested())
    assert np.all(iv.is_subset(r.cuts, f.cuts))  # repaired ⊆ original
    for x in xs:
        inside = iv.contains(f.cuts, x)  # (L, n)
        kept = np.logical_and.accumulate(inside, axis=0)  # inside every cut up to level l
        assert np.all(iv.contains(r.cuts, x)[kept])
        assert np.array_equal(iv.contains(r.cuts, x), kept)  # and nothing else
    if np.all(f.is_nested()):
        assert np.all(r.cuts == f.cuts)
    # The repaired membership never exceeds the original one.
    x = np.array(xs)[:, None]
    assert np.all(r.membership(x) <= f.membership(x))


def test_from_numbers_ragged_and_long_reprs():
    with pytest.raises(FuzzyNumberError, match="regular nested list"):
        FuzzyArray.from_numbers([[tfn(0, 1, 2)], [tfn(0, 1, 2), None]], LEVELS)
    long = from_cuts(np.linspace(0.01, 1, 100), np.zeros(100), np.ones(100))
    with pytest.raises(LevelError) as err:
        long.cut(2.0)
    assert len(str(err.value)) < 160 and "from_cuts([0.01," in str(err.value)
