"""The ~ contractor (equality modulo 2π) and branch normalisation, against exact arithmetic."""

import math

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fuzzloc import intervals as I
from fuzzloc.angles import contract_same_angle, normalize, same_angle, wrap

mpmath.mp.prec = 350
MP_PI = mpmath.pi


def _enclose(value):
    """The tightest float interval around an mpmath number."""
    f = float(value)
    lo = f if mpmath.mpf(f) <= value else math.nextafter(f, -math.inf)
    hi = f if mpmath.mpf(f) >= value else math.nextafter(f, math.inf)
    return lo, hi


def _inside(x, value):
    return mpmath.mpf(float(x.lo)) <= value <= mpmath.mpf(float(x.hi))


angle = st.floats(-4 * math.pi, 4 * math.pi, allow_nan=False)
width = st.floats(0, math.pi)
turns = st.integers(-5, 5)


@settings(max_examples=400, deadline=None)
@given(angle, turns, width, width, st.floats(0, 1), st.floats(0, 1))
def test_same_angle_keeps_every_solution(a, k, wa, wb, ua, ub):
    """A point a of A and its exact translate a + 2kπ in B both survive the contraction."""
    exact_b = mpmath.mpf(a) + 2 * k * MP_PI
    b_lo, b_hi = _enclose(exact_b)
    A = I.IntervalArray(a - ua * wa, a + (1 - ua) * wa)
    B = I.IntervalArray(b_lo - ub * wb, b_hi + (1 - ub) * wb)
    A2, B2 = contract_same_angle(A, B)
    assert I.contains(A2, a)
    assert _inside(B2, exact_b)
    assert I.is_subset(A2, A) and I.is_subset(B2, B)


@settings(max_examples=300, deadline=None)
@given(angle, angle, width, width)
def test_same_angle_is_minimal_for_short_arcs(a, b, wa, wb):
    """For arcs of width <= π the result is the exact intersection A ∩ (B + 2kπ), up to ulps."""
    A = I.IntervalArray(a, a + wa)
    B = I.IntervalArray(b, b + wb)
    A2 = same_angle(A, B)
    # Exact: the intersection with the nearest translates.
    pieces = []
    for k in range(-4, 5):
        lo = max(mpmath.mpf(a), mpmath.mpf(b) + 2 * k * MP_PI)
        hi = min(mpmath.mpf(a + wa), mpmath.mpf(b + wb) + 2 * k * MP_PI)
        if lo <= hi:
            pieces.append((lo, hi))
    if not pieces:
        # Up to the outward rounding of 2kπ, a near-touching pair may survive as a sliver.
        assert I.is_empty(A2) or float(I.width(A2)) < 1e-12
        return
    lo = min(p[0] for p in pieces)
    hi = max(p[1] for p in pieces)
    assert float(A2.lo) <= lo and float(A2.hi) >= hi  # enclosure
    if wa + wb > 2 * math.pi - 1e-9:
        return  # two translates touch A at its two ends: the hull is tight only up to a sliver
    assert abs(float(A2.lo) - float(lo)) < 1e-12 and abs(float(A2.hi) - float(hi)) < 1e-12  # tightness


def test_same_angle_disjoint_arcs_are_empty():
    A = I.IntervalArray(0.0, 0.5)
    B = I.IntervalArray(1.0 + 2 * math.pi, 1.5 + 2 * math.pi)
    assert I.is_empty(same_angle(A, B))


def test_same_angle_with_unknown_angle_keeps_everything():
    A = I.IntervalArray(0.2, 0.3)
    A2, B2 = contract_same_angle(A, I.entire())
    assert float(A2.lo) == 0.2 and float(A2.hi) == 0.3
    # B narrows to the hull of the translates of A it holds: still unbounded.
    assert np.isneginf(B2.lo) and np.isposinf(B2.hi)


def test_same_angle_vectorized_over_arrays():
    rng = np.random.default_rng(3)
    a = rng.uniform(-10, 10, (5, 4, 4))
    k = rng.integers(-3, 4, a.shape)
    A = I.IntervalArray(a - 0.1, a + 0.2)
    B = I.IntervalArray(a + 2 * math.pi * k - 0.3, a + 2 * math.pi * k + 0.05)
    A2, B2 = contract_same_angle(A, B)
    assert A2.shape == a.shape
    assert I.contains(A2, a).all()
    # Translating A2 by 2kπ reproduces B2's arc within rounding.
    assert np.allclose(A2.lo + 2 * math.pi * k, B2.lo, atol=1e-12)


@pytest.mark.parametrize("center", [0.0, 3.0, -100.0])
def test_normalize_moves_midpoint_within_pi(center):
    rng = np.random.default_rng(5)
    a = rng.uniform(-50, 50, 200)
    A = I.IntervalArray(a, a + rng.uniform(0, 1, 200))
    N = normalize(A, center)
    mid = I.midpoint(N)
    assert (np.abs(mid - center) <= math.pi + 1e-9).all()
    # The same arc: a shift by a multiple of 2π, enclosed.
    k = np.round((A.lo - N.lo) / (2 * math.pi))
    assert np.allclose(A.lo - 2 * math.pi * k, N.lo, atol=1e-12)
    assert (N.lo <= A.lo - 2 * math.pi * k + 1e-13).all()


def test_wrap_range():
    t = np.linspace(-20, 20, 1001)
    w = wrap(t)
    assert (w >= -math.pi).all() and (w < math.pi).all()
    assert np.allclose(np.cos(w), np.cos(t)) and np.allclose(np.sin(w), np.sin(t))


def test_eq33_is_not_used_because_it_accepts_half_turns():
    """sin(α - β) = 0 holds for β = α + π, which the ~ contractor rightly rejects."""
    A = I.IntervalArray(1.0, 1.0)
    B = I.IntervalArray(1.0 + math.pi - 1e-9, 1.0 + math.pi + 1e-9)
    assert abs(math.sin(1.0 - (1.0 + math.pi))) < 1e-15
    assert I.is_empty(same_angle(A, B))


def test_in_arc_is_the_one_heading_check_of_results():
    """``in_arc``, which Result.truth_kept and TrackResult.truth_inside both use: an angle a turn
    away is inside, one 1e-9 rad beyond the arc is not, a full turn holds everything, and its
    tolerance grows with the magnitudes (an arc 1e5 rad along and a truth near 0)."""
    from fuzzloc.angles import in_arc

    lo, hi = np.array([0.5]), np.array([0.6])
    assert in_arc(0.55 + 2 * np.pi, lo, hi).all() and in_arc(0.6 - 4 * np.pi, lo, hi).all()
    assert not in_arc(0.6 + 1e-9, lo, hi).any() and not in_arc(0.5 - 1e-9, lo, hi).any()
    assert in_arc(3.0, np.array([-1.0]), np.array([-1.0 + 2 * np.pi])).all()
    big = 1e5
    k = round(big / (2 * np.pi))
    assert in_arc(big - 2 * np.pi * k, np.array([big - 1e-10]), np.array([big + 1e-10])).all()
    assert not in_arc(big - 2 * np.pi * k + 1e-7, np.array([big - 1e-10]), np.array([big + 1e-10])).any()
