"""Numerical hygiene: degenerate cuts, zero spreads, coincident robots, angles at ±π, extreme scales.

The suite runs with numpy warnings turned into errors (pyproject's filterwarnings = error), so
every test here also shows that no floating-point warning escapes.
"""

import math

import numpy as np
import pytest

import fuzzloc
from fuzzloc import intervals as I
from fuzzloc.scenario import Scenario, Truth
from fuzzloc.simulate import exact_measurements, simulate, truth_contained
from fuzzloc.solve import ResourceLimitError


def _scenario_from_truth(x, y, heading, spread_angle=0.02, spread_dist=0.05, missing=()):
    t = Truth(np.asarray(x, float), np.asarray(y, float), np.asarray(heading, float))
    m = exact_measurements(t)
    n = len(x)
    mats = {}
    for name in ("azimuth", "distance", "bearing"):
        arr = np.full((n, n), None, dtype=object)
        for i in range(n):
            for j in range(n):
                if i == j or (i, j) in missing:
                    continue
                v = float(m[name][i, j])
                s = spread_angle if name != "distance" else spread_dist * max(v, 1e-300) + 1e-12
                arr[i, j] = fuzzloc.tfn(v - s, v, v + s) if s > 0 else fuzzloc.crisp(v)
        mats[name] = arr
    return Scenario(n=n, truth=t, **mats)


@pytest.mark.parametrize("size", [1e-3, 1.0, 1e6])
def test_extreme_scales_keep_the_truth(size):
    sc = simulate(6, seed=4, size=size, distance_floor=1e-4 * size, truth_level=0.5)
    for cs in (("az", "dist", "azdist"), ("br", "dist", "brdist")):
        res = fuzzloc.localize(sc, cs, levels=(0.2, 0.5))
        assert res.status == ["ok", "ok"]
        assert truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()}).all()


def test_angles_at_plus_minus_pi():
    # Robot 1 due south of robot 0: azimuth exactly ±π; robot 2 due west: bearing ±π for heading 0.
    sc = _scenario_from_truth([0.0, 0.0, -5.0], [0.0, -7.0, 0.0], [0.0, 1.0, -2.0])
    assert abs(abs(exact_measurements(sc.truth)["azimuth"][0, 1]) - math.pi) < 1e-15
    for cs in (("az", "dist", "azdist"), ("br", "dist", "brdist")):
        res = fuzzloc.localize(sc, cs, levels=(0.2, 0.6))
        assert truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()}).all()
        t = res.truth_in_frame()
        assert (I.contains(res.poses["x"].cuts, t["x"]) & I.contains(res.poses["y"].cuts, t["y"])).all()


def test_degenerate_cuts_at_level_one_and_zero_spreads():
    # Crisp measurements (zero spreads) of a configuration with exactly representable values:
    # a right isosceles layout, distances 3, 4, 5 and azimuths 0, π/2.
    x, y = [0.0, 0.0, 4.0], [0.0, 3.0, 0.0]
    sc = _scenario_from_truth(x, y, [0.3, -1.0, 2.0], spread_angle=0.0, spread_dist=0.0)
    res = fuzzloc.contract(sc, ("dist",), levels=(0.5, 1.0))
    assert res.status == ["ok", "ok"]  # exact distances are consistent
    d = res.matrices["distance"].cuts
    assert d.lo[1, 1, 2] == 5.0 == d.hi[1, 1, 2]
    # Crisp azimuths rounded to floats may be inconsistent at r = 1: reported, never a crash.
    res = fuzzloc.contract(sc, ("az", "dist", "azdist"), levels=(1.0,))
    assert res.status[0] in ("ok", "empty")


def test_coincident_robots():
    # Robots 1 and 2 at the same place: their mutual azimuth and bearing are undefined (missing),
    # their distance is 0 (a tfn(0, 0, 0.1) measurement).
    x, y = [0.0, 3.0, 3.0, -2.0], [0.0, 4.0, 4.0, 1.0]
    sc = _scenario_from_truth(x, y, [0.0, 1.0, 2.0, -1.0], missing={(1, 2), (2, 1)})
    sc.distance[1, 2] = sc.distance[2, 1] = fuzzloc.tfn(0.0, 0.0, 0.1)
    for cs in (("az", "dist", "azdist"), ("br", "dist", "brdist")):
        res = fuzzloc.localize(sc, cs, levels=(0.2, 0.5))
        assert res.status == ["ok", "ok"]
        t = res.truth_in_frame()
        assert (I.contains(res.poses["x"].cuts, t["x"]) & I.contains(res.poses["y"].cuts, t["y"])).all()


def test_wide_angle_entry_is_rejected_with_its_name():
    sc = _scenario_from_truth([0.0, 1.0, 2.0], [0.0, 2.0, -1.0], [0.0, 0.5, 1.0])
    sc.azimuth[0, 2] = fuzzloc.gfn(float(exact_measurements(sc.truth)["azimuth"][0, 2]), 2.0, 2.0)
    with pytest.raises(fuzzloc.ScenarioError, match=r"azimuth\[0\]\[2\]: an angle entry wider than pi"):
        fuzzloc.contract(sc, ("az",), levels=(0.2,))


def test_resource_limits_have_clear_messages():
    sc = simulate(5, seed=1)
    with pytest.raises(ResourceLimitError, match="exceed the limit of 4"):
        fuzzloc.contract(sc, ("az",), max_robots=4)
    big = simulate(40, seed=1, measure=("azimuth", "distance"))
    with pytest.raises(ResourceLimitError, match="above the limit of 1 MB"):
        fuzzloc.contract(big, ("az", "dist", "azdist"), max_memory_mb=1)
