"""What every part of :mod:`fuzzloc.fuzzy` checks: parameters, levels, and their error messages."""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..arguments import not_numbers

# The package's own helpers (check_cut_levels, real, fmt, short) are not re-exported by fuzzloc.fuzzy.
__all__ = ["FuzzyNumberError", "LevelError", "check_levels"]


class FuzzyNumberError(ValueError):
    """Invalid parameters of a fuzzy number or a fuzzy array."""


class LevelError(FuzzyNumberError):
    """A level ``r`` outside the range accepted by a fuzzy set's :meth:`~fuzzloc.fuzzy.FuzzySet.cut`."""


def fmt(v) -> str:
    """A number as a user typed it: ``3`` rather than ``3.0``, ``-inf``, ``0.1``."""
    s = repr(float(v))
    return s[:-2] if s.endswith(".0") else s


def short(obj, limit: int = 72) -> str:
    """``repr(obj)``, cut short for error messages (a from_cuts repr can be long)."""
    s = repr(obj)
    return s if len(s) <= limit else s[: limit - 3] + "..."


def real(family: str, name: str, value, allow_inf: bool = False) -> float:
    """``value`` as a float, or a :class:`FuzzyNumberError` naming the family and parameter."""
    scalar = (isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))) or (
        isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf"
    )
    if not scalar:
        raise FuzzyNumberError(f"{family} needs real numbers, got {name}={value!r}")
    try:
        f = float(value)
    except (TypeError, ValueError, OverflowError):
        raise FuzzyNumberError(f"{family} needs real numbers, got {name}={value!r}") from None
    if math.isnan(f) or (math.isinf(f) and not allow_inf):
        what = "real numbers (not nan)" if allow_inf else "finite real numbers"
        raise FuzzyNumberError(f"{family} needs {what}, got {name}={fmt(f)}")
    return f


def _real_array(levels, error, who: str, what: str = "levels") -> np.ndarray:
    """``levels`` as float64, or ``error`` naming ``who``: strings and booleans are not levels
    (numpy would read ``"0.5"`` as 0.5 and ``True`` as 1.0), nor points (``what``)."""
    a = np.asarray(levels)
    if not_numbers(a):
        raise error(f"{who}: {what} must be real numbers, got {short(levels)}")
    try:
        return np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise error(f"{who}: {what} must be real numbers, got {short(levels)}") from None


def points(x, who: str = "membership") -> np.ndarray:
    """The points ``x`` a membership is asked at, as float64 (a :class:`FuzzyNumberError` for strings
    and booleans)."""
    return _real_array(x, FuzzyNumberError, who, "points")


def check_cut_levels(r, min_level, who: str) -> np.ndarray:
    """``r`` (any shape) as a float64 array, after checking every level lies in the accepted range.

    ``min_level`` is 0.0 (levels in [0, 1]) or None (levels in (0, 1]).
    """
    r = _real_array(r, LevelError, who)
    with np.errstate(invalid="ignore"):
        low_ok = (r > 0) if min_level is None else (r >= 0)
        bad = ~(low_ok & (r <= 1))  # nan fails both comparisons
    if bad.any():
        v = r[bad].flat[0]
        if min_level is None:
            span = "(0, 1] (its support is unbounded, so the 0-cut would be the whole line)"
        else:
            span = "[0, 1]"
        raise LevelError(f"{who}: levels r must lie in {span}, got r={fmt(v)}")
    return r


def check_levels(levels, who: str = "FuzzyArray") -> np.ndarray:
    """The grid of levels of a :class:`~fuzzloc.fuzzy.FuzzyArray`: a read-only float64 array.

    Parameters
    ----------
    levels : array_like, shape (L,)
        Strictly increasing, in [0, 1], at least one.
    who : str
        Named in the error message.

    Raises
    ------
    FuzzyNumberError
        Naming ``who``, the first level at fault and why.
    """
    lv = np.array(_real_array(levels, FuzzyNumberError, who), ndmin=1)
    if lv.ndim != 1 or lv.size == 0:
        raise FuzzyNumberError(f"{who}: levels must be a non-empty 1-D array, got shape {lv.shape}")
    if not (lv.min() >= 0 and lv.max() <= 1):  # nan fails both
        with np.errstate(invalid="ignore"):
            ok = (lv >= 0) & (lv <= 1)
        raise FuzzyNumberError(f"{who}: levels must lie in [0, 1], got {fmt(lv[~ok][0])}")
    if lv.size > 1 and not (lv[1:] > lv[:-1]).all():
        k = 1 + int(np.flatnonzero(~(lv[1:] > lv[:-1]))[0])
        raise FuzzyNumberError(
            f"{who}: levels must be strictly increasing, got levels[{k - 1}]={fmt(lv[k - 1])}, levels[{k}]={fmt(lv[k])}"
        )
    lv.setflags(write=False)
    return lv
