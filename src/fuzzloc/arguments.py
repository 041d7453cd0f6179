"""Checks of arguments shared by the layers: the fixed point, results, ``contract`` / ``localize`` and ``track``.

An index or a count must be an integer of the right range: a bool is refused (``True`` is 1 to
Python), and so is a float (``1.5`` would be truncated or fail deep inside the engine). Levels
are a sequence of real numbers: neither a bare number, nor bools, nor strings (``"0.5"``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["is_integer", "is_real", "not_numbers", "check_index", "check_robot", "check_count", "check_positive", "check_tolerance",
           "check_flag", "check_indices", "check_seed", "check_names", "names_in", "refuse_string", "level_values"]


def is_integer(x) -> bool:
    """Whether ``x`` is a Python or numpy integer (not a bool)."""
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


def is_real(x) -> bool:
    """Whether ``x`` is one real number: a Python or numpy integer or float (not a bool, nor a string
    that numpy or ``float()`` would read as one)."""
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


def not_numbers(a: np.ndarray) -> bool:
    """Whether the array ``a`` holds strings or booleans, which numpy would convert to floats
    (``"1"`` to 1.0, ``True`` to 1.0); an object array is looked at entry by entry."""
    kind = a.dtype.kind
    return kind in "bUSV" or (kind == "O" and any(isinstance(x, (str, bytes, bool, np.bool_)) for x in a.flat))


def check_index(value, size: int, name: str) -> None:
    """Raise ``ValueError`` unless ``value`` is an integer index ``0..size-1`` (a bool, a float, ``None``
    or a negative index would be read by numpy as a mask, a slice or from the end: another entry)."""
    if not is_integer(value) or not 0 <= value < size:
        raise ValueError(f"{name} {value!r} is not in 0..{size - 1}")


def check_indices(values, size: int, name: str) -> list:
    """``values`` (one index or a sequence of them) as a list of indices ``0..size-1``; raise
    ``ValueError`` for any other (a negative index, a float level such as ``0.5``, a bool)."""
    if isinstance(values, np.ndarray) and values.dtype.kind in "iu":  # a batch: whole-array tests
        flat = values.ravel()
        bad = (flat < 0) | (flat >= size)
        if bad.any():
            raise ValueError(f"{name} {int(flat[np.argmax(bad)])} is not in 0..{size - 1}")
        return flat.tolist()
    seq = [values] if is_integer(values) else values
    try:
        out = list(seq)
    except TypeError:
        raise ValueError(f"{name} must be indices in 0..{size - 1}, got {values!r}") from None
    for v in out:
        check_index(v, size, name)
    return [int(v) for v in out]


def check_robot(reference, n: int) -> None:
    """Raise ``ValueError`` unless ``reference`` is a robot index ``0..n-1``."""
    check_index(reference, n, "reference robot")


#: the largest count taken (the compiled engine holds counts in machine integers)
COUNT_MAX = 2**31 - 1


def check_count(value, name: str, note: str = "", most: int | None = COUNT_MAX) -> None:
    """Raise ``ValueError`` unless ``value`` is an integer ``0..most`` (``most=None``: any ``>= 0``;
    ``note``: what else it may be)."""
    if not is_integer(value) or value < 0 or (most is not None and value > most):
        bound = ">= 0" if most is None else f"from 0 to {most}"
        raise ValueError(f"{name} must be an integer {bound}{note}, got {value!r}")


def check_positive(value, name: str, allow_none: bool = False) -> None:
    """Raise ``ValueError`` unless ``value`` is an integer ``1..COUNT_MAX`` (or ``None`` if ``allow_none``)."""
    if value is None and allow_none:
        return
    if not is_integer(value) or not 1 <= value <= COUNT_MAX:
        raise ValueError(f"{name} must be an integer from 1 to {COUNT_MAX}{' or None' if allow_none else ''}, got {value!r}")


def check_callback(value, name: str, call: str) -> None:
    """Raise ``TypeError`` unless ``value`` is ``None`` or callable (as ``call``)."""
    if value is not None and not callable(value):
        raise TypeError(f"{name} must be a function {call} or None, got {type(value).__name__} {value!r}")


def check_flag(value, name: str) -> None:
    """Raise ``ValueError`` unless ``value`` is ``True`` or ``False`` (a string such as ``"no"`` is
    truthy to Python: it would switch the option on)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")


def check_seed(value) -> None:
    """Raise ``ValueError`` unless ``value`` is an integer ``>= 0``, the seed of a simulation
    (numpy's own message would not name the argument)."""
    if not is_integer(value) or value < 0:
        raise ValueError(f"seed must be an integer >= 0, got {value!r}")


def names_in(text: str) -> tuple:
    """The names of a comma-separated string ("az, dist" -> ``('az', 'dist')``; blanks dropped)."""
    return tuple(p.strip() for p in text.split(",") if p.strip())


def refuse_string(values, name: str) -> None:
    """Raise ``ValueError`` if ``values`` is a string where a sequence of names is taken
    (``tuple("az")`` is its letters), with the sequence it likely means as the example."""
    if isinstance(values, str):
        raise ValueError(f"{name} must be a sequence of names, e.g. {names_in(values) or (values,)!r}, got the string "
                         f"{values!r}")


def check_names(values, known: tuple, name: str) -> tuple:
    """``values`` as a tuple of distinct names among ``known``, or ``ValueError`` naming ``name``
    (a string is refused: ``tuple("azimuth")`` is its letters)."""
    refuse_string(values, name)
    try:
        out = tuple(values)
    except TypeError:
        raise ValueError(f"{name} must be a sequence of names among {known}, got {values!r}") from None
    if not out or any(m not in known for m in out) or len(set(out)) != len(out):
        raise ValueError(f"{name} must be distinct names among {known}, got {out!r}")
    return out


def check_tolerance(value, name: str) -> None:
    """Raise ``ValueError`` unless ``value`` is a real number ``>= 0`` and finite (nan compares false:
    a fixed point would stop at once and call itself converged)."""
    if not is_real(value) or not 0 <= value < np.inf:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")


def level_values(levels) -> list:
    """The floats of a sequence of levels (a list, a tuple, a 1-D numeric array, any iterable of
    numbers), or ``ValueError`` naming what was given instead; their range and order are the
    caller's to check."""
    if isinstance(levels, np.ndarray) and levels.ndim == 1 and levels.dtype.kind in "iuf":
        return levels.tolist()  # read at once (a bool or string array is looked at below)
    try:
        values = list(levels) if not isinstance(levels, (str, bytes)) else None
    except TypeError:  # a bare number
        values = None
    if values is None or not all(isinstance(r, (int, float, np.integer, np.floating))
                                 and not isinstance(r, (bool, np.bool_)) for r in values):
        raise ValueError(f"levels must be a sequence of numbers in [0, 1], got {levels!r}")
    return [float(r) for r in values]
