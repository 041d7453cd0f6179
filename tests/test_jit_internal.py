"""Compiled functions without a Python entry (``fuzzloc.jit_internal``): compiled callers reach them,
a call from Python raises a clear ``TypeError`` (not numba's segmentation fault), and
``python_entry`` calls them from Python with the same doubles."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap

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
