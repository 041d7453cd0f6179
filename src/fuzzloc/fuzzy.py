"""Fuzzy numbers and fuzzy arrays of r-cuts (the paper's Section 2, eqs. 2-18).

A fuzzy set ``A`` of the real line is given by its membership function
``mu_A : R -> [0, 1]`` (eq. 4). Its r-cut is the crisp set ``A_r = {x : mu_A(x) >= r}``
(eq. 10); for the fuzzy numbers below every cut is a closed interval. The 0-cut, which
eq. 10 would make the whole line, is taken here, as usual, to be the closure of the
support ``{x : mu_A(x) > 0}``.

Two worlds meet in this module:

* **Cuts are guaranteed.** :meth:`FuzzySet.cut` returns an
  :class:`~fuzzloc.intervals.IntervalArray` that *encloses* the exact real cut of the
  number whose parameters are the given doubles. Every bound is computed with the
  outward-rounded interval arithmetic of :mod:`fuzzloc.intervals`, never in plain floats.
  Levels ``r`` are taken as the doubles they are (``0.2`` is the double nearest 0.2).
* **Memberships are for display.** :meth:`FuzzySet.membership` evaluates the membership
  function in ordinary floating point (round to nearest). It is meant for plots and
  tables, and carries no guarantee.

Families (eqs. 7-9, 11, 12) and their constructors, named as in the paper and
scikit-fuzzy:

=====================  ======================  =============================================
constructor            class                   r-cut
=====================  ======================  =============================================
``tfn(a, b, c)``       :class:`TriangularFN`   ``[a + (b - a) r, c - (c - b) r]``
``trap(a, b, c, d)``   :class:`TrapezoidalFN`  ``[a + (b - a) r, d - (d - c) r]``
``gfn(a, s1, s2)``     :class:`GaussianFN`     ``[a - s1 sqrt(-2 ln r), a + s2 sqrt(-2 ln r)]``
``crisp(v)``           :class:`CrispFN`        ``[v, v]``
``interval_fn(l, h)``  :class:`IntervalFN`     ``[l, h]``
``from_cuts(...)``     :class:`CutsFN`         the given cut of the smallest level >= r
=====================  ======================  =============================================

Operations: :func:`intersection` (eq. 14), :func:`union` (eq. 16), :func:`is_included` /
:func:`includes` (eq. 18), :func:`hypograph` (eq. 5) and :func:`hypograph_polygon`.

:class:`FuzzyArray` holds the r-cuts of a whole array of fuzzy numbers at a common grid of
levels, as one :class:`~fuzzloc.intervals.IntervalArray` of shape ``(L, *shape)``: the
form in which the contractors work.
"""

from __future__ import annotations

import abc
import math
import numbers

import numpy as np

from . import intervals as iv
from .intervals import IntervalArray

__all__ = [
    "FuzzyNumberError",
    "LevelError",
    "FuzzySet",
    "FuzzyNumber",
    "TriangularFN",
    "TrapezoidalFN",
    "GaussianFN",
    "CrispFN",
    "IntervalFN",
    "CutsFN",
    "FuzzyIntersection",
    "FuzzyUnion",
    "FuzzyArray",
    "tfn",
    "trap",
    "gfn",
    "crisp",
    "interval_fn",
    "from_cuts",
    "intersection",
    "union",
    "is_included",
    "is_subset",
    "includes",
    "hypograph",
    "hypograph_polygon",
    "INCLUSION_LEVELS",
]

#: The default levels on which :func:`is_included` compares cuts: ``k / 256`` for
#: ``k = 1 .. 256`` (dyadic, hence exact doubles; 0 is left out so that numbers with an
#: unbounded support can be compared too).
INCLUSION_LEVELS = np.arange(1, 257, dtype=np.float64) / 256.0
INCLUSION_LEVELS.setflags(write=False)


class FuzzyNumberError(ValueError):
    """Invalid parameters of a fuzzy number or a fuzzy array."""


class LevelError(FuzzyNumberError):
    """A level ``r`` outside the range accepted by a fuzzy set's :meth:`~FuzzySet.cut`."""


# ---------------------------------------------------------------- helpers


def _fmt(v) -> str:
    """A number as a user typed it: ``3`` rather than ``3.0``, ``-inf``, ``0.1``."""
    s = repr(float(v))
    return s[:-2] if s.endswith(".0") else s


def _real(family: str, name: str, value, allow_inf: bool = False) -> float:
    """``value`` as a float, or a :class:`FuzzyNumberError` naming the family and parameter."""
    scalar = isinstance(value, numbers.Real) or (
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
        raise FuzzyNumberError(f"{family} needs {what}, got {name}={_fmt(f)}")
    return f


def _f64(v):
    return np.asarray(v, dtype=np.float64)


def _as_levels(r, who: str) -> np.ndarray:
    try:
        return _f64(r)
    except (TypeError, ValueError):
        raise LevelError(f"{who}: levels must be real numbers, got {r!r}") from None


def _check_levels(r, min_level, who: str) -> np.ndarray:
    """``r`` as a float64 array, after checking every level lies in the accepted range.

    ``min_level`` is 0.0 (levels in [0, 1]) or None (levels in (0, 1]).
    """
    r = _as_levels(r, who)
    with np.errstate(invalid="ignore"):
        low_ok = (r > 0) if min_level is None else (r >= 0)
        bad = ~(low_ok & (r <= 1))  # nan fails both comparisons
    if bad.any():
        v = r[bad].flat[0]
        if min_level is None:
            span = "(0, 1] (its support is unbounded, so the 0-cut would be the whole line)"
        else:
            span = "[0, 1]"
        raise LevelError(f"{who}: levels r must lie in {span}, got r={_fmt(v)}")
    return r


def _short(obj, limit: int = 72) -> str:
    """``repr(obj)``, cut short for error messages (a from_cuts repr can be long)."""
    s = repr(obj)
    return s if len(s) <= limit else s[: limit - 3] + "..."


def _point(v) -> IntervalArray:
    v = _f64(v)
    return IntervalArray(v, v)


# ---------------------------------------------------------------- vectorized family cuts
# Each takes parameter arrays and levels (already validated), broadcasts them together and
# returns the enclosure. They are shared by the scalar classes and FuzzyArray.from_numbers.


def _linear_cut(a, b, c, d, r) -> IntervalArray:
    """Enclosure of ``[a + (b - a) r, d - (d - c) r]`` (a trapezoid; a tfn has b == c)."""
    a, b, c, d, r = np.broadcast_arrays(_f64(a), _f64(b), _f64(c), _f64(d), _f64(r))
    A, B, C, D = _point(a), _point(b), _point(c), _point(d)
    lo = (A + (B - A) * r).lo
    hi = (D - (D - C) * r).hi
    # The exact bounds lie in [a, d]: clipping keeps the enclosure and stays in the support.
    lo = np.maximum(lo, a)
    hi = np.minimum(hi, d)
    # r = 0 and r = 1 give exact cuts: the support and the core, with no rounding at all.
    lo = np.where(r == 0, a, np.where(r == 1, b, lo))
    hi = np.where(r == 0, d, np.where(r == 1, c, hi))
    return IntervalArray(lo, hi)


def _gauss_cut(a, s1, s2, r) -> IntervalArray:
    """Enclosure of ``[a - s1 t, a + s2 t]`` with ``t = sqrt(-2 ln r)`` (eq. 12).

    ``r = 0`` gives the support (a half-line or the line where a spread is positive).
    """
    r = _f64(r)
    # t depends on the level only: computed on the levels' own shape, then broadcast
    # (elementwise, hence the same enclosure as on the broadcast shape).
    t = iv.sqrt(-2.0 * iv.log(_point(np.where(r > 0, r, 1.0))))
    a, s1, s2, r = np.broadcast_arrays(_f64(a), _f64(s1), _f64(s2), r)
    pos = r > 0
    t = t.broadcast_to(r.shape)
    A = _point(a)
    lo = np.minimum((A - _point(s1) * t).lo, a)
    hi = np.maximum((A + _point(s2) * t).hi, a)
    # A zero spread is a vertical side, and r = 1 the core {a}: exact, with no rounding.
    lo = np.where((s1 == 0) | (r == 1), a, np.where(pos, lo, -np.inf))
    hi = np.where((s2 == 0) | (r == 1), a, np.where(pos, hi, np.inf))
    return IntervalArray(lo, hi)


def _constant_cut(lo, hi, r) -> IntervalArray:
    lo, hi, r = np.broadcast_arrays(_f64(lo), _f64(hi), _f64(r))
    return IntervalArray(lo.copy(), hi.copy())


def _linear_membership(a, b, c, d, x):
    """Plain-float trapezoid membership (eqs. 7-8), 1 on a vertical side's foot."""
    x = _f64(x)
    with np.errstate(all="ignore"):
        left = (x - a) / (b - a) if b > a else np.ones_like(x)
        right = (d - x) / (d - c) if d > c else np.ones_like(x)
        mu = np.clip(np.minimum(left, right), 0.0, 1.0)
        mu = np.where((x < a) | (x > d), 0.0, mu)
    return mu


# ---------------------------------------------------------------- base classes


class FuzzySet(abc.ABC):
    """A fuzzy subset of the real line, known through its membership and its r-cuts.

    Subclasses provide :meth:`membership`, ``_cut`` (the enclosure for validated levels,
    with ``r = 0`` meaning the closure of the support), :attr:`min_level` and
    :attr:`support`. Instances are immutable.
    """

    __slots__ = ()

    def __setattr__(self, name, value):
        raise AttributeError(f"{type(self).__name__} is immutable")

    def __delattr__(self, name):
        raise AttributeError(f"{type(self).__name__} is immutable")

    def _init(self, **fields):
        for k, v in fields.items():
            object.__setattr__(self, k, v)

    # ------------------------------------------------------------ interface
    @abc.abstractmethod
    def membership(self, x):
        """The membership ``mu(x)``, vectorized over ``x``, in plain floating point.

        For display (plots, tables) only: unlike :meth:`cut`, it is not outward rounded.

        Parameters
        ----------
        x : float or array_like

        Returns
        -------
        numpy.ndarray or numpy.float64
            Values in [0, 1], of the shape of ``x``.
        """

    @abc.abstractmethod
    def _cut(self, r: np.ndarray) -> IntervalArray:
        """The cuts at validated levels ``r`` (an array)."""

    def cut(self, r) -> IntervalArray:
        """The r-cut ``{x : mu(x) >= r}`` (eq. 10), enclosed with outward rounding.

        Parameters
        ----------
        r : float or array_like
            Levels in [0, 1], or in (0, 1] when :attr:`min_level` is None (an unbounded
            support). ``r = 0`` gives the closure of the support.

        Returns
        -------
        IntervalArray
            Of the shape of ``r``; each interval contains the exact cut (its hull for a
            union). It may be empty (``[nan, nan]``) for a fuzzy set that is not normal.

        Raises
        ------
        LevelError
            If a level lies outside the accepted range (or is nan).
        """
        r = _check_levels(r, self.min_level, f"{_short(self)}.cut")
        return self._cut(r)

    @property
    def min_level(self):
        """0.0 if :meth:`cut` accepts ``r = 0``; None if levels must be > 0.

        Levels must be > 0 exactly for sets whose 0-cut would be unbounded and carry no
        information (a gfn with a positive spread). Numbers whose cuts are constant
        (:func:`interval_fn`, :func:`from_cuts`) accept 0 even with infinite bounds.
        """
        return 0.0

    @property
    @abc.abstractmethod
    def support(self) -> IntervalArray:
        """The closure of ``{x : mu(x) > 0}`` (an enclosure of it for composite sets)."""

    @property
    def bounded(self) -> bool:
        """Whether the support is bounded."""
        s = self.support
        return bool(np.isfinite(s.lo) and np.isfinite(s.hi))

    # ------------------------------------------------------------ operators
    def __and__(self, other):
        if not isinstance(other, FuzzySet):
            return NotImplemented
        return intersection(self, other)

    def __or__(self, other):
        if not isinstance(other, FuzzySet):
            return NotImplemented
        return union(self, other)


class FuzzyNumber(FuzzySet):
    """A normal, convex fuzzy set of the real line whose cuts are closed intervals (eq. 6).

    Common interface of the families: :meth:`membership`, :meth:`cut`, :attr:`support`,
    :attr:`core`, :attr:`peak`, :attr:`bounded`, :attr:`min_level`, :attr:`params`.
    Instances are immutable, hashable, comparable with ``==`` (same family and parameters)
    and picklable.
    """

    __slots__ = ("_args",)
    _name = "?"

    @property
    def params(self) -> tuple:
        """The constructor's arguments, as floats."""
        return self._args

    @property
    def core(self) -> IntervalArray:
        """The 1-cut ``{x : mu(x) = 1}`` (enclosed)."""
        return self._cut(np.asarray(1.0))

    @property
    def peak(self) -> float:
        """The midpoint of the core, a float (for display and starting points)."""
        return float(iv.midpoint(self.core))

    @property
    def support(self) -> IntervalArray:
        return self._cut(np.asarray(0.0))

    def __repr__(self):
        return f"{self._name}({', '.join(_fmt(p) for p in self._args)})"

    def _key(self):
        return (type(self), self._args)

    def __eq__(self, other):
        if not isinstance(other, FuzzyNumber):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    def __reduce__(self):
        return (type(self), self._args)


# ---------------------------------------------------------------- families


class TrapezoidalFN(FuzzyNumber):
    """Trapezoidal fuzzy number ``trap(a, b, c, d)``: support [a, d], core [b, c].

    Parameters
    ----------
    a, b, c, d : float
        Finite, ``a <= b <= c <= d``; ``a == b`` or ``c == d`` is a vertical side.
    """

    __slots__ = ()
    _name = "trap"

    def __init__(self, a, b, c, d):
        who = "trap(a, b, c, d)"
        a, b, c, d = (_real(who, n, v) for n, v in zip("abcd", (a, b, c, d)))
        if not (a <= b <= c <= d):
            raise FuzzyNumberError(
                f"{who} needs a <= b <= c <= d, got a={_fmt(a)}, b={_fmt(b)}, c={_fmt(c)}, d={_fmt(d)}"
            )
        self._init(_args=(a, b, c, d))

    _family_cut = staticmethod(_linear_cut)

    def _cut(self, r):
        return _linear_cut(*self._args, r)

    def membership(self, x):
        return _linear_membership(*self._args, x)[()]


class TriangularFN(FuzzyNumber):
    """Triangular fuzzy number ``tfn(a, b, c)`` (eqs. 7-8): support [a, c], peak b.

    Its r-cut is ``[a + (b - a) r, c - (c - b) r]`` (eq. 11).

    Parameters
    ----------
    a, b, c : float
        Finite, ``a <= b <= c``; ``a == b`` or ``b == c`` is a vertical side.
    """

    __slots__ = ()
    _name = "tfn"

    def __init__(self, a, b, c):
        who = "tfn(a, b, c)"
        a, b, c = (_real(who, n, v) for n, v in zip("abc", (a, b, c)))
        if not (a <= b <= c):
            raise FuzzyNumberError(f"{who} needs a <= b <= c, got a={_fmt(a)}, b={_fmt(b)}, c={_fmt(c)}")
        self._init(_args=(a, b, c))

    @staticmethod
    def _family_cut(a, b, c, r):
        return _linear_cut(a, b, b, c, r)

    def _cut(self, r):
        a, b, c = self._args
        return _linear_cut(a, b, b, c, r)

    def membership(self, x):
        a, b, c = self._args
        return _linear_membership(a, b, b, c, x)[()]


class GaussianFN(FuzzyNumber):
    """Gaussian (bell-shaped) fuzzy number ``gfn(a, s1, s2)`` (eq. 9).

    ``mu(x) = exp(-(x - a)^2 / (2 s1^2))`` for ``x < a`` and
    ``exp(-(x - a)^2 / (2 s2^2))`` for ``x >= a``; its r-cut is
    ``[a - s1 sqrt(-2 ln r), a + s2 sqrt(-2 ln r)]`` (eq. 12).

    Parameters
    ----------
    a : float
        The peak (finite).
    s1, s2 : float
        Left and right spreads, finite and ``>= 0``; 0 is a vertical side. With a
        positive spread the support is unbounded and :meth:`cut` needs ``r > 0``.
    """

    __slots__ = ()
    _name = "gfn"

    def __init__(self, a, s1, s2):
        who = "gfn(a, s1, s2)"
        a, s1, s2 = (_real(who, n, v) for n, v in zip(("a", "s1", "s2"), (a, s1, s2)))
        if not (s1 >= 0 and s2 >= 0):
            raise FuzzyNumberError(f"{who} needs spreads s1 >= 0 and s2 >= 0, got s1={_fmt(s1)}, s2={_fmt(s2)}")
        self._init(_args=(a, s1, s2))

    _family_cut = staticmethod(_gauss_cut)

    def _cut(self, r):
        return _gauss_cut(*self._args, r)

    @property
    def min_level(self):
        _, s1, s2 = self._args
        return 0.0 if s1 == 0 and s2 == 0 else None

    def membership(self, x):
        a, s1, s2 = self._args
        x = _f64(x)
        with np.errstate(all="ignore"):  # overflow / 0-spread divisions give the right limits
            z = x - a
            s = np.where(z < 0, s1, s2)
            mu = np.exp(-0.5 * np.square(z / s))
            mu = np.where(z == 0, 1.0, mu)
        return mu[()]


class CrispFN(FuzzyNumber):
    """The crisp number ``crisp(v)`` as a fuzzy number: its cut is ``[v, v]`` at every level."""

    __slots__ = ()
    _name = "crisp"

    def __init__(self, v):
        v = _real("crisp(v)", "v", v)
        self._init(_args=(v,))

    @staticmethod
    def _family_cut(v, r):
        return _constant_cut(v, v, r)

    def _cut(self, r):
        return _constant_cut(self._args[0], self._args[0], r)

    def membership(self, x):
        return np.where(_f64(x) == self._args[0], 1.0, 0.0)[()]


class IntervalFN(FuzzyNumber):
    """The interval ``[lo, hi]`` as a fuzzy number ``interval_fn(lo, hi)``: the same cut at every level.

    Infinite bounds are allowed (a missing or one-sided measurement).
    """

    __slots__ = ()
    _name = "interval_fn"

    def __init__(self, lo, hi):
        who = "interval_fn(lo, hi)"
        lo = _real(who, "lo", lo, allow_inf=True)
        hi = _real(who, "hi", hi, allow_inf=True)
        if not (lo <= hi and lo < math.inf and hi > -math.inf):
            raise FuzzyNumberError(
                f"{who} needs lo <= hi, lo < inf and hi > -inf, got lo={_fmt(lo)}, hi={_fmt(hi)}"
            )
        self._init(_args=(lo, hi))

    _family_cut = staticmethod(_constant_cut)

    def _cut(self, r):
        return _constant_cut(*self._args, r)

    def membership(self, x):
        x = _f64(x)
        lo, hi = self._args
        return np.where((lo <= x) & (x <= hi), 1.0, 0.0)[()]


class CutsFN(FuzzyNumber):
    """A fuzzy number given by its r-cuts at a few levels: ``from_cuts(levels, lo, hi)``.

    Its membership is ``mu(x) = max{levels[k] : lo[k] <= x <= hi[k]}`` (0 if none), the
    staircase that the given cuts define. Its r-cut is accordingly the given cut of the
    smallest level ``>= r`` (the cut at ``levels[0]`` for ``r <= levels[0]``).

    This staircase lies *below* every fuzzy number whose cuts at ``levels`` are the
    given ones, so for ``r`` strictly between two levels :meth:`cut` is an *inner* reading
    of such a number. When the given cuts are outer enclosures of an unknown fuzzy number
    (contractor results), the guaranteed reading between levels is :meth:`outer_cut`.

    Parameters
    ----------
    levels : array_like, shape (L,)
        Strictly increasing, in (0, 1], the last equal to 1.
    lo, hi : array_like, shape (L,)
        Nested cuts: ``lo`` non-decreasing, ``hi`` non-increasing, ``lo <= hi``. Infinite
        bounds are allowed (``lo < inf``, ``hi > -inf``); nan is not.
    """

    __slots__ = ("_levels", "_lo", "_hi")
    _name = "from_cuts"

    def __init__(self, levels, lo, hi):
        who = "from_cuts(levels, lo, hi)"
        try:
            lv, lo, hi = (np.array(v, dtype=np.float64, ndmin=1) for v in (levels, lo, hi))
        except (TypeError, ValueError):
            raise FuzzyNumberError(f"{who} needs arrays of real numbers") from None
        if lv.ndim != 1 or lo.shape != lv.shape or hi.shape != lv.shape or lv.size == 0:
            raise FuzzyNumberError(
                f"{who} needs three 1-D arrays of one length >= 1, got shapes {lv.shape}, {lo.shape}, {hi.shape}"
            )

        def fail(reason, k):
            raise FuzzyNumberError(f"{who} needs {reason}, violated at index {k}")

        def first(mask):
            return int(np.flatnonzero(mask)[0])

        if not np.all(np.isfinite(lv)):
            fail("finite levels", first(~np.isfinite(lv)))
        if not (lv[0] > 0 and lv[-1] == 1):
            raise FuzzyNumberError(
                f"{who} needs levels in (0, 1] ending at 1, got levels[0]={_fmt(lv[0])}, levels[-1]={_fmt(lv[-1])}"
            )
        if lv.size > 1 and not np.all(lv[1:] > lv[:-1]):
            fail("strictly increasing levels", 1 + first(~(lv[1:] > lv[:-1])))
        if np.isnan(lo).any() or np.isnan(hi).any():
            fail("bounds that are not nan", first(np.isnan(lo) | np.isnan(hi)))
        ok = (lo <= hi) & (lo < np.inf) & (hi > -np.inf)
        if not ok.all():
            k = first(~ok)
            raise FuzzyNumberError(
                f"{who} needs non-empty cuts lo <= hi, got lo={_fmt(lo[k])} > hi={_fmt(hi[k])} at index {k}"
                if lo[k] > hi[k]
                else f"{who} needs lo < inf and hi > -inf, got [{_fmt(lo[k])}, {_fmt(hi[k])}] at index {k}"
            )
        if lv.size > 1:
            if not np.all(lo[1:] >= lo[:-1]):
                fail("nested cuts (lo non-decreasing with the level)", 1 + first(~(lo[1:] >= lo[:-1])))
            if not np.all(hi[1:] <= hi[:-1]):
                fail("nested cuts (hi non-increasing with the level)", 1 + first(~(hi[1:] <= hi[:-1])))
        for v in (lv, lo, hi):
            v.setflags(write=False)
        self._init(_levels=lv, _lo=lo, _hi=hi, _args=(tuple(lv.tolist()), tuple(lo.tolist()), tuple(hi.tolist())))

    @property
    def levels(self) -> np.ndarray:
        """The given levels (read-only)."""
        return self._levels

    @property
    def lo(self) -> np.ndarray:
        """The given lower bounds (read-only)."""
        return self._lo

    @property
    def hi(self) -> np.ndarray:
        """The given upper bounds (read-only)."""
        return self._hi

    def _cut(self, r):
        k = np.searchsorted(self._levels, r, side="left")  # first level >= r (r <= 1 = last)
        return IntervalArray(self._lo[k], self._hi[k])

    def outer_cut(self, r) -> IntervalArray:
        """The given cut of the largest level ``<= r``; the line for ``r < levels[0]``.

        If the given cuts enclose the cuts of an unknown fuzzy number at ``levels``, this
        encloses its r-cut for every r in [0, 1] (cuts shrink as r grows).
        """
        r = _check_levels(r, 0.0, f"{_short(self)}.outer_cut")
        k = np.searchsorted(self._levels, r, side="right") - 1
        kk = np.maximum(k, 0)
        lo = np.where(k >= 0, self._lo[kk], -np.inf)
        hi = np.where(k >= 0, self._hi[kk], np.inf)
        return IntervalArray(lo, hi)

    def membership(self, x):
        x = _f64(x)[..., None]
        inside = (self._lo <= x) & (x <= self._hi)
        return np.max(np.where(inside, self._levels, 0.0), axis=-1)[()]

    def __repr__(self):
        def lst(v):
            return "[" + ", ".join(_fmt(t) for t in v) + "]"

        return f"from_cuts({lst(self._levels)}, {lst(self._lo)}, {lst(self._hi)})"

    def __reduce__(self):
        return (type(self), (self._levels, self._lo, self._hi))


# ---------------------------------------------------------------- constructors


def tfn(a, b, c) -> TriangularFN:
    """Triangular fuzzy number (eqs. 7-8, 11): ``a <= b <= c``, peak ``b``.

    Examples
    --------
    >>> tfn(-1, 3, 5).cut(0.5).lo  # the lower bound of [-1 + 4 r, 5 - 2 r] at r = 0.5
    array(1.)
    """
    return TriangularFN(a, b, c)


def trap(a, b, c, d) -> TrapezoidalFN:
    """Trapezoidal fuzzy number: ``a <= b <= c <= d``, support [a, d], core [b, c]."""
    return TrapezoidalFN(a, b, c, d)


def gfn(a, s1, s2) -> GaussianFN:
    """Gaussian fuzzy number (eqs. 9, 12): peak ``a``, left and right spreads ``s1, s2 >= 0``."""
    return GaussianFN(a, s1, s2)


def crisp(v) -> CrispFN:
    """The crisp number ``v``: cut ``[v, v]`` at every level."""
    return CrispFN(v)


def interval_fn(lo, hi) -> IntervalFN:
    """The interval ``[lo, hi]`` at every level; infinite bounds allowed."""
    return IntervalFN(lo, hi)


def from_cuts(levels, lo, hi) -> CutsFN:
    """A fuzzy number from nested cuts ``[lo[k], hi[k]]`` at increasing ``levels`` ending at 1.

    See :class:`CutsFN`.
    """
    return CutsFN(levels, lo, hi)


# ---------------------------------------------------------------- operations


class _FuzzyPair(FuzzySet):
    """A set built from two operands, with one membership combiner and one cut combiner."""

    __slots__ = ("_a", "_b")
    _name = ""

    def __init__(self, a: FuzzySet, b: FuzzySet):
        self._init(_a=a, _b=b)

    @property
    def operands(self):
        return (self._a, self._b)

    def __repr__(self):
        return f"{self._name}({self._a!r}, {self._b!r})"

    def __reduce__(self):
        return (type(self), (self._a, self._b))


class FuzzyIntersection(_FuzzyPair):
    """``A ∩ B`` (eq. 14): membership ``min(mu_A, mu_B)``; r-cut ``A_r ∩ B_r``.

    Generally not normal: high cuts may be empty. Its cuts are the intersections of the
    operands' enclosures, hence enclosures of the exact cuts (for ``r = 0``, of the closure
    of its support).
    """

    __slots__ = ()
    _name = "intersection"

    def membership(self, x):
        return np.minimum(self._a.membership(x), self._b.membership(x))[()]

    def _cut(self, r):
        return iv.intersect(self._a._cut(r), self._b._cut(r))

    @property
    def min_level(self):
        # The 0-cut is bounded as soon as one operand's is: accept 0 if either accepts it.
        return 0.0 if (self._a.min_level == 0.0 or self._b.min_level == 0.0) else None

    @property
    def support(self):
        return iv.intersect(self._a.support, self._b.support)


class FuzzyUnion(_FuzzyPair):
    """``A ∪ B`` (eq. 16): membership ``max(mu_A, mu_B)``.

    Its r-cut ``A_r ∪ B_r`` is a union of two intervals, not always an interval:
    :meth:`cut` returns the hull, an outer approximation.
    """

    __slots__ = ()
    _name = "union"

    def membership(self, x):
        return np.maximum(self._a.membership(x), self._b.membership(x))[()]

    def _cut(self, r):
        return iv.hull(self._a._cut(r), self._b._cut(r))

    @property
    def min_level(self):
        return 0.0 if (self._a.min_level == 0.0 and self._b.min_level == 0.0) else None

    @property
    def support(self):
        return iv.hull(self._a.support, self._b.support)


def _need_set(f, *sets):
    for s in sets:
        if not isinstance(s, FuzzySet):
            raise TypeError(f"{f} needs fuzzy sets, got {s!r}")


def intersection(a: FuzzySet, b: FuzzySet) -> FuzzyIntersection:
    """Fuzzy intersection (eq. 14); also ``a & b``.

    Returns
    -------
    FuzzyIntersection
        A fuzzy set (generally not normal) with ``membership`` = min and ``cut`` = the
        intersection of the cuts (possibly empty ``[nan, nan]``).
    """
    _need_set("intersection", a, b)
    return FuzzyIntersection(a, b)


def union(a: FuzzySet, b: FuzzySet) -> FuzzyUnion:
    """Fuzzy union (eq. 16); also ``a | b``. Its ``cut`` is the hull of the cuts (outer)."""
    _need_set("union", a, b)
    return FuzzyUnion(a, b)


def _two_set_levels(a, b, levels, who):
    if levels is None:
        return INCLUSION_LEVELS
    lv = _check_levels(levels, a.min_level, f"{who}: {_short(a)}")
    return _check_levels(lv, b.min_level, f"{who}: {_short(b)}")


def is_included(a: FuzzySet, b: FuzzySet, levels=None) -> bool:
    """Whether ``A ⊆ B`` (eq. 18: ``mu_A <= mu_B`` everywhere), tested on cuts.

    ``A ⊆ B`` iff ``A_r ⊆ B_r`` for every level r. This checks it at the given levels only
    (a necessary condition), on the computed outward-rounded enclosures: a bound of
    ``A_r`` that touches the matching bound of ``B_r`` is decided within the rounding
    (a few ulps), so read the answer as a numerical check, not a proof.

    Parameters
    ----------
    a, b : FuzzySet
    levels : array_like, optional
        The levels checked; default :data:`INCLUSION_LEVELS` (``k / 256``, k = 1..256).

    Returns
    -------
    bool
    """
    _need_set("is_included", a, b)
    lv = _two_set_levels(a, b, levels, "is_included")
    return bool(np.all(iv.is_subset(a._cut(lv), b._cut(lv))))


#: Alias of :func:`is_included`, ``is_subset(A, B)`` is ``A ⊆ B`` as in :func:`fuzzloc.intervals.is_subset`.
is_subset = is_included


def includes(a: FuzzySet, b: FuzzySet, levels=None) -> bool:
    """Whether ``A`` includes ``B``, i.e. ``B ⊆ A``: ``is_included(b, a, levels)``.

    Mind the order: ``includes(tfn(-1, 3, 5), tfn(1, 3, 4))`` is True.
    """
    _need_set("includes", a, b)
    return is_included(b, a, levels)


def hypograph(a: FuzzySet, x, y):
    """Membership of points in the hypograph ``{(x, y) : 0 < y < mu_A(x)}`` (eq. 5).

    Vectorized: ``x`` and ``y`` broadcast together. Uses the plain-float membership
    (display only).

    Returns
    -------
    numpy.ndarray of bool
    """
    y = _f64(y)
    return ((0 < y) & (y < a.membership(x)))[()]


def hypograph_polygon(a: FuzzySet, levels=None):
    """Vertices of the region under the membership, built from cuts, for plotting.

    The polygon goes up the lower cut bounds and down the upper ones, from
    ``(lo_0, 0)`` to ``(hi_0, 0)`` where ``[lo_0, hi_0]`` is the cut at the lowest level
    (for a gfn the tails below that level are cut off). Levels whose cut is empty are
    dropped; a union's hull fills the gap between its two parts.

    Parameters
    ----------
    a : FuzzySet
    levels : array_like, optional
        Default 101 levels ``0, 0.01, ..., 1``, without 0 if ``a.min_level`` is None.

    Returns
    -------
    xs, ys : numpy.ndarray
        The vertices (unclosed), e.g. for ``matplotlib.pyplot.fill(xs, ys)``. Empty if
        every cut is empty.
    """
    if levels is None:
        levels = np.linspace(0.0, 1.0, 101)
        if a.min_level is None:
            levels = levels[1:]
    lv = np.unique(_check_levels(levels, a.min_level, f"hypograph_polygon: {_short(a)}").ravel())
    c = a._cut(lv)
    keep = ~c.is_empty()
    lv, lo, hi = lv[keep], c.lo[keep], c.hi[keep]
    if lv.size == 0:
        return np.empty(0), np.empty(0)
    xs = np.concatenate([lo, hi[::-1]])
    ys = np.concatenate([lv, lv[::-1]])
    if lv[0] > 0:  # drop the sides down to the axis
        xs = np.concatenate([[lo[0]], xs, [hi[0]]])
        ys = np.concatenate([[0.0], ys, [0.0]])
    return xs, ys


# ---------------------------------------------------------------- fuzzy arrays


def _check_array_levels(levels, who="FuzzyArray") -> np.ndarray:
    try:
        lv = np.array(levels, dtype=np.float64, ndmin=1)
    except (TypeError, ValueError):
        raise FuzzyNumberError(f"{who}: levels must be real numbers, got {levels!r}") from None
    if lv.ndim != 1 or lv.size == 0:
        raise FuzzyNumberError(f"{who}: levels must be a non-empty 1-D array, got shape {lv.shape}")
    with np.errstate(invalid="ignore"):
        ok = (lv >= 0) & (lv <= 1)
    if not ok.all():
        raise FuzzyNumberError(f"{who}: levels must lie in [0, 1], got {_fmt(lv[~ok][0])}")
    if lv.size > 1 and not np.all(lv[1:] > lv[:-1]):
        k = 1 + int(np.flatnonzero(~(lv[1:] > lv[:-1]))[0])
        raise FuzzyNumberError(
            f"{who}: levels must be strictly increasing, got levels[{k - 1}]={_fmt(lv[k - 1])}, levels[{k}]={_fmt(lv[k])}"
        )
    lv.setflags(write=False)
    return lv


class FuzzyArray:
    """An array of fuzzy numbers stored as their r-cuts at a common grid of levels.

    Parameters
    ----------
    levels : array_like, shape (L,)
        Strictly increasing, in [0, 1].
    cuts : IntervalArray, shape (L, *shape)
        ``cuts[l]`` is the array of the entries' cuts at ``levels[l]``. Entries may be
        empty and need not be nested (see :meth:`is_nested`, :meth:`repair_nested`).

    Notes
    -----
    ``cuts`` is not copied; treat a FuzzyArray as immutable.
    """

    __slots__ = ("_levels", "_cuts")

    def __init__(self, levels, cuts):
        lv = _check_array_levels(levels)
        if not isinstance(cuts, IntervalArray):
            raise FuzzyNumberError(f"FuzzyArray: cuts must be an IntervalArray, got {type(cuts).__name__}")
        if cuts.ndim < 1 or cuts.shape[0] != lv.size:
            raise FuzzyNumberError(
                f"FuzzyArray: cuts must have shape (L, ...) with L = {lv.size} levels, got {cuts.shape}"
            )
        self._levels = lv
        self._cuts = cuts

    @classmethod
    def _make(cls, levels, cuts):
        obj = cls.__new__(cls)
        obj._levels = levels
        obj._cuts = cuts
        return obj

    # ------------------------------------------------------------ constructors
    @classmethod
    def from_numbers(cls, numbers, levels, missing=None) -> "FuzzyArray":
        """The cuts of an array of fuzzy numbers at ``levels``.

        Parameters
        ----------
        numbers : nested list or object array of FuzzySet or None
            ``None`` marks a missing entry.
        levels : array_like, shape (L,)
            Strictly increasing in [0, 1]; must be > 0 if some entry has an unbounded
            support (``min_level`` None).
        missing : IntervalArray, optional
            The cut of a missing entry, broadcastable to (L,); default ``[-inf, inf]``.

        Returns
        -------
        FuzzyArray
        """
        lv = _check_array_levels(levels, "FuzzyArray.from_numbers")
        L = lv.size
        try:
            arr = np.array(numbers, dtype=object)
        except ValueError as e:  # ragged nesting
            raise FuzzyNumberError(f"FuzzyArray.from_numbers: numbers must be a regular nested list ({e})") from None
        shape = arr.shape
        flat = arr.reshape(-1)
        n = flat.size
        lo = np.empty((L, n))
        hi = np.empty((L, n))
        m = iv.entire() if missing is None else iv.as_interval(missing)
        try:
            m = m.broadcast_to((L,))
        except ValueError:
            raise FuzzyNumberError(f"FuzzyArray.from_numbers: missing must broadcast to ({L},), got {m.shape}") from None

        def where(i):
            return tuple(int(t) for t in np.unravel_index(i, shape)) if shape else ()

        groups: dict[type, list[int]] = {}
        # Missing entries all at once (a sparse group's matrices are mostly missing).
        absent = np.fromiter((item is None for item in flat), dtype=bool, count=n)
        lo[:, absent] = m.lo[:, None]
        hi[:, absent] = m.hi[:, None]
        for i in np.flatnonzero(~absent).tolist():
            item = flat[i]
            if isinstance(item, (list, tuple, np.ndarray)):  # numpy keeps ragged nesting as objects
                raise FuzzyNumberError("FuzzyArray.from_numbers: numbers must be a regular nested list (ragged)")
            if not isinstance(item, FuzzySet):
                raise FuzzyNumberError(
                    f"FuzzyArray.from_numbers: entry {where(i)} is {_short(item)}, not a fuzzy number or None"
                )
            if item.min_level is None and lv[0] <= 0:
                raise FuzzyNumberError(
                    f"FuzzyArray.from_numbers: entry {where(i)} is {_short(item)}, whose support is unbounded: "
                    f"levels must be > 0, got levels[0]={_fmt(lv[0])}"
                )
            if isinstance(item, FuzzyNumber) and "_family_cut" in vars(type(item)):
                groups.setdefault(type(item), []).append(i)
            else:
                c = item._cut(lv)
                lo[:, i], hi[:, i] = c.lo, c.hi
        # One vectorized call per family: parameters as columns against the levels as rows.
        for kind, idx in groups.items():
            params = np.array([flat[i].params for i in idx], dtype=np.float64)
            c = kind._family_cut(*params.T, lv[:, None])
            lo[:, idx], hi[:, idx] = c.lo, c.hi
        return cls._make(lv, IntervalArray._own(lo.reshape((L,) + shape), hi.reshape((L,) + shape)))

    @classmethod
    def crisp(cls, values, levels) -> "FuzzyArray":
        """Crisp entries: the cut ``[v, v]`` at every level.

        Parameters
        ----------
        values : array_like of finite floats
        levels : array_like, shape (L,)
        """
        lv = _check_array_levels(levels, "FuzzyArray.crisp")
        v = _f64(values)
        if not np.all(np.isfinite(v)):
            raise FuzzyNumberError("FuzzyArray.crisp needs finite values")
        b = np.broadcast_to(v, (lv.size,) + v.shape).copy()
        return cls._make(lv, IntervalArray(b, b))

    # ------------------------------------------------------------ array protocol
    @property
    def levels(self) -> np.ndarray:
        """The levels, shape (L,), read-only."""
        return self._levels

    @property
    def cuts(self) -> IntervalArray:
        """The cuts, shape (L, *shape)."""
        return self._cuts

    @property
    def L(self) -> int:
        """The number of levels."""
        return self._levels.size

    @property
    def shape(self) -> tuple:
        """The shape of the entries (without the level axis)."""
        return self._cuts.shape[1:]

    @property
    def ndim(self) -> int:
        return len(self.shape)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))

    def __getitem__(self, index) -> "FuzzyArray":
        """Index the entry axes (numpy rules); the level axis is kept."""
        if not isinstance(index, tuple):
            index = (index,)
        return FuzzyArray._make(self._levels, self._cuts[(slice(None),) + index])

    def __repr__(self):
        return f"FuzzyArray(L={self.L}, shape={self.shape})"

    # ------------------------------------------------------------ fuzzy views
    def membership(self, x):
        """Membership reconstructed from the cuts: ``max{levels[l] : x in cut_l}``, 0 if none.

        Parameters
        ----------
        x : array_like
            Broadcastable with the entry shape.

        Returns
        -------
        numpy.ndarray
            Of the broadcast shape of ``x`` and the entries.
        """
        x = _f64(x)
        target = np.broadcast_shapes(x.shape, self.shape)
        pad = (1,) * (len(target) - self.ndim)  # align the entry axes to the right
        c = self._cuts.reshape((self.L,) + pad + self.shape)
        inside = iv.contains(c, x[None, ...])
        lv = self._levels.reshape((self.L,) + (1,) * len(target))
        return np.max(np.where(inside, lv, 0.0), axis=0)

    def is_nested(self) -> np.ndarray:
        """Per entry, whether each cut lies inside the cut at every lower level.

        Empty cuts count as nested inside anything. Returns a bool array of the entry shape.
        """
        if self.L == 1:
            return np.ones(self.shape, dtype=bool)
        # Inclusion is transitive, so consecutive levels suffice.
        return np.all(iv.is_subset(self._cuts[1:], self._cuts[:-1]), axis=0)

    def repair_nested(self) -> "FuzzyArray":
        """Nested cuts: the cut at level l becomes the intersection of the cuts at levels <= l.

        Guaranteed: if every input cut at every level <= l contains a value, the repaired
        cut at l contains it. Cuts that enclose the nested cuts of a true fuzzy number
        therefore still enclose them after the repair. An empty cut empties all the
        cuts above it.
        """
        # nan (empty) propagates through maximum / minimum, hence upward through the levels.
        lo = np.maximum.accumulate(self._cuts.lo, axis=0)
        hi = np.minimum.accumulate(self._cuts.hi, axis=0)
        return FuzzyArray._make(self._levels, IntervalArray._own(lo, hi))  # lo > hi becomes empty

    def number(self, index) -> CutsFN:
        """The entry at ``index`` as a :class:`CutsFN` (level 0, if present, is dropped).

        Raises
        ------
        FuzzyNumberError
            If ``index`` does not select one entry, or its cuts do not make a fuzzy number
            (levels not ending at 1, an empty or non-nested cut: see :meth:`repair_nested`).
        """
        sub = self[index]
        if sub.shape != ():
            raise FuzzyNumberError(f"FuzzyArray.number: index {index!r} selects shape {sub.shape}, not one entry")
        lv, lo, hi = self._levels, sub.cuts.lo, sub.cuts.hi
        if lv[0] == 0:  # a level-0 cut adds nothing to max{level : x in cut}
            lv, lo, hi = lv[1:], lo[1:], hi[1:]
        if lv.size == 0:
            raise FuzzyNumberError("FuzzyArray.number: no level > 0")
        if np.isnan(lo).any():
            k = int(np.flatnonzero(np.isnan(lo))[0])
            raise FuzzyNumberError(f"FuzzyArray.number: entry {index!r} has an empty cut at level {_fmt(lv[k])}")
        try:
            return CutsFN(lv, lo, hi)
        except FuzzyNumberError as e:
            raise FuzzyNumberError(f"FuzzyArray.number: entry {index!r}: {e}") from None
