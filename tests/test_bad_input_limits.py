"""Bad input found by the second audit of the input surfaces: keys given twice, sizes beyond what
the tables can index, time spans beyond any grid of steps, a truth that covers only part of a run,
names with control characters. Each refused in one line naming the file, the entry (or option)
and the reason, exit status 2, no traceback, no warning; or, for the truth, reported as it is."""

from __future__ import annotations

import copy
import json
import pathlib
import re
import sys
import warnings

import numpy as np
import pytest
import fuzzloc
from fuzzloc.errors import one_line
from fuzzloc.names import MAX_ROBOTS

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from test_bad_input_audit import _invoke, _one_line_exit_2  # noqa: E402 -- the first audit's helpers

#: two robots with odometry, a landmark, one measurement, and a truth over t = 0 .. 0.5
MOTION = {
    "format": "fuzzloc-motion/1", "name": "two robots", "n": 2, "meta": {"dt": 0.5},
    "landmarks": [{"x": 3.0, "y": {"tfn": [0.9, 1.0, 1.1]}}],
    "initial": {"t": 0.0, "x": [0.0, None], "y": [0.0, None], "heading": [{"tfn": [0.05, 0.1, 0.15]}, None]},
    "odometry": [{"t": 0.0, "robot": 0, "v": {"tfn": [0.45, 0.5, 0.55]}, "omega": {"tfn": [0.08, 0.1, 0.12]}},
                 {"t": 0.0, "robot": 1, "v": 0.3, "omega": 0.0}],
    "measurements": [{"t": 0.27, "from": 0, "to": 1, "bearing": {"tfn": [-0.15, -0.05, 0.05]},
                      "distance": {"tfn": [0.8, 0.87, 0.95]}}],
    "truth": {"t": [0.0, 0.5], "x": [[0.0, 1.0], [0.248, 1.0001]], "y": [[0.0, 0.0], [0.0312, 0.15]],
              "heading": [[0.1, 1.57], [0.15, 1.57]]},
}
SCENARIO = '{"format": "fuzzloc-scenario/1", "n": 2, "distance": [[null, {"tfn": [9, 10, 11]}], [DUP, null]]}'


@pytest.mark.parametrize("text, key", [
    (SCENARIO.replace("DUP", '{"tfn": [9, 10, 11], "tfn": [1, 2, 3]}'), r"distance\[1\]\[0\]\.tfn"),  # its entry named
    (SCENARIO.replace("DUP", "null").replace('"n": 2,', '"n": 2, "n": 3,'), "n"),
])
def test_a_key_given_twice_is_refused_not_resolved_to_the_last(tmp_path, text, key):
    p = tmp_path / "s.json"
    p.write_text(text)
    with pytest.raises(fuzzloc.ScenarioError, match=f"{key}: given twice in one object"):
        fuzzloc.load_scenario(p)
    _one_line_exit_2(_invoke("contract", p, "-q"), str(p), key.replace("\\", ""), "given twice")


def test_a_motion_key_given_twice_is_refused(tmp_path):
    p = tmp_path / "m.json"
    p.write_text(json.dumps(MOTION).replace('"v": 0.3', '"v": 0.3, "v": 30.0'))
    with pytest.raises(fuzzloc.MotionError, match=r"odometry\[1\]\.v: given twice"):
        fuzzloc.load_motion(p)


@pytest.mark.parametrize("n", [MAX_ROBOTS + 1, 2**33, 2**70])
def test_a_robot_count_beyond_the_tables_is_refused(tmp_path, n):
    """2**70 once raised an OverflowError; 2**33 made two different pairs collide in their int64 keys."""
    p = tmp_path / "s.json"
    p.write_text(json.dumps({"format": "fuzzloc-scenario/1", "n": n, "measurements": [
        {"from": 0, "to": 5, "distance": 3.0}, {"from": 2**31, "to": 5, "distance": 3.0}]}))
    _one_line_exit_2(_invoke("contract", p, "-q"), "n: must be a positive integer up to 2147483647")
    m = tmp_path / "m.json"
    m.write_text(json.dumps(dict(MOTION, n=n)))
    with pytest.raises(fuzzloc.MotionError, match="n: must be a positive integer up to"):
        fuzzloc.load_motion(m)


@pytest.mark.parametrize("change, args, needle", [
    (("measurements", 0, "t"), (), "1e+308 s"),  # a measurement at t = 1e308: once an OverflowError
    (("meta", "dt"), (), "dt = 1e-300 s"),  # once numpy's "Maximum allowed size exceeded"
    (None, ("--dt", "1e-12"), "makes 5e+11 steps"),  # once "not enough memory to track its 2 robots"
])
def test_a_grid_of_too_many_steps_is_refused_with_its_count(tmp_path, change, args, needle):
    d = copy.deepcopy(MOTION)
    if change is not None:
        x = d
        for k in change[:-1]:
            x = x[k]
        x[change[-1]] = 1e308 if change[-1] == "t" else 1e-300
    p = tmp_path / "m.json"
    p.write_text(json.dumps(d))
    _one_line_exit_2(_invoke("track", p, "-q", *args), str(p), needle, "more than 10,000,000")


def test_steps_the_truth_does_not_cover_are_not_counted_as_lost(tmp_path):
    """An odometry sample at t = -1 adds steps before the truth's first time: those have no truth,
    which once read as TRUTH LOST in half of the robot-steps."""
    d = copy.deepcopy(MOTION)
    d["odometry"].append({"t": -1.0, "robot": 0, "v": 0.4, "omega": 0.0})
    p, out = tmp_path / "m.json", tmp_path / "t.json"
    p.write_text(json.dumps(d))
    r = _invoke("track", p, "--out", out)
    assert r.exit_code == 0 and "TRUTH LOST" not in r.output, r.output
    assert "truth inside (of the 4 the truth covers)" in r.output, r.output
    res = fuzzloc.track(fuzzloc.load_motion(p), levels=[0.5])
    known = res.truth_known()
    assert known.tolist() == [[False, False], [False, False], [True, True], [True, True]]
    assert res.truth_inside()[0][known].all()
    assert json.loads(out.read_text())["truth_inside"] == [[None, None, True, True], [None, None, True, True]]


@pytest.mark.parametrize("args, needles", [
    (("-n", "200000"), ("--robots", "measured pairs, more than 50,000,000", "--sensing-range")),
    (("-n", "3", "--steps", "1000000000", "--dt", "0.5"), ("--steps", "more than 50,000,000")),
    (("-n", "3", "--steps", "3", "--dt", "0.5", "--rate", "1e12"), ("--rate",)),
    (("-n", "3", "--steps", "3", "--dt", "0.5", "--landmarks", "1000000000"), ("--landmarks",)),
    (("-n", "3", "--seed", "-1"), ("--seed",)),
])
def test_a_simulation_too_large_is_refused_at_once(tmp_path, args, needles):
    """Once refused only after tens of seconds, by a MemoryError, naming other options."""
    _one_line_exit_2(_invoke("simulate", *args, "--out", tmp_path / "x.json"), *needles)
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize("text", ["0_5", "nan", "inf", "0x1", "1e"])
def test_levels_are_decimal_numbers(tmp_path, text):
    """float() also reads '0_5' (as 5.0), 'nan' and 'inf'."""
    p = tmp_path / "s.json"
    p.write_text(SCENARIO.replace("DUP", "null"))
    _one_line_exit_2(_invoke("contract", p, "-q", "--levels", text), "--levels: expected comma-separated numbers")


def test_names_with_control_characters_are_escaped_on_one_line(tmp_path):
    assert one_line("ロボット\n\u202eevil") == "ロボット\\n\\u202eevil"  # printable scripts kept
    d = json.loads(SCENARIO.replace("DUP", "null"))
    d["name"] = "two\nrobots"
    p = tmp_path / "s.json"
    p.write_text(json.dumps(d))
    r = _invoke("contract", p, "--levels", "0.5")
    assert r.stdout.splitlines()[0].startswith("two\\nrobots: "), r.stdout
    bad = tmp_path / "a\nb.json"
    bad.write_text("{")
    _one_line_exit_2(_invoke("contract", bad, "-q"), "a\\nb.json", "not valid JSON")


def test_bounds_near_the_largest_double_warn_nothing(tmp_path):
    """The midpoint of an interval or a trapezoid once overflowed (numpy's RuntimeWarning on stderr)."""
    big = 1.5e308
    d = {"format": "fuzzloc-scenario/1", "n": 2,
         "distance": [[None, {"interval": [big, 1.7e308]}], [{"trap": [big, 1.6e308, 1.65e308, 1.7e308]}, None]]}
    p = tmp_path / "s.json"
    p.write_text(json.dumps(d))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sc = fuzzloc.load_scenario(p)
        res = fuzzloc.contract(sc, ("dist",), levels=[0.5])
    assert np.isfinite(res.matrices["distance"].cuts.lo[0, 0, 1])


@pytest.mark.parametrize("levels", [0.5, [True], ["0.5"], "0.5", np.array([True]), np.array([[0.5]])])
def test_levels_are_a_sequence_of_numbers_for_every_solver(levels):
    """``track`` once took a bare number and ``contract`` a bool (as 1.0) or a string (as its number)."""
    sc = fuzzloc.simulate(3, seed=1, measure=["distance"])
    with pytest.raises(ValueError, match="levels must be a sequence of numbers"):
        fuzzloc.contract(sc, levels=levels)
    with pytest.raises(ValueError, match="levels must be a sequence of numbers"):
        fuzzloc.track(fuzzloc.simulate_motion(2, 3, 0.5, seed=1), levels=levels)


@pytest.mark.parametrize("kw, needle", [
    (dict(rtol=float("nan")), "rtol must be a finite number >= 0"),  # once: one sweep, called converged
    (dict(rtol=-1.0), "rtol must be"),
    (dict(max_sweeps=0), "max_sweeps must be an integer from 1 to"),  # once: inconsistent levels reported ok
    (dict(max_sweeps=1.5), "max_sweeps must be"),
    (dict(threads=0), "threads must be an integer from 1 to 2147483647 or None"),
    (dict(max_robots=float("nan")), "max_robots must be"),  # once: no limit at all
    (dict(max_variants=float("nan")), "max_variants must be"),
    (dict(constraints=()), "no constraint given"),
    (dict(constraints="az"), "got the string 'az'"),  # once: the constraints 'a' and 'z'
    (dict(reference=2), "reference: only with the poses"),  # once: ignored
    (dict(poses="no"), "poses must be True or False"),  # once: poses computed
])
def test_solver_arguments_are_checked(kw, needle):
    """The third audit (the Python API): arguments once ignored, misread or failing deep inside."""
    sc = fuzzloc.simulate(4, seed=1, measure=["azimuth", "distance"])
    with pytest.raises(ValueError, match=needle):
        fuzzloc.contract(sc, **{"levels": [0.5], **kw})


def test_a_progress_that_is_no_function_is_refused_by_name():
    """A hunt: ``progress=5`` raised ``'int' object is not callable`` from inside the fixed point."""
    sc = fuzzloc.simulate(3, seed=1, measure=["distance"])
    with pytest.raises(TypeError, match=r"progress must be a function progress\(sweep, box\) or None, got int 5"):
        fuzzloc.localize(sc, levels=[0.5], progress=5)
    with pytest.raises(TypeError, match=r"progress must be a function progress\(done_steps, total_steps\)"):
        fuzzloc.track(fuzzloc.simulate_motion(2, 3, 0.5, seed=1), levels=[0.5], progress="yes")
    seen = []
    fuzzloc.track(fuzzloc.simulate_motion(2, 3, 0.5, seed=1), levels=[0.5], progress=lambda d, t: seen.append((d, t)))
    assert seen and seen[-1][0] == seen[-1][1]
    box, _ = fuzzloc.solve.initial_box(sc, ("dist",), [0.5])
    c = fuzzloc.solve._joint_contractor(("dist",), fuzzloc.solve.storage_pairs(sc, ["distance"]))
    with pytest.raises(TypeError, match="progress must be a function"):  # the public fixed point too
        fuzzloc.fixpoint(c, box, progress=5)


def test_fixpoint_and_track_tolerances_are_checked():
    sc = fuzzloc.simulate(3, seed=1, measure=["distance"])
    box, _ = fuzzloc.solve.initial_box(sc, ("dist",), [0.5])
    c = fuzzloc.solve._joint_contractor(("dist",), fuzzloc.solve.storage_pairs(sc, ["distance"]))
    for kw in (dict(rtol=float("nan")), dict(atol=-1.0), dict(max_sweeps=0)):
        with pytest.raises(ValueError, match="must be"):
            fuzzloc.fixpoint(c, box, **kw)
    motion = fuzzloc.simulate_motion(2, 3, 0.5, seed=1)
    for kw in (dict(rtol=float("nan")), dict(passes=0), dict(threads=-1)):
        with pytest.raises(ValueError, match="must be"):
            fuzzloc.track(motion, **kw)


def test_result_accessors_check_their_arguments():
    """robots_outside(None) once listed robots 9 to 19 of a group of 4; entry(-1, 0) read robot 3's."""
    res = fuzzloc.localize(fuzzloc.simulate(4, seed=1, measure=["azimuth", "distance"]), levels=[0.2, 0.5])
    for level in (None, True, -1, 2, 0.5):
        with pytest.raises(ValueError, match="level index"):
            res.robots_outside(level)
    for i in (-1, 4, True, 1.5, None):
        with pytest.raises(ValueError, match="robot"):
            res.entry("azimuth", i, 0)
    with pytest.raises(ValueError, match="no matrix 'bearing'"):
        res.dense("bearing")
    assert res.robots_outside(1).tolist() == []


@pytest.mark.parametrize("edit, entry, reason", [
    (("distance", 0, 1, "tfn", (-3, -2, -1)), "distance[0][1]", "must not be below 0"),  # once: every level empty
    (("distance", 0, 0, "tfn", (1, 2, 3)), "distance[0][0]", "diagonal entry must be null or 0"),  # once: ignored
    (("azimuth", 1, 1, "tfn", (1, 2, 3)), "azimuth[1][1]", "diagonal entry"),
])
def test_entries_edited_in_memory_are_checked_as_in_files(edit, entry, reason):
    sc = fuzzloc.simulate(4, seed=3, measure=["azimuth", "distance"])
    m, i, j, family, params = edit
    getattr(sc, m)[i, j] = getattr(fuzzloc, family)(*params)
    with pytest.raises(fuzzloc.ScenarioError, match=f"{re.escape(entry)}: .*{reason}"):
        fuzzloc.contract(sc, levels=[0.5])


@pytest.mark.parametrize("kw, needle", [
    (dict(n=2, azimuth=np.full((3, 3), None, object)), "azimuth: expected a matrix of 2 x 2"),  # once: robot 2 dropped
    (dict(n=-1), "n must be a number of robots"),
    (dict(n=1.5), "n must be"), (dict(n="3"), "n must be"), (dict(n=True), "n must be"),
    (dict(n=3, azimuth="x"), "azimuth: expected a matrix of 3 x 3"),
    (dict(n=3, truth="abc"), "truth must be a Truth of 3 real positions"),  # once: failed in truth_kept
])
def test_the_scenario_constructor_checks_what_it_is_given(kw, needle):
    from fuzzloc.scenario import Scenario

    with pytest.raises(ValueError, match=needle):
        Scenario(**kw)
    sc = fuzzloc.simulate(4, seed=1)
    with pytest.raises(ValueError, match="distance: expected a matrix of 4 x 4"):
        sc.distance = "x"


def test_the_robot_count_of_a_scenario_is_fixed():
    sc = fuzzloc.simulate(4, seed=1)
    with pytest.raises(AttributeError):  # once: taken, and localize returned a group of 5 robots, one never measured
        sc.n = 5
    assert sc.n == 4


@pytest.mark.parametrize("value", ["x", 3.0, object()])
def test_a_wrongly_typed_entry_names_its_matrix_and_entry(value):
    sc = fuzzloc.simulate(4, seed=1, measure=["azimuth", "distance"])
    sc.azimuth[2, 1] = value  # once: "entry 0 is 'x'", the matrix and the robots unnamed
    with pytest.raises(TypeError, match=r"simulated-n4-seed1: azimuth\[2\]\[1\] is .*not a fuzzy number or None"):
        fuzzloc.localize(sc, levels=[0.5])


@pytest.mark.parametrize("call, error, needle", [
    (lambda: fuzzloc.tfn(1, 2, 3).cut("0.5"), "LevelError", "levels must be real numbers, got '0.5'"),  # once: 0.5
    (lambda: fuzzloc.tfn(1, 2, 3).cut(True), "LevelError", "got True"),  # once: the 1-cut
    (lambda: fuzzloc.tfn(1, 2, 3).cut(np.array(["0.5"])), "LevelError", "levels must be real numbers"),
    (lambda: fuzzloc.tfn(True, 2, 3), "FuzzyNumberError", "needs real numbers, got a=True"),  # once: tfn(1, 2, 3)
    (lambda: fuzzloc.gfn(1, np.True_, 2), "FuzzyNumberError", "got s1=np.True_"),
    (lambda: fuzzloc.IntervalArray("1"), "TypeError", "interval bounds must be real numbers, got '1'"),  # once: [1, 1]
    (lambda: fuzzloc.IntervalArray(0.0, [True]), "TypeError", "interval bounds must be real numbers"),
    (lambda: fuzzloc.IntervalArray(np.array([1, "2"], dtype=object)), "TypeError", "real numbers"),
])
def test_strings_and_booleans_are_not_numbers(call, error, needle):
    with pytest.raises(Exception, match=re.escape(needle)) as caught:
        call()
    assert type(caught.value).__name__ == error


def test_numbers_of_every_real_type_are_still_numbers():
    from fractions import Fraction

    assert fuzzloc.tfn(np.int64(1), Fraction(2), np.float32(3)).cut(np.float32(0.5)).lo == 1.5
    x = fuzzloc.IntervalArray(np.arange(3), np.array([Fraction(7, 2)] * 3, dtype=object))
    assert x.lo.tolist() == [0.0, 1.0, 2.0] and x.hi.tolist() == [3.5] * 3


def test_a_matrix_held_as_an_array_is_read_once_per_solve(monkeypatch):
    """Each read of an edited array is a pass over its n² objects: the checks of edited entries once
    read them again, and the solver read them several times more."""
    from fuzzloc.entries import FuzzyEntries

    sc = fuzzloc.simulate(6, seed=2, measure=["azimuth", "distance"])
    sc.azimuth[0, 1] = sc.azimuth[0, 1]  # both held as arrays, as after an edit
    sc.distance[0, 1] = sc.distance[0, 1]
    reads = []
    original = FuzzyEntries.from_dense.__func__
    monkeypatch.setattr(FuzzyEntries, "from_dense", classmethod(lambda cls, *a, **k: reads.append(1) or original(cls, *a, **k)))
    res = fuzzloc.localize(sc, levels=[0.5], outliers=1, max_variants=10**6)
    assert res.status == ["ok"] and len(reads) == 2
    assert sc.held_as_array("azimuth")  # the caller's scenario is left as it was
