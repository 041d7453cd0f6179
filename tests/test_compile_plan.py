"""The plan of a cold compile shared among processes (engine/compile_plan.py, engine/parallel_warm.py)."""

import json
import os
import subprocess
import sys
import textwrap
import threading
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
import numba
from numba.core import types

from fuzzloc import jit_cache
from fuzzloc.engine import compile_plan, parallel_warm


def test_the_shipped_plan_is_current():
    plan = compile_plan.load()
    assert plan is not None, "src/fuzzloc/engine/compile_plan.json is missing or unreadable"
    assert not compile_plan.stale(plan), (
        "a compiled module changed since the compile plan was made: run .venv/bin/python tools/make_compile_plan.py")
    registry = compile_plan.dispatchers()
    for name, spec in plan["functions"].items():
        assert name in registry, name
        assert spec["stages"] and set(spec["stages"]) <= {"engine", "solve", "track", "gauss"}
        assert all(c in plan["functions"] for c in spec["callees"]), name
        for texts in spec["signatures"]:
            assert len(texts) == registry[name].py_func.__code__.co_argcount, name
            [compile_plan.decode_type(t) for t in texts]
    # the kernels are linked into their entries, not into the propagation loops (called by address),
    # each stage what its call compiles: the still propagation for localize, not for track
    functions = plan["functions"]
    engine = functions["fuzzloc.engine.propagate:_run_levels"]
    assert set(engine["stages"]) == {"engine", "solve"}
    assert "fuzzloc.engine.kernels:law_of_sines" in functions["fuzzloc.engine.kernel_calls:still_kernels"]["callees"]
    assert "fuzzloc.engine.shaving:shave" in functions["fuzzloc.engine.kernel_calls:moving_kernels"]["callees"]
    for loop in ("fuzzloc.engine.propagate:_run_levels", "fuzzloc.engine.tracking:_relaxed_levels",
                 "fuzzloc.engine.tracking:_propagate"):
        assert not any(c.startswith("fuzzloc.engine.kernel") for c in functions[loop]["callees"]), loop
    assert functions["fuzzloc.engine.tracking:_relaxed_levels"]["stages"] == ["track", "gauss"]
    assert "fuzzloc.engine.kernel_calls:moving_kernels" not in [n for n, f in functions.items() if "engine" in f["stages"]]
    assert "solve" in functions["fuzzloc.engine.scatter:scatter_gauss"]["stages"]
    assert "track" in functions["fuzzloc.engine.kernels:law_of_sines"]["stages"]
    # the tables of Gaussian numbers' cuts: not compiled by a first track of triangular numbers
    assert functions["fuzzloc.fuzzy.gauss_kernel:_gauss_table"]["stages"] == ["gauss"]
    assert "track" not in functions["fuzzloc.fuzzy.gauss_kernel:entry_cut"]["stages"]


@pytest.mark.parametrize("t", [
    types.float64, types.int32, types.boolean, types.none, types.Omitted(None), types.literal(3), types.literal(False),
    types.Array(types.float64, 1, "C"), types.Array(types.int64, 2, "C", readonly=True), types.Array(types.float64, 1, "A"),
    types.UniTuple(types.float64, 2), types.Tuple((types.Array(types.int32, 1, "C"), types.float64)),
    types.CPointer(types.float64), types.CPointer(types.int32)])
def test_types_read_back_as_written(t):
    assert compile_plan.decode_type(compile_plan.encode_type(t)) == t


def test_a_type_text_is_no_program():
    with pytest.raises(Exception):
        compile_plan.decode_type("__import__('os').getcwd()")


@st.composite
def call_graphs(draw):
    n = draw(st.integers(1, 25))
    functions = {}
    for i in range(n):  # f_i calls only earlier ones: no cycle
        callees = draw(st.lists(st.integers(0, i - 1), unique=True, max_size=4)) if i else []
        functions[f"f{i}"] = {"cost": draw(st.floats(0, 3)), "callees": [f"f{c}" for c in callees] + ["outside"]}
    return functions


@settings(max_examples=150, deadline=None)
@given(call_graphs(), st.integers(1, 4), st.sampled_from([0.0, compile_plan.HELPER_START_S, 2.5]))
def test_a_schedule_deals_each_function_once_after_its_callees(functions, workers, helper_start):
    parts = compile_plan.schedule(functions, workers, helper_start)
    dealt = [f for part in parts for f in part]
    assert sorted(dealt) == sorted(functions) and len(parts) <= workers
    # replayed on the planned costs: no function starts before its callees are done
    done_at, free_at = {}, [0.0] * len(parts)
    pending = [list(p) for p in parts]
    while any(pending):
        progressed = False
        for w, part in enumerate(pending):
            if part and all(c in done_at for c in functions[part[0]]["callees"] if c in functions):
                f = part.pop(0)
                start = max([free_at[w]] + [done_at[c] for c in functions[f]["callees"] if c in functions])
                free_at[w] = done_at[f] = start + functions[f]["cost"]
                progressed = True
        assert progressed, "a process waits for a function dealt after it"
    if workers == 1:
        assert len(parts) == 1


@settings(max_examples=150, deadline=None)
@given(call_graphs(), st.integers(1, 4))
def test_the_shared_order_holds_every_function_once_after_its_callees(functions, workers):
    names = compile_plan.order(functions, workers)
    assert sorted(names) == sorted(functions)
    rank = {f: k for k, f in enumerate(names)}
    assert all(rank[c] < rank[f] for f in functions for c in functions[f]["callees"] if c in functions)


def test_a_stale_plan_compiles_what_it_can_and_raises_nothing():
    plan = {"functions": {"fuzzloc.engine.rounding:up": {"callees": [], "signatures": [["float64", "float64"], ["nonsense("]]},
                          "fuzzloc.engine.gone:away": {"callees": [], "signatures": [["float64"]]}}}
    registry = compile_plan.dispatchers()
    assert parallel_warm.compile_part(list(plan["functions"]), plan, registry) == 0


@pytest.mark.parametrize("text, expected", [("2", 2), ("1", 1), ("0", 1), ("-2", 1), ("many", 1), ("100000", None)])
def test_the_number_of_processes_asked(monkeypatch, text, expected):
    monkeypatch.setenv("FUZZLOC_COMPILE_WORKERS", text)
    assert parallel_warm.workers_available() == min(expected or os.cpu_count(), os.cpu_count())


@pytest.mark.parametrize("files, expected", [({"cpu.max": "150000 100000"}, 1), ({"cpu.max": "max 100000"}, None),
                                             ({"cpu.max": "400000 100000"}, 4), ({"cpu/cpu.cfs_quota_us": "200000",
                                                                                  "cpu/cpu.cfs_period_us": "100000"}, 2),
                                             ({"cpu/cpu.cfs_quota_us": "-1", "cpu/cpu.cfs_period_us": "100000"}, None),
                                             ({}, None), ({"cpu.max": "garbage"}, None)])
def test_a_containers_cpu_quota(tmp_path, files, expected):
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text + "\n")
    assert parallel_warm._cpu_quota(str(tmp_path)) == expected


class _Never:
    """A compiled function whose machine code never reaches the cache (another process died)."""
    overloads = {}

    def compile(self, sig):
        pass


def test_a_process_waits_in_vain_once_at_most(monkeypatch):
    monkeypatch.setattr(jit_cache, "saved_signatures", lambda d: set())
    monkeypatch.setattr(parallel_warm, "_PATIENCE_S", 0.3)
    plan = {"functions": {"c": {"cost": 0.0, "callees": [], "signatures": [["float64"]]},
                          **{f: {"cost": 0.0, "callees": ["c"], "signatures": [["float64"]]} for f in "abde"}}}
    registry = {f: _Never() for f in "abcde"}
    t0 = time.monotonic()
    assert parallel_warm.compile_part(list("abde"), plan, registry) == 4
    assert 0.3 <= time.monotonic() - t0 < 0.9  # one wait, not four
    t0 = time.monotonic()
    parallel_warm.compile_part(list("abde"), plan, registry, others_alive=lambda: False)
    assert time.monotonic() - t0 < 0.2  # nobody left to compile it: no wait
    assert parallel_warm.compile_part(list("abde"), plan, registry, go_on=lambda: False) == 0


class _Shared:
    """A compiled function whose machine code goes to a cache that every process (here: thread) sees."""

    def __init__(self, name, cache, log, seconds=0.0):
        self.name, self.cache, self.log, self.seconds, self.overloads = name, cache, log, seconds, {}

    def compile(self, sig):
        self.log.append((self.name, threading.get_ident()))
        time.sleep(self.seconds)
        self.overloads[sig] = True
        self.cache.add(self.name)


def _shared_registry(monkeypatch, names, seconds=0.0):
    cache, log = set(), []
    registry = {f: _Shared(f, cache, log, seconds) for f in names}
    monkeypatch.setattr(jit_cache, "saved_signatures", lambda d: {(types.float64,)} if d.name in cache else set())
    return registry, cache, log


def test_processes_sharing_claims_compile_each_function_once_after_its_callees(monkeypatch, tmp_path):
    """Two processes (threads here) go through one list with one folder of claims: every function
    is compiled once, by one of them, after its callees; both take part."""
    functions = {f"f{i}": {"cost": 0.01, "callees": [f"f{j}" for j in range(i) if (i * 7 + j) % 3 == 0],
                           "signatures": [["float64"]]} for i in range(30)}
    registry, cache, log = _shared_registry(monkeypatch, functions, seconds=0.005)
    names = compile_plan.order(functions, 2)
    counts = []
    threads = [threading.Thread(target=lambda: counts.append(parallel_warm.compile_part(names, {"functions": functions}, registry,
                                                                                        claims=str(tmp_path))))
               for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    compiled = [f for f, _ in log]
    assert sorted(compiled) == sorted(functions) and sum(counts) == 30
    rank = {f: k for k, f in enumerate(compiled)}
    assert all(rank[c] < rank[f] for f in functions for c in functions[f]["callees"])
    assert len({who for _, who in log}) == 2, "one process compiled everything"


def test_a_process_compiles_what_is_ready_while_another_compiles_a_callee(monkeypatch, tmp_path):
    """``a`` waits for ``c``, which another process claimed and compiles; ``b`` is ready, so it is
    compiled meanwhile, and ``a`` once ``c`` is in the cache."""
    functions = {"c": {"cost": 0.1, "callees": [], "signatures": [["float64"]]},
                 "a": {"cost": 0.1, "callees": ["c"], "signatures": [["float64"]]},
                 "b": {"cost": 0.1, "callees": [], "signatures": [["float64"]]}}
    registry, cache, log = _shared_registry(monkeypatch, functions)
    (tmp_path / "c").touch()  # claimed by the other process
    other = threading.Timer(0.3, lambda: cache.add("c"))
    other.start()
    t0 = time.monotonic()
    assert parallel_warm.compile_part(["c", "a", "b"], {"functions": functions}, registry, claims=str(tmp_path)) == 2
    other.join()
    assert [f for f, _ in log] == ["b", "a"] and time.monotonic() - t0 >= 0.3


def test_a_damaged_plan_keeps_its_well_formed_functions(tmp_path):
    good = {"stages": ["engine"], "cost": 0.1, "callees": [], "signatures": [["float64"]]}
    bad = ["a string", {**good, "cost": "1"}, {**good, "callees": None}, {**good, "stages": "engine"},
           {**good, "signatures": [[1.0]]}, {**good, "cost": True}]
    path = tmp_path / "plan.json"
    path.write_text(json.dumps({"functions": {"good": good, **{f"bad{i}": b for i, b in enumerate(bad)}}}))
    assert list(compile_plan.load(path)["functions"]) == ["good"]
    for text in ("[]", '{"functions": []}', "{", '"x"'):
        path.write_text(text)
        assert compile_plan.load(path) is None


def test_the_first_calls_share_their_stage(monkeypatch):
    """localize and contract (stage solve), track (stage track) and the engine's entry (stage
    engine) each ask once for the cold compile of what they need."""
    import importlib

    import fuzzloc
    from fuzzloc import engine, measurements, solve

    track_module = importlib.import_module("fuzzloc.track")

    asked = []
    monkeypatch.setattr(parallel_warm, "before_first_call", lambda stages, probe: asked.append((stages, probe)))
    monkeypatch.setattr(engine, "before_first_call", parallel_warm.before_first_call)
    monkeypatch.setattr(track_module, "before_first_call", parallel_warm.before_first_call)
    monkeypatch.setattr(solve, "_ENGINE", None)
    monkeypatch.setattr(measurements, "_ENGINE", None)
    fuzzloc.localize(fuzzloc.simulate(4, seed=1), levels=[0.2, 0.5])
    fuzzloc.track(fuzzloc.simulate_motion(2, 3, 0.5, landmarks=1, seed=1), levels=[0.1], window=2)
    fuzzloc.track(fuzzloc.simulate_motion(2, 3, 0.5, landmarks=1, seed=1, family="gfn"), levels=[0.1], window=2)
    stages = {s for s, _ in asked}
    assert {("solve",), ("engine",), ("track",), ("track", "gauss")} <= stages
    probes = {s: p for s, p in asked}
    from fuzzloc.engine import propagate, scatter, tracking
    assert probes[("solve",)] is scatter.scatter_gauss and probes[("engine",)] is propagate._run_levels
    assert probes[("track",)] is tracking._relaxed_levels


def test_the_default_number_of_processes(monkeypatch):
    monkeypatch.delenv("FUZZLOC_COMPILE_WORKERS", raising=False)
    assert 1 <= parallel_warm.workers_available() <= parallel_warm.MAX_WORKERS


def test_a_first_call_shares_a_cold_compile_once_and_says_so(monkeypatch, caplog):
    """A hunt as a new user: the first Python call compiled for 30 s without a word."""
    from fuzzloc import jit_cache

    calls = []
    monkeypatch.setattr(parallel_warm, "compile_ahead", lambda stages: calls.append(stages))
    monkeypatch.setattr(parallel_warm, "_first_calls", set())
    monkeypatch.setattr(parallel_warm, "_tell", [True])
    monkeypatch.setattr(jit_cache, "cached", lambda probe: probe)
    with caplog.at_level("WARNING", logger="fuzzloc.engine.parallel_warm"):
        parallel_warm.before_first_call(("track",), False)  # not in the cache: shared
        parallel_warm.before_first_call(("track",), False)  # once per process
        parallel_warm.before_first_call(("y",), True)  # in the cache: nothing to do
        parallel_warm.before_first_call(("z",), None)  # unknown (no cache): nothing to do
        parallel_warm.tell_cold_compiles(False)  # the command line says it its own way
        parallel_warm.before_first_call(("engine",), False)
    assert calls == [("track",), ("engine",)]
    said = [r.getMessage() for r in caplog.records]
    assert len(said) == 1 and said[0].startswith("fuzzloc: compiling the tracking kernels for this machine"), said


HELPERS = textwrap.dedent("""
    import json, os, sys, time
    from fuzzloc import jit_cache
    from fuzzloc.engine import compile_plan, parallel_warm
    claim, t0 = parallel_warm._claim, time.monotonic()
    def claim_after_the_helper(claims, name):  # this process only: it claims once the helper has claimed one
        while not os.listdir(claims) and time.monotonic() - t0 < 120:
            time.sleep(0.01)
        return claim(claims, name)
    parallel_warm._claim = claim_after_the_helper
    used = parallel_warm.compile_ahead(("engine",), workers=2, plan_file=sys.argv[1])
    registry = compile_plan.dispatchers()
    plan = compile_plan.load(sys.argv[1])
    saved = {name: [list(s) for s in jit_cache.saved_signatures(registry[name])] for name in plan["functions"]}
    here = {name: bool(registry[name].overloads) for name in plan["functions"]}
    print(json.dumps({"used": used, "saved": {n: [[str(t) for t in s] for s in v] for n, v in saved.items()}, "here": here}))
""")


def test_helpers_compile_their_share_into_the_cache(tmp_path):
    """Two processes, a small plan, an empty cache: each planned function's machine code is saved,
    some of it by the helper (not compiled in the calling process). The small plan compiles in
    about the time a helper takes to start, so the calling process makes its first claim once the
    helper has made one: without that, a loaded machine let the caller take every function (a
    fresh-clone CI run)."""
    full = compile_plan.load()["functions"]
    names, todo = set(), ["fuzzloc.engine.arith:add", "fuzzloc.engine.arith:mul", "fuzzloc.engine.rounding:down_n"]
    while todo:  # the small plan closed under calls
        names.add(todo[-1])
        todo = todo[:-1] + [c for c in full[todo[-1]]["callees"] if c not in names]
    names = sorted(names)
    plan = {"stamp": compile_plan.current_stamp(), "numba": numba.__version__,
            "functions": {n: dict(full[n], stages=["engine"]) for n in names}}
    for n in names:
        plan["functions"][n]["callees"] = [c for c in full[n]["callees"] if c in names]
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-c", HELPERS, str(path)], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["used"] == 2
    for n in names:
        assert sorted(res["saved"][n]) == sorted([str(compile_plan.decode_type(t)) for t in sig] for sig in full[n]["signatures"]), n
    assert not all(res["here"].values()), "the helper compiled none of the plan"
    assert any(res["here"].values()), "the calling process compiled none of the plan"


def test_a_helper_that_cannot_start_leaves_its_share_to_the_caller(monkeypatch):
    """The caller goes through every function, callees first: what a helper that did not start
    would have taken is the caller's."""
    plan = {"functions": {"a": {"cost": 1.0, "callees": []}, "b": {"cost": 1.0, "callees": []},
                          "c": {"cost": 1.0, "callees": ["a", "b"]}}}
    compiled = []
    monkeypatch.setattr(parallel_warm.compile_plan, "load", lambda path: plan)
    monkeypatch.setattr(parallel_warm, "_planned", lambda stages, p: (p["functions"], {}))
    monkeypatch.setattr(parallel_warm.compile_plan, "stale", lambda p: False)
    monkeypatch.setattr(parallel_warm, "_can_start_helpers", lambda: True)
    monkeypatch.setattr(parallel_warm, "_start_helper", lambda names, path, claims: None)
    monkeypatch.setattr(parallel_warm, "compile_part", lambda names, p, registry, *rest, **kw: compiled.extend(names))
    assert parallel_warm.compile_ahead(("engine",), workers=2) == 1
    assert sorted(compiled) == ["a", "b", "c"] and compiled[-1] == "c"


def test_no_temporary_folder_means_no_shared_compile_and_no_error(monkeypatch):
    """Where the temporary folder cannot be written, the claims cannot be shared: the first call
    compiles alone, as without a plan, instead of failing."""
    plan = {"functions": {"a": {"cost": 1.0, "callees": []}, "b": {"cost": 1.0, "callees": []}}}
    monkeypatch.setattr(parallel_warm.compile_plan, "load", lambda path: plan)
    monkeypatch.setattr(parallel_warm, "_planned", lambda stages, p: (p["functions"], {}))
    monkeypatch.setattr(parallel_warm.compile_plan, "stale", lambda p: False)

    def unwritable(*args, **kw):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(parallel_warm.tempfile, "mkdtemp", unwritable)
    monkeypatch.setattr(parallel_warm.tempfile, "TemporaryFile", unwritable)
    assert parallel_warm.compile_ahead(("engine",), workers=2) == 0
    assert parallel_warm._start_helper(["a"], "plan.json", "claims") is None


def test_no_helper_outlives_an_interrupted_caller(monkeypatch):
    class Helper:
        killed = waited = False

        def kill(self):
            self.killed = True

        def wait(self):
            self.waited = True

    helper = Helper()
    plan = {"functions": {"a": {"cost": 1.0, "callees": []}, "b": {"cost": 1.0, "callees": []}}}
    monkeypatch.setattr(parallel_warm.compile_plan, "load", lambda path: plan)
    monkeypatch.setattr(parallel_warm, "_planned", lambda stages, p: (p["functions"], {}))
    monkeypatch.setattr(parallel_warm.compile_plan, "stale", lambda p: False)
    monkeypatch.setattr(parallel_warm, "_can_start_helpers", lambda: True)
    monkeypatch.setattr(parallel_warm, "_start_helper", lambda names, path, claims: helper)

    def interrupted(names, p, registry, *rest, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(parallel_warm, "compile_part", interrupted)
    with pytest.raises(KeyboardInterrupt):
        parallel_warm.compile_ahead(("engine",), workers=2)
    assert helper.killed and helper.waited


def test_signatures_that_are_no_types_are_left_out():
    spec = {"signatures": [["float64"], ["[]"], ["{}"], ["float64", "(1, 2)"], ["float64", "int64"]]}
    assert parallel_warm._signatures(spec) == [(types.float64,), (types.float64, types.int64)]


def test_a_helper_ignores_the_working_folder_and_an_orphan_does_nothing(tmp_path):
    """A ``pathlib.py`` in the working folder does not shadow the standard library's in a helper
    (``-c`` puts that folder first on the path); a helper whose caller is gone compiles nothing."""
    (tmp_path / "pathlib.py").write_text("raise ImportError('the working folder shadowed the standard library')\n")
    names = json.dumps(["fuzzloc.engine.rounding:up"])
    root = str(os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(compile_plan.__file__)))))
    for caller, code in ((os.getpid(), 0), (1, 1)):  # this process, then one that is not its parent
        out = subprocess.run([sys.executable, "-c", parallel_warm._HELPER, root, str(caller), str(compile_plan.PLAN_FILE),
                              names], cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert out.returncode == code, out.stderr


def test_a_plan_of_another_numba_release_is_stale():
    plan = {"stamp": compile_plan.current_stamp(), "numba": numba.__version__}
    assert not compile_plan.stale(plan)
    major_minor = ".".join(numba.__version__.split(".")[:2])
    assert not compile_plan.stale(dict(plan, numba=major_minor + ".99"))  # a patch release types alike
    assert compile_plan.stale(dict(plan, numba="0.1.0"))
    assert compile_plan.stale({"stamp": compile_plan.current_stamp()})


@pytest.mark.parametrize("program, warned", [("import sys; sys.stderr.write('boom\\n'); sys.exit(3)", True),
                                             ("import sys; sys.stderr.write('noise\\n')", False)])
def test_a_helper_that_fails_is_reported(monkeypatch, caplog, program, warned):
    """A helper that ends with an error is named in a warning with its last line of error output
    (before, its failure was silent: only time was lost); one that ends well is not."""
    plan = {"functions": {"a": {"cost": 1.0, "callees": []}, "b": {"cost": 1.0, "callees": []}}}
    monkeypatch.setattr(parallel_warm.compile_plan, "load", lambda path: plan)
    monkeypatch.setattr(parallel_warm, "_planned", lambda stages, p: (p["functions"], {}))
    monkeypatch.setattr(parallel_warm.compile_plan, "stale", lambda p: False)
    monkeypatch.setattr(parallel_warm, "_can_start_helpers", lambda: True)
    monkeypatch.setattr(parallel_warm, "_HELPER", program)
    monkeypatch.setattr(parallel_warm, "compile_part", lambda *args, **kw: 0)
    with caplog.at_level("WARNING", logger="fuzzloc.engine.parallel_warm"):
        assert parallel_warm.compile_ahead(("engine",), workers=2) == 2
    messages = [r.getMessage() for r in caplog.records]
    if warned:
        assert len(messages) == 1 and "status 3: boom" in messages[0], messages
    else:
        assert messages == []
