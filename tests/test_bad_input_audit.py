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
from fuzzloc.scenario import ScenarioError, parse_scenario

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
    fuzzloc.save_motion(fuzzloc.simulate_motion(2, 4, 0.5, seed=1, landmarks=1), p)
    return p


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


def test_an_angle_cut_of_infinite_width_is_refused_without_a_warning(tmp_path):
    """The width of the refused cut overflowed in numpy: a RuntimeWarning before the error line."""
    p = _file(tmp_path, _mutated(("azimuth", 0, 1), {"gfn": [PI / 2, 1e308, 1e308]}))
    r = _invoke("contract", p, "--engine", "reference", "--levels", "0.5", "-q")
    _one_line_exit_2(r, "azimuth[0][1]", "spans inf rad")


def test_a_huge_integer_in_a_motion_file_is_an_error_line(tmp_path, moving):
    d = json.loads(moving.read_text())
    d["odometry"][0]["v"] = 10 ** 400
    r = _invoke("track", _file(tmp_path, d, "m.json"), "--levels", "0.5", "-q")
    _one_line_exit_2(r, "odometry[", ".v", "beyond the largest float")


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
    _one_line_exit_2(r, "Barcodes.dat", "expected subjects 1..20")


def test_mrclam_truth_grid_too_large_names_duration_and_rate(tmp_path):
    """'Maximum allowed size exceeded' from numpy, naming nothing, before."""
    d = tiny_dataset(tmp_path / "MRCLAM_Tiny")
    r = _invoke("import", "mrclam", d, "--start", 0, "--duration", "1e300", "--out", tmp_path / "m.json", "-q")
    _one_line_exit_2(r, str(d), "duration, truth_rate", "rows, more than")
