"""Compiled functions without a Python entry (``fuzzloc.jit_internal``): compiled callers reach them,
a call from Python raises a clear ``TypeError`` (not numba's segmentation fault), and
``python_entry`` calls them from Python with the same doubles."""

from __future__ import annotations

import dis
import importlib
import importlib.util
import inspect
import math
import os
import pkgutil
import subprocess
import sys
import textwrap
import types

import numpy as np
import pytest
from numba import njit

import fuzzloc.engine.arith as A
import fuzzloc.engine.kernels as K
from fuzzloc.jit_internal import InternalDispatcher, njit_internal, python_entries, python_entry


def _run(code: str, tmp_path):
    (tmp_path / "mod.py").write_text(textwrap.dedent(code))
    return subprocess.run([sys.executable, "-c", "import mod"], capture_output=True, text=True, cwd=tmp_path,
                          env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")},
                          timeout=300)


def test_a_python_call_raises_a_type_error_naming_the_way_in(tmp_path):
    code = """
        from numba import njit
        from fuzzloc.jit_internal import njit_internal, python_entry

        @njit_internal()
        def inner(x, y=2.0):
            return x * y

        @njit
        def outer(x):
            return inner(x, 3.0)

        assert outer(2.0) == 6.0
        try:
            inner(2.0)
        except TypeError as e:
            print(e)
        print(python_entry(inner)(2.0), python_entry(inner)(2.0, 5.0))
    """
    p = _run(code, tmp_path)
    assert p.returncode == 0, p.stderr  # a bare no_cpython_wrapper dies here with SIGSEGV (-11)
    lines = p.stdout.splitlines()
    assert "mod.inner is compiled for compiled callers only" in lines[0]
    assert "python_entry(inner)" in lines[0]
    assert lines[1] == "4.0 10.0"  # the defaults are the function's own


def test_the_package_primitives_have_no_python_entry_but_python_entry_calls_them():
    assert isinstance(A.mul, InternalDispatcher) and isinstance(K.law_of_sines, InternalDispatcher)
    with pytest.raises(TypeError, match="fuzzloc.engine.arith.mul is compiled for compiled callers only"):
        A.mul(1.0, 2.0, 3.0, 4.0)
    lo, hi = python_entry(A.mul)(1.0, 2.0, 3.0, 4.0)
    assert lo <= 3.0 <= 8.0 <= hi and hi - lo < 5.0 + 1e-14

    @njit
    def through_a_compiled_caller(al, ah, bl, bh):
        return A.mul(al, ah, bl, bh)

    assert through_a_compiled_caller(1.0, 2.0, 3.0, 4.0) == (lo, hi)


def test_python_entries_wraps_the_internal_functions_of_a_module_and_leaves_the_rest():
    EA = python_entries(A)
    assert EA.INF == math.inf and EA.NAN is A.NAN
    assert EA.mul is python_entry(A.mul)  # made once per function
    lo, hi = EA.sqrt(4.0, 4.0)
    assert lo <= 2.0 <= hi and np.nextafter(lo, 3.0) >= 2.0 - 1e-15


def test_a_compiled_caller_of_an_internal_function_is_cached_and_loaded(tmp_path):
    code = """
        from numba import njit
        from fuzzloc.jit_internal import njit_internal

        @njit_internal()
        def inner(x):
            return x + 1.0

        @njit(cache=True)
        def outer(x):
            return inner(x) * 2.0

        print(outer(1.0), sum(outer.stats.cache_hits.values()))
    """
    assert _run(code, tmp_path).stdout.split() == ["4.0", "0"]  # compiled
    assert _run(code, tmp_path).stdout.split() == ["4.0", "1"]  # loaded from the cache


def test_njit_internal_keeps_numba_options():
    @njit_internal(error_model="numpy")
    def divide(x, y):
        return x / y

    @njit
    def call(x, y):
        return divide(x, y)

    assert call(1.0, 0.0) == math.inf  # numpy's error model: no ZeroDivisionError



def _python_reads_of_internal_functions(modules):
    """(module, function, name) for each Python function of ``modules`` whose bytecode reads an
    internal function: as a global, as an attribute of a module (``K.law_of_sines``, and
    ``_engine().nesting.settle`` by the module's last name), or imported in its body."""
    short = {m.__name__.rsplit(".", 1)[-1]: m for m in modules}
    found = set()

    def internal(module, name):
        return isinstance(getattr(module, name, None), InternalDispatcher)

    def codes(co):
        yield co
        for c in co.co_consts:
            if isinstance(c, types.CodeType):
                yield from codes(c)

    for m in modules:
        fns = [f for f in vars(m).values() if inspect.isfunction(f) and f.__module__ == m.__name__]
        for cls in [c for c in vars(m).values() if inspect.isclass(c) and c.__module__ == m.__name__]:
            fns += [v for v in vars(cls).values() if inspect.isfunction(v)]
            fns += [v.fget for v in vars(cls).values() if isinstance(v, property) and v.fget]
        package = m.__name__ if hasattr(m, "__path__") else m.__name__.rpartition(".")[0]
        for f in fns:
            for co in codes(f.__code__):
                prev, consts, source, seen = None, [], None, []
                for ins in dis.get_instructions(co):
                    name = ins.argval if isinstance(ins.argval, str) else None
                    # handed to python_entry (its argument, read right after it) is the way to call one
                    entry = [i.argval for i in seen[-2:]].count("python_entry") > 0
                    if ins.opname == "LOAD_GLOBAL" and isinstance(f.__globals__.get(name), InternalDispatcher):
                        if not entry:
                            found.add((m.__name__, f.__qualname__, name))
                    elif ins.opname in ("LOAD_ATTR", "LOAD_METHOD") and prev:
                        base = f.__globals__.get(prev)
                        base = base if isinstance(base, types.ModuleType) else short.get(prev)
                        if base is not None and internal(base, name) and not entry:
                            found.add((m.__name__, f.__qualname__, f"{prev}.{name}"))
                    elif ins.opname == "IMPORT_NAME":  # after LOAD_CONST level, LOAD_CONST fromlist
                        level = consts[-2] if len(consts) >= 2 and isinstance(consts[-2], int) else 0
                        target = importlib.util.resolve_name("." * level + name, package) if level else name
                        source = _fuzzloc_module(target)
                    elif ins.opname == "IMPORT_FROM" and source is not None and internal(source, name):
                        found.add((m.__name__, f.__qualname__, f"from {source.__name__} import {name}"))
                    seen.append(ins)
                    consts = consts + [ins.argval] if ins.opname == "LOAD_CONST" else []
                    prev = name if ins.opname in ("LOAD_GLOBAL", "LOAD_ATTR", "LOAD_METHOD", "LOAD_FAST") else None
    return found


def _fuzzloc_module(name):
    """The fuzzloc module ``name`` (None for any other: the reader imports no third-party module, codac
    least of all, and none a missing optional extra would refuse)."""
    if name.split(".")[0] != "fuzzloc":
        return None
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


def _package_modules():
    import fuzzloc

    names = [i.name for i in pkgutil.walk_packages(fuzzloc.__path__, "fuzzloc.")]
    return [importlib.import_module(n) for n in names if not n.startswith("fuzzloc.campaign")] + \
        ([importlib.import_module(n) for n in names if n.startswith("fuzzloc.campaign")]
         if importlib.util.find_spec("distributed") else [])


def test_no_python_function_of_the_package_reads_an_internal_function():
    """A Python call of an internal function raises ``TypeError``; the package must make none,
    including on paths the other tests do not walk. The two entries called by address are only
    handed to ``kernel_calls._address``, which compiles them and takes their C wrapper."""
    found = _python_reads_of_internal_functions(_package_modules())
    allowed = {("fuzzloc.engine.kernel_calls", "addresses", "still_kernels"),
               ("fuzzloc.engine.kernel_calls", "addresses", "moving_kernels")}
    assert found - allowed == set()


def test_the_reader_of_internal_functions_finds_each_way_of_reading_one(tmp_path, monkeypatch):
    (tmp_path / "probe_reads.py").write_text(textwrap.dedent("""
        import fuzzloc.engine.arith as A
        from fuzzloc.engine.arith import sqrt
        import fuzzloc.engine as E
        from fuzzloc.jit_internal import python_entry

        def through_a_module(x):
            return A.mul(x, x, x, x)

        def a_global(x):
            return sqrt(x, x)

        def imported_here(x):
            from fuzzloc.engine.arith import neg
            return neg(x, x)

        def by_the_module_s_last_name(x):
            return E.arith.sqr(x, x)

        def none_of_them(x):
            return A.NAN, python_entry_free(x), python_entry(A.mul)(x, x, x, x), python_entry(sqrt)(x, x)

        def python_entry_free(x):
            return x
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    probe = importlib.import_module("probe_reads")
    found = _python_reads_of_internal_functions([probe, A])
    assert {(fn, what) for _, fn, what in found} == {("through_a_module", "A.mul"), ("a_global", "sqrt"),
                                                     ("imported_here", "from fuzzloc.engine.arith import neg"),
                                                     ("by_the_module_s_last_name", "arith.sqr")}


def test_no_benchmark_reads_an_internal_function_from_python():
    """The benchmarks call the primitives from Python too (``bench/law_of_sines_costs.py``): only
    through ``python_entry``. Read in a subprocess: a benchmark module's imports stay out of this one."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    code = textwrap.dedent("""
        import importlib, pkgutil, sys, warnings
        sys.path[:0] = [sys.argv[1], sys.argv[1] + "/tests"]
        warnings.simplefilter("ignore")
        import bench
        from test_jit_internal import _python_reads_of_internal_functions
        mods = [importlib.import_module(i.name) for i in pkgutil.iter_modules(bench.__path__, "bench.")]
        print(len(mods), sorted(_python_reads_of_internal_functions(mods)))
    """)
    p = subprocess.run([sys.executable, "-c", code, root], capture_output=True, text=True, timeout=300, cwd=root)
    assert p.returncode == 0, p.stderr
    count, found = p.stdout.strip().splitlines()[-1].split(" ", 1)
    assert int(count) > 20 and found == "[]"
