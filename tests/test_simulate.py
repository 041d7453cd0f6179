"""Simulated scenarios: poses, exact measurements (conventions), truth containment by construction."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from fuzzloc import intervals as I
from fuzzloc.fuzzy import GaussianFN, TriangularFN
from fuzzloc.intervals import IntervalArray
from fuzzloc.scenario import Truth
from fuzzloc.scenario_read import load_scenario
from fuzzloc.scenario_write import save_scenario
from fuzzloc.simulate import (
    ANGLE_TOLERANCE,
    exact_measurements,
    measurement_cuts,
    random_poses,
    scenario_for,
    simulate,
    truth_contained,
    truth_inside,
)

TWO_PI = 2 * math.pi
ANGLES = ("azimuth", "bearing")


def wrap(t):
    return (np.asarray(t) + np.pi) % TWO_PI - np.pi


def entry_cuts(matrix, levels):
    """Bounds (L, n, n) of every entry's own cut() at the levels; nan for None."""
    levels = np.asarray(levels, dtype=float)
    n = matrix.shape[0]
    lo = np.full((levels.size, n, n), np.nan)
    hi = np.full((levels.size, n, n), np.nan)
    for i in range(n):
        for j in range(n):
            if matrix[i, j] is not None:
                c = matrix[i, j].cut(levels)
                lo[:, i, j], hi[:, i, j] = c.lo, c.hi
    return lo, hi


def exact_in_own_branch(name, matrix, exact):
    """The exact values, angles shifted by 2 k pi to the branch of each entry's peak."""
    if name not in ANGLES:
        return exact
    peak = np.array([[np.nan if f is None else f.peak for f in row] for row in matrix])
    k = np.round(np.where(np.isnan(peak), 0.0, peak - exact) / TWO_PI)
    return exact + k * TWO_PI


# ---------------------------------------------------------------- exact measurements


def test_exact_measurements_hand_made_example():
    truth = Truth(np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, math.pi / 2, 3.0]))
    m = exact_measurements(truth)
    az, d, br = m["azimuth"], m["distance"], m["bearing"]
    assert az[0, 1] == 0.0  # robot 1 due north of robot 0
    assert az[0, 2] == math.pi / 2  # robot 2 due east: clockwise from north
    assert az[1, 0] == math.pi  # south
    assert az[2, 0] == -math.pi / 2  # west
    assert br[0, 1] == math.pi / 2  # heading 0 (east), target north: CCW quarter turn
    assert br[0, 2] == 0.0
    assert br[1, 0] == -math.pi  # heading north, target south: wrapped into [-pi, pi)
    assert br[2, 0] == pytest.approx(math.pi - 3.0, abs=1e-15)
    assert d[0, 1] == d[1, 0] == d[0, 2] == 1.0
    assert d[1, 2] == pytest.approx(math.sqrt(2), abs=1e-15)
    for a in (az, d, br):
        assert a.dtype == np.float64 and a.shape == (3, 3)
        assert np.all(np.diag(a) == 0.0)


def test_exact_measurements_without_headings_has_no_bearing():
    m = exact_measurements(Truth(np.array([0.0, 3.0]), np.array([0.0, 4.0])))
    assert set(m) == {"azimuth", "distance"}
    assert m["distance"][0, 1] == 5.0


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 8), st.integers(0, 2**32 - 1))
def test_exact_measurements_conventions(n, seed):
    truth = random_poses(n, np.random.default_rng(seed))
    m = exact_measurements(truth)
    az, d, br = m["azimuth"], m["distance"], m["bearing"]
    off = ~np.eye(n, dtype=bool)
    # eq. 31.1: alpha_ji ~ alpha_ij + pi; eq. 35.1: d symmetric (exactly)
    assert np.all(np.abs(wrap(az.T - az - math.pi))[off] < 1e-12)
    assert np.array_equal(d, d.T)
    assert np.all(d[off] > 0)
    # p_j - p_i = d_ij (sin alpha_ij, cos alpha_ij) = d_ij (cos(beta_ij + theta_i), sin(...))
    dx = truth.x[None, :] - truth.x[:, None]
    dy = truth.y[None, :] - truth.y[:, None]
    assert np.allclose(d * np.sin(az), dx, atol=1e-10) and np.allclose(d * np.cos(az), dy, atol=1e-10)
    th = truth.heading[:, None]
    assert np.allclose(d * np.cos(br + th), dx, atol=1e-10) and np.allclose(d * np.sin(br + th), dy, atol=1e-10)
    # beta_ij ~ pi/2 - alpha_ij - theta_i, reported in [-pi, pi)
    assert np.all(np.abs(wrap(br - (math.pi / 2 - az - th)))[off] < 1e-12)
    assert np.all((br >= -math.pi) & (br < math.pi))
    assert np.all((az >= -math.pi) & (az <= math.pi))


# ---------------------------------------------------------------- poses


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 30), st.integers(0, 2**32 - 1), st.floats(1.0, 1000.0))
def test_random_poses_distinct_and_in_range(n, seed, size):
    t = random_poses(n, np.random.default_rng(seed), size=size)
    assert t.x.shape == t.y.shape == t.heading.shape == (n,)
    assert np.all((t.x >= 0) & (t.x <= size) & (t.y >= 0) & (t.y <= size))
    assert np.all((t.heading >= -math.pi) & (t.heading < math.pi))
    off = ~np.eye(n, dtype=bool)
    d = np.hypot(t.x[:, None] - t.x[None, :], t.y[:, None] - t.y[None, :])
    assert np.all(d[off] >= size / (10 * math.sqrt(n)))
    dh = np.abs(wrap(t.heading[:, None] - t.heading[None, :]))
    assert np.all(dh[off] >= math.pi / (10 * n))


def test_random_poses_custom_separations_and_impossible():
    t = random_poses(6, 7, size=10.0, min_separation=2.0, heading_separation=0.5)
    d = np.hypot(t.x[:, None] - t.x[None, :], t.y[:, None] - t.y[None, :])
    assert d[~np.eye(6, dtype=bool)].min() >= 2.0
    dh = np.abs(wrap(t.heading[:, None] - t.heading[None, :]))
    assert dh[~np.eye(6, dtype=bool)].min() >= 0.5
    with pytest.raises(ValueError, match="apart"):
        random_poses(3, 0, size=1.0, min_separation=5.0, max_rounds=20)
    with pytest.raises(ValueError):
        random_poses(0, 0)


# ---------------------------------------------------------------- simulate


def _params(sc):
    return {k: [[None if f is None else (type(f).__name__, f.params) for f in row] for row in m]
            for k, m in sc.matrices().items()}


def test_simulate_is_deterministic_and_named():
    a, b = simulate(5, seed=11), simulate(5, seed=11)
    assert a.name == "simulated-n5-seed11" and a.n == 5
    assert np.array_equal(a.truth.x, b.truth.x) and np.array_equal(a.truth.heading, b.truth.heading)
    assert _params(a) == _params(b)
    c = simulate(5, seed=12)
    assert not np.array_equal(a.truth.x, c.truth.x) and _params(a) != _params(c)
    assert set(a.matrices()) == {"azimuth", "distance", "bearing"}
    for m in a.matrices().values():
        assert m.dtype == object and m.shape == (5, 5)
        assert all(m[i, i] is None for i in range(5))
        assert all(isinstance(m[i, j], GaussianFN) for i in range(5) for j in range(5) if i != j)
    # Streams are separate: a subset of the matrices has the same poses and entries.
    only = simulate(5, seed=11, measure=("distance",))
    assert set(only.matrices()) == {"distance"}
    assert np.array_equal(only.truth.y, a.truth.y) and _params(only)["distance"] == _params(a)["distance"]


def test_simulate_entries_are_asymmetric_with_noisy_peaks():
    sc = simulate(6, seed=2)
    exact = exact_measurements(sc.truth)
    for name, m in sc.matrices().items():
        entries = [(i, j, m[i, j]) for i in range(6) for j in range(6) if i != j]
        assert any(f.params[1] != f.params[2] for _, _, f in entries)
        assert all(f.peak != exact[name][i, j] for i, j, f in entries)
        if name in ANGLES:
            assert all(-math.pi <= f.peak < math.pi for _, _, f in entries)
        else:
            assert all(f.peak >= 0 for _, _, f in entries)


CASES = [
    dict(family="gfn", truth_level=0.5),
    dict(family="gfn", truth_level=0.2, asymmetry=0.9, angle_spread=0.3),
    dict(family="gfn", truth_level=0.9, distance_spread=0.0, distance_floor=0.5),
    dict(family="tfn", truth_level=0.5),
    dict(family="tfn", truth_level=0.0, asymmetry=0.0),
    dict(family="gfn", truth_level=1.0),
]


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_truth_in_every_cut_up_to_truth_level(case, seed):
    """membership(exact) >= truth_level, checked with each entry's own outward-rounded cut()."""
    n = 6
    sc = simulate(n, seed=seed, **case)
    t = case["truth_level"]
    exact = exact_measurements(sc.truth)
    lowest = 0.0 if case["family"] == "tfn" else 0.01
    levels = np.unique(np.r_[np.linspace(lowest, t, 6), t])
    levels = levels[levels > 0] if case["family"] == "gfn" else levels
    off = ~np.eye(n, dtype=bool)
    for name, m in sc.matrices().items():
        lo, hi = entry_cuts(m, levels)
        e = exact_in_own_branch(name, m, exact[name])
        tol = ANGLE_TOLERANCE if name in ANGLES else 0.0
        assert np.all((lo - tol <= e) & (e <= hi + tol) | ~off), name
        mu = np.array([[m[i, j].membership(e[i, j]) for j in range(n) if j != i] for i in range(n)])
        assert np.all(mu >= t * (1 - 1e-9))
    cuts = measurement_cuts(sc, levels)
    assert truth_contained(sc.truth, cuts, levels).all()
    if t < 1:
        # Above truth_level the noise shows: some entry's cut misses the truth.
        above = np.array([(1 + t) / 2, 1.0])
        assert not truth_contained(sc.truth, measurement_cuts(sc, above), above).any()


def test_without_noise_the_peaks_are_the_truth():
    sc = simulate(5, seed=4, noise=False)
    levels = np.array([0.01, 0.5, 1.0])
    assert truth_contained(sc.truth, measurement_cuts(sc, levels), levels).all()


@pytest.mark.parametrize("family", ["gfn", "tfn"])
def test_angle_cuts_at_most_pi_wide_at_min_level(family):
    for min_level in (0.01, 0.001):
        sc = simulate(6, seed=5, family=family, angle_spread=3.0, min_level=min_level)
        exact = exact_measurements(sc.truth)
        for name in ANGLES:
            m = getattr(sc, name)
            lo, hi = entry_cuts(m, [min_level])
            w = (hi - lo)[0][~np.eye(6, dtype=bool)]
            assert np.all(w <= math.pi) and np.all(w > 1.0)  # clipped, but not to nothing
            levels = np.array([min_level, 0.5])
            lo, hi = entry_cuts(m, levels)
            e = exact_in_own_branch(name, m, exact[name])
            assert np.all((lo - 1e-12 <= e) & (e <= hi + 1e-12) | np.eye(6, dtype=bool))


def test_saved_simulated_scenario_loads(tmp_path):
    sc = simulate(4, seed=9, drop=0.3, family="tfn")
    path = tmp_path / "sim.json"
    save_scenario(sc, path)
    back = load_scenario(path)
    assert back.n == 4 and back.name == sc.name
    assert np.array_equal(back.truth.x, sc.truth.x)
    assert _params(back) == _params(sc)
    assert all(isinstance(f, TriangularFN) for m in back.matrices().values() for f in m.flat if f is not None)


def test_sensing_range_and_drop():
    n = 20
    full = simulate(n, seed=3)
    d = exact_measurements(full.truth)["distance"]
    off = ~np.eye(n, dtype=bool)
    r = float(np.median(d[off]))
    sr = simulate(n, seed=3, sensing_range=r)
    far = d > r
    assert far.any() and (~far & off).any()
    for name, m in sr.matrices().items():
        present = np.vectorize(lambda f: f is not None, otypes=[bool])(m)
        assert np.array_equal(present, off & ~far), name
    # drop: independent per ordered pair and per matrix; survivors unchanged
    dr = simulate(n, seed=3, sensing_range=r, drop=0.5)
    masks = []
    for name, m in dr.matrices().items():
        present = np.vectorize(lambda f: f is not None, otypes=[bool])(m)
        assert not np.any(present & ~(off & ~far)) and not np.any(np.diag(present))
        frac = present.sum() / (off & ~far).sum()
        assert 0.35 < frac < 0.65, (name, frac)
        assert all(m[i, j].params == sr.matrices()[name][i, j].params for i, j in zip(*np.nonzero(present)))
        masks.append(present)
    assert not np.array_equal(masks[0], masks[1]) and not np.array_equal(masks[1], masks[2])
    assert not np.array_equal(masks[0], masks[0].T)  # ordered pairs drop independently
    none = simulate(n, seed=3, drop=1.0)
    assert all(f is None for m in none.matrices().values() for f in m.flat)
    # Missing entries are unknown in the solver's view: the truth is still contained.
    levels = np.array([0.1, 0.5])
    assert truth_contained(dr.truth, measurement_cuts(dr, levels), levels).all()


@pytest.mark.parametrize(
    "kwargs",
    [dict(family="nope"), dict(measure=("speed",)), dict(measure=("azimuth", "azimuth")), dict(truth_level=0.0),
     dict(truth_level=1.5), dict(angle_spread=0.0), dict(asymmetry=1.0), dict(drop=-0.1), dict(drop=2.0),
     dict(distance_spread=0.0, distance_floor=0.0), dict(min_level=0.0), dict(sensing_range=-1.0)],
)
def test_simulate_rejects_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        simulate(3, **kwargs)


def test_scenario_for():
    t = Truth(np.array([0.0, 1.0]), np.array([0.0, 0.0]), np.array([0.0, 0.0]))
    m = np.full((2, 2), None, dtype=object)
    sc = scenario_for(t, {"distance": m}, name="x")
    assert sc.n == 2 and sc.name == "x" and sc.distance is m and sc.truth is t and sc.azimuth is None
    with pytest.raises(ValueError):
        scenario_for(t, {"speed": m})
    with pytest.raises(ValueError):
        scenario_for(t, {"distance": np.full((3, 3), None, dtype=object)})


# ---------------------------------------------------------------- truth_contained


def _simulated_cuts(seed=6, n=5):
    sc = simulate(n, seed=seed)
    levels = np.array([0.05, 0.25, 0.5])
    return sc, levels, measurement_cuts(sc, levels)


def test_truth_contained_detects_a_moved_cut():
    sc, levels, cuts = _simulated_cuts()
    assert truth_contained(sc.truth, cuts, levels).tolist() == [True, True, True]
    for name in ("azimuth", "distance", "bearing"):
        moved = dict(cuts)
        c = cuts[name].copy()
        c.lo[1, 0, 2] += 5.0
        c.hi[1, 0, 2] += 5.0
        moved[name] = c
        assert truth_contained(sc.truth, moved, levels).tolist() == [True, False, True]
        per = truth_contained(sc.truth, moved, levels, by_name=True)
        assert per[name].tolist() == [True, False, True]
        assert all(v.all() for k, v in per.items() if k != name)
        inside = truth_inside(sc.truth, moved)[name]
        assert inside.shape == (3, 5, 5) and inside.sum() == inside.size - 1 and not inside[1, 0, 2]


def test_truth_contained_angles_modulo_two_pi_and_special_cuts():
    sc, levels, cuts = _simulated_cuts()
    exact = exact_measurements(sc.truth)
    shifted = dict(cuts)
    shifted["azimuth"] = cuts["azimuth"] + I.TWO_PI * np.array([-3.0, 1.0, 7.0])[:, None, None]
    assert truth_contained(exact, shifted, levels).all()  # exact measurements accepted as truth too
    # a 2 pi shift of a distance is a different distance
    shifted = dict(cuts, distance=cuts["distance"] + TWO_PI)
    assert not truth_contained(sc.truth, shifted, levels).any()
    # whole circle / unbounded angle cuts contain everything; empty cuts nothing
    az = cuts["azimuth"].copy()
    az.lo[0, 1, 2], az.hi[0, 1, 2] = 100.0, 100.0 + TWO_PI
    az.lo[1, 1, 2], az.hi[1, 1, 2] = -np.inf, np.inf
    az.lo[2, 1, 2], az.hi[2, 1, 2] = np.nan, np.nan
    assert truth_contained(sc.truth, {"azimuth": az}, levels).tolist() == [True, True, False]
    # the diagonal is 0
    dist = cuts["distance"].copy()
    dist.lo[0, 3, 3], dist.hi[0, 3, 3] = 1.0, 2.0
    assert truth_contained(sc.truth, {"distance": dist}).tolist() == [False, True, True]
    # a single (n, n) level, and mismatches
    assert truth_contained(sc.truth, {"bearing": cuts["bearing"][2]}).tolist() == [True]
    with pytest.raises(ValueError):
        truth_contained(sc.truth, cuts, levels[:2])
    with pytest.raises(ValueError):
        truth_contained(sc.truth, {"matrix": cuts["distance"]})


angle = st.floats(-math.pi, math.pi, exclude_max=True)


@settings(max_examples=300, deadline=None)
@given(angle, st.integers(-20, 20), st.floats(0, 3.0), st.floats(0, 3.0))
def test_truth_contained_angle_in_any_branch(a, k, w1, w2):
    """An angle inside a cut centred on any float translate a + 2k pi is found inside."""
    x = a + k * TWO_PI
    cut = IntervalArray(np.array([[[0.0, x - w1], [0.0, 0.0]]]), np.array([[[0.0, x + w2], [0.0, 0.0]]]))
    exact = {"azimuth": np.array([[0.0, a], [0.0, 0.0]])}
    assert truth_contained(exact, {"azimuth": cut}).tolist() == [True]


@settings(max_examples=300, deadline=None)
@given(angle, st.integers(-20, 20), st.floats(1e-9, 3.0), st.floats(0, 3.0))
def test_truth_contained_angle_outside_every_branch(a, k, gap, w):
    """A cut that starts ``gap`` after a + 2k pi and ends ``gap`` before the next translate misses a."""
    x = a + k * TWO_PI
    cut = IntervalArray(np.array([[[0.0, x + gap], [0.0, 0.0]]]), np.array([[[0.0, x + gap + w], [0.0, 0.0]]]))
    exact = {"azimuth": np.array([[0.0, a], [0.0, 0.0]])}
    assume(gap + w < TWO_PI - 1e-9)
    assert truth_contained(exact, {"azimuth": cut}).tolist() == [False]


def test_a_tfn_group_can_be_simulated_for_level_0():
    """min_level had to be above 0, so a tfn group's cuts at r = 0 (its supports) were not clipped
    to pi: localize refused the group at its natural lowest level."""
    import fuzzloc

    sc = simulate(6, seed=0, measure=("bearing", "distance"), family="tfn", angle_spread=0.5, min_level=0.0)
    res = fuzzloc.localize(sc, levels=(0.0, 0.5))
    assert res.status == ["ok", "ok"] and all(res.truth_kept())
    with pytest.raises(ValueError, match=r"min_level must be in \(0, 1\)"):
        simulate(4, family="gfn", min_level=0.0)
