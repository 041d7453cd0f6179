"""The Python API as a new user drives it (the API hunt of session 16): numpy scalars in, files
written whole, a truth checked as a file's is, and errors that name the argument."""

import json

import numpy as np
import pytest

import fuzzloc
from fuzzloc.scenario import Truth


@pytest.fixture(scope="module")
def group():
    return fuzzloc.simulate(4, seed=2, measure=("azimuth", "distance"))


def test_numpy_scalars_are_saved_as_plain_numbers(tmp_path):
    sc = fuzzloc.simulate(4, seed=np.int64(1), measure=("azimuth", "distance"), angle_spread=np.float32(0.05))
    path = tmp_path / "g.json"
    fuzzloc.save_scenario(sc, path)
    back = fuzzloc.load_scenario(path)
    assert back.meta["meta"]["seed"] == 1 and isinstance(back.meta["meta"]["seed"], int)
    m = fuzzloc.simulate_motion(3, steps=3, dt=np.float32(0.5), seed=np.int64(1))
    fuzzloc.save_motion(m, tmp_path / "m.json")
    assert fuzzloc.load_motion(tmp_path / "m.json").n == 3


def test_a_value_json_cannot_hold_leaves_the_file_as_it_was(tmp_path, group):
    path = tmp_path / "g.json"
    fuzzloc.save_scenario(group, path)
    before = path.read_text()
    group.meta["meta"]["odd"] = object()
    try:
        with pytest.raises(TypeError, match="not a JSON value"):
            fuzzloc.save_scenario(group, path)
    finally:
        del group.meta["meta"]["odd"]
    assert path.read_text() == before


def test_a_numpy_reference_robot_is_a_plain_int_in_the_result(group):
    r = fuzzloc.localize(group, levels=(0.2, 0.5), reference=np.int64(1))
    assert type(r.reference) is int
    json.dumps(r.to_dict())


def test_truth_of_lists_is_taken_as_arrays(tmp_path, group):
    sc = fuzzloc.Scenario(4, azimuth=group.azimuth, distance=group.distance,
                          truth=Truth(group.truth.x.tolist(), group.truth.y.tolist()))
    assert sc.truth.x.dtype == float
    fuzzloc.save_scenario(sc, tmp_path / "t.json")
    assert fuzzloc.load_scenario(tmp_path / "t.json").truth.x.tolist() == group.truth.x.tolist()


@pytest.mark.parametrize("bad, message", [(np.nan, r"truth.x\[2\]: nan is not a finite number"),
                                          (np.inf, r"truth.x\[2\]: inf is not a finite number")])
def test_a_non_finite_truth_is_refused_as_a_file_refuses_it(group, bad, message):
    x = group.truth.x.copy()
    x[2] = bad
    with pytest.raises(ValueError, match=message):
        fuzzloc.Scenario(4, azimuth=group.azimuth, truth=Truth(x, group.truth.y))
    with pytest.raises(ValueError, match="offsets between robots overflow"):
        fuzzloc.Scenario(4, azimuth=group.azimuth, truth=Truth(np.array([0, 1e308, -1e308, 0]), group.truth.y))


@pytest.mark.parametrize("seed", [-1, 1.5, "1", True])
def test_a_bad_seed_is_named(seed):
    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        fuzzloc.simulate(3, seed=seed)
    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        fuzzloc.simulate_motion(3, steps=2, dt=0.5, seed=seed)


def test_names_given_as_one_string_get_a_hint_that_works(group):
    with pytest.raises(ValueError, match=r"e\.g\. \('azimuth', 'distance'\), got the string"):
        fuzzloc.simulate(3, measure="azimuth,distance")
    with pytest.raises(ValueError, match=r"e\.g\. \('az', 'dist'\), got the string"):
        fuzzloc.contract(group, constraints="az, dist")
    fuzzloc.contract(group, constraints=("az", "dist"), levels=(0.5,))  # the hint, followed


def test_localize_names_itself_for_an_unknown_keyword(group):
    with pytest.raises(TypeError, match=r"localize\(\) got an unexpected keyword argument 'foo'"):
        fuzzloc.localize(group, foo=1)


def test_membership_names_x_and_y_for_shapes_that_do_not_broadcast(group):
    r = fuzzloc.localize(group, levels=(0.2, 0.5))
    for refine in (True, False):
        with pytest.raises(ValueError, match=r"membership: x and y must have shapes that broadcast together, got \(3,\) and \(2,\)"):
            r.membership(1, [0, 1, 2], [0, 1], refine=refine)
    from fuzzloc.intervals import IntervalArray
    from fuzzloc.regions import feasible
    with pytest.raises(ValueError, match="bx and by must be one box each, or as many"):
        feasible(r, 0, 1, IntervalArray(np.array([1.0, 2.0])), IntervalArray(np.array([1.0, 2.0, 3.0])))


def test_a_result_read_back_says_it_holds_no_initial_cuts(tmp_path, group):
    r = fuzzloc.localize(group, levels=(0.2, 0.5))
    assert r.dense("azimuth", initial=True).cuts.shape == (2, 4, 4)
    back = fuzzloc.Result.from_dict(json.loads(json.dumps(r.to_dict())))
    with pytest.raises(ValueError, match="holds no initial cuts"):
        back.dense("azimuth", initial=True)
    assert back.dense("azimuth").cuts.shape == (2, 4, 4)


def test_robots_outside_without_a_truth_does_not_blame_a_file():
    sc = fuzzloc.simulate(4, seed=3, measure=("azimuth", "distance"))
    sc.truth = None
    r = fuzzloc.localize(sc, constraints=("az", "dist", "azdist"), levels=(0.2,))
    with pytest.raises(ValueError, match="no truth was given: its scenario has none"):
        r.robots_outside(0)


@pytest.mark.filterwarnings("ignore::fuzzloc.errors.AngleUnitWarning")
@pytest.mark.parametrize("turns", [1e9, 1e12, 1e13])
def test_the_truth_check_of_a_cut_written_many_turns_out_misses_a_wrong_angle(turns):
    """A slack of 1e-12 rad per turn was 1 rad at 1e12 turns: a cut 0.9 rad from the truth read as
    holding it, while ``angles.in_arc`` (the check of ``truth_kept``) said no."""
    from fuzzloc.angles import in_arc
    from fuzzloc.intervals import IntervalArray
    from fuzzloc.truth import truth_contained

    truth = Truth(np.array([0.0, 0.0]), np.array([0.0, 1.0]))  # robot 1 due north: azimuth 0
    shift = 2 * np.pi * turns
    lo = np.array([[[0.0, 0.9 + shift], [np.pi - 0.1, 0.0]]])
    hi = np.array([[[0.0, 1.1 + shift], [np.pi + 0.1, 0.0]]])
    assert truth_contained(truth, {"azimuth": IntervalArray(lo, hi)}).tolist() == [False]
    assert not in_arc(0.0, lo[0, 0, 1], hi[0, 0, 1])
    near = np.array([[[0.0, -1e-3 + shift], [np.pi - 0.1, 0.0]]])  # holding 0 by a margin far above the rounding
    assert truth_contained(truth, {"azimuth": IntervalArray(near, hi)}).tolist() == [True]


@pytest.mark.parametrize("peak", [0.0, 0.05, -0.05, 1.2])
def test_a_missing_azimuth_is_narrowed_by_its_reverse_across_the_turns_end(peak):
    """Robot 1 sees robot 0 towards ``peak`` (near north): ``α_01`` lies near ``peak + π``, an arc
    across ±π. The missing entry started as ``[-π, π]``, which splits that arc: the antipodal
    relation (a hull in the entry's branch) left it the whole turn, on both engines."""
    from fuzzloc.angles import in_arc
    from fuzzloc.scenario import Scenario

    A = np.full((2, 2), None, dtype=object)
    A[1, 0] = fuzzloc.tfn(peak - 0.2, peak, peak + 0.2)
    cuts = []
    for engine in ("compiled", "reference"):
        r = fuzzloc.contract(Scenario(2, azimuth=A), constraints=("az",), levels=[0.0, 0.5], engine=engine)
        c = r.matrices["azimuth"].cuts
        lo, hi = c.lo[:, 0, 1], c.hi[:, 0, 1]
        assert np.allclose(hi - lo, [0.4, 0.2], atol=1e-9)
        for true in (peak + np.pi, peak + np.pi - 0.19, peak + np.pi + 0.19):  # every α_01 the cut at 0 allows
            assert in_arc(true, lo[0], hi[0])
        assert abs(0.5 * (lo + hi)).max() <= np.pi + 1e-9  # the reported branch: within π of 0
        cuts.append((lo.tolist(), hi.tolist()))
    assert np.allclose(cuts[0], cuts[1], rtol=1e-13, atol=0)  # the engines round apart by ulps


def test_empty_pose_matrices_are_named_not_the_constraints():
    sc = fuzzloc.simulate(4, seed=1, measure=("bearing", "distance"))
    with pytest.raises(ValueError, match="pose_matrices: none given"):
        fuzzloc.localize(sc, constraints=("br", "dist"), levels=(0.2, 0.5), pose_matrices=())


def _facing(h1):
    """Three robots with exact bearings and distances (tfn, half-width 0.05 and 0.1), robot 1's heading ``h1``."""
    import math

    x, y, h = [0.0, 10.0, 0.0], [0.0, 0.0, 10.0], [0.0, h1, 0.5]
    B = np.full((3, 3), None, dtype=object)
    D = np.full((3, 3), None, dtype=object)
    for i in range(3):
        for j in range(3):
            if i != j:
                b = (math.atan2(y[j] - y[i], x[j] - x[i]) - h[i] + math.pi) % (2 * math.pi) - math.pi
                d = math.hypot(x[j] - x[i], y[j] - y[i])
                B[i, j], D[i, j] = fuzzloc.tfn(b - 0.05, b, b + 0.05), fuzzloc.tfn(d - 0.1, d, d + 0.1)
    return fuzzloc.Scenario(3, bearing=B, distance=D, truth=Truth(np.array(x), np.array(y), np.array(h)))


@pytest.mark.parametrize("engine", ["compiled", "reference"])
@pytest.mark.parametrize("h1", [np.pi - 0.02, -np.pi + 0.02, np.pi, 1.0])
def test_a_heading_near_pi_is_narrowed_as_one_elsewhere(engine, h1):
    """Robot 1's heading arc crosses ±π: the start turn [-π, π] split it, and its hull was the
    whole turn (the same group with the heading at 1.0 gave an arc 0.2 wide)."""
    from fuzzloc.angles import in_arc

    r = fuzzloc.localize(_facing(h1), constraints=("br", "dist", "brdist"), levels=(0.0, 0.5), reference=0, engine=engine)
    H = r.poses["heading"].cuts
    assert r.status == ["ok", "ok"] and all(r.truth_kept())
    assert (H.hi[:, 1] - H.lo[:, 1]).max() < 0.25
    assert in_arc(h1, H.lo[:, 1], H.hi[:, 1]).all()
    assert np.all(H.lo[1] >= H.lo[0]) and np.all(H.hi[1] <= H.hi[0])  # the levels nested in one branch


def test_the_pose_relations_alone_are_a_request():
    """``localize(sc, (), pose_matrices=...)`` (the pose relations alone, as ``bench.pose_widths``
    asks for them) was refused as "no constraint given" since the arguments' third audit."""
    sc = fuzzloc.simulate(5, seed=2, measure=("bearing", "distance"))
    for engine in ("compiled", "reference"):
        r = fuzzloc.localize(sc, (), levels=(0.2, 0.5), pose_matrices=("bearing", "distance"), engine=engine)
        assert r.status == ["ok", "ok"] and all(r.truth_kept()) and r.constraints == ()
    with pytest.raises(ValueError, match="no constraint given"):
        fuzzloc.localize(sc, (), levels=(0.2,))
    with pytest.raises(ValueError, match="no constraint given"):
        fuzzloc.contract(sc, (), levels=(0.2,))
