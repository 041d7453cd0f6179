"""numba's cache of fuzzloc's compiled code, made stale by a change to any compiled module.

numba keys a function's cached machine code on the function's own source file, yet that
code holds the functions it calls from other files, compiled into it: after an edit of
``engine/rounding.py`` (a ``git pull``, a fix), the kernels of ``engine/kernels.py`` would
load the old rounding from the cache, silently. So every function of fuzzloc is stamped with
one hash of all the package's modules that compile code (those that mention ``njit``): a change
to any of them compiles them all again. Installed once, before the first ``njit`` decorator of
the package runs (``engine/__init__.py`` and ``fuzzy/gauss_kernel.py`` import this module first).
"""

from __future__ import annotations

import hashlib
import os
import warnings
from pathlib import Path

from numba.core import caching

__all__ = ["compiled_sources", "package_stamp", "install", "cached", "saved_signatures"]

_ROOT = Path(__file__).resolve().parent


def compiled_sources(root: Path = _ROOT) -> list:
    """The package's modules that compile code with numba (their text mentions ``njit``), sorted."""
    return sorted(p for p in root.rglob("*.py") if b"njit" in p.read_bytes())


def package_stamp(files, root: Path = _ROOT) -> bytes:
    """One SHA-256 of the files' names (relative to ``root``) and contents."""
    h = hashlib.sha256()
    for f in files:
        h.update(os.path.relpath(f, root).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.digest()


def _stamped(base, files: frozenset, stamp: bytes):
    """numba's locator ``base`` (where the cache lives: in-tree, NUMBA_CACHE_DIR or user-wide), for
    fuzzloc's files only, with the package's stamp in place of the file's own."""

    class Locator(base):
        fuzzloc_files = files  # the package copy it stamps

        def get_source_stamp(self):
            return ("fuzzloc", stamp)

        @classmethod
        def from_function(cls, py_func, py_file):
            if os.path.realpath(py_file) not in files:
                return None  # not fuzzloc's: numba's own locators decide
            return super().from_function(py_func, py_file)

    Locator.__name__ = Locator.__qualname__ = f"Fuzzloc{base.__name__}"
    return Locator


def install(root: Path = _ROOT) -> None:
    """Put the stamped locators of the package at ``root`` first in numba's list (once per process
    and copy of the package: a process may import several, as ``bench.ab_trees`` does, and each
    keeps its own stamp; a copy without one fell to numba's locators, whose stamps, a file's time
    and size, then took the place of the package's in its cache, which every later process found
    stale). A numba whose cache internals differ keeps its own stamps, with a warning: nothing
    else changes."""
    files = compiled_sources(root)
    names = frozenset(os.path.realpath(f) for f in files)
    try:
        impl = caching.CompileResultCacheImpl
        if any(getattr(c, "fuzzloc_files", None) == names for c in impl._locator_classes):
            return
        mixin = caching._SourceFileBackedLocatorMixin
        bases = [c for c in impl._locator_classes if issubclass(c, mixin) and not hasattr(c, "fuzzloc_files")]
    except AttributeError as exc:  # numba's internals, not a public API
        warnings.warn(f"fuzzloc cannot stamp numba's cache ({exc}): after an edit of one compiled module, "
                      "clear the __pycache__ folders of fuzzloc (or NUMBA_CACHE_DIR)", stacklevel=2)
        return
    stamp = package_stamp(files, root)
    impl._locator_classes = [_stamped(b, names, stamp) for b in bases] + list(impl._locator_classes)

install()


def saved_signatures(dispatcher):
    """The argument types (tuples of numba types) of the machine code numba's cache holds for
    ``dispatcher`` (an ``njit(cache=True)`` function) and its current source; None where that
    cannot be told (numba's cache index is not a public API, or compiling is disabled)."""
    try:
        index = dispatcher._cache._cache_file._load_index()  # keys: (signature, machine, code hashes)
    except Exception:  # any numba version's internals: unknown, not an error
        return None
    return {key[0] for key in index}


def cached(dispatcher):
    """Whether numba's cache holds machine code of ``dispatcher`` for its current source: False
    before its first compile after an install or a change of the package's compiled modules;
    None where that cannot be told."""
    saved = saved_signatures(dispatcher)
    return None if saved is None else bool(saved)
