"""Fuzzing scenario files: every malformed input is a ScenarioError naming the entry, nothing else escapes."""

import copy
import json
import pathlib
import warnings

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fuzzloc
from fuzzloc.errors import AngleUnitWarning
from fuzzloc.scenario import ScenarioError
from fuzzloc.scenario_read import load_scenario, parse_scenario

EX = pathlib.Path(__file__).resolve().parents[1] / "examples"
BASES = [json.loads((EX / f).read_text()) for f in ("paper-example-1.json", "paper-examples-2-3.json", "paper-example-5.json")]

json_leaf = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-10**20, 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
)
json_value = st.recursive(json_leaf, lambda c: st.one_of(st.lists(c, max_size=5), st.dictionaries(st.text(max_size=6), c, max_size=3)), max_leaves=10)
entry_value = st.one_of(
    json_value,
    st.builds(lambda k, v: {k: v}, st.sampled_from(["tfn", "gfn", "trap", "interval", "cuts", "bogus"]),
              st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=5)),
    st.builds(lambda lv, lo, hi: {"cuts": {"levels": lv, "lo": lo, "hi": hi}},
              st.lists(st.floats(-1, 2), min_size=1, max_size=3), st.lists(st.floats(-5, 5), min_size=1, max_size=3),
              st.lists(st.floats(-5, 5), min_size=1, max_size=3)),
)


def _paths(d, prefix=()):
    """Every path into the JSON tree (dict keys and list indices)."""
    yield prefix
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _paths(v, prefix + (i,))


@st.composite
def mutated(draw):
    base = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(base))
        path = draw(st.sampled_from(paths))
        kind = draw(st.sampled_from(["replace", "delete", "entry", "truncate"]))
        if not path:
            if kind == "replace":
                base = draw(json_value)
            continue
        parent = base
        for p in path[:-1]:
            parent = parent[p]
        key = path[-1]
        if kind == "delete":
            if isinstance(parent, dict):
                del parent[key]
            else:
                parent.pop(key)
        elif kind == "truncate" and isinstance(parent[key], list):
            parent[key] = parent[key][: draw(st.integers(0, max(0, len(parent[key]) - 1)))]
        elif kind == "entry":
            parent[key] = draw(entry_value)
        else:
            parent[key] = draw(json_value)
        if not isinstance(base, (dict, list)):
            break
    return base


def _constraints_for(sc):
    if sc.matrix is not None:
        return ("sym",)
    if sc.azimuth is not None and sc.distance is not None:
        return ("az", "dist", "azdist")
    if sc.bearing is not None and sc.distance is not None:
        return ("br", "dist", "brdist")
    if sc.distance is not None:
        return ("dist",)
    return None


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_scenarios_are_rejected_cleanly_or_contracted(data):
    try:
        sc = parse_scenario(data, "fuzz.json")
    except ScenarioError as exc:
        msg = str(exc)
        assert msg.startswith("fuzz.json") and "\n" not in msg and exc.reason
        return
    cs = _constraints_for(sc)
    if cs is None:
        return
    try:
        with warnings.catch_warnings():  # a mutated angle far beyond two turns: warned about, then contracted
            warnings.simplefilter("ignore", AngleUnitWarning)
            res = fuzzloc.contract(sc, constraints=cs, levels=(0.3, 0.7), max_sweeps=50)
    except ScenarioError as exc:
        assert str(exc).startswith("fuzz.json")
        return
    assert len(res.status) == 2 and set(res.status) <= {"ok", "empty"}
    json.dumps(res.to_dict(), allow_nan=False)  # the result file is valid JSON (no NaN / inf)


def test_non_json_and_missing_files(tmp_path):
    p = tmp_path / "x.json"
    p.write_text("{not json")
    for path, needle in ((p, "not valid JSON"), (tmp_path / "nope.json", "no such file"), (tmp_path, "directory")):
        try:
            load_scenario(path)
        except ScenarioError as exc:
            assert needle in str(exc) and str(path) in str(exc)
        else:
            raise AssertionError("no error")
    p.write_text('{"format": "fuzzloc-scenario/1", "n": 2, "matrix": [[NaN, 1], [1, 1]]}')
    try:
        load_scenario(p)
    except ScenarioError as exc:
        assert "matrix[0][0]" in str(exc) and "not a finite number" in str(exc)
    else:
        raise AssertionError("NaN accepted")


def test_specific_rejections_name_the_entry():
    base = copy.deepcopy(BASES[1])
    cases = [
        (("distance", 0, 1), {"tfn": [-3, -2, -1]}, "distance[0][1]"),
        (("azimuth", 1, 1), 0.5, "azimuth[1][1]"),
        (("azimuth", 0, 1), {"gfn": [0.1, -1, 0.1]}, "azimuth[0][1]"),
        (("distance", 2, 3), {"trap": [1, 2, 3]}, "distance[2][3]"),
        (("azimuth", 0, 2), {"interval": [0, 4]}, "azimuth[0][2]"),
    ]
    for (key, i, j), value, where in cases:
        d = copy.deepcopy(base)
        d[key][i][j] = value
        try:
            parse_scenario(d, "s.json")
        except ScenarioError as exc:
            assert f"s.json: {where}:" in str(exc), str(exc)
        else:
            raise AssertionError(f"{where} = {value} accepted")
    d = copy.deepcopy(base)
    d["n"] = 5
    try:
        parse_scenario(d, "s.json")
    except ScenarioError as exc:
        assert "rows, but n = 5" in str(exc)
