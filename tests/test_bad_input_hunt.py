"""Bad input found by a second adversarial hunt (files, options and the Python API): each case
was a traceback, an obscure numpy or numba error, or a silently wrong answer, and is now a clear
message (exit status 2 from the command) or the right answer.

The commands run in process (click's CliRunner), small inputs only.
"""

from __future__ import annotations

import copy
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

import fuzzloc
from fuzzloc.cli import main
from fuzzloc.entries import TFN, FuzzyEntries
from fuzzloc.errors import AngleUnitWarning
from fuzzloc.result_file import parse_result
from fuzzloc.scenario import Scenario, ScenarioError, Truth
from test_bad_input_audit import GROUP, _one_line_exit_2  # tests/ is on sys.path

P = np.array([[9.0, 10.0, 11.0, np.nan]])
MOTION = {"format": "fuzzloc-motion/1", "name": "two robots", "n": 2, "meta": {"dt": 0.5},
          "odometry": [{"t": 0.0, "robot": 0, "v": {"tfn": [0.45, 0.5, 0.55]}, "omega": {"tfn": [0.08, 0.1, 0.12]}},
                       {"t": 0.0, "robot": 1, "v": 0.3, "omega": 0.0}],
          "measurements": [{"t": 0.27, "from": 0, "to": 1, "bearing": {"tfn": [-0.15, -0.05, 0.05]},
                            "distance": {"tfn": [0.8, 0.87, 0.95]}}],
          "truth": {"t": [0.0, 0.5], "x": [[0.0, 1.0], [0.248, 1.0001]], "y": [[0.0, 0.0], [0.0312, 0.15]],
                    "heading": [[0.1, 1.57], [0.15, 1.57]]}}


def _invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _file(tmp_path, data, name="s.json"):
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return p


# ---------------------------------------------------------------- silently wrong answers, once

def test_a_truth_whose_offsets_overflow_is_refused_not_read_as_kept(tmp_path):
    """x = [-1e308, 1e308, ...]: the offset from the reference overflowed to inf, the check's slack
    (a few ulps of it) became inf, and every box "held" the truth: "truth inside", exit 0."""
    data = copy.deepcopy(GROUP)
    data["truth"]["x"] = [-1e308, 1e308, -1e308]
    _one_line_exit_2(_invoke("localize", _file(tmp_path, data), "--levels", "0.5"), "s.json", "truth.x", "overflow")
    motion = copy.deepcopy(MOTION)
    motion["truth"]["x"] = [[-1e308, 1e308], [-1e308, 1e308]]
    _one_line_exit_2(_invoke("track", _file(tmp_path, motion, "m.json"), "--levels", "0.5"), "m.json", "truth.x",
                     "overflow")


def test_a_truth_edited_to_infinity_reads_as_lost():
    sc = fuzzloc.simulate(4, seed=1, measure=["azimuth", "distance"])
    assert fuzzloc.localize(sc, levels=[0.5]).truth_kept().all()
    sc.truth.x[1] = np.inf
    res = fuzzloc.localize(sc, levels=[0.5])
    assert not res.truth_kept().any() and 1 in res.robots_outside(0)


@pytest.mark.parametrize("entries, needle", [
    (lambda: FuzzyEntries(3, [0], [5], [TFN], P), "distance[0][5]: outside 0..2"),  # once put on pair (1, 2)
    (lambda: FuzzyEntries(3, [0], [1], [TFN], P[:, ::-1][:, [1, 2, 3, 0]]), "distance[0][1]: has parameters"),
    (lambda: FuzzyEntries(3, [0], [1], [TFN], np.full((1, 4), np.nan)), "distance[0][1]: has parameters"),
    (lambda: FuzzyEntries(3, [1], [1], [TFN], P), "distance[1][1]: a diagonal entry"),  # once ignored
    (lambda: FuzzyEntries(3, [0], [1], [TFN], -P), "distance[0][1]: "),  # once a silent "empty"
    (lambda: FuzzyEntries(3, [0], [1], [9], P), "is not a fuzzy number of a known family"),
    (lambda: fuzzloc.simulate(4, seed=1, measure=["distance"]).entries("distance"), "a group of 4 robots, not 3"),
    (lambda: "x", "must be a FuzzyEntries"),
])
def test_entries_given_in_memory_are_checked_as_a_file(entries, needle):
    with pytest.raises(ScenarioError, match=None) as err:
        Scenario(3, entries={"distance": entries()})
    assert needle in str(err.value), err.value


def test_strings_are_not_flags_nor_steps():
    m = fuzzloc.simulate_motion(2, 3, 0.5, seed=1)
    for kw, needle in ((dict(restart="no"), "restart must be True or False"), (dict(shave="no"), "shave must be"),
                       (dict(dt="0.5"), "dt must be a positive finite number"), (dict(dt=True), "dt must be")):
        with pytest.raises(ValueError, match=needle):
            fuzzloc.track(m, levels=(0.5,), **kw)
    with pytest.raises(ValueError, match="noise must be True or False"):
        fuzzloc.simulate(3, noise="no")
    for name in ("noise", "async_odometry"):
        with pytest.raises(ValueError, match=f"{name} must be True or False"):
            fuzzloc.simulate_motion(2, 3, 0.5, **{name: "no"})


@pytest.fixture(scope="module")
def located():
    return fuzzloc.localize(fuzzloc.simulate(3, seed=2, measure=["azimuth", "distance"]), levels=[0.2, 0.5])


def test_indices_of_robots_and_levels_are_checked_where_figures_take_them(located):
    """A negative index drew the last robot or level, a level 0.5 drew level 0."""
    from fuzzloc import plot, regions

    for call in (lambda: regions.paving(located, 1, -1), lambda: regions.paving(located, -1, 0),
                 lambda: regions.pavings(located, levels=[0.5]), lambda: regions.pavings(located, robots=[3]),
                 lambda: plot.localization_figure(located, levels=[-1])):
        with pytest.raises(ValueError, match="not in 0.."):
            call()
    with pytest.raises(ValueError, match="no poses"):
        plot.localization_figure(fuzzloc.contract(fuzzloc.simulate(3, seed=2), levels=[0.5]))


def test_track_figure_checks_its_levels_and_robots():
    from fuzzloc.plot_track import track_figure

    res = fuzzloc.track(fuzzloc.simulate_motion(2, 3, 0.5, seed=1), levels=(0.2, 0.5))
    for kw in (dict(levels=[-1]), dict(levels=[0.5]), dict(levels=[5]), dict(robots=[-1]), dict(robots=[7])):
        with pytest.raises(ValueError, match="not in 0.."):
            track_figure(res, **kw)


def test_membership_checks_its_robot_and_points(located):
    for robot in (-1, 3, 1.0, True):
        with pytest.raises(ValueError, match="robot .* is not in 0..2"):
            located.membership(robot, 10.0, 0.0)
    with pytest.raises(ValueError, match="x must be numbers"):
        located.membership(1, "10", 0.0)  # was read as 10
    # hunt H: None, nan and inf answered 0, "impossible"
    for x, said in ((None, "nan \\(or None\\)"), (float("nan"), "nan"), ([0.0, float("inf")], "inf")):
        with pytest.raises(ValueError, match=f"x must be finite numbers, got {said}"):
            located.membership(1, x, 0.0)
    with pytest.raises(ValueError, match="y must be finite numbers"):
        located.membership(1, 0.0, -float("inf"), refine=False)
    with pytest.raises(ValueError, match=r"x and y must be real numbers, got \(1\+0j\)"):  # review K: "shapes"
        located.membership(1, complex(1, 0), 0.0)


def test_a_paving_refuses_a_region_it_does_not_hold(located):
    from fuzzloc.regions import pavings

    pv = pavings(located, robots=[1], depth=2)
    assert len(pv.boxes(1, 0)[0]) >= 1
    for robot, level in ((9, 0), (0, 0), (1, 7)):  # hunt H: empty boxes, as of an empty region
        with pytest.raises(ValueError, match=f"robot {robot} at level index {level} is not in this paving"):
            pv.boxes(robot, level)


@pytest.mark.parametrize("call", [
    lambda m, sc: fuzzloc.track(m, levels=(0.5,), outliers=2**63),  # a numba TypingError
    lambda m, sc: fuzzloc.track(m, levels=(0.5,), passes=2**70),  # an OverflowError
    lambda m, sc: fuzzloc.contract(sc, levels=(0.5,), threads=2**70),  # "Maximum allowed dimension exceeded"
])
def test_counts_beyond_machine_integers_are_refused(call):
    with pytest.raises(ValueError, match="must be an integer from [01] to 2147483647"):
        call(fuzzloc.simulate_motion(2, 3, 0.5, seed=1), fuzzloc.simulate(3, seed=1))


# ---------------------------------------------------------------- tracebacks from the command, once

def test_a_bearing_truth_without_headings_is_not_checked_rather_than_a_crash(tmp_path):
    """The frame turns with the reference robot's heading: a truth without headings cannot be put
    in it (a TypeError from the report, the result's truth_kept and plot --scenario)."""
    data = {"format": "fuzzloc-scenario/1", "n": 3, "truth": {"x": [0, 10, 0], "y": [0, 0, 10]},
            "bearing": [[None, {"tfn": [-0.05, 0, 0.05]}, {"tfn": [1.52, 1.5708, 1.62]}],
                        [{"tfn": [3.09, 3.1416, 3.19]}, None, {"tfn": [2.31, 2.3562, 2.40]}],
                        [{"tfn": [-1.62, -1.5708, -1.52]}, {"tfn": [-0.83, -0.7854, -0.74]}, None]],
            "distance": GROUP["distance"]}
    path = _file(tmp_path, data)
    r = _invoke("localize", path, "--levels", "0.5", "--out", tmp_path / "r.json")
    assert r.exit_code == 0 and "truth not checked: the frame turns with robot 0's (R1's) heading" in r.stdout, r.output
    assert fuzzloc.localize(fuzzloc.load_scenario(path), levels=[0.5]).truth_kept() is None
    r = _invoke("plot", tmp_path / "r.json", "--scenario", path, "--out", tmp_path / "p.png")
    assert r.exit_code == 0 and (tmp_path / "p.png").stat().st_size > 0, r.output


def test_figures_of_one_robot_and_of_bounds_near_the_largest_double(tmp_path):
    one = _file(tmp_path, {"format": "fuzzloc-scenario/1", "n": 1, "distance": [[None]]}, "one.json")
    wide = _file(tmp_path, {"format": "fuzzloc-scenario/1", "n": 3, "measurements": [
        {"from": 0, "to": 1, "distance": {"interval": [0, 1.7e308]}},
        {"from": 0, "to": 2, "distance": {"interval": [0, 1.7e308]}},
        {"from": 1, "to": 0, "azimuth": {"interval": [0, 3]}}]}, "wide.json")
    for path in (one, wide):  # "Axis limits cannot be NaN or Inf"; a TypeError naming the frame's axis
        out = tmp_path / (path.stem + ".png")
        r = _invoke("localize", path, "--levels", "0.5", "--plot", out, "--out", tmp_path / "r.json")
        assert r.exit_code == 0 and out.stat().st_size > 0, r.output
        r = _invoke("plot", tmp_path / "r.json", "--out", tmp_path / "again.png")
        assert r.exit_code == 0, r.output


def test_integers_of_more_digits_than_python_converts(tmp_path):
    big = "1" + "0" * 5000
    _one_line_exit_2(_invoke("contract", _file(tmp_path, f'{{"format": "fuzzloc-scenario/1", "n": {big}}}')),
                     "s.json", "n: ")
    res = tmp_path / "r.json"
    assert _invoke("localize", _file(tmp_path, GROUP, "g.json"), "--levels", "0.5", "--out", res).exit_code == 0
    text = res.read_text().replace('"sweeps": ', f'"sweeps": {big}, "_": ', 1)
    _one_line_exit_2(_invoke("plot", _file(tmp_path, text, "big.json"), "--out", tmp_path / "p.png"), "big.json")
    spec = _file(tmp_path, f"groups = {big}\n", "c.toml")
    _one_line_exit_2(_invoke("campaign", spec, "--out", tmp_path / "camp"), "c.toml", "not valid TOML")


def test_a_deeply_nested_or_huge_value_is_shown_short(tmp_path):
    from fuzzloc.errors import shown as _show

    deep = json.dumps(MOTION).replace('"v": 0.3', '"v": ' + "[" * 980 + "0.5" + "]" * 980)
    # A RecursionError while writing the message (or, with less stack, while parsing: also one line).
    _one_line_exit_2(_invoke("track", _file(tmp_path, deep, "m.json")), "m.json", "nested too deeply")
    value = 0.5
    for _ in range(100_000):
        value = [value]
    assert _show(value) == "a list nested too deeply to show"
    assert len(_show(list(range(200_000)))) == 60
    data = copy.deepcopy(GROUP)
    data["distance"][0][1] = {"tfn": list(range(200_000))}  # a 1.5 MB line
    r = _invoke("contract", _file(tmp_path, data))
    _one_line_exit_2(r, "s.json", "distance[0][1]")
    assert len(r.stderr) < 300, len(r.stderr)


def test_outliers_beyond_machine_integers_from_the_command(tmp_path):
    r = _invoke("track", _file(tmp_path, MOTION, "m.json"), "--outliers", "99999999999999999999")
    _one_line_exit_2(r, "outliers must be an integer from 0 to 2147483647")


def test_strings_and_booleans_are_not_cut_bounds_values_or_points():
    from fuzzloc import FuzzyArray
    from fuzzloc.fuzzy import FuzzyNumberError

    for call in (lambda: fuzzloc.from_cuts(["0.5", "1"], [0, 1], [2, 1.5]), lambda: fuzzloc.from_cuts([True], [0], [1]),
                 lambda: fuzzloc.from_cuts([0.5, 1], ["0", 1], [2, 1.5]), lambda: FuzzyArray.crisp(["1"], [0.5]),
                 lambda: FuzzyArray.crisp([True], [0.5]), lambda: fuzzloc.tfn(0, 1, 2).membership("0.5"),
                 lambda: fuzzloc.gfn(0, 1, 2).membership(["0.5"]), lambda: fuzzloc.trap(0, 1, 2, 3).membership(True),
                 lambda: FuzzyArray.crisp([1.0], [0.5]).membership("1")):
        with pytest.raises(FuzzyNumberError, match="real numbers"):
            call()
    assert fuzzloc.tfn(0, 1, 2).membership(0.5) == 0.5 and fuzzloc.tfn(0, 1, 2).membership(np.float32(1.5)) == 0.5


# ---------------------------------------------------------------- the command's words, once Python's

def test_simulate_names_its_options_not_its_parameters(tmp_path):
    out = tmp_path / "s.json"
    for args, needle in ((["--measure", "distance,distance"], "--measure: 'distance' is given twice"),
                         (["--angle-spread", "inf"], "--angle-spread must be"),
                         (["--distance-spread", "inf"], "--distance-spread must be finite"),
                         (["--size", "inf"], "--size must be"), (["--truth-level", "0", "--family", "gfn"], "--truth-level must")):
        r = _invoke("simulate", "-n", "3", *args, "--out", out)
        _one_line_exit_2(r, needle)
        assert "_spread" not in r.stderr and "distance_floor" not in r.stderr, r.stderr


def test_levels_and_names_are_read_strictly(tmp_path):
    path = _file(tmp_path, GROUP)
    for levels, needle in (("0.5,", "expected comma-separated numbers"), (",0.5", "expected"), ("0.5,,0.6", "expected"),
                           ("1e-400", "1e-400 is below the smallest double")):
        _one_line_exit_2(_invoke("contract", path, f"--levels={levels}"), "--levels", needle)
    r = _invoke("contract", path, "--levels=-0,0.5")  # the group's gfn have no 0-cut: the message names r = 0
    _one_line_exit_2(r, "got r = 0")
    assert "r = -0" not in r.stderr, r.stderr
    _one_line_exit_2(_invoke("contract", path, "--constraints", "az,az", "--levels", "0.5"), "--constraints: 'az' is given twice")


def test_an_output_that_is_the_input_is_refused(tmp_path):
    path = _file(tmp_path, GROUP)
    before = path.read_text()
    _one_line_exit_2(_invoke("contract", path, "--levels", "0.5", "--out", path), "--out", "is the input file")
    _one_line_exit_2(_invoke("localize", path, "--levels", "0.5", "--out", path), "--out", "is the input file")
    assert path.read_text() == before


def test_an_error_of_the_group_against_the_options_names_the_file(tmp_path):
    data = {"format": "fuzzloc-scenario/1", "n": 2, "matrix": [[0, 1], [1, 0]]}
    _one_line_exit_2(_invoke("localize", _file(tmp_path, data), "--levels", "0.5"), "s.json: ", "nothing to localize")


# ---------------------------------------------------------------- accepted silently, once

def test_a_reference_robot_the_frame_does_not_use_is_refused():
    m = fuzzloc.simulate_motion(2, 3, 0.5, seed=1, landmarks=2)  # landmarks: the world's frame
    with pytest.raises(ValueError, match="reference: the landmarks or the initial positions fix the frame"):
        fuzzloc.track(m, levels=(0.5,), reference=1)


def test_a_truth_set_later_is_checked_as_one_given_at_construction():
    sc = fuzzloc.simulate(3, seed=1)
    for bad in ("abc", Truth(np.zeros(2), np.zeros(3)), Truth(np.array(["a", "b", "c"]), np.zeros(3)),
                Truth(np.zeros(3), np.zeros(3), np.zeros(2))):
        with pytest.raises(ValueError, match="truth must be a Truth of 3 real positions"):
            sc.truth = bad
    sc.truth = None
    assert sc.truth is None


@pytest.mark.parametrize("call, needle", [
    (lambda sc, m: fuzzloc.contract(sc, levels=[0.5], max_memory_mb="10"), "max_memory_mb must be a positive number"),
    (lambda sc, m: fuzzloc.contract(sc, constraints=5, levels=[0.5]), "constraints must be a sequence of names"),
    (lambda sc, m: fuzzloc.track(m, levels=[0.5], outliers=1, outlier_unit="episode", episode_gap="1"),
     "episode gap must be a positive number"),
    (lambda sc, m: Scenario(4, meta=[1, 2]), "meta must be a dict"),
])
def test_arguments_of_the_wrong_type_get_a_message_not_a_type_error(call, needle):
    with pytest.raises(ValueError, match=needle):
        call(fuzzloc.simulate(3, seed=1), fuzzloc.simulate_motion(2, 3, 0.5, seed=1))


def test_animation_rates_and_byte_paths(tmp_path):
    from fuzzloc.plot_track import track_animation

    res = fuzzloc.track(fuzzloc.simulate_motion(2, 3, 0.5, seed=1), levels=(0.5,))
    for kw in (dict(fps=0), dict(fps=-5), dict(fps="10"), dict(dpi=0)):  # a ZeroDivisionError, an OverflowError
        with pytest.raises(ValueError, match="must be a positive number"):
            track_animation(res, tmp_path / "a.gif", **kw)
    path = _file(tmp_path, GROUP)
    assert fuzzloc.load_scenario(str(path).encode()).n == 3  # "name and source must be strings"


def test_landmarks_must_be_bounded_and_initial_headings_narrower_than_pi(tmp_path):
    base = dict(MOTION, landmarks=[{"x": 3.0, "y": {"tfn": [0.9, 1.0, 1.1]}}],
                initial={"t": 0.0, "x": [0.0, None], "y": [0.0, None], "heading": [{"tfn": [0.05, 0.1, 0.15]}, None]})
    assert _invoke("track", _file(tmp_path, base, "m.json"), "--levels", "0.5", "-q").exit_code == 0
    lm = copy.deepcopy(base)
    lm["landmarks"][0]["y"] = {"interval": [None, None]}  # "invalid value encountered in add", and frame "world"
    _one_line_exit_2(_invoke("track", _file(tmp_path, lm, "m.json"), "--levels", "0.5"), "landmarks[0].y", "bounded")
    hd = copy.deepcopy(base)
    hd["initial"]["heading"][0] = {"interval": [0, 7]}
    _one_line_exit_2(_invoke("track", _file(tmp_path, hd, "m.json"), "--levels", "0.5"), "initial.heading[0]",
                     "wider than pi")


def test_a_result_file_with_an_empty_box_on_an_ok_level_or_infinite_seconds(tmp_path):
    res = tmp_path / "r.json"
    assert _invoke("localize", _file(tmp_path, GROUP), "--levels", "0.5", "--out", res).exit_code == 0
    data = json.loads(res.read_text())
    data["poses"]["x"]["lo"][0][1] = data["poses"]["x"]["hi"][0][1] = 1e400  # Infinity: [inf, inf] is empty
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    _one_line_exit_2(_invoke("plot", path, "--out", tmp_path / "p.png"), "poses.x[0][1]", "an empty interval")
    data = json.loads(res.read_text())
    data["seconds"] = 1e400
    path.write_text(json.dumps(data))
    _one_line_exit_2(_invoke("plot", path, "--out", tmp_path / "p.png"), "seconds", "finite")


def test_outliers_of_a_group_without_measurements_are_refused():
    """``contract(sc, ("sym",), outliers=1)`` made no variant (the generic matrix is no measurement)
    and reported an inconsistent group empty as if a wrong entry had been allowed for."""
    M = np.empty((2, 2), object)
    M[:] = None
    M[0, 1], M[1, 0] = fuzzloc.tfn(0.5, 1, 1.5), fuzzloc.tfn(4.5, 5, 5.5)
    with pytest.raises(ValueError, match="outliers: count wrong azimuths, bearings or distances"):
        fuzzloc.contract(Scenario(2, matrix=M), ("sym",), levels=(0.5,), outliers=1)
    assert fuzzloc.contract(Scenario(2, matrix=M), ("sym",), levels=(0.5,)).status == ["empty"]


def test_options_that_would_be_unused_are_refused(tmp_path):
    path = _file(tmp_path, GROUP)
    motion = _file(tmp_path, MOTION, "m.json")
    for args, needle in ((("localize", path, "--paving-depth", "3"), "--paving-depth: only with --plot"),
                         (("localize", path, "--max-variants", "10"), "--max-variants: only with --outliers"),
                         (("contract", path, "--max-variants", "10"), "--max-variants: only with --outliers"),
                         (("track", motion, "--outlier-unit", "episode"), "--outlier-unit: only with --outliers"),
                         (("track", motion, "--outliers", "1", "--episode-gap", "2"), "--episode-gap: only with"),
                         (("plot", path, "--out", tmp_path / "p.png", "--entry", "distance:0:1", "--paving-depth", "2"),
                          "--paving-depth: only with a figure of the group")):
        _one_line_exit_2(_invoke(*args, "--levels", "0.5") if args[0] != "plot" else _invoke(*args), needle)
    r = _invoke("track", motion, "--outliers", "1", "--outlier-unit", "episode", "--episode-gap", "2", "--levels", "0.5", "-q")
    assert r.exit_code == 0, r.output


@pytest.mark.parametrize("where, named", [
    (("measurements", 0, "bearing", {"tfn": [43.0, 45.0, 47.0]}), "the bearing from robot 0 to robot 1 at t = 0.27"),
    (("initial", None, None, {"t": 0.0, "x": [0.0, None], "y": [0.0, None], "heading": [{"tfn": [85, 90, 95]}, None]}),
     "the initial heading of robot 0"),
])
def test_angles_of_a_motion_file_in_degrees_are_warned_about(tmp_path, where, named):
    """A scenario's angles beyond two turns were warned about, a motion file's were read silently as
    radians (a bearing of 45 'degrees' lost the truth at r = 0.5 without a word)."""
    data = copy.deepcopy(MOTION)
    key, k, kind, value = where
    if k is None:
        data[key] = value
    else:
        data[key][k][kind] = value
    with pytest.warns(AngleUnitWarning, match=f"^m.json: {named}: its cut at r = 0.5 lies beyond two turns"):
        fuzzloc.track(fuzzloc.io.parse_motion(data, "m.json"), levels=(0.0, 0.5))
    path = _file(tmp_path, data, "m.json")
    p = subprocess.run([sys.executable, "-m", "fuzzloc", "track", str(path), "-q"], capture_output=True, text=True,
                       timeout=300)
    assert f"fuzzloc: warning: {path}: {named}: its cut" in p.stderr and p.returncode in (0, 1), p.stderr
    assert p.stderr.count("\n") == 1, p.stderr
    fuzzloc.track(fuzzloc.io.parse_motion(MOTION), levels=(0.0, 0.5))  # radians: no warning (warnings are errors here)


def test_a_constraint_given_twice_is_refused_by_the_api_as_by_the_command():
    """``--constraints az,az`` was refused, ``contract(sc, ("az", "az"))`` ran and recorded both."""
    sc = fuzzloc.simulate(4, seed=1, measure=["azimuth", "distance"])
    with pytest.raises(ValueError, match="constraint 'az' is given twice"):
        fuzzloc.contract(sc, constraints=("az", "dist", "az"), levels=(0.5,))
    assert fuzzloc.contract(sc, constraints=("az", "dist"), levels=(0.5,)).constraints == ("az", "dist")


@pytest.mark.parametrize("value, reason", [(float("nan"), "got nan"), ("1.5", 'got "1.5"')])
def test_a_result_file_names_the_bound_it_refuses(tmp_path, value, reason):
    """A nan or a string among a result file's bounds named the whole array (``poses.x.lo``)."""
    d = fuzzloc.localize(fuzzloc.simulate(3, seed=2, measure=["azimuth", "distance"]), levels=(0.2, 0.5)).to_dict()
    d["poses"]["x"]["lo"][1][2] = value
    with pytest.raises(fuzzloc.ResultError, match=re.escape(f"r.json: poses.x.lo[1][2]: expected a number or null, {reason}")):
        parse_result(d, "r.json")


# ---------------------------------------------------------------- the CLI hunt of session 16

def test_track_and_its_figures_never_overwrite_the_motion_file(tmp_path):
    path = _file(tmp_path, MOTION, "m.json")
    before = path.read_text()
    for option in ("--out", "--plot", "--animate"):
        same = tmp_path / {"--out": "m.json", "--plot": "m.png", "--animate": "m.gif"}[option]
        if option != "--out":  # a figure's name must end as one: the input given under such a name
            same.write_text(before)
        _one_line_exit_2(_invoke("track", same if option != "--out" else path, "--levels", "0.5", option, same),
                         option, "is the input file")
    assert path.read_text() == before


@pytest.mark.parametrize("args, needle", [
    (("localize", "S", "--constraints", "az", "--constraints", "dist"), "--constraints: given twice"),
    (("contract", "S", "--levels", "0.2", "--levels=0.5"), "--levels: given twice"),
    (("track", "M", "--window", "2", "--window", "all"), "--window: given twice"),
    (("track", "M", "--restart", "--no-restart"), "--restart and --no-restart: give one of them"),
    (("localize", "S", "--max-sweeps", "1_0"), "--max-sweeps: '1_0' is not a number"),
    (("simulate", "--robots", "1_0", "--out", "X"), "--robots: '1_0' is not a number"),
    (("track", "M", "--window", "1_0"), "--window: expected a number of steps >= 0 or 'all', got '1_0'"),
    (("campaign", "C", "--scheduler", "", "--out", "X"), "--scheduler: an empty address"),
    (("campaign", "C", "--groups-per-task", "0", "--out", "X"), "--groups-per-task"),
    (("campaign", "C", "--groups-per-task", "2", "--groups-per-task", "3", "--out", "X"), "--groups-per-task: given twice"),
    (("simulate", "-n5", "-n", "6", "--out", "X"), "-n: given twice"),  # a short option's value attached
    (("simulate", "--robots", "5", "-n6", "--out", "X"), "-n: given twice (also as --robots)"),
    (("simulate", "-qn1_0", "--out", "X"), "-n: '1_0' is not a number"),
    (("localize", "S", "--reference", "-1", "--reference", "2"), "--reference: given twice"),  # values like options
    (("localize", "S", "--levels", "0.5", "--levels=-0.5"), "--levels: given twice"),
])
def test_options_given_twice_or_with_an_underscore_are_refused(tmp_path, args, needle):
    """click kept the last of two values and dropped the first without a word (``dist`` alone
    ran); Python reads ``1_0`` as 10; an empty --scheduler ran on a local cluster."""
    files = {"S": _file(tmp_path, GROUP), "M": _file(tmp_path, MOTION, "m.json"), "C": tmp_path / "c.toml",
             "X": tmp_path / "out"}
    files["C"].write_text("groups = 1\nlevels = [0.5]\n[grid]\nrobots = [3]\n")
    _one_line_exit_2(_invoke(*[files.get(a, a) for a in args]), needle)


def test_flags_may_repeat_and_help_is_help(tmp_path):
    path = _file(tmp_path, GROUP)
    assert _invoke("contract", path, "--levels", "0.5", "-q", "--quiet").exit_code == 0
    r = _invoke("localize", path, "--levels", "0.5", "--levels", "0.2", "--help")
    assert r.exit_code == 0 and r.stdout.startswith("Usage: "), r.stderr
    _one_line_exit_2(_invoke("localize", path, "--levels", "-0.5"), "--levels: -0.5 is outside [0, 1]")


def test_plot_entry_indices_are_plain_integers(tmp_path):
    path = tmp_path / "g.json"
    fuzzloc.save_scenario(fuzzloc.simulate(12, seed=1, measure=("azimuth", "distance")), path)  # 1_0 read as 10: a robot
    assert _invoke("contract", path, "--levels", "0.5", "--out", tmp_path / "r.json", "-q").exit_code == 0
    _one_line_exit_2(_invoke("plot", tmp_path / "r.json", "--entry", "azimuth:0:1_0", "--out", tmp_path / "e.png"),
                     "--entry: expected MATRIX:I:J")


def test_a_truth_list_with_a_boolean_is_refused():
    sc = fuzzloc.simulate(3, seed=1)
    with pytest.raises(ValueError, match="truth must be a Truth of 3 real positions"):
        sc.truth = Truth([0.0, True, 2.0], [0.0, 1.0, 2.0])


@pytest.mark.skipif(sys.platform != "linux", reason="a file size limit (RLIMIT_FSIZE) makes the write fail part-way")
@pytest.mark.parametrize("command", [["simulate", "--robots", "30", "--out", "OUT"],
                                     ["localize", "IN", "--levels", "0.5", "--out", "OUT"]])
def test_a_write_that_fails_part_way_leaves_no_half_file(tmp_path, command):
    """It left the first kilobyte under the output's name, a file that read as a truncated JSON."""
    import resource

    inp, out = tmp_path / "s.json", tmp_path / "out.json"
    fuzzloc.save_scenario(fuzzloc.simulate(8, seed=1, measure=("azimuth", "distance")), inp)  # a result of 20 kB
    out.write_text('{"older": true}\n')
    args = [str(inp) if a == "IN" else str(out) if a == "OUT" else a for a in command]
    limit = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (1024, 1024))  # noqa: E731
    p = subprocess.run([sys.executable, "-m", "fuzzloc.cli", *args], capture_output=True, text=True, preexec_fn=limit,
                       cwd=tmp_path)
    assert p.returncode == 2 and "cannot write (File too large)" in p.stderr, p.stderr
    assert sorted(f.name for f in tmp_path.iterdir()) == ["s.json"]


def test_writes_go_through_links_and_to_devices_in_place(tmp_path):
    from fuzzloc.fileio import write_text

    target = tmp_path / "target.json"
    target.write_text("old")
    target.chmod(0o640)
    (tmp_path / "link.json").symlink_to(target)
    write_text(tmp_path / "link.json", "new")
    assert (tmp_path / "link.json").is_symlink() and target.read_text() == "new"
    assert target.stat().st_mode & 0o777 == 0o640  # the file keeps its permissions
    write_text("/dev/null", "to a device, in place")
    with pytest.raises(IsADirectoryError):
        write_text(str(tmp_path / "folder") + os.sep, "a folder was meant")


def test_simulate_warns_of_robots_in_no_measured_pair(tmp_path):
    r = _invoke("simulate", "--robots", "4", "--drop", "1", "--out", tmp_path / "g.json")
    assert r.exit_code == 0 and r.stderr == "fuzzloc: warning: robots 0, 1, 2, 3 are in no measured pair (localize leaves them unbounded)\n"
    r = _invoke("simulate", "--robots", "4", "--out", tmp_path / "g.json")
    assert r.exit_code == 0 and r.stderr == ""
