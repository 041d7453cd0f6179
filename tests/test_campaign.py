"""Campaigns without a cluster: the spec and its errors, one task's rows, the noise models, the
Parquet store and the report's aggregates (the cluster itself: tests/test_campaign_cluster.py)."""

import math
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("pyarrow", reason="campaigns need pyarrow: pip install 'fuzzloc[campaign]'")

import pyarrow as pa  # noqa: E402

from fuzzloc.campaign import SpecError, load_spec, parse_spec  # noqa: E402
from fuzzloc.campaign import factor_graph, noise  # noqa: E402
from fuzzloc.campaign.report import columns, coverage_table, size_table  # noqa: E402
from fuzzloc.campaign.store import SCHEMA, Store  # noqa: E402
from fuzzloc.campaign.rows import COLUMNS, Rows  # noqa: E402
from fuzzloc.campaign.task import chunk_rows, make_group, run_task, task_rows  # noqa: E402
from fuzzloc.simulate import exact_at, simulate  # noqa: E402

SPEC = """
name = "t"
groups = 3
levels = [0.5, 0.2]
methods = ["fuzzloc", "gtsam"]
[grid]
robots = [4, 5]
measure = ["distance,azimuth", "bearing,distance"]
noise = ["bounded", "biased:1", "outlier:1"]
drop = [0.0, 0.25]
"""


def spec(text=SPEC, **kw):
    from fuzzloc.campaign.spec import tomllib  # tomli before Python 3.11

    data = tomllib.loads(text)
    data.update(kw)
    return parse_spec(data, "spec.toml")


def test_spec_grid_and_stable_task_ids():
    s = spec()
    assert s.levels == (0.2, 0.5) and s.methods == ("fuzzloc", "gtsam")
    assert s.measure == ("azimuth,distance", "bearing,distance")  # canonical order
    assert s.noise == ("bounded", "biased", "outlier")  # default amounts dropped
    tasks = s.tasks()
    assert len(tasks) == 2 * 2 * 3 * 2 * 3
    ids = [t["task"] for t in tasks]
    assert len(set(ids)) == len(ids)
    assert ids[0] == "n4-azimuth+distance-bounded-drop0.0-s0"
    assert spec().tasks() == tasks  # the same spec, the same tasks
    # Growing the grid keeps the ids of the points already there (so resume finds them).
    grown = spec(grid={"robots": [4, 5, 6], "measure": ["azimuth,distance", "bearing,distance"],
                       "noise": ["bounded", "biased", "outlier"], "drop": [0.0, 0.25]})
    assert set(ids) < {t["task"] for t in grown.tasks()}
    # Only the spec's parameters travel: plain values.
    assert all(isinstance(v, (int, float, str, list, dict, type(None))) for v in tasks[0].values())


@pytest.mark.parametrize("change, key, needle", [
    ({"colour": 1}, "colour", "unknown key"),
    ({"groups": 0}, "groups", "not in [1,"),
    ({"groups": 2.5}, "groups", "expected an integer"),
    ({"levels": [0.2, 1.5]}, "levels[1]", "is not in (0, 1]"),
    ({"levels": [0.2, 0.2]}, "levels[1]", "repeated"),
    ({"levels": []}, "levels", "empty"),
    ({"methods": ["fuzzloc", "ekf"]}, "methods[1]", "unknown method 'ekf'"),
    ({"truth_level": 0}, "truth_level", "not in (0, 1]"),
    ({"grid": {"robots": [1]}}, "grid.robots[0]", "not in [2,"),
    ({"grid": {"robots": [4, True]}}, "grid.robots[1]", "expected an integer"),
    ({"grid": {"measure": ["azimuth,range"]}}, "grid.measure[0]", "expected comma-separated names"),
    ({"grid": {"noise": ["gaussian"]}}, "grid.noise[0]", "unknown noise model 'gaussian'"),
    ({"grid": {"noise": ["biased:-1"]}}, "grid.noise[0]", "must be a number from 0 to 1e+06"),
    ({"grid": {"noise": ["biased:1e308"]}}, "grid.noise[0]", "must be a number from 0 to 1e+06"),
    ({"grid": {"noise": ["outlier:0"]}}, "grid.noise[0]", "at least 1"),
    ({"grid": {"noise": ["biased"], "measure": ["azimuth"]}}, "grid.noise", "has none"),
    # audit: K beyond every distance of the smallest group made every task an error row, exit 0
    ({"grid": {"robots": [3, 10], "noise": ["bounded", "outlier:7"]}}, "grid.noise[1]",
     "7 outliers asked for, but a group of 3 robots (grid.robots) measures at most 6 distances"),
    ({"grid": {"robots": [4], "noise": "outlier:99999999999999999999"}}, "grid.noise", "at most 12 distances"),
    ({"grid": {"drop": [1.0]}}, "grid.drop[0]", "not in [0, 1)"),
    ({"grid": {"size": [1]}}, "grid.size", "unknown key"),
    ({"grid": 3}, "grid", "expected a table"),
    ({"debug": {"fail_seeds": [-1]}}, "debug.fail_seeds[0]", "not in [0,"),
    # hunt I: 10^7 groups grew the client to 6.5 GB before a task ran
    ({"groups": 10**7}, "groups", "tasks, more than the 1,000,000 of one campaign (split it into several)"),
    ({"groups": 50_000}, "groups", "50,000 groups at each of the grid's 24 points make 1,200,000 tasks"),
])
def test_bad_spec_names_the_key_and_the_reason(change, key, needle):
    with pytest.raises(SpecError) as e:
        spec(**change)
    assert e.value.key == key and needle in e.value.reason
    assert str(e.value).startswith(f"spec.toml: {key}: ")


def test_a_single_value_stands_for_a_list_of_one_and_outliers_may_fill_the_smallest_group():
    s = spec(levels=0.5, methods="fuzzloc", grid={"robots": 3, "noise": "outlier:6", "drop": 0.0})
    assert (s.levels, s.methods, s.robots, s.noise, s.drop) == ((0.5,), ("fuzzloc",), (3,), ("outlier:6",), (0.0,))


def test_a_campaign_of_a_million_tasks_is_allowed():
    assert spec(groups=41_666).groups == 41_666  # 999,984 tasks


def test_bad_spec_files(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("groups = [\n")
    with pytest.raises(SpecError, match="c.toml: not valid TOML"):
        load_spec(p)
    p.write_text("levels = [0.5]\n")
    with pytest.raises(SpecError, match="c.toml: groups: missing"):
        load_spec(p)
    with pytest.raises(SpecError, match="no such file"):
        load_spec(tmp_path / "none.toml")


def test_cli_bad_spec_exits_2_with_one_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('groups = 2\nlevels = [0.5]\n[grid]\nnoise = ["loud"]\n')
    r = subprocess.run([sys.executable, "-m", "fuzzloc.cli", "campaign", str(p), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip() == f"fuzzloc: error: {p}: grid.noise[0]: unknown noise model 'loud' (known: bounded, biased[:B], outlier[:K])"
    assert not (tmp_path / "o").exists()


def test_a_file_is_no_campaign_directory(tmp_path):
    import fuzzloc
    from fuzzloc.campaign import CampaignError

    (tmp_path / "f").write_text("")
    with pytest.raises(CampaignError, match="f/out: cannot be a campaign directory"):
        fuzzloc.run_campaign(spec(), tmp_path / "f" / "out", quiet=True)


def test_import_fuzzloc_imports_no_dask():
    code = ("import sys, fuzzloc; fuzzloc.campaign, fuzzloc.run_campaign; "
            "print(any(m.split('.')[0] in ('dask', 'distributed', 'pyarrow') for m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "False", r.stderr


def test_fuzzloc_campaign_is_the_package_and_still_callable(tmp_path):
    import types

    import fuzzloc
    import fuzzloc.campaign.store
    from fuzzloc.campaign import CampaignError, run_campaign

    assert isinstance(fuzzloc.campaign, types.ModuleType) and fuzzloc.campaign.store is fuzzloc.campaign.store
    assert fuzzloc.run_campaign is run_campaign is fuzzloc.campaign.run_campaign
    (tmp_path / "f").write_text("")
    # The name of the function before: the package called, with a warning, does the same.
    with pytest.warns(DeprecationWarning, match="fuzzloc.run_campaign"), pytest.raises(CampaignError, match="cannot be a campaign"):
        fuzzloc.campaign(spec(), tmp_path / "f" / "out", quiet=True)


# ---------------------------------------------------------------- noise models


def _inside(sc, kind, level):
    e = sc.entries(kind)
    c = e.cuts([level])
    x = exact_at(sc.truth, e.i, e.j, (kind,))[kind]
    return (c.lo[0] <= x) & (x <= c.hi[0])


def test_biased_noise_puts_the_truth_at_the_edge_of_the_truth_level_cut():
    sc = simulate(6, seed=3, measure=("azimuth", "distance"), truth_level=0.5)
    b1 = noise.biased(sc, 0.5, 1.0)
    assert _inside(b1, "distance", 0.5).all()  # B = 1: still inside, ...
    q = math.sqrt(-2 * math.log(0.5))
    e, x = b1.entries("distance"), exact_at(sc.truth, b1.entries("distance").i, b1.entries("distance").j)["distance"]
    assert np.allclose(x - e.params[:, 0], 0.999 * q * e.params[:, 2])  # ... at 0.999 of the upper half-width
    assert not _inside(noise.biased(sc, 0.5, 1.2), "distance", 0.5).any()  # B > 1: outside that cut
    assert np.array_equal(b1.entries("azimuth").params, sc.entries("azimuth").params, equal_nan=True)  # angles untouched


def test_outlier_noise_replaces_k_distances():
    sc = simulate(6, seed=3, measure=("azimuth", "distance"), truth_level=0.5)
    out = noise.outlier(sc, np.random.default_rng(1), 3)
    assert (~_inside(out, "distance", 0.01)).sum() == 3
    assert _inside(sc, "distance", 0.5).all()
    with pytest.raises(ValueError, match="only 30 distances"):
        noise.outlier(sc, 1, 31)


def test_noise_names():
    assert noise.parse("biased:0.5") == ("biased", 0.5) and noise.parse("outlier") == ("outlier", 1)
    assert noise.canonical("outlier:2") == "outlier:2" and noise.canonical("biased:1.0") == "biased"
    for bad in ("bounded:1", "outlier:x", "hum"):
        with pytest.raises(ValueError):
            noise.parse(bad)


# ---------------------------------------------------------------- one task


def _strip(rows):
    return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]


def test_task_rows_one_per_method_and_level_and_deterministic():
    s = spec()
    for p in s.tasks()[::13]:
        rows = run_task(p)
        assert [(r["method"], r["level"]) for r in rows] == [(m, r) for m in s.methods for r in s.levels]
        assert all(r["task"] == p["task"] and r["seed"] == p["seed"] for r in rows)
        assert _strip(run_task(p)) == _strip(rows)
        pa.Table.from_pylist(rows, schema=SCHEMA)  # the schema's columns and types


def test_rows_travel_compact_and_whole():
    import pickle

    from dask.sizeof import sizeof

    assert COLUMNS == tuple(SCHEMA.names)
    s = spec(debug={"fail_seeds": [1]})
    ok, failed = task_rows(s.tasks()[0]), task_rows(s.tasks()[1])
    assert _strip(ok.dicts()) == _strip(run_task(s.tasks()[0])) and len(ok) == 4
    back = pickle.loads(pickle.dumps(ok))
    assert isinstance(back, Rows) and back.values == ok.values
    assert failed.failed() and not ok.failed()
    # Dask's size of a result is read at once (not by walking every value), and grows with the rows.
    assert sizeof(ok) == sizeof(Rows(ok.values * 2)) - 4 * 160 and sizeof(ok) >= len(pickle.dumps(ok.values))
    skipped = Rows.of([{**r, "status": "skipped", "error": "skipped: why"} for r in ok.dicts()])
    assert skipped.skipped()[0] == ("fuzzloc", "skipped: why")


def test_fuzzloc_rows_keep_the_truth_under_bounded_noise():
    # The guarantee: simulated cuts hold the truth up to the truth level, so must the regions.
    s = spec(grid={"robots": [5], "measure": ["azimuth,distance", "bearing,distance"], "drop": [0.0, 0.25]},
             methods=["fuzzloc"])
    for p in s.tasks():
        rows = run_task(p)
        assert all(r["status"] == "ok" and r["truth_kept"] and r["robots_inside"] == 1.0 for r in rows), rows
        assert all(r["mean_box_side"] > 0 and r["sweeps"] >= 1 and r["seconds"] > 0 for r in rows)
        side = [r["mean_box_side"] for r in rows]
        assert side[0] >= side[1]  # the higher level's boxes are nested inside the lower's


def test_fuzzloc_row_matches_the_result_truth_report():
    import fuzzloc

    p = spec(grid={"robots": [5], "noise": ["biased:3"]}, methods=["fuzzloc"], groups=4).tasks()[3]
    sc, k = make_group(p)
    res = fuzzloc.localize(sc, levels=p["levels"], threads=1)
    rows = run_task(p)
    for lv, r in enumerate(rows):
        assert r["truth_kept"] == bool(res.truth_kept()[lv])
        outside = set(res.robots_outside(lv).tolist()) - {res.reference}
        assert r["robots_inside"] == 1 - len(outside) / 4


def test_a_failing_task_is_rows_with_its_error():
    p = spec(debug={"fail_seeds": [1]}).tasks()[1]
    rows = run_task(p)
    assert len(rows) == 4 and all(r["status"] == "error" for r in rows)
    assert all(r["error"] == "RuntimeError: made to fail by debug.fail_seeds (seed 1)" for r in rows)
    assert all(r["truth_kept"] is None for r in rows)


def test_a_task_that_raised_outside_run_task_is_rows_with_its_error():
    # What Dask hands back for a task whose worker died three times, or that it could not run.
    from types import SimpleNamespace

    from fuzzloc.campaign.run import _rows_of

    ps = spec().tasks()[:2]  # one Dask task of two groups
    exc = RuntimeError("Attempted to run task on 3 different workers,\n all died")
    both = _rows_of(SimpleNamespace(status="error", exception=lambda: exc), None, ps)
    for p, rows in zip(ps, both, strict=True):  # each group of the Dask task: its own rows, the same error
        rows = rows.dicts()
        assert len(rows) == 4 and {r["status"] for r in rows} == {"error"} and {r["task"] for r in rows} == {p["task"]}
        assert rows[0]["error"] == "RuntimeError: Attempted to run task on 3 different workers, all died"
    assert _rows_of(SimpleNamespace(status="cancelled"), None, ps) == [None, None]  # not written: a resume computes it
    done = chunk_rows(ps)
    assert _rows_of(SimpleNamespace(status="finished"), done, ps) is done
    # A result lost with its worker and not computed again: nothing written, a resume computes it.
    assert _rows_of(SimpleNamespace(status="finished"), None, ps) == [None, None]
    assert _rows_of(SimpleNamespace(status="finished"), done[:1], ps) == [None, None]  # not the Dask task's groups


def test_a_group_that_raises_in_a_dask_task_fails_alone(monkeypatch):
    """A Dask task's groups are tasks of their own: what escapes one (here its rows) is its error only."""
    from fuzzloc.campaign import task

    ps = spec(methods=["fuzzloc"]).tasks()[:3]
    real = task.run_task
    monkeypatch.setattr(task, "run_task", lambda p: 1 / 0 if p is ps[1] else real(p))
    rows = [r.dicts() for r in task.chunk_rows(ps)]
    assert [{r["status"] for r in rs} for rs in rows] == [{"ok"}, {"error"}, {"ok"}]
    assert rows[1][0]["error"] == "ZeroDivisionError: division by zero" and rows[1][0]["task"] == ps[1]["task"]


def test_slots_gate_from_the_environment(monkeypatch):
    from fuzzloc.campaign import slots

    monkeypatch.delenv(slots.ENVIRON, raising=False)
    assert slots.gate() is None
    monkeypatch.setenv(slots.ENVIRON, "1")
    g = slots.gate()
    assert g is slots.gate()  # one semaphore per process, shared by the worker's threads
    assert g.acquire(blocking=False) and not g.acquire(blocking=False)  # one group at a time
    g.release()
    monkeypatch.setenv(slots.ENVIRON, "2")
    two = slots.gate()
    assert two.acquire(blocking=False) and two.acquire(blocking=False) and not two.acquire(blocking=False)
    two.release(), two.release()
    p = spec(methods=["fuzzloc"]).tasks()[0]
    for bad in ("0", "one", "-1"):
        monkeypatch.setenv(slots.ENVIRON, bad)
        rows = task_rows(p).dicts()  # the task's rows carry the message; no exception
        assert {r["status"] for r in rows} == {"error"}
        assert rows[0]["error"] == f"ValueError: {slots.ENVIRON}={bad!r} in the worker's environment: not a whole number >= 1"


def test_a_task_waits_for_the_group_before_it_under_one_slot(monkeypatch):
    import threading
    import time

    from fuzzloc.campaign import slots

    monkeypatch.setenv(slots.ENVIRON, "1")
    s = spec(methods=["fuzzloc"], debug={"sleep": 0.2})
    spans = []

    def one(p):
        t0 = time.perf_counter()
        task_rows(p)
        spans.append((t0, time.perf_counter()))

    threads = [threading.Thread(target=one, args=(p,)) for p in s.tasks()[:2]]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    (a0, a1), (b0, b1) = sorted(spans, key=lambda s: s[1])
    assert b1 - a1 >= 0.2 - 1e-3  # the second ran its 0.2 s only after the first ended


class _Future:
    """A future whose states follow a script: one state per look, the last one kept."""

    def __init__(self, key, states):
        self.key, self.states = key, list(states)

    @property
    def status(self):
        return self.states.pop(0) if len(self.states) > 1 else self.states[0]

    def exception(self):
        return RuntimeError("worker died")


def test_finished_yields_every_task_once_and_waits_again_for_a_lost_result(monkeypatch):
    from fuzzloc.campaign import run

    monkeypatch.setattr(run, "POLL_SECONDS", 0.001)
    monkeypatch.setattr(run, "GATHER_SECONDS", 0.0)
    s = spec(methods=["fuzzloc"])
    params = {f"k{i}": [p] for i, p in enumerate(s.tasks()[:4])}
    rows = {k: [Rows.of(run.error_rows(p, "stand-in"))] for k, (p,) in params.items()}
    lost_once = {"k1"}

    class Client:
        gathers = 0

        def gather(self, futures, errors):
            assert errors == "skip"
            Client.gathers += 1
            out = {}
            for k, f in futures.items():
                if k in lost_once:  # lost with its worker while fetched: computed again, finished later
                    lost_once.discard(k)
                    f.states = ["pending", "pending", "finished"]
                else:
                    out[k] = rows[k]
            return out

    futures = {"k0": _Future("k0", ["finished"]), "k1": _Future("k1", ["pending", "finished"]),
               "k2": _Future("k2", ["pending", "pending", "error"]), "k3": _Future("k3", ["cancelled"])}
    got = list(run._finished(Client(), futures, params))
    keys = [next(k for k, p in params.items() if p is q) for q, _ in got]
    assert sorted(keys) == ["k0", "k1", "k2", "k3"] and not futures  # each once; every future handed over
    by = dict(zip(keys, (r for _, r in got)))
    assert by["k0"] is rows["k0"] and by["k1"] is rows["k1"] and by["k3"] == [None]  # cancelled: left to a resume
    assert by["k2"][0].dicts()[0]["error"] == "RuntimeError: worker died"
    assert Client.gathers >= 2


def test_gtsam_absent_is_skipped_with_a_reason(monkeypatch):
    monkeypatch.setitem(sys.modules, "gtsam", None)  # import gtsam now raises ImportError
    rows = run_task(spec().tasks()[0])
    g = [r for r in rows if r["method"] == "gtsam"]
    assert len(g) == 2 and all(r["status"] == "skipped" and "gtsam is not importable" in r["error"] for r in g)
    assert all(r["status"] == "ok" for r in rows if r["method"] == "fuzzloc")


def test_gtsam_rows():
    pytest.importorskip("gtsam", reason="the gtsam method needs gtsam: pip install gtsam")
    for p in spec(groups=2).tasks()[::7]:
        g = [r for r in run_task(p) if r["method"] == "gtsam"]
        assert all(r["status"] == "ok" and 0 <= r["robots_inside"] <= 1 and r["sweeps"] >= 1 for r in g), g
        # the level-0.2 ellipse (k = 1.79) holds the level-0.5 one (k = 1.18)
        assert g[0]["mean_box_side"] > g[1]["mean_box_side"] and g[0]["robots_inside"] >= g[1]["robots_inside"]


def test_ellipse_containment_and_box():
    mu, cov = np.zeros((2, 2)), np.array([np.diag([4.0, 1.0]), np.diag([1.0, 1.0])])
    t = np.array([[2.0, 0.0], [0.0, 1.01]])
    assert factor_graph.inside(mu, cov, t, 1.0).tolist() == [True, False]
    assert factor_graph.box_side(cov, 3.0).tolist() == [9.0, 6.0]
    assert factor_graph.sigma_multiple(math.exp(-4.5)) == pytest.approx(3.0)
    assert factor_graph.sigma_multiple(0.5, 3.0) == 3.0


# ---------------------------------------------------------------- store and report


def _row(task, method, level, status="ok", kept=True, inside=1.0, side=1.0, seconds=0.1, sweeps=3, **kw):
    return {"task": task, "robots": kw.get("robots", 5), "measure": "azimuth,distance", "noise": kw.get("noise", "bounded"),
            "drop": 0.0, "seed": 0, "method": method, "level": level, "status": status, "truth_kept": kept,
            "robots_inside": inside, "mean_box_side": side, "seconds": seconds, "sweeps": sweeps, "error": kw.get("error")}


def test_store_batches_are_whole_and_read_back(tmp_path):
    store = Store(tmp_path)
    assert store.done_tasks() == set() and store.read().num_rows == 0
    store.write([_row("a", "fuzzloc", 0.2), _row("a", "fuzzloc", 0.5)])
    store.write([_row("b", "fuzzloc", 0.2, status="error", kept=None, inside=None, side=None, error="boom")])
    (store.path / ".part-x.parquet.tmp").write_bytes(b"half a file")  # a batch being written: not read
    assert store.done_tasks() == {"a", "b"}
    t = store.read()
    assert t.num_rows == 3 and t.schema == SCHEMA
    assert sorted(t.column("error").to_pylist(), key=str) == [None, None, "boom"]
    # Rows as tuples in the schema's order: the same table as from dicts.
    store.write_values([tuple(_row("c", "fuzzloc", 0.2)[c] for c in COLUMNS)])
    assert store.read().to_pylist()[-1] == _row("c", "fuzzloc", 0.2)


def test_a_resume_of_rows_without_their_record_is_refused(tmp_path):
    """Hunt I: with campaign.json gone, a resume of other settings adopted the rows and recorded
    its own settings over them (exit 0)."""
    from fuzzloc.campaign.run import CampaignError, _check_dir

    def check(*args):  # the run's checks, its lock released at once
        lock = _check_dir(*args)
        if lock is not None:
            lock.close()

    spec = parse_spec({"groups": 2, "levels": [0.2, 0.5], "grid": {"robots": [4]}}, "a.toml")
    check(tmp_path, spec, False, Store(tmp_path))  # a first run records its settings, then writes rows
    Store(tmp_path).write([_row("a", "fuzzloc", 0.2)])
    check(tmp_path, spec, True, Store(tmp_path))  # the record there: the resume can compare
    (tmp_path / "campaign.json").unlink()
    with pytest.raises(CampaignError, match="campaign.json: missing, so the settings of the rows in .* are unknown"):
        check(tmp_path, spec, True, Store(tmp_path))
    assert not (tmp_path / "campaign.json").exists()
    check(tmp_path / "new", spec, True, Store(tmp_path / "new"))  # a resume of nothing is a first run


def test_store_drops_the_rows_of_failed_tasks_in_place(tmp_path):
    store = Store(tmp_path)
    store.write([_row("a", "fuzzloc", 0.2), _row("b", "fuzzloc", 0.2, status="error", error="boom"), _row("b", "gtsam", 0.2)])
    store.write([_row("c", "fuzzloc", 0.2, status="error", error="KilledWorker: ...")])
    store.write([_row("d", "fuzzloc", 0.2, status="empty", kept=False)])
    files = store.parts()
    assert store.failed_tasks() == {"b", "c"}
    assert store.drop_tasks({"b", "c", "absent"}) == 3
    assert store.done_tasks() == {"a", "d"} and store.failed_tasks() == set()
    # The first file rewritten under its own name, the one holding only failed rows removed, the last untouched.
    assert store.parts() == [files[0], files[2]]
    assert [r["task"] for r in store.read().to_pylist()] == ["a", "d"]
    assert not [p for p in store.path.iterdir() if p.name.startswith(".")]  # no temporary file left
    assert store.drop_tasks(set()) == 0


def test_report_aggregates(tmp_path):
    rows = [_row("a", "fuzzloc", 0.2, side=1.0), _row("b", "fuzzloc", 0.2, kept=False, inside=0.5, side=3.0),
            _row("c", "fuzzloc", 0.2, status="empty", kept=False, inside=0.0, side=None),
            _row("d", "fuzzloc", 0.2, status="error", kept=None, inside=None, side=None, seconds=None, sweeps=None),
            _row("a", "gtsam", 0.2, side=2.0, robots=10), _row("b", "gtsam", 0.2, side=float("inf"), robots=10)]
    cols = columns(pa.Table.from_pylist(rows, schema=SCHEMA))
    cov = {(r[0], r[2]): r for r in coverage_table(cols)}
    assert cov[("fuzzloc", "0.2")][3:] == [3, "33.3 %", "50.0 %", 1, 0]  # empty counts as lost, error apart
    assert cov[("gtsam", "0.2")][3:] == [2, "100.0 %", "100.0 %", 0, 0]
    size = {(r[0], r[2]): r for r in size_table(cols)}
    assert size[("fuzzloc", 5)][4:6] == [2, "2"]  # median of 1 and 3, over the ok rows
    assert size[("gtsam", 10)][5] == "inf"  # an unbounded box is an infinite side, not dropped
    from fuzzloc.campaign.report import write_report

    write_report(tmp_path, spec(), pa.Table.from_pylist(rows, schema=SCHEMA))
    md = (tmp_path / "summary.md").read_text()
    assert "| fuzzloc | bounded | 0.2 | 3 | 33.3 % | 50.0 % | 1 | 0 |" in md and "![" in md
    assert (tmp_path / "coverage.png").stat().st_size > 1000 and "<table>" in (tmp_path / "index.html").read_text()


def test_a_file_named_as_the_rows_folder_is_refused_before_any_task(tmp_path):
    """It was found only when the first rows were written: every task ran, then a traceback."""
    import fuzzloc
    from fuzzloc.campaign import CampaignError

    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "results.parquet").write_text("")
    with pytest.raises(CampaignError, match="results.parquet: is a file, not the folder of a campaign's rows"):
        fuzzloc.run_campaign(spec(), tmp_path / "out", quiet=True)


def test_a_resume_with_fewer_tasks_reports_the_spec_s_tasks_and_the_methods_order_is_no_setting(tmp_path):
    """The report counted every row in the directory ("48 of 24 tasks"); the same methods in
    another order were refused as another setting."""
    import fuzzloc

    text = 'name = "s"\ngroups = 2\nlevels = [0.5]\nmethods = ["fuzzloc"]\n[grid]\nrobots = [3, 4]\n'
    (tmp_path / "big.toml").write_text(text)
    (tmp_path / "small.toml").write_text(text.replace("robots = [3, 4]", "robots = [3]"))
    fuzzloc.run_campaign(tmp_path / "big.toml", tmp_path / "out", quiet=True, workers=1)
    fuzzloc.run_campaign(tmp_path / "small.toml", tmp_path / "out", resume=True, quiet=True, workers=1)
    summary = (tmp_path / "out" / "summary.md").read_text()
    assert "2 of 2 tasks in the directory" in summary, summary
    from fuzzloc.campaign.run import _setting

    assert _setting("methods", ["gtsam", "fuzzloc"]) == _setting("methods", ["fuzzloc", "gtsam"])
    assert _setting("levels", [0.2, 0.5]) != _setting("levels", [0.5, 0.2])


def test_an_outlier_budget_error_row_names_no_option_a_campaign_lacks():
    from fuzzloc.campaign.task import _message
    from fuzzloc.outliers import OutlierBudgetError

    text = _message(OutlierBudgetError("tolerating 2 wrong measurement(s) among 112 takes 6,216 variants, above the "
                                       "limit of 5,000 (lower outliers / --outliers, or raise max_variants / --max-variants)"))
    assert "--outliers" not in text and "--max-variants" not in text and "6,216 variants" in text


def test_a_campaign_stopped_by_sigterm_writes_its_report_and_says_to_resume(tmp_path):
    """The report stayed at its last live version ("about 10 s left", reloading every 15 s), or
    was never written before the first 30 s; SIGTERM killed the process without a word."""
    import signal
    import time

    (tmp_path / "c.toml").write_text('name = "c"\ngroups = 40\nlevels = [0.5]\n[grid]\nrobots = [3]\n[debug]\nsleep = 0.4\n')
    p = subprocess.Popen([sys.executable, "-m", "fuzzloc.cli", "campaign", str(tmp_path / "c.toml"), "--out",
                          str(tmp_path / "out"), "--workers", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rows = tmp_path / "out" / "results.parquet"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (rows.is_dir() and any(rows.iterdir())):
        time.sleep(0.2)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 1 and "did not finish; run again with --resume" in err, err
    assert "Aborted!" not in err and err.rstrip().endswith("(run again with --resume for the rest)"), err
    summary = (tmp_path / "out" / "summary.md").read_text()
    assert "left" not in summary and "tasks in the directory" in summary


def test_a_scheduler_out_of_reach_runs_nothing_and_reports_nothing(monkeypatch, tmp_path, capsys):
    """A hunt as a new user: it said "did not finish; run again with --resume" beside the
    connection error, and wrote an empty report."""
    from fuzzloc.campaign import run

    def unreachable(workers, scheduler, quiet=False):
        raise run.CampaignError(f"--scheduler {scheduler}: cannot connect (timed out)")

    monkeypatch.setattr(run, "_connect", unreachable)
    with pytest.raises(run.CampaignError, match="cannot connect"):
        run.execute(spec(), tmp_path / "c", scheduler="tcp://127.0.0.1:1")
    err = capsys.readouterr().err
    assert "resume" not in err and not (tmp_path / "c" / "summary.md").exists() and not Store(tmp_path / "c").parts()
