"""Defects found by a hunt of the files, the API's edges and the campaign specs (each test failed before its fix)."""

import json

import numpy as np
import pytest

import fuzzloc
from fuzzloc.campaign import noise, parse_spec
from fuzzloc.result_file import parse_result
from fuzzloc.scenario_write import scenario_to_dict

N = None


def _write(path, d):
    path.write_text(json.dumps(d))
    return path


@pytest.mark.parametrize("form", ["auto", "list"])
def test_a_diagonal_of_zeros_reads_back_from_the_list_form(tmp_path, form):
    n = 30  # a chain: sparse, so "auto" writes the list form
    D = [[0 if i == j else N for j in range(n)] for i in range(n)]
    for i in range(n - 1):
        D[i][i + 1] = D[i + 1][i] = {"tfn": [0.9, 1.0, 1.1]}
    sc = fuzzloc.load_scenario(_write(tmp_path / "in.json", {"format": "fuzzloc-scenario/1", "n": n, "distance": D}))
    assert sc.sparse
    fuzzloc.save_scenario(sc, tmp_path / "out.json", form=form)
    back = fuzzloc.load_scenario(tmp_path / "out.json")
    assert scenario_to_dict(back, "matrix") == scenario_to_dict(sc, "matrix")


def test_a_matrix_without_a_measured_entry_survives_the_list_form(tmp_path):
    sc = fuzzloc.load_scenario(_write(tmp_path / "in.json", {
        "format": "fuzzloc-scenario/1", "n": 3, "azimuth": [[N] * 3] * 3,
        "distance": [[N, 1, 1], [1, N, 1], [1, 1, N]]}))
    fuzzloc.save_scenario(sc, tmp_path / "out.json", form="list")
    back = fuzzloc.load_scenario(tmp_path / "out.json")
    assert back.kinds == sc.kinds == ("azimuth", "distance")
    a, b = (fuzzloc.localize(s, levels=(0.5,)) for s in (sc, back))
    assert a.frame == b.frame and a.constraints == b.constraints


def _result(tmp_path):
    sc = fuzzloc.simulate(4, seed=1, measure=["azimuth", "distance"], truth_level=0.5)
    return fuzzloc.localize(sc, levels=(0.2, 0.5)).to_dict()


@pytest.mark.parametrize("edit, entry", [
    (lambda d: d.update(levels=[0.2, 10**400]), "levels[1]"),
    (lambda d: d.update(seconds=10**400), "seconds"),
    (lambda d: d.update(matrices={"distance": {"n": 4, "pairs": [[0, 2**70], [2**70, 0]], "lo": [[1, 1]] * 2,
                                               "hi": [[2, 2]] * 2}}), "matrices.distance.pairs[0]"),
])
def test_integers_beyond_a_double_in_a_result_file_are_refused_by_entry(tmp_path, edit, entry):
    d = _result(tmp_path)
    edit(d)
    with pytest.raises(fuzzloc.ScenarioError) as e:
        parse_result(d, "r.json")
    assert f"r.json: {entry}:" in str(e.value) and len(str(e.value)) < 200


def test_pair_form_matrices_may_list_their_pairs_in_different_orders():
    sc = fuzzloc.simulate(40, seed=2, measure=("azimuth", "distance"), sensing_range=30)
    r = fuzzloc.localize(sc, levels=(0.5,))
    d = r.to_dict()
    m = d["matrices"]["distance"]
    m["pairs"], m["lo"], m["hi"] = m["pairs"][::-1], [x[::-1] for x in m["lo"]], [x[::-1] for x in m["hi"]]
    back = parse_result(d)
    for k in r.matrices:
        assert np.array_equal(back.matrices[k].cuts.lo, r.matrices[k].cuts.lo, equal_nan=True)
        assert np.array_equal(back.matrices[k].cuts.hi, r.matrices[k].cuts.hi, equal_nan=True)


@pytest.mark.parametrize("name, amount", [("biased:1.2345678", 1.2345678), ("biased:0.9999999", 0.9999999),
                                          ("outlier:1000000", 1000000), ("biased:2", 2.0), ("biased:1e-7", 1e-7)])
def test_a_campaigns_noise_amount_is_the_one_written(name, amount):
    grid = {"robots": [1001], "noise": [name]}  # a group of 1001 robots measures 1 001 000 distances
    task = parse_spec({"groups": 1, "levels": [0.5], "grid": grid}, source="s.toml").tasks()[0]
    assert noise.parse(task["noise"]) == (name.partition(":")[0], amount)


def test_two_close_biases_are_two_models():
    spec = parse_spec({"groups": 1, "levels": [0.5], "grid": {"robots": [4], "noise": ["biased:1.5", "biased:1.5000001"]}},
                      source="s.toml")
    assert len({t["noise"] for t in spec.tasks()}) == 2


def test_regions_refuse_what_they_cannot_pave_by_name():
    from fuzzloc import regions
    from fuzzloc.intervals import IntervalArray

    sc = fuzzloc.simulate(4, seed=1, measure=["azimuth", "distance"], truth_level=0.5)
    z = IntervalArray(np.zeros(1))
    r = fuzzloc.localize(sc, levels=(0.2, 0.5))
    cases = [(lambda: regions.pavings(fuzzloc.contract(sc, levels=(0.5,))), "no poses: use fuzzloc.localize"),
             (lambda: regions.feasible(r, 7, 0, z, z), "level index 7 is not in 0..1"),
             (lambda: regions.feasible(r, 0, 9, z, z), "robot 9 is not in 0..3"),
             (lambda: regions.pavings(r, depth=1.5), "depth must be an integer")]
    for call, message in cases:
        with pytest.raises(ValueError, match=message):
            call()
    t = r.truth_in_frame()  # one point, not a batch of candidates, is taken too
    assert regions.feasible(r, 1, 1, IntervalArray(float(t["x"][1])), IntervalArray(float(t["y"][1]))).tolist() == [True]


@pytest.mark.parametrize("kw, error, message", [
    (dict(threads=0), ValueError, "threads must be an integer"),
    (dict(workers=0), ValueError, "workers must be an integer"),
    (dict(groups_per_task=0), ValueError, "groups_per_task must be an integer"),
    (dict(groups_per_task=2.5), ValueError, "groups_per_task must be an integer"),
    (dict(spec={"groups": 1}), TypeError, "a spec file's path or a Spec"),
])
def test_run_campaign_refuses_bad_arguments_before_any_task(tmp_path, kw, error, message):
    spec = kw.pop("spec", None) or parse_spec({"groups": 1, "levels": [0.5], "grid": {"robots": [4]}}, source="s.toml")
    with pytest.raises(error, match=message):
        fuzzloc.run_campaign(spec, tmp_path / "c", quiet=True, **kw)
    assert not (tmp_path / "c").exists()


def test_meta_a_file_cannot_hold_is_refused_not_dropped(tmp_path):
    D = np.empty((3, 3), object)
    D[0, 1] = D[1, 0] = fuzzloc.tfn(1, 2, 3)
    sc = fuzzloc.Scenario(3, distance=D, meta={"seed": 7, "description": "kept"})
    with pytest.raises(ValueError, match=r'meta: \["seed"\] has no place in a scenario file'):
        fuzzloc.save_scenario(sc, tmp_path / "m.json")
    ok = fuzzloc.Scenario(3, distance=D, meta={"meta": {"seed": 7}, "description": "kept"})
    fuzzloc.save_scenario(ok, tmp_path / "m.json")
    assert fuzzloc.load_scenario(tmp_path / "m.json").meta == ok.meta

