"""Bad input found by the adversarial audit of every input surface: each case one line naming the
file, the entry (or option) and the reason, exit status 2 from the command, no traceback, no
warning, and nothing accepted silently.

The commands run in process (click's CliRunner), small inputs only.
"""

from __future__ import annotations

import copy
import json
import math
import pathlib
import sys

import numpy as np
import pytest
from click.testing import CliRunner

import fuzzloc
from fuzzloc.campaign.spec import SpecError, parse_spec
from fuzzloc.cli import main
from fuzzloc.scenario import ScenarioError
from fuzzloc.scenario_read import parse_scenario

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from test_mrclam import tiny_dataset  # noqa: E402 -- the fake MRCLAM folder of the importer's tests

PI = math.pi
TFN = {"tfn": [9, 10, 11]}
#: three robots at (0, 0), (10, 0), (0, 10): azimuths and distances, with the truth
GROUP = {
    "format": "fuzzloc-scenario/1", "n": 3, "name": "three",
    "truth": {"x": [0, 10, 0], "y": [0, 0, 10]},
    "azimuth": [[None, {"gfn": [PI / 2, 0.05, 0.05]}, {"gfn": [0, 0.05, 0.05]}],
                [{"gfn": [-PI / 2, 0.05, 0.05]}, None, {"gfn": [-PI / 4, 0.05, 0.05]}],
                [{"gfn": [PI, 0.05, 0.05]}, {"gfn": [3 * PI / 4, 0.05, 0.05]}, None]],
    "distance": [[None, TFN, TFN], [TFN, None, {"tfn": [13, 14.14, 15]}], [TFN, {"tfn": [13, 14.14, 15]}, None]],
}


def _invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _one_line_exit_2(r, *needles):
    """Exit 2, one line on stderr holding every needle, no exception (SystemExit aside)."""
    assert r.exception is None or isinstance(r.exception, SystemExit), r.exception
    lines = r.stderr.strip().splitlines()
    assert r.exit_code == 2 and len(lines) == 1, r.stderr
    assert lines[0].startswith("fuzzloc: error: ") and all(n in lines[0] for n in needles), lines[0]


def _file(tmp_path, data, name="s.json"):
    p = tmp_path / name
    p.write_text(json.dumps(data))
    return p


@pytest.fixture(scope="module")
def group(tmp_path_factory):
    return _file(tmp_path_factory.mktemp("group"), GROUP)


@pytest.fixture(scope="module")
def moving(tmp_path_factory):
    p = tmp_path_factory.mktemp("moving") / "m.json"
    fuzzloc.save_motion(fuzzloc.simulate_motion(2, 4, 0.5, seed=1, landmarks=1, family="gfn"), p)  # no 0-cut
    return p


# ---------------------------------------------------------------- click's own usage errors

@pytest.mark.parametrize("args, needles", [
    (("contract", "GROUP", "--outliers", "-1"), ("--outliers", "-1 is not in the range")),
    (("localize", "GROUP", "--engine", "bogus"), ("--engine", "'bogus' is not one of")),
    (("localize", "GROUP", "--reference", "1.5"), ("--reference", "not a valid integer")),
    (("contract", "GROUP", "--threads", "0"), ("No such option", "--threads")),
    (("contract", "DIR"), ("SCENARIO", "is a directory")),
    (("localize", "GROUP", "--out", "DIR"), ("--out", "is a directory")),
    (("simulate", "-n", "1", "--out", "X.json"), ("--robots", "1 is not in the range")),
    (("track", "MOVING", "--outlier-unit", "bogus"), ("--outlier-unit", "'bogus' is not one of")),
    (("bogus",), ("No such command 'bogus'",)),
    (("--bogus",), ("No such option", "--bogus")),
    (("import", "bogus"), ("No such command 'bogus'",)),
])
def test_usage_errors_are_one_line(tmp_path, group, moving, args, needles):
    """click printed the usage, a hint and the error on four lines."""
    where = {"GROUP": group, "MOVING": moving, "DIR": tmp_path, "X.json": tmp_path / "x.json"}
    r = _invoke(*(where.get(a, a) for a in args))
    _one_line_exit_2(r, *needles)
    assert "--help" in r.stderr  # where to look next


def test_no_command_still_shows_the_help():
    r = _invoke()
    assert "Usage" in r.output and "Commands" in r.output


# ---------------------------------------------------------------- scenario files

def _mutated(path, value):
    d = copy.deepcopy(GROUP)
    x = d
    for k in path[:-1]:
        x = x[k]
    x[path[-1]] = value
    return d


@pytest.mark.parametrize("path, value, needles", [
    (("distance", 0, 1), 10 ** 400, ("distance[0][1]", "beyond the largest float")),  # was an OverflowError
    (("azimuth", 0, 1), {"gfn": [PI / 2, 10 ** 400, 0.1]}, ("azimuth[0][1]", "beyond the largest float")),
    (("truth", "x"), [0, 10 ** 400, 0], ("truth.x[1]", "beyond the largest float")),
    (("description",), 5, ("description", "must be a string")),  # were kept, and written back
    (("source",), [1], ("source", "must be a string")),
    (("meta",), "x", ("meta", "must be an object")),
])
def test_scenario_values_once_accepted_or_crashing(tmp_path, path, value, needles):
    p = _file(tmp_path, _mutated(path, value))
    r = _invoke("contract", p, "--engine", "reference", "--levels", "0.5", "-q")
    _one_line_exit_2(r, str(p), *needles)
    with pytest.raises(ScenarioError, match=needles[-1]):
        parse_scenario(_mutated(path, value), "s.json")


@pytest.mark.parametrize("path, value, entry", [
    (("truth", "heading"), [1e308, 0.0, 0.0], "truth.heading[0]"),  # was "truth inside" (a slack of 1e293 rad)
    (("azimuth", 0, 1), 1e308, "azimuth[0][1]"),  # was read, its sines [-1, 1]: the entry counted for nothing
    (("azimuth", 0, 1), {"tfn": [-3e9 - 0.1, -3e9, -3e9 + 0.1]}, "azimuth[0][1]"),
])
def test_angles_beyond_2_to_the_30_are_refused(tmp_path, path, value, entry):
    p = _file(tmp_path, _mutated(path, value))
    for command in ("contract", "localize"):
        _one_line_exit_2(_invoke(command, p, "--levels", "0.5", "-q"), str(p), entry, "beyond 2^30 rad")
    inside = [2.0**30 - 1, 0.0, 0.0] if path[-1] == "heading" else {"tfn": [2.0**29, 2.0**29 + 0.1, 2.0**29 + 0.2]}
    near = _file(tmp_path, _mutated(path, inside), "near.json")
    r = _invoke("contract", near, "--levels", "0.5", "-q")  # within the bound: read (with a warning of degrees)
    assert r.exit_code in (0, 1) and "beyond 2^30" not in r.stderr, r.stderr


def test_huge_angles_of_a_motion_file_are_refused(tmp_path, moving):
    d = json.loads(moving.read_text())
    d["truth"]["heading"][1][1] = -1e300
    _one_line_exit_2(_invoke("track", _file(tmp_path, d, "h.json"), "-q"), "truth.heading[1][1]", "beyond 2^30 rad")
    d = json.loads(moving.read_text())
    k = next(k for k, m in enumerate(d["measurements"]) if "bearing" in m)
    d["measurements"][k]["bearing"] = 1e308
    _one_line_exit_2(_invoke("track", _file(tmp_path, d, "b.json"), "--levels", "0.5", "-q"), "the bearing from robot",
                     "beyond 2^30 rad")


def test_an_angle_cut_of_infinite_width_is_refused_without_a_warning(tmp_path):
    """The width of the refused cut overflowed in numpy: a RuntimeWarning before the error line."""
    p = _file(tmp_path, _mutated(("azimuth", 0, 1), {"gfn": [PI / 2, 1e308, 1e308]}))
    r = _invoke("contract", p, "--engine", "reference", "--levels", "0.5", "-q")
    _one_line_exit_2(r, "azimuth[0][1]", "spans inf rad")


# ---------------------------------------------------------------- motion files and track

def test_a_huge_integer_in_a_motion_file_is_an_error_line(tmp_path, moving):
    d = json.loads(moving.read_text())
    d["odometry"][0]["v"] = 10 ** 400
    r = _invoke("track", _file(tmp_path, d, "m.json"), "--levels", "0.5", "-q")
    _one_line_exit_2(r, "odometry[", ".v", "beyond the largest float")


@pytest.mark.parametrize("args, needles", [
    (("--dt", "inf"), ("--dt", "not a finite number")),  # was a RuntimeWarning, then one step
    (("--episode-gap", "inf"), ("--episode-gap", "not a finite number")),
    (("--plot", "FIG"), ("--plot", "ending in .png or .svg")),  # was written as a PNG
    (("--plot", "FIG.pdf"), ("--plot", "ending in .png or .svg")),
    (("--animate", "FIG.png"), ("--animate", "ending in .gif")),  # was a GIF named .png
    (("--plot", "NO/t.png"), ("NO/t.png", "cannot write the figure")),  # was a traceback
    (("--animate", "NO/t.gif"), ("NO/t.gif", "cannot write the figure")),
])
def test_track_options(tmp_path, moving, args, needles):
    sub = {"FIG": str(tmp_path / "fig"), "NO": str(tmp_path / "no")}

    def fill(a):
        for k, v in sub.items():
            a = a.replace(k, v)
        return a

    r = _invoke("track", moving, "--levels", "0.5", "--window", "2", "-q", *map(fill, args))
    _one_line_exit_2(r, *map(fill, needles))
    assert not (tmp_path / "fig").exists() and not (tmp_path / "fig.png").exists()


def test_a_window_longer_than_any_int64_is_the_whole_run(moving):
    """--window 99999999999999999999999 overflowed int64 in the compiled tracker."""
    m = fuzzloc.load_motion(moving)
    steps = len(fuzzloc.track(m, levels=(0.5,), window=0).times)
    huge = fuzzloc.track(m, levels=(0.5,), window=10 ** 30)
    full = fuzzloc.track(m, levels=(0.5,), window=steps)
    for k in ("x", "y"):
        assert np.array_equal(huge.poses[k].lo, full.poses[k].lo) and np.array_equal(huge.poses[k].hi, full.poses[k].hi)
    r = _invoke("track", moving, "--levels", "0.5", "--window", "99999999999999999999999", "-q")
    assert r.exit_code == 0 and r.exception is None, r.output


@pytest.mark.parametrize("kw, needle", [
    (dict(window=-1), "window must be an integer >= 0"),  # -1 passed as the whole run
    (dict(window=1.5), "window must be an integer >= 0"),  # was truncated to 1
    (dict(dt=math.inf), "dt must be a positive finite number"),  # a RuntimeWarning, then one step
    (dict(reference=1.5), "reference robot 1.5"),  # accepted
    (dict(outliers=1.5), "outliers must be an integer"),  # accepted
])
def test_track_api_arguments(moving, kw, needle):
    with pytest.raises(ValueError, match=needle):
        fuzzloc.track(fuzzloc.load_motion(moving), levels=(0.5,), **kw)


# ---------------------------------------------------------------- contract, localize, plot, simulate

@pytest.mark.parametrize("args, needles", [
    (("contract", "GROUP", "--max-memory", "nan"), ("--max-memory", "not a finite number")),  # refused nothing
    (("localize", "GROUP", "--plot", "FIG"), ("--plot", "ending in .png or .svg")),  # was a PNG named FIG
    (("simulate", "-n", "3", "--measure", "", "--out", "FIG.json"), ("--measure", "nothing given")),  # was the default
    # the result was written, then the figure over it: exit 0 and no result left
    (("localize", "GROUP", "--levels", "0.2", "--out", "FIG.png", "--plot", "FIG.png"), ("--plot", "is also the --out file")),
    (("contract", "GROUP", "--out", ""), ("--out", "an empty file name")),  # was nothing written, exit 0
    (("localize", "GROUP", "--out", ""), ("--out", "an empty file name")),
    (("simulate", "-n", "3", "--out", ""), ("--out", "an empty file name")),  # was ": cannot write (...)"
    # robots drawn onto each other: a group its own solver found empty, "containing the truth up to 0.5"
    (("simulate", "-n", "4", "--size", "5e-324", "--out", "FIG.json"), ("--size", "at least 1e-290")),
    (("contract", "GROUP", "--constraints", "az,"), ("--constraints", "an empty name in 'az,'")),  # was "az"
    (("simulate", "-n", "3", "--measure", "azimuth,,distance", "--out", "FIG.json"), ("--measure", "an empty name")),
])
def test_command_options(tmp_path, group, args, needles):
    where = {"GROUP": group, "FIG": tmp_path / "fig", "FIG.json": tmp_path / "fig.json", "FIG.png": tmp_path / "fig.png"}
    r = _invoke(*(where.get(a, a) for a in args), "-q")
    _one_line_exit_2(r, *needles)
    assert not any((tmp_path / f).exists() for f in ("fig", "fig.json", "fig.png"))


def test_track_outputs_and_plot_entries(tmp_path, group, moving):
    """Two outputs on one file, an empty output name, a diagonal or empty ``--entry``."""
    fig = tmp_path / "t.png"
    _one_line_exit_2(_invoke("track", moving, "--levels", "0.5", "--out", fig, "--plot", fig, "-q"),
                     "--plot", "is also the --out file")
    _one_line_exit_2(_invoke("track", moving, "--levels", "0.5", "--out", "", "-q"), "--out", "an empty file name")
    assert not fig.exists()
    res = tmp_path / "r.json"
    assert _invoke("contract", group, "--levels", "0.2", "--out", res, "-q").exit_code == 0
    _one_line_exit_2(_invoke("plot", res, "--entry", "azimuth:1:1", "--out", fig), "--entry", "azimuth:1:1 is on the diagonal")
    _one_line_exit_2(_invoke("plot", res, "--entry", "", "--out", fig), "--entry", "expected MATRIX:I:J")
    assert not fig.exists()


def test_plot_refuses_a_scenario_of_another_group(tmp_path, group):
    """The truth of 14 robots was drawn over a result of 3."""
    res = tmp_path / "r.json"
    r = _invoke("localize", group, "--levels", "0.5", "--engine", "reference", "--out", res, "-q")
    assert r.exit_code == 0, r.output
    other = pathlib.Path(__file__).resolve().parents[1] / "examples" / "paper-example-4.json"
    r = _invoke("plot", res, "--scenario", other, "--out", tmp_path / "p.png")
    _one_line_exit_2(r, "--scenario", "has 14 robots, the result 3")
    r = _invoke("plot", res, "--out", tmp_path / "p")
    _one_line_exit_2(r, "--out", "ending in .png or .svg")


@pytest.mark.parametrize("fn", [fuzzloc.contract, fuzzloc.localize])
@pytest.mark.parametrize("kw, needle", [
    (dict(outliers=1.5), "outliers must be an integer"),  # was a TypeError from the variants' count
    (dict(max_memory_mb=math.nan), "max_memory_mb must be a positive number"),  # refused nothing
])
def test_solver_api_arguments(group, fn, kw, needle):
    with pytest.raises(ValueError, match=needle):
        fn(fuzzloc.load_scenario(group), levels=(0.5,), engine="reference", **kw)


def test_localize_reference_not_an_integer(group):
    """An IndexError from numpy before."""
    with pytest.raises(ValueError, match="reference robot 1.5 is not in 0..2"):
        fuzzloc.localize(fuzzloc.load_scenario(group), levels=(0.5,), reference=1.5, engine="reference")


# ---------------------------------------------------------------- campaign specs, MRCLAM folders

@pytest.mark.parametrize("key", ["truth_level", "angle_spread", "distance_spread", "gtsam_sigmas"])
def test_spec_huge_integer(key):
    """An OverflowError before."""
    spec = {"groups": 1, "levels": [0.5], key: 10 ** 400}
    with pytest.raises(SpecError, match=f"spec.toml: {key}: an integer beyond the largest float"):
        parse_spec(spec, "spec.toml")


def test_mrclam_barcode_beyond_int64_is_one_line(tmp_path):
    """The cast to int64 warned (RuntimeWarning) before the error line."""
    d = tiny_dataset(tmp_path / "MRCLAM_Tiny")
    lines = (d / "Barcodes.dat").read_text().splitlines()
    lines[1] = "1 1e300"
    (d / "Barcodes.dat").write_text("\n".join(lines) + "\n")
    r = _invoke("import", "mrclam", d, "--start", 0, "--duration", 5, "--out", tmp_path / "m.json", "-q")
    _one_line_exit_2(r, "Barcodes.dat", "data row 1: holds a number beyond 1e+15")


def test_mrclam_truth_grid_too_large_names_duration_and_rate(tmp_path):
    """'Maximum allowed size exceeded' from numpy, naming nothing, before."""
    d = tiny_dataset(tmp_path / "MRCLAM_Tiny")
    r = _invoke("import", "mrclam", d, "--start", 0, "--duration", "1e300", "--out", tmp_path / "m.json", "-q")
    _one_line_exit_2(r, str(d), "duration, truth_rate", "rows, more than")


def test_track_at_level_0_of_an_unbounded_number_names_the_file(tmp_path, moving):
    """The error named the odometry sample but not the file it came from."""
    r = _invoke("track", moving, "--levels", "0,0.5", "-q")
    _one_line_exit_2(r, f"{moving}: the ", "whose support is unbounded", "levels must be > 0")


def test_demo_folders(tmp_path):
    """A --mrclam folder without the dataset fell back to another copy (or skipped the section
    after every other example had run); an --out under a file was a NotADirectoryError."""
    r = _invoke("demo", "--out", tmp_path / "out", "--mrclam", tmp_path / "none")
    _one_line_exit_2(r, "--mrclam", "no MRCLAM_Dataset7 folder in it")
    (tmp_path / "file").write_text("x")
    r = _invoke("demo", "--out", tmp_path / "file" / "sub")
    _one_line_exit_2(r, "file/sub: cannot create the folder")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("module, function, args", [
    ("fuzzloc.simulate", "simulate", ("-n", "5000")),  # more robots are refused before (test_bad_input_limits)
    ("fuzzloc.cli_simulate_motion", "write_moving_group", ("-n", "300000", "--steps", "3")),
])
def test_simulate_out_of_memory_is_one_line(tmp_path, monkeypatch, module, function, args):
    """simulate -n 300000 (9e10 pairs) ended in numpy's MemoryError traceback."""
    import importlib

    def too_large(*a, **k):
        raise MemoryError

    monkeypatch.setattr(importlib.import_module(module), function, too_large)
    r = _invoke("simulate", *args, "--out", tmp_path / "s.json", "-q")
    _one_line_exit_2(r, "--robots", f"not enough memory to simulate {args[1]} robots")


def test_track_out_of_memory_is_one_line(tmp_path, moving, monkeypatch):
    """n = 10**9 in a motion file: numpy's MemoryError traceback (7.45 GiB for one count per robot)."""
    import importlib

    def too_large(*a, **k):
        raise MemoryError

    d = json.loads(moving.read_text())
    d["n"] = 10 ** 9
    d.pop("truth")  # its rows hold 2 robots
    monkeypatch.setattr(importlib.import_module("fuzzloc.track"), "track", too_large)  # the package's name is the function
    r = _invoke("track", _file(tmp_path, d, "m.json"), "--levels", "0.5", "-q")
    _one_line_exit_2(r, "m.json: not enough memory to track its 1000000000 robots")


def test_a_group_over_the_robot_limit_names_the_file(tmp_path):
    """'1000000000 robots exceed the limit of 5000' named no file."""
    p = _file(tmp_path, {"format": "fuzzloc-scenario/1", "n": 10 ** 9, "measurements": [{"from": 0, "to": 1, "distance": 3}]})
    r = _invoke("contract", p, "-q")
    _one_line_exit_2(r, f"{p}: 1000000000 robots exceed the limit of 5000", "--max-robots")


# --- the Python API given the wrong kind of object (a path instead of a scenario, levels not numbers)

@pytest.mark.parametrize("given", ["examples/paper-example-4.json", {"n": 3}, None])
def test_localize_and_contract_name_the_object_they_expect(given):
    for call in (fuzzloc.localize, fuzzloc.contract):
        with pytest.raises(TypeError, match="expected a fuzzloc.Scenario, got .*load_scenario"):
            call(given)


@pytest.mark.parametrize("levels", [None, "abc", [0.5, "x"], [[0.2], [0.5, 0.6]]])
def test_levels_that_are_not_numbers_are_one_value_error(levels):
    sc = fuzzloc.simulate(4, seed=1)
    with pytest.raises(ValueError, match="levels must be"):
        fuzzloc.contract(sc, levels=levels)


def test_track_names_the_object_it_expects():
    with pytest.raises(TypeError, match="expected a fuzzloc motion"):
        fuzzloc.track("motion.json")
    with pytest.raises(TypeError, match="expected a fuzzloc motion"):
        fuzzloc.track(fuzzloc.simulate(4, seed=1))
    motion = fuzzloc.simulate_motion(3, 4, 0.5, seed=1)
    with pytest.raises(ValueError, match="levels must be"):
        fuzzloc.track(motion, levels="abc")
