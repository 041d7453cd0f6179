"""Result files read back (``fuzzloc.load_result``, ``fuzzloc plot``): what ``--out`` wrote loads as it
was; a file that is not a valid ``fuzzloc-result/1`` is refused naming the file, the entry and the
reason (``ResultError``), never a traceback from the drawing code, never drawn as if valid."""

from __future__ import annotations

import copy
import json
import pathlib
import sys

import numpy as np
import pytest
from click.testing import CliRunner

import fuzzloc
from fuzzloc.cli import main
from fuzzloc.result_file import ResultError, parse_result

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from test_motion_io import DEL as _DELETE, _set as mutation  # noqa: E402 -- the motion files' mutations


@pytest.fixture(scope="module")
def dense():
    sc = fuzzloc.simulate(4, seed=3, measure=["azimuth", "distance"], truth_level=0.5)
    return fuzzloc.localize(sc, levels=[0.2, 0.5, 0.9]).to_dict()


@pytest.fixture(scope="module")
def sparse():
    # at least 30 robots, under half the pairs measured: stored in pair form (solve.storage_pairs)
    sc = fuzzloc.simulate(30, seed=2, measure=["azimuth", "distance"], sensing_range=25.0, size=80.0)
    res = fuzzloc.contract(sc, ("az", "dist"), levels=[0.3, 0.6])
    assert res.pairs is not None, "the fixture should be a sparse group"
    return res.to_dict()


def _same(a, b):
    for k in a.matrices:
        np.testing.assert_array_equal(a.matrices[k].cuts.lo, b.matrices[k].cuts.lo)
        np.testing.assert_array_equal(a.matrices[k].cuts.hi, b.matrices[k].cuts.hi)
    for k in a.poses:
        np.testing.assert_array_equal(a.poses[k].cuts.lo, b.poses[k].cuts.lo)


@pytest.mark.parametrize("which", ["dense", "sparse"])
def test_a_written_result_loads_as_it_was(tmp_path, which, request):
    d = request.getfixturevalue(which)
    p = tmp_path / "r.json"
    p.write_text(json.dumps(d))
    res = fuzzloc.load_result(p)
    _same(res, fuzzloc.Result.from_dict(json.loads(p.read_text())))
    assert res.status == d["status"] and list(res.levels) == d["levels"]
    assert (res.pairs is None) == (which == "dense")


def _set(d, path, value):
    """A copy of ``d`` with ``path`` (keys and indices) set to ``value`` (``_DELETE``: removed)."""
    return mutation(path, value)(copy.deepcopy(d))


@pytest.mark.parametrize("path, value, needles", [
    (("format",), _DELETE, ("format", "missing")),
    (("format",), "fuzzloc-track/1", ("format", "is not a result")),
    (("levels",), ["0.2", "0.5", "0.9"], ("levels", "list of numbers")),
    (("levels",), [0.5, 0.2, 0.9], ("levels", "ascending")),
    (("status",), ["ok", "ok"], ("status", "each of the 3 levels")),
    (("status",), ["ok", "okay", "ok"], ("status",)),
    (("constraints",), 5, ("constraints", "list of strings")),
    (("sweeps",), "many", ("sweeps", "integer")),
    (("truth_kept",), [True], ("truth_kept",)),
    (("extra",), 1, ("extra", "unknown key")),
    (("matrices",), [], ("matrices", "object")),
    (("matrices", "azimut"), {"lo": [], "hi": []}, ("matrices.azimut", "unknown matrix")),
    (("matrices", "distance", "lo", 0, 0, 1), "9.5", ("matrices.distance.lo[0][0][1]", "a number or null")),
    (("matrices", "distance", "hi", 1), [[1.0]], ("matrices.distance.hi", "3 x 4 x 4")),
    (("matrices", "distance", "hi", 1, 0, 1), 10**400, ("matrices.distance.hi", "beyond the largest float")),
    (("matrices", "distance", "hi", 1, 0, 1), True, ("matrices.distance.hi", "got true")),
    (("matrices", "distance", "hi"), _DELETE, ("matrices.distance.hi", "missing")),
    (("poses",), "x", ("poses", "object")),
    (("poses", "x"), _DELETE, ("poses.x", "missing")),
    (("poses", "reference"), 99, ("poses.reference", "0..3")),
    (("poses", "reference"), "zero", ("poses.reference",)),
    (("poses", "frame"), "mars", ("poses.frame", "world")),
    (("poses", "y", "lo", 0), [0.0, 1.0], ("poses.y.lo", "3 x 4")),
    (("poses", "x", "lo", 1, 1), float("nan"), ("poses.x.lo[1][1]", "a number or null, got nan")),
])
def test_a_bad_result_names_its_entry(dense, path, value, needles):
    with pytest.raises(ResultError) as e:
        parse_result(_set(dense, path, value), "r.json")
    assert str(e.value).startswith("r.json: ") and all(n in str(e.value) for n in needles), str(e.value)


def test_crossed_bounds_on_an_ok_level_are_refused_and_an_empty_level_holds_nulls(dense):
    d = _set(dense, ("poses", "x", "lo", 1, 2), 1e9)  # far above its upper bound
    with pytest.raises(ResultError, match=r"poses\.x\[1\]\[2\]: an empty interval \(lower bound 1000000000\.0, upper bound"):
        parse_result(d, "r.json")
    d["status"] = ["ok", "empty", "ok"]
    d["truth_kept"][1] = False  # an empty level holds no truth
    with pytest.raises(ResultError, match=r"\[1\]\[0\]\[0\]: a number on a level reported empty"):  # as written: null there
        parse_result(d, "r.json")
    for m in list(d["matrices"].values()) + [d["poses"][k] for k in ("x", "y", "heading") if k in d["poses"]]:
        for side in ("lo", "hi"):
            m[side][1] = np.full(np.shape(m[side][1]), None).tolist()
    assert parse_result(d, "r.json").status[1] == "empty"


@pytest.mark.parametrize("path, value, needles", [
    (("constraints",), ["az", "nope"], ("constraints[1]", "unknown constraint 'nope'")),
    (("constraints",), ["az", "dist", "az"], ("constraints[2]", "'az' given twice")),
    (("matrices", "distance", "lo", 0, 0, 1), -5.0, ("matrices.distance.lo[0][0][1]", "a negative distance (-5.0)")),
    (("matrices", "distance", "hi", 0, 2, 2), 1.0, ("matrices.distance[0][2][2]", "distance to itself must be 0")),
    (("matrices", "distance", "lo", 1, 0, 1), 0.0, ("matrices.distance[1][0][1]", "level index 1 is not inside the one at level index 0")),
    (("poses", "y", "hi", 1, 1), 1e9, ("poses.y[1][1]", "level index 1 is not inside the one at level index 0")),
])
def test_impossible_contents_are_refused(dense, path, value, needles):
    """Values no run writes (audit): a negative distance, a robot's distance to itself, cuts that are
    not nested, unknown or repeated constraints."""
    with pytest.raises(ResultError) as e:
        parse_result(_set(dense, path, value), "r.json")
    assert str(e.value).startswith("r.json: ") and all(n in str(e.value) for n in needles), str(e.value)


def test_the_constraint_names_are_the_solver_s():
    from fuzzloc.names import CONSTRAINT_NAMES
    from fuzzloc.solve import CONSTRAINTS

    assert tuple(CONSTRAINTS) == CONSTRAINT_NAMES


@pytest.mark.parametrize("path, value, needles", [
    (("matrices", "distance", "pairs", 0), [0, 99], ("pairs[0]", "distinct robots in 0..29")),
    (("matrices", "distance", "pairs"), "all", ("matrices.distance.pairs", "[i, j] pairs")),
    (("matrices", "distance", "n"), True, ("matrices.distance.n", "positive integer")),
    # audit: another n was "not on the same pairs", which did not say n was wrong
    (("matrices", "distance", "n"), 31, ("matrices.distance.n", "31 robots, where the matrices before it have 30")),
])
def test_a_bad_pair_form_names_its_entry(sparse, path, value, needles):
    with pytest.raises(ResultError) as e:
        parse_result(_set(sparse, path, value), "r.json")
    assert all(n in str(e.value) for n in needles), str(e.value)


def test_pairs_without_their_reverse_or_on_other_pairs_are_refused(sparse):
    d = copy.deepcopy(sparse)
    m = d["matrices"]["distance"]
    m["pairs"], m["lo"], m["hi"] = m["pairs"][1:], [r[1:] for r in m["lo"]], [r[1:] for r in m["hi"]]
    with pytest.raises(ResultError, match="with its reverse"):
        parse_result(d, "r.json")


def test_plot_refuses_a_bad_result_in_one_line(tmp_path, dense):
    p = tmp_path / "r.json"
    p.write_text(json.dumps(_set(dense, ("poses", "x"), _DELETE)))
    r = CliRunner().invoke(main, ["plot", str(p), "--out", str(tmp_path / "f.png")])
    lines = r.stderr.strip().splitlines()
    assert r.exit_code == 2 and len(lines) == 1 and "poses.x: missing" in lines[0], r.stderr
    assert not (tmp_path / "f.png").exists()


def test_plot_refuses_a_result_nested_too_deeply(tmp_path):
    p = tmp_path / "deep.json"
    p.write_text("[" * 100_000 + "]" * 100_000)
    r = CliRunner().invoke(main, ["plot", str(p), "--out", str(tmp_path / "f.png")])
    assert r.exit_code == 2 and "nested too deeply" in r.stderr, r.stderr


@pytest.mark.parametrize("engine", ["compiled", "reference"])
def test_what_every_run_writes_passes_the_checks(engine):
    """Both engines, outliers (``outliers=K`` among the constraints), bearings with headings, gfn
    and tfn numbers, levels found empty, dense and pair form: the stricter checks refuse none."""
    runs = 0
    for seed, (measure, constraints) in enumerate([(("azimuth", "distance"), ("az", "dist", "azdist")),
                                                   (("bearing", "distance"), ("br", "dist", "brdist", "brcos"))]):
        for n, kw in ((6, {}), (6, {"outliers": 1}), (32, {"sensing_range": 25.0, "size": 80.0})):
            sc = fuzzloc.simulate(n, seed=seed, measure=measure, family=("gfn", "tfn")[seed],
                                  **{k: v for k, v in kw.items() if k != "outliers"})
            for fn in (fuzzloc.contract, fuzzloc.localize):
                res = fn(sc, constraints=constraints, levels=(0.1, 0.5, 0.9, 1.0), engine=engine,
                         outliers=kw.get("outliers", 0))
                back = parse_result(json.loads(json.dumps(res.to_dict())), "r.json")
                assert back.status == res.status
                runs += 1
    assert runs == 12


def test_headings_in_a_frame_of_distances_are_refused():
    sc = fuzzloc.simulate(4, seed=3, measure=["bearing", "distance"], truth_level=0.5)
    d = fuzzloc.localize(sc, levels=[0.2, 0.5]).to_dict()
    assert "heading" in d["poses"] and parse_result(d, "r.json")
    with pytest.raises(ResultError, match=r"r\.json: poses\.heading: a frame of distances alone holds no headings"):
        parse_result(_set(d, ("poses", "frame"), "distances"), "r.json")
