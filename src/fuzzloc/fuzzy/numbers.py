"""The fuzzy number families (the paper's eqs. 6-9, 11-12) and their constructors.

Each family is a frozen dataclass of its parameters with one cut method,
``family_cut(*params, r)``: the enclosures of the r-cuts of a whole array of numbers of the
family at once (parameters as arrays, broadcast with the levels), in the outward-rounded
arithmetic of :mod:`fuzzloc.intervals`. A number's own :meth:`~FuzzySet.cut` is that
method on its parameters; :class:`~fuzzloc.fuzzy.FuzzyArray` and
:class:`~fuzzloc.entries.FuzzyEntries` call it on columns of parameters, hence the same
cuts bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import intervals as iv
from ..arguments import not_numbers
from ..intervals import IntervalArray
from .levels import FuzzyNumberError, check_cut_levels, fmt, points, real, short
from .ops import FuzzySet

__all__ = [
    "FuzzyNumber",
    "TriangularFN",
    "TrapezoidalFN",
    "GaussianFN",
    "CrispFN",
    "IntervalFN",
    "CutsFN",
    "tfn",
    "trap",
    "gfn",
    "crisp",
    "interval_fn",
    "from_cuts",
]


def _point(v) -> IntervalArray:
    """``[v, v]`` (a copy of ``v``'s doubles; an infinite ``v`` is empty, as in the constructor)."""
    v = np.array(v, dtype=np.float64, order="C")
    return IntervalArray.wrap(v, v.copy())


def _stacked(x, y, shape) -> np.ndarray:
    """``[x, y]``, each broadcast to ``shape``: one contiguous ``(2, *shape)`` operand, so that two
    interval operations of the same kind are one kernel call (elementwise: the same doubles)."""
    out = np.empty((2,) + shape)
    out[0] = x
    out[1] = y
    return out


def _points(x, y, shape) -> IntervalArray:
    """The point intervals ``[v, v]`` of :func:`_stacked` ``(x, y)``, empty where ``v`` is not
    finite (as :func:`_point`); both bounds one array, which the kernels only read."""
    v = _stacked(x, y, shape)
    finite = np.isfinite(v)
    if not finite.all():
        v[~finite] = np.nan
    return IntervalArray.wrap(v, v, check=False)


def _sum_bounds(p, q, x, signs, shape):
    """``(p ± x[0]).lo`` and ``(q ± x[1]).hi`` (``signs``: +1 or -1 each) in one interval sum:
    ``p - x`` is ``p + (-x)``, the same doubles (IEEE 754 defines subtraction so, in every
    rounding direction)."""
    lo = np.empty((2,) + shape)
    hi = np.empty((2,) + shape)
    for k, sign in enumerate(signs):
        if sign > 0:
            lo[k], hi[k] = x.lo[k], x.hi[k]
        else:  # slices: an out= array even for one interval
            np.negative(x.hi[k:k + 1], out=lo[k:k + 1])
            np.negative(x.lo[k:k + 1], out=hi[k:k + 1])
    s = _points(p, q, shape) + IntervalArray.wrap(lo, hi, check=False)
    return s.lo[0], s.hi[1]


def _linear_cut(a, b, c, d, r) -> IntervalArray:
    """Enclosure of ``[a + (b - a) r, d - (d - c) r]`` (a trapezoid; a tfn has b == c).

    Both bounds in three stacked interval operations: ``b - a`` with ``d - c``, their products
    with ``r``, then the sums (see :func:`_sums`).
    """
    a, b, c, d, r = (np.asarray(v, dtype=np.float64) for v in (a, b, c, d, r))
    shape = np.broadcast(a, b, c, d, r).shape
    w = _points(b, d, shape) - _points(a, c, shape)
    lo, hi = _sum_bounds(a, d, w * _points(r, r, shape), (1, -1), shape)
    # The exact bounds lie in [a, d]: clipping keeps the enclosure and stays in the support.
    lo = np.maximum(lo, a)
    hi = np.minimum(hi, d)
    # r = 0 and r = 1 give exact cuts: the support and the core, with no rounding at all.
    lo = np.where(r == 0, a, np.where(r == 1, b, lo))
    hi = np.where(r == 0, d, np.where(r == 1, c, hi))
    return IntervalArray.wrap(lo, hi)


def _linear_membership(a, b, c, d, x):
    """Plain-float trapezoid membership (eqs. 7-8), 1 on a vertical side's foot."""
    x = points(x)
    with np.errstate(all="ignore"):
        left = (x - a) / (b - a) if b > a else np.ones_like(x)
        right = (d - x) / (d - c) if d > c else np.ones_like(x)
        mu = np.clip(np.minimum(left, right), 0.0, 1.0)
        mu = np.where((x < a) | (x > d), 0.0, mu)
    return mu


def _constant_cut(lo, hi, r) -> IntervalArray:
    lo, hi, r = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (lo, hi, r)))
    return IntervalArray(lo.copy(), hi.copy())


def _set_fields(obj, **fields):
    """Set the (checked) fields of a frozen dataclass, in its ``__post_init__``."""
    for k, v in fields.items():
        object.__setattr__(obj, k, v)


class FuzzyNumber(FuzzySet):
    """A normal, convex fuzzy set of the real line whose cuts are closed intervals (eq. 6).

    Common interface of the families: :meth:`membership`, :meth:`cut`, :attr:`support`,
    :attr:`core`, :attr:`peak`, :attr:`bounded`, :attr:`min_level`, :attr:`params`.
    Instances are frozen dataclasses: immutable, hashable, comparable with ``==`` (same
    family and parameters) and picklable.
    """

    _name: ClassVar[str] = "?"
    #: the family's vectorized cut ``family_cut(*params, r)`` (see the module docstring)
    family_cut: ClassVar = None
    #: optionally, the same cuts of a table of numbers ``table_cut(params, levels)``: parameters
    #: ``(M, >= arity)`` as rows, levels ``(L,)``, cuts ``(L, M)``; None where ``family_cut`` serves
    table_cut: ClassVar = None
    #: whether the parameters may be infinite
    _allow_inf: ClassVar[bool] = False

    def __post_init__(self):
        # Every parameter a float (or the error naming it), then the family's own rule.
        names = self.__match_args__
        who = f"{self._name}({', '.join(names)})"
        values = [real(who, n, getattr(self, n), self._allow_inf) for n in names]
        _set_fields(self, **dict(zip(names, values)))
        broken = self._broken(*values)
        if broken:
            raise FuzzyNumberError(f"{who} needs {broken}")

    @staticmethod
    def _broken(*params) -> str | None:
        """What the parameters (floats) break of the family's rule, or None."""
        return None

    @property
    def params(self) -> tuple:
        """The constructor's arguments, as floats."""
        return tuple(getattr(self, name) for name in self.__match_args__)  # the dataclass fields

    def _cut(self, r):
        return self.family_cut(*self.params, r)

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
        return f"{self._name}({', '.join(fmt(p) for p in self.params)})"

    def __reduce__(self):
        return (type(self), self.params)


@dataclass(frozen=True, repr=False)
class TrapezoidalFN(FuzzyNumber):
    """Trapezoidal fuzzy number ``trap(a, b, c, d)``: support [a, d], core [b, c].

    Parameters
    ----------
    a, b, c, d : float
        Finite, ``a <= b <= c <= d``; ``a == b`` or ``c == d`` is a vertical side.
    """

    a: float
    b: float
    c: float
    d: float
    _name: ClassVar[str] = "trap"
    family_cut: ClassVar = staticmethod(_linear_cut)

    @staticmethod
    def _broken(a, b, c, d):
        return None if a <= b <= c <= d else f"a <= b <= c <= d, got a={fmt(a)}, b={fmt(b)}, c={fmt(c)}, d={fmt(d)}"

    def membership(self, x):
        return _linear_membership(self.a, self.b, self.c, self.d, x)[()]


def _triangle_cut(a, b, c, r) -> IntervalArray:
    return _linear_cut(a, b, b, c, r)


@dataclass(frozen=True, repr=False)
class TriangularFN(FuzzyNumber):
    """Triangular fuzzy number ``tfn(a, b, c)`` (eqs. 7-8): support [a, c], peak b.

    Its r-cut is ``[a + (b - a) r, c - (c - b) r]`` (eq. 11).

    Parameters
    ----------
    a, b, c : float
        Finite, ``a <= b <= c``; ``a == b`` or ``b == c`` is a vertical side.
    """

    a: float
    b: float
    c: float
    _name: ClassVar[str] = "tfn"
    family_cut: ClassVar = staticmethod(_triangle_cut)

    @staticmethod
    def _broken(a, b, c):
        return None if a <= b <= c else f"a <= b <= c, got a={fmt(a)}, b={fmt(b)}, c={fmt(c)}"

    def membership(self, x):
        return _linear_membership(self.a, self.b, self.b, self.c, x)[()]


def _gauss_cut(a, s1, s2, r) -> IntervalArray:
    """Enclosure of ``[a - s1 t, a + s2 t]`` with ``t = sqrt(-2 ln r)`` (eq. 12).

    ``r = 0`` gives the support (a half-line or the line where a spread is positive). A table
    of numbers (1-D parameters) at a column of levels is cut by one compiled call giving the
    doubles of the interval expression (:mod:`fuzzloc.fuzzy.gauss_kernel`), where it applies;
    anything else by the expression itself (:func:`_gauss_expression`).
    """
    r = np.asarray(r, dtype=np.float64)
    a, s1, s2 = (np.asarray(v, dtype=np.float64) for v in (a, s1, s2))
    if r.ndim == 2 and r.shape[1] == 1 and a.ndim == 1 and a.shape == s1.shape == s2.shape:
        from .gauss_kernel import gauss_cuts  # numba, imported on the first table cut: `import fuzzloc` stays light

        t = _gauss_factor(r, r.shape)
        cuts = gauss_cuts(a, s1, s2, r[:, 0], t.hi[0, :, 0], iv.backend_name())
        if cuts is not None:
            return IntervalArray.wrap(*cuts, check=False)  # canonical, as the expression's
    return _gauss_expression(a, s1, s2, r)


def _gauss_table_cut(params, levels) -> IntervalArray:
    """:func:`_gauss_cut` of the numbers ``gfn(*params[m, :3])`` (a table ``(M, >= 3)``) at the
    ``levels`` ``(L,)``: ``(L, M)``, the same doubles, with no column of the table copied."""
    from .gauss_kernel import gauss_table_cuts  # numba, imported on the first table cut

    r = np.asarray(levels, dtype=np.float64).reshape(-1, 1)
    cuts = gauss_table_cuts(params, r[:, 0], gauss_factor_bounds(r), iv.backend_name())
    if cuts is not None:
        return IntervalArray.wrap(*cuts, check=False)  # canonical, as the expression's
    return _gauss_expression(*(np.asarray(params[:, k], dtype=np.float64) for k in range(3)), r)


def gauss_factor_bounds(levels) -> np.ndarray:
    """The upper bounds of the factor ``sqrt(-2 ln r)`` of the cuts of ``gfn`` at the ``levels``, ``(L,)``,
    as the interval backend in use encloses them: what the compiled table cuts take
    (:mod:`fuzzloc.fuzzy.gauss_kernel`); read-only."""
    r = np.asarray(levels, dtype=np.float64).reshape(-1, 1)
    return _gauss_factor(r, r.shape).hi[0, :, 0]


def _gauss_expression(a, s1, s2, r) -> IntervalArray:
    """:func:`_gauss_cut` by its interval expression, both bounds in two stacked interval
    operations: ``s1 t`` with ``s2 t``, then the sums."""
    shape = np.broadcast(a, s1, s2, r).shape
    st = _points(s1, s2, shape) * _gauss_factor(r, shape)
    lo, hi = _sum_bounds(a, a, st, (-1, 1), shape)
    lo = np.minimum(lo, a)
    hi = np.maximum(hi, a)
    positive = r > 0
    if not positive.all():  # r = 0: the support
        lo, hi = np.where(positive, lo, -np.inf), np.where(positive, hi, np.inf)
    # A zero spread is a vertical side, and r = 1 the core {a}: exact, with no rounding.
    core = r == 1
    lo = np.where((s1 == 0) | core, a, lo)
    hi = np.where((s2 == 0) | core, a, hi)
    return IntervalArray.wrap(lo, hi)


def _gauss_factor(r: np.ndarray, shape: tuple) -> IntervalArray:
    """``sqrt(-2 ln r)`` enclosed, twice, as the ``(2, *shape)`` operand of :func:`_gauss_cut`
    (computed on the levels' own shape, then broadcast: elementwise, hence the same enclosure as on
    the broadcast shape); 0 where ``r <= 0`` (unused there). Read-only.

    Remembered, when small, for the last few level grids, shapes and backends: a solver cuts the
    entries of its matrices at the same levels, call after call.
    """
    key = (iv.backend_name(), r.shape, r.tobytes(), shape)
    t = _GAUSS_FACTORS.pop(key, None)
    if t is None:
        t = iv.sqrt(-2.0 * iv.log(_point(np.where(r > 0, r, 1.0))))
        t = IntervalArray.wrap(_stacked(t.lo, t.lo, shape), _stacked(t.hi, t.hi, shape), check=False)
        t.lo.setflags(write=False)
        t.hi.setflags(write=False)
    if t.lo.size <= _GAUSS_FACTOR_CACHED_SIZE:
        _GAUSS_FACTORS[key] = t  # the most recent last
        while len(_GAUSS_FACTORS) > 16:
            del _GAUSS_FACTORS[next(iter(_GAUSS_FACTORS))]
    return t


#: the largest factor arrays remembered (bounds per array): larger ones cost little to rebuild
_GAUSS_FACTOR_CACHED_SIZE = 1 << 14
_GAUSS_FACTORS: dict = {}


@dataclass(frozen=True, repr=False)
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

    a: float
    s1: float
    s2: float
    _name: ClassVar[str] = "gfn"
    family_cut: ClassVar = staticmethod(_gauss_cut)
    table_cut: ClassVar = staticmethod(_gauss_table_cut)

    @staticmethod
    def _broken(a, s1, s2):
        return None if s1 >= 0 and s2 >= 0 else f"spreads s1 >= 0 and s2 >= 0, got s1={fmt(s1)}, s2={fmt(s2)}"

    @property
    def min_level(self):
        return 0.0 if self.s1 == 0 and self.s2 == 0 else None

    def membership(self, x):
        x = points(x)
        with np.errstate(all="ignore"):  # overflow / 0-spread divisions give the right limits
            z = x - self.a
            s = np.where(z < 0, self.s1, self.s2)
            mu = np.exp(-0.5 * np.square(z / s))
            mu = np.where(z == 0, 1.0, mu)
        return mu[()]


def _crisp_cut(v, r) -> IntervalArray:
    return _constant_cut(v, v, r)


@dataclass(frozen=True, repr=False)
class CrispFN(FuzzyNumber):
    """The crisp number ``crisp(v)`` as a fuzzy number: its cut is ``[v, v]`` at every level."""

    v: float
    _name: ClassVar[str] = "crisp"
    family_cut: ClassVar = staticmethod(_crisp_cut)

    def membership(self, x):
        return np.where(points(x) == self.v, 1.0, 0.0)[()]


@dataclass(frozen=True, repr=False)
class IntervalFN(FuzzyNumber):
    """The interval ``[lo, hi]`` as a fuzzy number ``interval_fn(lo, hi)``: the same cut at every level.

    Infinite bounds are allowed (a missing or one-sided measurement).
    """

    lo: float
    hi: float
    _name: ClassVar[str] = "interval_fn"
    family_cut: ClassVar = staticmethod(_constant_cut)
    _allow_inf: ClassVar[bool] = True

    @staticmethod
    def _broken(lo, hi):
        if lo <= hi and lo < math.inf and hi > -math.inf:
            return None
        return f"lo <= hi, lo < inf and hi > -inf, got lo={fmt(lo)}, hi={fmt(hi)}"

    def membership(self, x):
        x = points(x)
        return np.where((self.lo <= x) & (x <= self.hi), 1.0, 0.0)[()]


@dataclass(frozen=True, repr=False, eq=False)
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
        bounds are allowed (``lo < inf``, ``hi > -inf``); nan is not. Kept read-only.
    """

    levels: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    _name: ClassVar[str] = "from_cuts"

    def __post_init__(self):
        lv, lo, hi = _checked_cuts(self.levels, self.lo, self.hi)
        for v in (lv, lo, hi):
            v.setflags(write=False)
        _set_fields(self, levels=lv, lo=lo, hi=hi)

    @property
    def params(self) -> tuple:
        """The levels and the bounds, as tuples of floats."""
        return tuple(self.levels.tolist()), tuple(self.lo.tolist()), tuple(self.hi.tolist())

    def __eq__(self, other):
        return isinstance(other, CutsFN) and self.params == other.params

    def __hash__(self):
        return hash((CutsFN, self.params))

    def _cut(self, r):
        k = np.searchsorted(self.levels, r, side="left")  # first level >= r (r <= 1 = last)
        return IntervalArray(self.lo[k], self.hi[k])

    def outer_cut(self, r) -> IntervalArray:
        """The given cut of the largest level ``<= r``; the line for ``r < levels[0]``.

        If the given cuts enclose the cuts of an unknown fuzzy number at ``levels``, this
        encloses its r-cut for every r in [0, 1] (cuts shrink as r grows).
        """
        r = check_cut_levels(r, 0.0, f"{short(self)}.outer_cut")
        k = np.searchsorted(self.levels, r, side="right") - 1
        kk = np.maximum(k, 0)
        return IntervalArray(np.where(k >= 0, self.lo[kk], -np.inf), np.where(k >= 0, self.hi[kk], np.inf))

    def membership(self, x):
        x = points(x)[..., None]
        inside = (self.lo <= x) & (x <= self.hi)
        return np.max(np.where(inside, self.levels, 0.0), axis=-1)[()]

    def __repr__(self):
        return f"from_cuts({', '.join('[' + ', '.join(fmt(t) for t in v) + ']' for v in (self.levels, self.lo, self.hi))})"


def _checked_cuts(levels, lo, hi):
    """The arrays of :class:`CutsFN`, or the :class:`FuzzyNumberError` of the first rule they break."""
    who = "from_cuts(levels, lo, hi)"
    try:
        if any(not_numbers(np.asarray(v)) for v in (levels, lo, hi)):  # "0.5" and True read as numbers
            raise TypeError
        lv, lo, hi = (np.array(v, dtype=np.float64, ndmin=1) for v in (levels, lo, hi))
    except (TypeError, ValueError):
        raise FuzzyNumberError(f"{who} needs arrays of real numbers") from None
    if lv.ndim != 1 or lo.shape != lv.shape or hi.shape != lv.shape or lv.size == 0:
        raise FuzzyNumberError(f"{who} needs three 1-D arrays of one length >= 1, got shapes {lv.shape}, {lo.shape}, {hi.shape}")

    def fail(reason, mask, offset=0):
        raise FuzzyNumberError(f"{who} needs {reason}, violated at index {offset + int(np.flatnonzero(mask)[0])}")

    if not np.all(np.isfinite(lv)):
        fail("finite levels", ~np.isfinite(lv))
    if not (lv[0] > 0 and lv[-1] == 1):
        raise FuzzyNumberError(f"{who} needs levels in (0, 1] ending at 1, got levels[0]={fmt(lv[0])}, levels[-1]={fmt(lv[-1])}")
    if not np.all(lv[1:] > lv[:-1]):
        fail("strictly increasing levels", ~(lv[1:] > lv[:-1]), 1)
    if np.isnan(lo).any() or np.isnan(hi).any():
        fail("bounds that are not nan", np.isnan(lo) | np.isnan(hi))
    ok = (lo <= hi) & (lo < np.inf) & (hi > -np.inf)
    if not ok.all():
        k = int(np.flatnonzero(~ok)[0])
        raise FuzzyNumberError(
            f"{who} needs non-empty cuts lo <= hi, got lo={fmt(lo[k])} > hi={fmt(hi[k])} at index {k}" if lo[k] > hi[k]
            else f"{who} needs lo < inf and hi > -inf, got [{fmt(lo[k])}, {fmt(hi[k])}] at index {k}")
    if not np.all(lo[1:] >= lo[:-1]):
        fail("nested cuts (lo non-decreasing with the level)", ~(lo[1:] >= lo[:-1]), 1)
    if not np.all(hi[1:] <= hi[:-1]):
        fail("nested cuts (hi non-increasing with the level)", ~(hi[1:] <= hi[:-1]), 1)
    return lv, lo, hi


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
