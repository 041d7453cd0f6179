"""numba's cache of fuzzloc's compiled code goes stale with any compiled module: numba's own
stamp (the function's file) let kernels load a callee's old code after an edit of its file."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import fuzzloc.engine.kernels as K
import fuzzloc.engine.propagate as P
import fuzzloc.engine.rounding as R
import fuzzloc.fuzzy.gauss_kernel as G
from fuzzloc import jit_cache

ROOT = Path(jit_cache.__file__).resolve().parent


def test_every_compiled_function_of_the_package_carries_the_package_stamp():
    stamp = jit_cache.package_stamp(jit_cache.compiled_sources())
    for f in (R.up, R.add_down, K.law_of_sines, G._gauss_table, P._run_levels):
        locator = f._cache._impl.locator
        assert type(locator).__name__.startswith("Fuzzloc"), (f, locator)
        assert locator.get_source_stamp() == ("fuzzloc", stamp)
    names = {str(p.relative_to(ROOT)) for p in jit_cache.compiled_sources()}
    assert {"engine/rounding.py", "engine/arith.py", "engine/kernels.py", "fuzzy/gauss_kernel.py"} <= names
    assert "cli.py" not in names and "solve.py" not in names


def test_the_stamp_changes_with_any_compiled_module_only(tmp_path):
    copy = tmp_path / "fuzzloc"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns("__pycache__"))

    def stamp():
        return jit_cache.package_stamp(jit_cache.compiled_sources(copy), copy)

    s0 = stamp()
    (copy / "cli.py").write_text((copy / "cli.py").read_text() + "\n# an edit\n")
    assert stamp() == s0  # no compiled code there
    (copy / "engine" / "arith.py").write_text((copy / "engine" / "arith.py").read_text() + "\n# an edit\n")
    s1 = stamp()
    assert s1 != s0
    (copy / "engine" / "rounding.py").write_text((copy / "engine" / "rounding.py").read_text() + "\n# an edit\n")
    assert stamp() != s1


def test_an_edit_of_another_compiled_module_makes_the_cache_stale(tmp_path):
    """A copy of the package: ``rounding.up`` compiled and cached, then ``arith.py`` edited (a file
    ``up`` is not in): the cache of ``up`` is stale in the next process, as for every function."""
    copy = tmp_path / "fuzzloc"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(tmp_path)}
    code = ("import fuzzloc, fuzzloc.engine.rounding as R; from fuzzloc.jit_cache import cached; "
            "from numba import float64; "
            "assert fuzzloc.__file__.startswith(%r); before = cached(R.up); R.up.compile((float64,)); print(before, cached(R.up))" % str(copy))

    def run():
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
        assert p.returncode == 0, p.stderr
        return p.stdout.split()

    assert run() == ["False", "True"]  # compiled, then cached
    assert run() == ["True", "True"]  # loaded
    (copy / "engine" / "arith.py").write_text((copy / "engine" / "arith.py").read_text() + "\n# an edit\n")
    assert run() == ["False", "True"]  # numba's own stamp would have said True: rounding.py is as it was


def test_a_numba_without_those_internals_keeps_its_own_stamps(monkeypatch):
    from numba.core import caching

    monkeypatch.delattr(caching, "_SourceFileBackedLocatorMixin")
    monkeypatch.setattr(caching.CompileResultCacheImpl, "_locator_classes",
                        [c for c in caching.CompileResultCacheImpl._locator_classes if not c.__name__.startswith("Fuzzloc")])
    import pytest

    with pytest.warns(UserWarning, match="cannot stamp numba's cache"):
        jit_cache.install()
    assert not any(c.__name__.startswith("Fuzzloc") for c in caching.CompileResultCacheImpl._locator_classes)


def test_two_copies_of_the_package_in_one_process_each_keep_their_stamp(tmp_path, monkeypatch):
    """A process may import two copies of the package (``bench.ab_trees`` imports two revisions): the
    second's files once fell to numba's own locators, whose stamps (a file's time and size) then took
    the place of the package's in that copy's cache, which every later process found stale."""
    from numba.core import caching

    copy = tmp_path / "fuzzloc"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "engine" / "arith.py").write_text((copy / "engine" / "arith.py").read_text() + "\n# another revision\n")
    impl = caching.CompileResultCacheImpl
    monkeypatch.setattr(impl, "_locator_classes", list(impl._locator_classes))
    before = len(impl._locator_classes)
    jit_cache.install(copy)
    added = impl._locator_classes[:len(impl._locator_classes) - before]
    assert added and all(c.__name__.startswith("Fuzzloc") for c in added)
    jit_cache.install(copy)  # once per copy
    jit_cache.install()  # this package's are there already
    assert len(impl._locator_classes) == before + len(added)

    def f():
        pass

    for root in (ROOT, copy):
        stamp = ("fuzzloc", jit_cache.package_stamp(jit_cache.compiled_sources(root), root))
        path = str(root / "engine" / "rounding.py")
        found = [loc for loc in (c.from_function(f, path) for c in impl._locator_classes) if loc is not None]
        assert found[0].get_source_stamp() == stamp, root
    assert jit_cache.package_stamp(jit_cache.compiled_sources(copy), copy) != jit_cache.package_stamp(
        jit_cache.compiled_sources())
