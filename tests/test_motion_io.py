"""Motion files (fuzzloc-motion/1): exact round trips, sorting, the in-memory API, and one
clear line with exit 2 from the CLI for every kind of bad input."""

import copy
import json
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_fuzz_scenarios import _paths, entry_value, json_value  # the scenario fuzzer's JSON strategies

from fuzzloc import fuzzy
from fuzzloc.cli import main
from fuzzloc.entries import GFN, TFN
from fuzzloc.io import (Motion, MotionError, MotionTruth, build_motion, load_motion, motion_to_dict, parse_motion,
                        save_motion, sequence)
from fuzzloc.simulate_motion import simulate_motion

LEVELS = [0.1, 0.3, 0.6, 1.0]


def base():
    """A small valid file: 3 robots, 2 landmarks, every family of fuzzy number, unsorted lists."""
    return {
        "format": "fuzzloc-motion/1", "name": "base", "n": 3, "meta": {"dt": 0.5, "note": [1, "a"]},
        "landmarks": [{"x": 3, "y": {"tfn": [0.9, 1.0, 1.1]}}, {"x": {"interval": [-1.0, 1.0]}, "y": -2.5}],
        "initial": {"t": -0.25, "x": [0.0, None, {"gfn": [1.0, 0.1, 0.2]}], "y": [0.0, None, 1.0],
                    "heading": [None, None, {"trap": [0.1, 0.2, 0.3, 0.4]}]},
        "odometry": [
            {"t": 0.5, "robot": 1, "v": {"gfn": [0.5, 0.02, 0.03]}, "omega": 0.1},
            {"t": 0.0, "robot": 2, "v": 1, "omega": {"interval": [None, 2.0]}},
            {"t": 0.0, "robot": 1, "v": {"tfn": [0.4, 0.5, 0.7]}, "omega": {"trap": [-0.2, -0.1, 0.1, 0.2]}},
            {"t": 0.0, "robot": 0, "v": {"cuts": {"levels": [0.2, 1.0], "lo": [0.1, 0.2], "hi": [0.5, 0.3]}}, "omega": 0.0},
            {"t": 1.0, "robot": 0, "v": 0.25, "omega": {"gfn": [0.0, 0.01, 0.01]}},
        ],
        "measurements": [
            {"t": 0.31, "from": 1, "to": "L1", "distance": {"tfn": [2.9, 3.0, 3.2]}},
            {"t": 0.27, "from": 0, "to": 1, "bearing": {"gfn": [0.3, 0.05, 0.05]}, "distance": 1.5},
            {"t": 0.27, "from": 2, "to": "L0", "azimuth": {"interval": [0.0, 0.5]}, "bearing": None},
            {"t": 0.9, "from": 1, "to": 0, "azimuth": 2.0, "bearing": {"trap": [-1, -0.5, 0.5, 1]}},
        ],
        "truth": {"t": [0.0, 0.5, 1.0], "x": [[0, 1, 2], [0.1, 1.1, 2.1], [0.2, 1.2, 2.2]],
                  "y": [[0, 0, 1], [0, 0.5, 1], [0, 1, 1]], "heading": [[0, 3.1, -3.1], [0.1, -3.1, 3.1], [0.2, -3.0, 3.0]]},
    }


def assert_same(a: Motion, b: Motion):
    """Every array, number, cut and meta equal (bit for bit)."""
    for key in ("n", "name", "landmarks", "initial_t", "meta"):
        assert getattr(a, key) == getattr(b, key), key
    for key in ("odo_t", "odo_robot", "meas_t", "meas_from", "meas_to"):
        x, y = getattr(a, key), getattr(b, key)
        assert x.dtype == y.dtype and np.array_equal(x, y), key
    assert (a.truth is None) == (b.truth is None)
    if a.truth is not None:
        for key in ("t", "x", "y", "heading"):
            assert np.array_equal(getattr(a.truth, key), getattr(b.truth, key)), key
    assert a.kinds == b.kinds
    for got, want in ((a.odometry_cuts(LEVELS), b.odometry_cuts(LEVELS)), (a.landmark_cuts(LEVELS), b.landmark_cuts(LEVELS))):
        for x, y in zip(got, want):
            assert np.array_equal(x.lo, y.lo) and np.array_equal(x.hi, y.hi)
    for kind in a.kinds:
        (ra, ca), (rb, cb) = a.measurement_cuts(kind, LEVELS), b.measurement_cuts(kind, LEVELS)
        assert np.array_equal(ra, rb) and np.array_equal(ca.lo, cb.lo) and np.array_equal(ca.hi, cb.hi)
    ia, ib = a.initial_cuts(LEVELS), b.initial_cuts(LEVELS)
    for key in ia:
        assert np.array_equal(ia[key].lo, ib[key].lo) and np.array_equal(ia[key].hi, ib[key].hi)


# ---------------------------------------------------------------- round trips and the API


def test_round_trip_of_a_file_with_every_family(tmp_path):
    m = parse_motion(base())
    path = tmp_path / "m.json"
    save_motion(m, path)
    back = load_motion(path)
    assert_same(m, back)
    assert motion_to_dict(back) == motion_to_dict(m)
    assert back.meta == {"dt": 0.5, "note": [1, "a"]}
    # Written once, the file is a fixed point: reading and writing again gives the same text.
    save_motion(back, tmp_path / "again.json")
    assert (tmp_path / "again.json").read_text() == path.read_text()


@pytest.mark.parametrize("family", ["gfn", "tfn"])
def test_round_trip_of_a_simulated_group(tmp_path, family):
    m = simulate_motion(4, steps=15, dt=0.3, seed=7, landmarks=3, landmark_spread=0.2, initial_spread=0.1,
                        measure=("azimuth", "bearing", "distance"), family=family, async_odometry=True, odometry_rate=5)
    path = tmp_path / "sim.json"
    save_motion(m, path)
    back = load_motion(path)
    assert_same(m, back)
    assert back.meta["dt"] == 0.3 and back.meta["seed"] == 7 and back.meta["truth_level"] == 0.5
    assert json.loads(path.read_text())["format"] == "fuzzloc-motion/1"


def test_lists_are_sorted_and_numbers_follow_their_items():
    m = parse_motion(base())
    assert m.odo_robot.tolist() == [0, 0, 1, 1, 2] and m.odo_t.tolist() == [0.0, 1.0, 0.0, 0.5, 0.0]
    v, omega = m.odometry_cuts([1.0])
    assert v.lo[0].tolist()[1:] == [0.25, 0.5, 0.5, 1.0]  # the cores of the samples (0,1), (1,0), (1,0.5), (2,0)
    assert omega.hi[0, 4] >= 2.0 and omega.lo[0, 4] == -np.inf
    # measurements by time, stable: the two at 0.27 keep their file order
    assert m.meas_t.tolist() == [0.27, 0.27, 0.31, 0.9]
    assert m.meas_from.tolist() == [0, 2, 1, 1] and m.meas_to.tolist() == [1, 3, 4, 0]
    rows, cuts = m.measurement_cuts("distance", [1.0])
    assert rows.tolist() == [0, 2] and cuts.lo[0, 0] == 1.5 and cuts.lo[0, 1] <= 3.0 <= cuts.hi[0, 1]
    rows, _ = m.measurement_cuts("bearing", [0.5])
    assert rows.tolist() == [0, 3]  # the null bearing of the measurement to L0 is absent
    rows, cuts = m.measurement_cuts("azimuth", [0.5, 1.0])
    assert rows.tolist() == [1, 3] and cuts.shape == (2, 2)


def test_landmarks_initial_and_times():
    m = parse_motion(base())
    assert m.landmarks == 2 and m.n == 3
    x, y = m.landmark_cuts([0.0, 1.0])
    assert x.shape == (2, 2) and x.lo[0, 0] == 3.0 and x.lo[0, 1] == -1.0 and x.hi[0, 1] == 1.0
    assert y.lo[1, 0] <= 1.0 <= y.hi[1, 0] and y.lo[0, 0] <= 0.9
    init = m.initial_cuts([0.5])
    assert init["x"].lo[0, 0] == 0.0 and np.isinf(init["x"].lo[0, 1]) and np.isinf(init["x"].hi[0, 1])
    assert init["x"].lo[0, 2] < 1.0 < init["x"].hi[0, 2]
    assert np.isinf(init["heading"].lo[0, :2]).all() and 0.1 <= init["heading"].lo[0, 2] <= 0.2
    assert m.initial_t == -0.25 and m.t_start == -0.25 and m.t_end == 1.0


def test_without_initial_every_pose_is_unbounded_and_times_come_from_the_data():
    d = base()
    del d["initial"], d["landmarks"]
    d["measurements"] = [it for it in d["measurements"] if isinstance(it["to"], int)]
    m = parse_motion(d)
    assert m.initial_t is None and m.landmarks == 0 and m.t_start == 0.0 and m.t_end == 1.0
    for c in m.initial_cuts([0.2, 0.9]).values():
        assert c.shape == (2, 3) and np.all(c.lo == -np.inf) and np.all(c.hi == np.inf)
    x, y = m.landmark_cuts([0.5])
    assert x.shape == (1, 0) and y.shape == (1, 0)


def test_level_zero_on_an_unbounded_number_names_its_row():
    m = parse_motion(base())
    with pytest.raises(fuzzy.FuzzyNumberError, match=r"^the speed v of the odometry sample of robot 1 at t = 0.5 is "
                                                     r"gfn\(0.5, 0.02, 0.03\), whose support is unbounded: levels must be > 0"):
        m.odometry_cuts([0.0, 0.5])
    with pytest.raises(fuzzy.FuzzyNumberError, match=r"^the bearing from robot 0 to robot 1 at t = 0.27 is gfn"):
        m.measurement_cuts("bearing", [0.0])
    with pytest.raises(fuzzy.FuzzyNumberError, match=r"^the initial x of robot 2 is gfn"):
        m.initial_cuts([0.0])
    with pytest.raises(ValueError, match="kind must be one of"):
        m.measurement_cuts("speed", [0.5])


def test_truth_at_interpolates_unwraps_and_is_nan_outside():
    tr = parse_motion(base()).truth
    got = tr.at([0.0, 0.25, 0.5, 1.0, -0.1, 1.1])
    assert np.array_equal(got["x"][[0, 2, 3]], tr.x)  # the stored values at the truth's own times
    assert np.allclose(got["x"][1], [0.05, 1.05, 2.05])
    # robot 1 turns from 3.1 through pi to -3.1 (= 3.183): halfway is 3.1416..., not 0
    assert got["heading"][1, 1] == pytest.approx(0.5 * (3.1 + (2 * np.pi - 3.1)), abs=1e-12)
    assert got["heading"][1, 2] == pytest.approx(-3.1 + 0.5 * ((3.1 - 2 * np.pi) + 3.1), abs=1e-12)
    assert np.isnan(got["x"][4:]).all() and np.isnan(got["heading"][4:]).all()
    one = MotionTruth([2.0], [[1.0]], [[2.0]], [[3.0]])
    assert one.at([2.0])["y"].tolist() == [[2.0]] and np.isnan(one.at([2.5])["y"]).all()


def test_an_in_memory_truth_refuses_what_a_file_refuses():
    """A nan heading at one time made every later heading of that robot nan (``at`` unwraps along time),
    so the truth read as lost or unknown at steps where it was given; a file cannot hold one."""
    th = np.array([[0.0, 1.0], [np.nan, 1.0], [0.5, 1.0]])
    with pytest.raises(ValueError, match=r"truth heading\[1\]\[0\] is nan: true poses must be finite"):
        MotionTruth([0.0, 1.0, 2.0], np.zeros((3, 2)), np.zeros((3, 2)), th)
    with pytest.raises(ValueError, match=r"truth x\[0\]\[1\] is inf"):
        MotionTruth([0.0], [[0.0, np.inf]], [[0.0, 0.0]], [[0.0, 0.0]])


def test_build_motion_sorts_and_checks():
    g = sequence(GFN, [[1.0, 0.1, 0.1, np.nan], [2.0, 0.1, 0.1, np.nan], [3.0, 0.1, 0.1, np.nan]])
    w = sequence(TFN, [[-1, 0, 1, np.nan]] * 3)
    dist = sequence(GFN, [[5.0, 0.2, 0.2, np.nan], [6.0, 0.2, 0.2, np.nan]], rows=[1, 0])
    m = build_motion(2, ([0.5, 0.0, 0.0], [0, 1, 0], g, w), ([0.7, 0.2], [0, 1], [1, 0], {"distance": dist}))
    assert m.odo_robot.tolist() == [0, 0, 1] and m.odo_t.tolist() == [0.0, 0.5, 0.0]
    assert m.odometry_cuts([1.0])[0].lo[0].tolist() == [3.0, 1.0, 2.0]
    rows, cuts = m.measurement_cuts("distance", [1.0])
    assert m.meas_t.tolist() == [0.2, 0.7] and cuts.lo[0].tolist() == [5.0, 6.0]
    with pytest.raises(ValueError, match="sorted by"):
        Motion(n=2, name="", odo_t=[0.5, 0.0], odo_robot=[0, 0], meas_t=[], meas_from=[], meas_to=[],
               _numbers={"v": sequence(GFN, [[1, 0, 0, 0]] * 2), "omega": sequence(GFN, [[1, 0, 0, 0]] * 2)})
    with pytest.raises(ValueError, match="has no kind"):
        build_motion(2, ([], [], sequence(GFN, np.zeros((0, 4))), sequence(GFN, np.zeros((0, 4)))),
                     ([0.1], [0], [1], {}))


# ---------------------------------------------------------------- bad input: one line, exit 2


def _set(path, value):
    """A mutation of the base file: ``path`` a tuple of keys and indices; ``value`` DEL to delete."""
    def apply(d):
        target = d
        for key in path[:-1]:
            target = target[key]
        if value is DEL:
            del target[path[-1]]
        else:
            target[path[-1]] = value
        return d
    return apply


DEL = object()
REPEAT = {"t": 0.5, "robot": 1, "v": 1.0, "omega": 0.0}
BAD = [
    (lambda d: [d], None, "the top level must be a JSON object"),
    (_set(("format",), "fuzzloc-scenario/1"), "format", "expected 'fuzzloc-motion/1'"),
    (_set(("speed",), 1), "speed", "unknown key"),
    (_set(("odometry",), DEL), "odometry", "is required"),
    (_set(("n",), 0), "n", "must be a positive integer"),
    (_set(("n",), True), "n", "must be a positive integer"),
    (_set(("name",), 3), "name", "must be a string"),
    (_set(("meta",), [1]), "meta", "must be an object"),
    (_set(("meta", "dt"), -0.5), "meta.dt", "must be a positive number of seconds"),
    (_set(("landmarks", 1, "y"), DEL), "landmarks[1].y", "is required"),
    (_set(("landmarks", 0, "x"), None), "landmarks[0].x", "must be a number or a fuzzy number"),
    (_set(("landmarks", 1, "x"), {"tfn": [3, 2, 1]}), "landmarks[1].x", "a <= b <= c"),
    (_set(("initial", "t"), DEL), "initial.t", "is required"),
    (_set(("initial", "x"), [0.0, 1.0]), "initial.x", "must be a list of n = 3 entries"),
    (_set(("initial", "heading", 1), "north"), "initial.heading[1]", "must be null, a number, or an object"),
    (_set(("initial", "z"), [0, 0, 0]), "initial.z", "unknown key"),
    (_set(("odometry",), {"t": 0}), "odometry", "must be a list"),
    (_set(("odometry", 2), [0.0, 1]), "odometry[2]", "must be an object"),
    (_set(("odometry", 2, "w"), 1.0), "odometry[2].w", "unknown key"),
    (_set(("odometry", 2, "omega"), DEL), "odometry[2].omega", "is required"),
    (_set(("odometry", 1, "robot"), 3), "odometry[1].robot", "must be a robot index in 0..2, got 3"),
    (_set(("odometry", 1, "robot"), True), "odometry[1].robot", "must be a robot index in 0..2, got true"),
    (_set(("odometry", 4, "t"), "1.0"), "odometry[4].t", 'must be a finite number, got "1.0"'),
    (_set(("odometry", 4, "t"), float("nan")), "odometry[4].t", "nan is not a finite number"),
    (_set(("odometry", 3, "t"), 10**400), "odometry[3].t", "is not a finite number"),
    (_set(("odometry", 4, "v"), {"gfn": [1, -1, 0]}), "odometry[4].v", ">= 0"),
    (_set(("odometry", 0, "v"), None), "odometry[0].v", "must be a number or a fuzzy number, got null"),
    (_set(("odometry", 1, "omega"), {"tfn": [0, 1]}), "odometry[1].omega", "tfn needs a list of 3 numbers"),
    (lambda d: d["odometry"].append(dict(REPEAT)) or d, "odometry[5]", "repeats the sample of robot 1 at t = 0.5 of odometry[0]"),
    (_set(("measurements", 2, "to"), "L2"), "measurements[2].to", "L2 is not a landmark: the file has 2 landmarks (L0..L1)"),
    (lambda d: d.pop("landmarks") and d, "measurements[0].to", "L1 is not a landmark: the file has no landmarks"),
    (_set(("measurements", 2, "to"), "X1"), "measurements[2].to", 'must be a robot index in 0..2 or "L<k>"'),
    (_set(("measurements", 2, "to"), 7), "measurements[2].to", 'must be a robot index in 0..2 or "L<k>"'),
    (_set(("measurements", 2, "from"), "L0"), "measurements[2].from", "must be a robot index in 0..2"),
    (_set(("measurements", 1, "to"), 0), "measurements[1]", "from and to are both 0"),
    (_set(("measurements", 1, "t"), DEL), "measurements[1].t", "is required"),
    (_set(("measurements", 2, "t"), float("inf")), "measurements[2].t", "inf is not a finite number"),
    (_set(("measurements", 2, "azimuth"), None), "measurements[2]", "has no measurement"),
    (_set(("measurements", 0, "speed"), 1.0), "measurements[0].speed", "unknown key"),
    (_set(("measurements", 0, "distance"), {"tfn": [-3, -2, -1]}), "measurements[0].distance", "must not be below 0"),
    (_set(("measurements", 3, "bearing"), {"interval": [0, 4]}), "measurements[3].bearing", "wider than pi"),
    (_set(("truth", "t", 2), 0.5), "truth.t[2]", "is not after truth.t[1] = 0.5: truth times must increase"),
    (_set(("truth", "x"), [[0, 1, 2]]), "truth.x", "must be a list of one row per time (3, as truth.t), got 1 rows"),
    (_set(("truth", "y", 1), [0, 1]), "truth.y[1]", "must be a list of n = 3 numbers, got 2 numbers"),
    (_set(("truth", "heading", 1, 2), None), "truth.heading[1][2]", "must be a finite number, got null"),
    (_set(("truth", "heading"), DEL), "truth.heading", "is required"),
    (lambda d: {**d, "odometry": [], "measurements": []}, "odometry", "neither odometry nor measurements"),
    (lambda d: {**d, "landmarks": d["landmarks"][:1]}, "measurements[0].to",
     "L1 is not a landmark: the file has 1 landmark (L0)"),
]


def _one_line_exit_2(args):
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2, (r.output, r.exception)
    assert isinstance(r.exception, SystemExit)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    return lines[0]


@pytest.mark.parametrize("mutate, entry, reason", BAD, ids=[f"{k}:{b[1]}" for k, b in enumerate(BAD)])
def test_bad_input_is_one_line_naming_file_entry_and_reason(tmp_path, mutate, entry, reason):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(mutate(copy.deepcopy(base()))))
    line = _one_line_exit_2(["track", str(path), "--levels", "0.5", "-q"])
    where = f"{path}: {entry}: " if entry else f"{path}: "
    assert where in line and reason in line, line
    with pytest.raises(MotionError) as info:  # the same from the library
        load_motion(path)
    assert info.value.entry == entry


def test_the_first_bad_item_is_the_one_named():
    d = base()
    d["odometry"][3]["robot"] = -1
    d["odometry"][1]["robot"] = 9
    with pytest.raises(MotionError, match=r"odometry\[1\]\.robot"):
        parse_motion(d)


def test_unreadable_files(tmp_path):
    assert "no such file" in _one_line_exit_2(["track", str(tmp_path / "none.json")])
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "fuzzloc-motion/1", "n": 2,')
    assert f"{bad}: not valid JSON (line 1" in _one_line_exit_2(["track", str(bad)])
    assert "is a directory, not a motion file" in str(pytest.raises(MotionError, load_motion, tmp_path).value)


def test_a_bad_file_in_a_real_process(tmp_path):
    d = base()
    d["odometry"][4]["t"] = None
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    p = subprocess.run([sys.executable, "-m", "fuzzloc.cli", "track", str(path)], capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.strip() == f"fuzzloc: error: {path}: odometry[4].t: must be a finite number, got null"


# ---------------------------------------------------------------- fuzzing


@st.composite
def mutated(draw):
    """The base file with 1 to 3 random edits: a value replaced (any JSON, or a fuzzy number
    with random parameters), deleted, or a list cut short."""
    d = base()
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(list(_paths(d))[1:]))
        parent = d
        for p in path[:-1]:
            parent = parent[p]
        key, kind = path[-1], draw(st.sampled_from(["replace", "delete", "entry", "truncate"]))
        if kind == "delete":
            del parent[key]
        elif kind == "truncate" and isinstance(parent[key], list):
            parent[key] = parent[key][: draw(st.integers(0, max(0, len(parent[key]) - 1)))]
        else:
            parent[key] = draw(entry_value if kind == "entry" else json_value)
    return d


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_fuzzed_files_are_read_or_named_never_a_crash(d):
    try:
        m = parse_motion(d, "fuzz.json")
    except MotionError as exc:
        assert str(exc).startswith("fuzz.json") and "\n" not in str(exc)
        return
    back = parse_motion(json.loads(json.dumps(motion_to_dict(m))), "again.json")
    assert motion_to_dict(back) == motion_to_dict(m)
    for part in (m.odometry_cuts([0.5, 1.0]), m.landmark_cuts([0.5]), m.initial_cuts([0.5]).values()):
        assert all(np.all(~(c.lo > c.hi)) for c in part)
