"""Compiled functions without the wrappers nobody calls: no Python entry, and a clear error instead.

numba compiles, beside every ``@njit`` function, a CPython wrapper that unboxes its arguments
and boxes its result, so that Python can call it, and a C wrapper (``cfunc``), for a caller by
address. The arithmetic, the kernels and the inner passes of the propagation are only ever
called by other compiled functions, and nothing here calls a function by its C wrapper but the
two entries of ``engine/kernel_calls.py``. The wrappers were a fifth of what LLVM optimised and
emitted in a cold compile: 15 489 and 6 474 of 108 795 LLVM instructions over the final modules
of ``fuzzloc warm`` (``docs/engine.md``, "No wrappers for compiled callers").
:func:`njit_internal` compiles a function without either (numba's ``no_cpython_wrapper`` and
``no_cfunc_wrapper``), :func:`njit_entry` one that Python calls without the C wrapper.

numba alone crashes the process (a segmentation fault) on a call from Python of a function
without its CPython wrapper. A function made by :func:`njit_internal` raises ``TypeError``
instead, naming itself and the way to call it from Python: :func:`python_entry`, a small compiled
function of the same parameters that calls it (the tests call the primitives this way, through
:func:`python_entries` of their module; it is compiled in the calling process, not cached).
"""

from __future__ import annotations

import inspect

from numba import njit
from numba.core.registry import CPUDispatcher

__all__ = ["njit_internal", "njit_entry", "python_entry", "python_entries", "InternalDispatcher"]


class InternalDispatcher(CPUDispatcher):
    """A dispatcher compiled without a CPython wrapper: callable from compiled code only."""

    def __call__(self, *args, **kwargs):
        f = self.py_func
        raise TypeError(f"{f.__module__}.{f.__qualname__} is compiled for compiled callers only (no Python "
                        f"entry); from Python call fuzzloc.jit_internal.python_entry({f.__name__})(...)")


def njit_internal(**options):
    """``numba.njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, **options)`` as a
    decorator (``no_cfunc_wrapper=False`` keeps the C wrapper, for a call by address), made an
    :class:`InternalDispatcher` (a call from Python raises ``TypeError``)."""
    def decorate(py_func):
        dispatcher = njit(cache=True, no_cpython_wrapper=True, **{"no_cfunc_wrapper": True, **options})(py_func)
        dispatcher.__class__ = InternalDispatcher  # the same object; only its Python call differs
        return dispatcher
    return decorate


def njit_entry(**options):
    """``numba.njit(cache=True, no_cfunc_wrapper=True, **options)``: a function that Python calls,
    without the C entry (numba's ``cfunc`` wrapper) that nothing here uses."""
    return njit(cache=True, no_cfunc_wrapper=True, **options)


_ENTRIES: dict = {}


def python_entry(dispatcher):
    """A compiled function of the parameters of ``dispatcher`` (and their defaults) that returns
    ``dispatcher(...)``: the way to call an internal function from Python. Made once per function
    and process; each signature it is called with compiles once."""
    if dispatcher not in _ENTRIES:
        params = list(inspect.signature(dispatcher.py_func).parameters)
        text = f"def entry({', '.join(params)}):\n    return _internal_target({', '.join(params)})\n"
        scope = {"_internal_target": dispatcher}
        exec(text, scope)  # noqa: S102 (the text is built from parameter names only)
        entry = scope["entry"]
        entry.__defaults__ = dispatcher.py_func.__defaults__
        entry.__name__ = entry.__qualname__ = f"python_entry_{dispatcher.py_func.__name__}"
        _ENTRIES[dispatcher] = njit(entry)
    return _ENTRIES[dispatcher]


class _Entries:
    """A module seen from Python: its internal functions replaced by their :func:`python_entry`."""

    def __init__(self, module):
        self._module = module

    def __getattr__(self, name):
        value = getattr(self._module, name)
        return python_entry(value) if isinstance(value, InternalDispatcher) else value


def python_entries(module):
    """``module`` with each of its internal functions callable from Python (:func:`python_entry`),
    and its other names as they are: ``A = python_entries(fuzzloc.engine.arith); A.mul(0., 1., 2., 3.)``."""
    return _Entries(module)
