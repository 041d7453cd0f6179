"""Gaps a mutation audit of the suite found: a relation half of which no test saw (the compass
link between headings, azimuths and bearings), and libm's outward steps, which no test pinned
(glibc's sin and cos err by under one ulp here, so one step fewer still enclosed every result)."""

import math

import numpy as np
import pytest

import fuzzloc
from fuzzloc import _kernels as NK
from fuzzloc.engine import arith as EA
from fuzzloc.engine import kernels as K
from fuzzloc.engine import rounding as RO
from fuzzloc.intervals import IntervalArray, backend
from fuzzloc.jit_internal import python_entries

# the compiled primitives have no Python entry of their own (fuzzloc.jit_internal)
EA = python_entries(EA)
K = python_entries(K)
RO = python_entries(RO)

POINTS = [x for x in np.linspace(-1.4, 1.4, 201) if abs(x) > 1e-3]


def test_the_compass_link_narrows_the_heading_in_the_pair_kernel():
    """``θ_i ~ π/2 − α_ij − β_ij``: with the positions free, the heading is as narrow as the
    azimuth and the bearing allow (dropping the link left it 0.218 wide)."""
    # xi, xj, yi, yj, θi, α_ij, β_ij, d_ij
    lo = np.array([0.0, -100.0, 0.0, -100.0, -math.pi, 0.69, -0.41, 5.0])
    hi = np.array([0.0, 100.0, 0.0, 100.0, math.pi, 0.71, -0.39, 6.0])
    assert K.pose_pair(lo, hi, np.arange(8, dtype=np.int32))
    assert lo[4] <= math.pi / 2 - 0.7 + 0.4 <= hi[4]
    assert hi[4] - lo[4] <= 0.04 + 1e-12, (lo[4], hi[4])


@pytest.mark.parametrize("engine", ["compiled", "reference"])
def test_the_compass_link_narrows_the_headings_in_both_engines(engine):
    """Two robots, narrow azimuths and bearings both ways, wide distances: each heading is at most
    the azimuth's cut plus the bearing's wide (the reference engine's link dropped: it was not)."""
    x, y, th = np.array([0.0, 3.0]), np.array([0.0, 4.0]), np.array([0.3, -1.0])
    az, br = np.full((2, 2), None, object), np.full((2, 2), None, object)
    dist = np.full((2, 2), None, object)
    for i, j in ((0, 1), (1, 0)):
        dx, dy = x[j] - x[i], y[j] - y[i]
        a, b = math.atan2(dx, dy), math.atan2(dy, dx) - th[i]
        az[i, j], br[i, j] = fuzzloc.tfn(a - 0.01, a, a + 0.01), fuzzloc.tfn(b - 0.01, b, b + 0.01)
        dist[i, j] = fuzzloc.tfn(1.0, 5.0, 20.0)
    from fuzzloc.scenario import Scenario, Truth

    sc = Scenario(2, "compass", azimuth=az, bearing=br, distance=dist, truth=Truth(x, y, th))
    res = fuzzloc.localize(sc, constraints=("az", "br"), levels=(0.5,), engine=engine)
    assert res.status == ["ok"] and res.truth_kept()[0]
    h = res.poses["heading"].cuts
    assert ((h.hi[0] - h.lo[0]) <= 0.01 + 0.01 + 1e-9).all(), (h.lo[0], h.hi[0])


@pytest.mark.parametrize("name, f", [("sin", np.sin), ("cos", np.cos), ("tan", np.tan), ("asin", np.arcsin),
                                     ("acos", np.arccos), ("exp", np.exp), ("log", np.log)])
def test_the_numpy_backend_steps_libm_results_by_libm_ulps(name, f):
    xs = np.array([abs(x) if name == "log" else x for x in POINTS])
    if name in ("asin", "acos"):
        xs = xs / 1.5  # inside (-1, 1)
    with backend("numpy"):
        got = getattr(fuzzloc.intervals, name)(IntervalArray(xs, xs))
    exact = f(xs)
    assert (got.lo <= NK._down(exact, NK.LIBM_ULPS)).all() and (got.hi >= NK._up(exact, NK.LIBM_ULPS)).all()


def test_the_numpy_backend_steps_atan2_by_atan2_ulps():
    ys = np.array(POINTS)
    xs = np.full_like(ys, 0.7)
    with backend("numpy"):
        got = fuzzloc.intervals.atan2(IntervalArray(ys, ys), IntervalArray(xs, xs))
    exact = np.arctan2(ys, xs)
    assert (got.lo <= NK._down(exact, NK.ATAN2_ULPS)).all() and (got.hi >= NK._up(exact, NK.ATAN2_ULPS)).all()


def _steps(v, k):
    return float(NK._up(v, k)) if k > 0 else float(NK._down(v, -k))


@pytest.mark.parametrize("name, f, scale", [("sin", math.sin, 1.0), ("cos", math.cos, 1.0), ("tan", math.tan, 1.0),
                                            ("asin", math.asin, 1 / 1.5), ("acos", math.acos, 1 / 1.5)])
def test_the_compiled_engine_steps_libm_results_by_libm_ulps(name, f, scale):
    for x in POINTS:
        x = x * scale
        lo, hi = getattr(EA, name)(x, x)
        assert lo <= _steps(f(x), -RO.LIBM_ULPS) and hi >= _steps(f(x), RO.LIBM_ULPS), (name, x, lo, hi)
        if name == "sin":
            lo, hi = EA.sin_point(x)
            assert lo <= _steps(f(x), -RO.LIBM_ULPS) and hi >= _steps(f(x), RO.LIBM_ULPS), ("sin_point", x)
    for y in POINTS:
        lo, hi = EA.atan2(y, y, 0.7, 0.7)
        a = math.atan2(y, 0.7)
        assert lo <= _steps(a, -RO.ATAN2_ULPS) and hi >= _steps(a, RO.ATAN2_ULPS), ("atan2", y, lo, hi)
