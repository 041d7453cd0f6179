"""Sparse end to end: the list form of scenario files, pair-form results, no n x n arrays on the way."""

import copy
import json
import pathlib
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest

import fuzzloc
from fuzzloc import intervals as I
from fuzzloc.result import Result
from fuzzloc.scenario import ScenarioError
from fuzzloc.scenario_read import load_scenario, parse_scenario
from fuzzloc.scenario_write import save_scenario, scenario_to_dict
from fuzzloc.simulate import simulate, truth_contained
from fuzzloc.solve import initial_box, storage_pairs

LEVELS = (0.2, 0.5)


def run(*args):
    p = subprocess.run([sys.executable, "-m", "fuzzloc.cli", *map(str, args)], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def _sparse(n=40, seed=3, measure=("azimuth", "distance"), **kw):
    return simulate(n, seed=seed, measure=measure, sensing_range=25.0, size=80.0, truth_level=0.5, **kw)


def _same_entries(a, b):
    assert a.kinds == b.kinds
    for k in a.kinds:
        ea, eb = a.entries(k), b.entries(k)
        assert np.array_equal(ea.i, eb.i) and np.array_equal(ea.j, eb.j), k
        assert np.array_equal(ea.family, eb.family), k
        assert np.array_equal(ea.params, eb.params, equal_nan=True), k
        assert [repr(v) for v in ea.others.values()] == [repr(v) for v in eb.others.values()], k


def _small_list_file(**extra):
    """A 4-robot scenario in list form (as a dict), plus ``extra`` top-level keys."""
    d = {
        "format": "fuzzloc-scenario/1", "name": "four", "n": 4,
        "measurements": [
            {"from": 0, "to": 1, "azimuth": {"gfn": [0.5, 0.02, 0.03]}, "distance": {"tfn": [9, 10, 11]}},
            {"from": 1, "to": 0, "azimuth": {"gfn": [-2.6, 0.02, 0.02]}},
            {"from": 2, "to": 3, "distance": 4.5, "bearing": {"interval": [0.1, 0.3]}},
            {"from": 3, "to": 0, "bearing": {"cuts": {"levels": [0.5, 1], "lo": [0, 0.1], "hi": [0.4, 0.2]}}},
        ],
    }
    d.update(extra)
    return d


# ---------------------------------------------------------------- list form: reading and writing


def test_list_form_round_trip(tmp_path):
    sc = _sparse(measure=("azimuth", "distance", "bearing"), drop=0.2)
    assert sc.sparse
    path = tmp_path / "s.json"
    save_scenario(sc, path)  # auto: the list form for a sparse group
    d = json.loads(path.read_text())
    assert "measurements" in d and not {"azimuth", "distance", "bearing"} & set(d)
    assert all(set(m) <= {"from", "to", "azimuth", "distance", "bearing"} for m in d["measurements"])
    keys = [(m["from"], m["to"]) for m in d["measurements"]]
    assert keys == sorted(set(keys))  # one object per measured pair, sorted
    back = load_scenario(path)
    _same_entries(sc, back)
    assert np.array_equal(back.truth.heading, sc.truth.heading) and back.name == sc.name
    # The matrix form reads to the same entries, and so do both forms of a small scenario.
    save_scenario(sc, tmp_path / "m.json", form="matrix")
    _same_entries(sc, load_scenario(tmp_path / "m.json"))
    small = parse_scenario(_small_list_file(), "small.json")
    for form in ("list", "matrix"):
        _same_entries(small, parse_scenario(json.loads(json.dumps(scenario_to_dict(small, form))), "again.json"))


def test_list_form_reads_like_the_matrices():
    small = parse_scenario(_small_list_file(), "small.json")
    assert small.kinds == ("azimuth", "distance", "bearing")
    assert small.azimuth[0, 1] == fuzzloc.gfn(0.5, 0.02, 0.03) and small.azimuth[1, 0] == fuzzloc.gfn(-2.6, 0.02, 0.02)
    assert small.distance[2, 3] == fuzzloc.crisp(4.5) and small.distance[1, 0] is None
    assert small.bearing[3, 0] == fuzzloc.from_cuts([0.5, 1], [0, 0.1], [0.4, 0.2])
    assert small.bearing[2, 3] == fuzzloc.interval_fn(0.1, 0.3)


def test_editing_the_matrix_view_reaches_the_solver():
    sc = _sparse()
    e = sc.entries("distance")
    i, j = int(e.i[0]), int(e.j[0])
    sc.distance[i, j] = None  # the object array built on first access is the scenario's from then on
    assert sc.entries("distance").find(i, j) == -1 and len(sc.entries("distance")) == len(e) - 1


def test_simulate_cli_writes_the_list_form_with_a_sensing_range(tmp_path):
    rc, so, se = run("simulate", "--robots", "40", "--seed", "2", "--size", "80", "--sensing-range", "25",
                     "--measure", "azimuth,distance", "--out", tmp_path / "sparse.json")
    assert rc == 0, se
    assert "list form" in so
    assert "measurements" in json.loads((tmp_path / "sparse.json").read_text())
    rc, so, se = run("simulate", "--robots", "5", "--seed", "2", "--out", tmp_path / "dense.json")
    d = json.loads((tmp_path / "dense.json").read_text())
    assert rc == 0 and "measurements" not in d and len(d["azimuth"]) == 5


# ---------------------------------------------------------------- list form: every error names file and entry


def _items(d):
    return d["measurements"]


ERRORS = [
    (lambda d: d.update(measurements={"from": 0}), "measurements", "must be a list"),
    (lambda d: _items(d).__setitem__(1, [0, 1]), "measurements[1]", "must be an object"),
    (lambda d: _items(d)[0].update(speed=3.0), "measurements[0].speed", "unknown key"),
    (lambda d: _items(d)[0].update(matrix=3.0), "measurements[0].matrix", "unknown key"),
    (lambda d: _items(d)[2].pop("from"), "measurements[2].from", "is required"),
    (lambda d: _items(d)[2].update(to=4), "measurements[2].to", "must be a robot index in 0..3, got 4"),
    (lambda d: _items(d)[2].update(to=-1), "measurements[2].to", "must be a robot index"),
    (lambda d: _items(d)[1].update({"from": True}), "measurements[1].from", "must be a robot index"),
    (lambda d: _items(d)[1].update({"from": 1.0}), "measurements[1].from", "must be a robot index"),
    (lambda d: _items(d)[3].update(to=3), "measurements[3]", "from and to are both 3"),
    (lambda d: _items(d).append({"from": 1, "to": 0, "distance": 2.0}), "measurements[4]",
     "repeats the pair from 1 to 0 of measurements[1]"),
    (lambda d: _items(d).append({"from": 2, "to": 3, "bearing": 0.5}), "measurements[4]",
     "repeats the pair from 2 to 3 of measurements[2]"),
    # A pair with no measurement, as motion files refuse it (a hunt found it read as nothing).
    (lambda d: _items(d).append({"from": 2, "to": 0}), "measurements[4]", "has no measurement: give at least one of"),
    (lambda d: _items(d).append({"from": 2, "to": 0, "azimuth": None}), "measurements[4]", "has no measurement"),
    (lambda d: d.update(distance=[[None] * 4 for _ in range(4)]), "measurements[0].distance",
     "also has the distance matrix"),
    (lambda d: _items(d)[0].update(distance={"tfn": [3, 2, 1]}), "measurements[0].distance", "a <= b <= c"),
    (lambda d: _items(d)[1].update(azimuth={"gfn": [0.1, -1, 0.1]}), "measurements[1].azimuth", "s1 >= 0"),
    (lambda d: _items(d)[0].update(distance={"tfn": [-3, -2, -1]}), "measurements[0].distance", "must not be below 0"),
    (lambda d: _items(d)[2].update(bearing={"interval": [0, 4]}), "measurements[2].bearing", "wider than pi"),
    (lambda d: _items(d)[2].update(distance={"trap": [1, 2, 3]}), "measurements[2].distance", "trap needs a list of 4"),
    (lambda d: _items(d)[2].update(distance={"tfn": [1, "2", 3]}), "measurements[2].distance", "expected a number"),
    (lambda d: _items(d)[2].update(distance=float("nan")), "measurements[2].distance", "not a finite number"),
    (lambda d: _items(d)[2].update(distance=True), "measurements[2].distance", "a boolean is not a measurement"),
    (lambda d: _items(d)[2].update(distance={"bogus": [1]}), "measurements[2].distance", "unknown fuzzy number"),
]


@pytest.mark.parametrize("mutate, where, reason", ERRORS, ids=[e[1] + ": " + e[2] for e in ERRORS])
def test_list_form_errors_name_the_file_the_entry_and_the_reason(tmp_path, mutate, where, reason):
    d = _small_list_file()
    mutate(d)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    exc = info.value
    assert exc.source == str(path) and exc.entry == where, str(exc)
    assert reason in exc.reason and str(exc).startswith(f"{path}: {where}: ")


@pytest.mark.parametrize("index", [0, 10, 12, 13])
def test_list_form_errors_exit_2_with_one_line(tmp_path, index):
    mutate, where, reason = ERRORS[index]
    d = _small_list_file()
    mutate(d)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    rc, so, se = run("contract", path, "--constraints", "dist", "--levels", "0.5")
    assert rc == 2
    assert f"{path}: {where}: " in se and reason in se
    assert "Traceback" not in se and len(se.strip().splitlines()) == 1


def test_errors_in_large_lists_name_the_first_bad_entry():
    sc = _sparse()
    d = scenario_to_dict(sc, "list")
    items = d["measurements"]
    for k in (7, 3):
        items[k]["distance"] = {"tfn": [5.0, 4.0, 6.0]}
    with pytest.raises(ScenarioError, match=r"measurements\[3\]\.distance: tfn"):
        parse_scenario(copy.deepcopy(d), "big.json")
    d = scenario_to_dict(sc, "list")
    for k in (9, 5):
        d["measurements"][k]["azimuth"] = {"trap": [0.0, 0.1, 3.5, 3.6]}
    with pytest.raises(ScenarioError, match=r"measurements\[5\]\.azimuth: an angle entry wider than pi"):
        parse_scenario(copy.deepcopy(d), "big.json")


# ---------------------------------------------------------------- the same solution from either form


@pytest.mark.parametrize("poses", [False, True])
def test_matrix_form_and_list_form_give_the_same_result(tmp_path, poses):
    sc = _sparse(measure=("azimuth", "distance"))
    save_scenario(sc, tmp_path / "m.json", form="matrix")
    save_scenario(sc, tmp_path / "l.json", form="list")
    solve = fuzzloc.localize if poses else fuzzloc.contract
    a = solve(load_scenario(tmp_path / "m.json"), ("az", "dist", "azdist"), levels=LEVELS)
    b = solve(load_scenario(tmp_path / "l.json"), ("az", "dist", "azdist"), levels=LEVELS)
    da, db = a.to_dict(), b.to_dict()
    da.pop("seconds"), db.pop("seconds")
    assert da == db
    assert a.pairs is not None and "pairs" in da["matrices"]["azimuth"]


def test_a_small_group_in_list_form_is_solved_as_before(tmp_path):
    sc = fuzzloc.load_scenario(pathlib.Path(__file__).resolve().parents[1] / "examples" / "paper-example-4.json")
    save_scenario(sc, tmp_path / "l.json", form="list")
    assert "measurements" in json.loads((tmp_path / "l.json").read_text())
    a = fuzzloc.localize(sc, levels=LEVELS).to_dict()
    b = fuzzloc.localize(load_scenario(tmp_path / "l.json"), levels=LEVELS).to_dict()
    a.pop("seconds"), b.pop("seconds")
    assert a == b and "pairs" not in a["matrices"]["azimuth"]  # a dense group keeps full matrices


# ---------------------------------------------------------------- pair-form results


def test_pair_form_result_json_round_trip(tmp_path):
    sc = _sparse(measure=("azimuth", "distance"))
    res = fuzzloc.localize(sc, ("az", "dist", "azdist"), levels=LEVELS)
    pairs = res.pairs
    assert pairs is not None and not pairs.complete
    assert all(f.cuts.shape == (2, len(pairs)) for f in list(res.matrices.values()) + list(res.initial.values()))
    assert truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()}, pairs=pairs).all()
    d = res.to_dict()
    text = json.dumps(d, allow_nan=False)
    m = d["matrices"]["distance"]
    assert m["n"] == 40 and m["pairs"] == [[int(i), int(j)] for i, j in zip(pairs.ei, pairs.ej)]
    assert len(m["lo"]) == 2 and len(m["lo"][0]) == len(pairs) and len(m["hi"][1]) == len(pairs)
    assert len(d["poses"]["x"]["lo"][0]) == 40  # poses unchanged
    back = Result.from_dict(json.loads(text))
    assert np.array_equal(back.pairs.flat, pairs.flat) and back.n == 40
    for k, f in res.matrices.items():
        assert np.array_equal(back.matrices[k].cuts.lo, f.cuts.lo) and np.array_equal(back.matrices[k].cuts.hi, f.cuts.hi)
    # The pairs may come in any order in a file.
    perm = np.random.default_rng(0).permutation(len(pairs))
    shuffled = json.loads(text)
    for mm in shuffled["matrices"].values():
        mm["pairs"] = [mm["pairs"][p] for p in perm]
        mm["lo"] = [[row[p] for p in perm] for row in mm["lo"]]
        mm["hi"] = [[row[p] for p in perm] for row in mm["hi"]]
    again = Result.from_dict(shuffled)
    assert np.array_equal(again.matrices["azimuth"].cuts.lo, res.matrices["azimuth"].cuts.lo)


def test_pair_form_result_readers(tmp_path):
    sc = _sparse(measure=("azimuth", "distance"))
    res = fuzzloc.localize(sc, ("az", "dist", "azdist"), levels=LEVELS)
    full = res.dense_view()
    assert full.pairs is None and full.matrices["azimuth"].cuts.shape == (2, 40, 40)
    pairs = res.pairs
    e = 5
    i, j = int(pairs.ei[e]), int(pairs.ej[e])
    assert np.array_equal(res.entry("azimuth", i, j).lo, full.matrices["azimuth"].cuts.lo[:, i, j])
    assert np.array_equal(res.entry("distance", 2, 2).hi, [0.0, 0.0])  # the diagonal
    absent = next((a, b) for a in range(40) for b in range(40) if a != b and pairs.find(a, b) < 0)
    assert res.entry("distance", *absent).hi[0] == np.inf and res.entry("azimuth", *absent).lo[0] < -3.14
    assert truth_contained(sc.truth, {k: f.cuts for k, f in full.matrices.items()}).all()
    # The membership of the true position is at least the highest level.
    t = res.truth_in_frame()
    r = int(np.flatnonzero(np.isfinite(res.poses["x"].cuts.hi[0]) & np.isfinite(res.poses["y"].cuts.hi[0]))[1])
    assert res.membership(r, t["x"][r], t["y"][r]) == 0.5
    assert res.membership(r, t["x"][r] + 1e6, t["y"][r]) == 0.0
    # The pair relations read the pair form as they read full matrices: the same memberships.
    X, Y = res.poses["x"].cuts, res.poses["y"].cuts
    gx, gy = np.meshgrid(np.linspace(X.lo[0, r], X.hi[0, r], 7), np.linspace(Y.lo[0, r], Y.hi[0, r], 7))
    assert np.array_equal(res.membership(r, gx, gy), full.membership(r, gx, gy))
    assert (I.contains(res.poses["x"].cuts, t["x"]) & I.contains(res.poses["y"].cuts, t["y"])).all()


def test_pair_form_result_through_the_cli(tmp_path):
    rc, so, se = run("simulate", "--robots", "40", "--seed", "2", "--size", "80", "--sensing-range", "25",
                     "--measure", "azimuth,distance", "--out", tmp_path / "s.json")
    assert rc == 0, se
    out, fig = tmp_path / "r.json", tmp_path / "f.png"
    rc, so, se = run("localize", tmp_path / "s.json", "--levels", "0.2,0.5", "--out", out, "--plot", fig, "--paving-depth", "1")
    assert rc == 0, se
    d = json.loads(out.read_text())
    assert "pairs" in d["matrices"]["azimuth"] and fig.stat().st_size > 1000
    m = d["matrices"]["azimuth"]
    i, j = m["pairs"][0]
    for entry in (f"azimuth:{i}:{j}", "distance:0:39"):
        rc, so, se = run("plot", out, "--out", tmp_path / "e.png", "--entry", entry)
        assert rc == 0, se
    for entry in ("distance:0:40", "distance:0:0"):  # out of range; the diagonal (no robot measures itself)
        rc, so, se = run("plot", out, "--out", tmp_path / "e.png", "--entry", entry)
        assert rc == 2 and "--entry" in se
    rc, so, se = run("plot", out, "--out", tmp_path / "g.png", "--scenario", tmp_path / "s.json")
    assert rc == 0, se


@pytest.mark.parametrize("mutate", [
    lambda m: m.update(n=0),
    lambda m: m.update(pairs=m["pairs"][1:]),  # lo / hi no longer match
    lambda m: m["pairs"].__setitem__(0, [0, 0]),
    lambda m: m["pairs"].__setitem__(0, m["pairs"][1]),  # a pair twice
    lambda m: m.pop("n"),
])
def test_malformed_pair_form_results_are_rejected(mutate):
    sc = _sparse(measure=("distance",))
    d = fuzzloc.contract(sc, ("dist",), levels=(0.5,)).to_dict()
    mutate(d["matrices"]["distance"])
    with pytest.raises(ValueError):
        Result.from_dict(d)


# ---------------------------------------------------------------- no n x n arrays for a sparse group


def test_a_sparse_group_never_builds_dense_arrays(tmp_path):
    n, L = 2000, 5
    levels = (0.2, 0.4, 0.6, 0.8, 1.0)
    # density n / 100^2 per unit area; a sensing range of 4.4 gives about 12 neighbours each
    sc = simulate(n, seed=1, measure=("azimuth", "distance", "bearing"), sensing_range=4.4, size=100.0)
    path = tmp_path / "big.json"
    save_scenario(sc, path)
    dense_bytes = n * n * L * 16  # one (L, n, n) interval array
    tracemalloc.start()
    try:
        loaded = load_scenario(path)  # the JSON objects of the file are the bulk of this peak
        _, load_peak = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        box, pairs = initial_box(loaded, ("az", "dist", "azdist", "br", "brdist"), levels, poses=True, max_robots=n)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    E = len(pairs)
    assert not pairs.complete and 8 * n < E < 20 * n, E
    assert pairs._adjacency is None  # not even an (n, n) boolean mask
    for k in ("azimuth", "distance", "bearing"):
        assert box[k].shape == (L, E), k
    for k in ("x", "y", "heading"):
        assert box[k].shape == (L, n), k
    assert all(v.lo.size <= L * max(E, n) for v in box.values())
    assert load_peak < dense_bytes / 4, f"load peak {load_peak / 2**20:.1f} MB"
    assert peak < dense_bytes / 10, f"initial box peak {peak / 2**20:.1f} MB"  # O(L E): a few (L, E) arrays
    assert storage_pairs(loaded, ["azimuth", "distance"]).flat.size == E


def test_simulated_entries_do_not_depend_on_how_the_pairs_are_found(monkeypatch):
    """The neighbour searches and the blocks of rows of the n x n matrices give the same group."""
    import importlib

    sim, poses = importlib.import_module("fuzzloc.simulate"), importlib.import_module("fuzzloc.random_poses")
    kw = dict(seed=5, sensing_range=15.0, drop=0.2, size=60.0, heading_separation=0.02)
    fast = sim.simulate(120, **kw)
    monkeypatch.setattr(poses, "_MAX_CANDIDATES", 0)  # every search gives way to blocks of rows
    monkeypatch.setattr(poses, "BLOCK", 1000)
    slow = sim.simulate(120, **kw)
    assert np.array_equal(fast.truth.x, slow.truth.x) and np.array_equal(fast.truth.heading, slow.truth.heading)
    _same_entries(fast, slow)


def test_save_scenario_keeps_meta(tmp_path):
    """A round trip through save_scenario keeps the file's `meta`, `source` and `description`."""
    from fuzzloc.scenario_write import save_scenario

    src = tmp_path / "a.json"
    src.write_text(json.dumps({"format": "fuzzloc-scenario/1", "name": "m", "n": 2, "source": "s", "description": "d",
                               "meta": {"seed": 7, "note": "kept"},
                               "distance": [[None, {"tfn": [1, 2, 3]}], [{"tfn": [1, 2, 3]}, None]]}))
    sc = fuzzloc.load_scenario(src)
    out = tmp_path / "b.json"
    save_scenario(sc, out)
    back = json.loads(out.read_text())
    assert back["meta"] == {"seed": 7, "note": "kept"} and back["source"] == "s" and back["description"] == "d"
    assert fuzzloc.load_scenario(out).meta == sc.meta


def test_unbounded_endpoints_are_null_and_read_back_infinite(tmp_path):
    """One convention for files: an unbounded endpoint is null, in scenarios as in results."""
    from fuzzloc.scenario_write import save_scenario

    src = tmp_path / "a.json"
    src.write_text(json.dumps({"format": "fuzzloc-scenario/1", "name": "u", "n": 2, "distance": [
        [None, {"interval": [1.5, None]}],
        [{"cuts": {"levels": [0.2, 1.0], "lo": [None, 1.0], "hi": [None, 3.0]}}, None]]}))
    sc = fuzzloc.load_scenario(src)
    out = tmp_path / "b.json"
    save_scenario(sc, out)
    text = out.read_text()
    assert "1e+308" not in text and "Infinity" not in text
    back = json.loads(text)["distance"]
    assert back[0][1] == {"interval": [1.5, None]}
    assert back[1][0]["cuts"]["lo"][0] is None and back[1][0]["cuts"]["hi"][0] is None
    again = fuzzloc.load_scenario(out)
    assert np.isinf(again.distance[0][1].support.hi) and again.distance[0][1].support.lo == 1.5
