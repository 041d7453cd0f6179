"""Vectorized, outward-rounded interval arithmetic over numpy arrays.

An :class:`IntervalArray` is a numpy-shaped array of closed real intervals, stored as two
float64 arrays ``lo`` and ``hi`` of the same shape. It broadcasts, indexes and reshapes
like a numpy array.

Guarantee
---------
Every operation returns, element by element, an interval that contains the exact real
result set ``{f(x, y) : x in X, y in Y}`` (its hull, for sets that are not intervals,
such as division by an interval containing 0). Operands that are floats are taken as the
doubles they are. The elementary kernels come from :mod:`fuzzloc._kernels`: correctly
rounded CORE-MATH kernels (``crival``), tightest possible, where available; otherwise
numpy with every bound moved outward by ``nextafter`` (1 ulp for ``+ - * / sqrt``, 3 ulps
for the libm functions, 4 for ``atan2``). ``with backend("numpy"):`` switches them. ``minimum``, ``maximum``, ``abs``, negation,
``intersect`` and ``hull`` are exact in floating point and need no rounding.

Conventions follow IEEE 1788: the empty interval is ``[nan, nan]``; ``-inf`` / ``+inf``
are allowed as bounds (the interval is then unbounded, never containing infinity itself);
``IntervalArray(lo, hi)`` is empty where ``lo > hi`` or either bound is nan.
"""

from __future__ import annotations

import contextlib
import math

import numpy as np

from . import _kernels
from ._kernels import PI_HI, PI_LO, TWO_PI_LO

__all__ = [
    "IntervalArray",
    "interval",
    "empty",
    "entire",
    "stack",
    "concatenate",
    "sqr",
    "sqrt",
    "exp",
    "log",
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan2",
    "abs",
    "minimum",
    "maximum",
    "intersect",
    "hull",
    "width",
    "midpoint",
    "radius",
    "magnitude",
    "contains",
    "is_empty",
    "is_subset",
    "PI",
    "TWO_PI",
    "HALF_PI",
    "PI_LO",
    "PI_HI",
    "TWO_PI_LO",
    "backend",
    "backend_name",
    "BACKENDS",
    "BACKEND",
]

_AVAILABLE = {b.name: b for b in (_kernels.crival_backend, _kernels.numpy_backend) if b is not None}
#: the kernel backends available here (``"crival"`` where its wheels exist, always ``"numpy"``)
BACKENDS = tuple(_AVAILABLE)
#: the backend chosen at import: ``FUZZLOC_KERNELS`` if set, else crival where available
BACKEND = _kernels.BACKEND_NAME
_K = _kernels.backend  # the kernels every operation calls: switched by backend()


def backend_name() -> str:
    """The name of the kernel backend in use (``"crival"`` or ``"numpy"``)."""
    return _K.name


@contextlib.contextmanager
def backend(name: str):
    """Use the kernel backend ``name`` inside a ``with`` block, then the one used before.

    Both backends enclose every exact result (see :mod:`fuzzloc._kernels`): crival's are the
    tightest possible, numpy's a few ulps wider. The switch is process-wide (not per
    thread). The environment variable ``FUZZLOC_KERNELS`` only chooses the initial one.

    Parameters
    ----------
    name : {"crival", "numpy"}
        One of :data:`BACKENDS`.

    Raises
    ------
    ValueError
        If ``name`` is not a backend available here.

    Examples
    --------
    >>> with backend("numpy"):
    ...     backend_name()
    'numpy'
    """
    global _K
    if name not in _AVAILABLE:
        raise ValueError(f"unknown or unavailable interval backend {name!r} (available: {', '.join(BACKENDS)})")
    saved, _K = _K, _AVAILABLE[name]
    try:
        yield name
    finally:
        _K = saved


def _bounds(v):
    """The doubles ``(below, above)`` enclosing the real numbers ``v``: ``v`` itself where it is a
    double (float64, float32, integers up to 2^53), else its neighbours on either side (an integer
    beyond 2^53, a ``Fraction``, a ``Decimal``, a long double: numpy's conversion rounds to nearest).
    Strings, booleans, complex numbers and dates are refused (numpy would read ``"1"`` and ``True``
    as 1.0, drop an imaginary part)."""
    a = np.asarray(v)
    if a.dtype.kind == "f" and a.ndim and not isinstance(v, np.ndarray) and not _floats_only(v):
        # numpy read a mix as floats: an integer beyond 2^53 rounded to nearest, True as 1.0
        o = np.asarray(v, dtype=object)
        a = o if o.shape == a.shape else a
    kind = a.dtype.kind
    types = {type(x) for x in a.flat} if kind == "O" else ()  # one pass over an object array
    if kind in "bUSVcmM" or kind not in "fiuO" or any(issubclass(t, (str, bytes, bool, np.bool_)) for t in types):
        text = repr(v)
        raise TypeError(f"interval bounds must be real numbers, got {text if len(text) <= 72 else text[:69] + '...'}")
    if a.dtype == np.float64 or (kind == "f" and a.dtype.itemsize < 8) or (kind in "iu" and a.dtype.itemsize <= 4):
        f = a.astype(np.float64, copy=False)
        return f, f
    if kind == "O":
        try:  # doubles, narrower floats and integers held as objects: exact but the large integers
            f = a.astype(np.float64) if types <= _AS_DOUBLES else None
        except OverflowError:  # an integer beyond the largest double
            f = None
        if f is not None:
            large = np.abs(f) >= 2.0**53
            if not large.any():
                return f, f
            below, above = f.copy(), f.copy()
            below[large], above[large] = _object_bounds(a[large])
            return below, above
        return _object_bounds(a)
    with np.errstate(over="ignore"):
        f = a.astype(np.float64)
    if kind in "iu" and not (np.abs(f) >= 2.0**53).any():  # 2^53 + 1 converts to 2^53
        return f, f
    if kind == "f":  # a long double: compared in its own precision
        with np.errstate(over="ignore"):  # beyond the largest double: inf, as outward rounding gives
            below = np.where(f.astype(a.dtype) > a, np.nextafter(f, -np.inf), f)
            above = np.where(f.astype(a.dtype) < a, np.nextafter(f, np.inf), f)
        return below, above
    return _object_bounds(a.astype(object))  # 64-bit integers beyond 2^53: exactly, one by one


#: the types of numbers a double holds exactly (integers up to 2^53)
_AS_DOUBLES = frozenset({float, int, np.float64, np.float32, np.float16, np.int8, np.int16, np.int32, np.int64, np.uint8,
                         np.uint16, np.uint32, np.uint64})


def _floats_only(v) -> bool:
    """Whether a sequence that numpy read as floats holds Python floats only (nested lists are
    looked at through numpy's object form): the common case, checked in one pass of ``type``."""
    if isinstance(v, list):
        types = set(map(type, v))
        if types <= {float}:
            return True
        if not types & {list, tuple}:
            return False
    return all(type(x) is float for x in np.asarray(v, dtype=object).flat)


def _object_bounds(a):
    """:func:`_bounds` of an object array, entry by entry against exact fractions (input only)."""
    from fractions import Fraction

    below, above = np.empty(a.shape), np.empty(a.shape)
    for k, x in enumerate(a.flat):
        try:
            exact = Fraction(int(x)) if isinstance(x, (int, np.integer)) else Fraction(*x.as_integer_ratio())
        except (AttributeError, TypeError, ValueError, OverflowError):  # None, nan, inf: no exact value
            below.flat[k] = above.flat[k] = np.nan if x is None else float(x)
            continue
        try:
            f = float(exact)
        except OverflowError:  # beyond the largest double
            f = np.inf if exact > 0 else -np.inf
        below.flat[k] = math.nextafter(f, -math.inf) if f > exact else f  # math's: no overflow warning
        above.flat[k] = math.nextafter(f, math.inf) if f < exact else f
    return below, above




class IntervalArray:
    """An array of closed intervals ``[lo, hi]`` with numpy shapes and broadcasting.

    Parameters
    ----------
    lo, hi : array_like
        Broadcastable arrays of bounds. ``hi`` defaults to ``lo`` (degenerate
        intervals). Entries with ``lo > hi``, a nan bound, ``lo = +inf`` or
        ``hi = -inf`` are empty. A bound that is no double (a ``Fraction``, a
        ``Decimal``, an integer beyond 2^53, a long double) is widened outward to
        the double next to it.

    Examples
    --------
    >>> x = IntervalArray([1.0, -2.0], [2.0, 3.0])
    >>> (x * x).lo
    array([ 1., -6.])
    """

    __slots__ = ("lo", "hi")
    __array_priority__ = 1000  # numpy arrays defer binary operators to us

    def __init__(self, lo, hi=None):
        lo, up = _bounds(lo)  # outward: a bound that is no double is widened to the next one
        hi = up if hi is None else _bounds(hi)[1]
        lo, hi = np.broadcast_arrays(lo, hi)
        with np.errstate(invalid="ignore"):
            bad = ~(lo <= hi) | (lo == np.inf) | (hi == -np.inf)
        if bad.any():
            lo = np.where(bad, np.nan, lo)
            hi = np.where(bad, np.nan, hi)
        else:
            lo, hi = lo.copy(), hi.copy()
        self.lo = lo
        self.hi = hi

    @classmethod
    def wrap(cls, lo, hi, *, check: bool = True) -> "IntervalArray":
        """An interval array on the bounds ``lo``, ``hi`` themselves: no copy, for arrays the
        caller gives up.

        Parameters
        ----------
        lo, hi : numpy.ndarray
            float64 arrays of one shape (a 0-d array for one interval).
        check : bool
            True: the canonical form of the constructor, made in place (entries with
            ``lo > hi``, a nan bound, ``lo = +inf`` or ``hi = -inf`` become empty). False:
            bounds known to be canonical already (the output of interval operations), taken
            with no work at all.

        Examples
        --------
        >>> IntervalArray.wrap(np.array([0.0, 2.0]), np.array([1.0, 1.0])).is_empty()
        array([False,  True])
        """
        if check:
            with np.errstate(invalid="ignore"):
                bad = ~(lo <= hi) | (lo == np.inf) | (hi == -np.inf)
            if bad.any():
                lo[bad] = np.nan
                hi[bad] = np.nan
        obj = cls.__new__(cls)
        obj.lo = lo
        obj.hi = hi
        return obj

    _own = wrap  # its former private name, for the modules not yet moved to wrap (io/motion.py)

    # ------------------------------------------------------------ array protocol
    @property
    def shape(self):
        return self.lo.shape

    @property
    def ndim(self):
        return self.lo.ndim

    @property
    def size(self):
        return self.lo.size

    def __len__(self):
        return len(self.lo)

    def __getitem__(self, index):
        return IntervalArray.wrap(np.asarray(self.lo[index]), np.asarray(self.hi[index]), check=False)

    def __setitem__(self, index, value):
        v = as_interval(value)
        self.lo[index] = v.lo
        self.hi[index] = v.hi

    def copy(self):
        return IntervalArray.wrap(self.lo.copy(), self.hi.copy(), check=False)

    def reshape(self, *shape):
        return IntervalArray.wrap(self.lo.reshape(*shape), self.hi.reshape(*shape), check=False)

    def transpose(self, *axes):
        return IntervalArray.wrap(self.lo.transpose(*axes), self.hi.transpose(*axes), check=False)

    def swapaxes(self, a, b):
        return IntervalArray.wrap(self.lo.swapaxes(a, b), self.hi.swapaxes(a, b), check=False)

    @property
    def T(self):
        return self.transpose()

    def broadcast_to(self, shape):
        return IntervalArray.wrap(np.broadcast_to(self.lo, shape), np.broadcast_to(self.hi, shape), check=False)

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    def __repr__(self):
        if self.ndim == 0:
            return f"IntervalArray({float(self.lo)!r}, {float(self.hi)!r})"
        return f"IntervalArray(lo={self.lo!r}, hi={self.hi!r})"

    def tolist(self):
        """Nested lists ending in ``[lo, hi]`` pairs, as lists (empty as ``[nan, nan]``)."""
        return np.stack([self.lo, self.hi], axis=-1).tolist()

    # ------------------------------------------------------------ predicates and measures
    def is_empty(self):
        return np.isnan(self.lo)

    def contains(self, value):
        return contains(self, value)

    @property
    def width(self):
        return width(self)

    @property
    def mid(self):
        return midpoint(self)

    # ------------------------------------------------------------ arithmetic
    def __neg__(self):
        return IntervalArray.wrap(-self.hi, -self.lo, check=False)

    def __pos__(self):
        return self

    def __add__(self, other):
        return _binary(_K.add, self, other)

    def __radd__(self, other):
        return _binary(_K.add, other, self)

    def __sub__(self, other):
        return _binary(_K.sub, self, other)

    def __rsub__(self, other):
        return _binary(_K.sub, other, self)

    def __mul__(self, other):
        return _binary(_K.mul, self, other)

    def __rmul__(self, other):
        return _binary(_K.mul, other, self)

    def __truediv__(self, other):
        return _binary(_K.div, self, other)

    def __rtruediv__(self, other):
        return _binary(_K.div, other, self)

    def __and__(self, other):
        return intersect(self, other)

    def __rand__(self, other):
        return intersect(other, self)

    def __or__(self, other):
        return hull(self, other)

    def __ror__(self, other):
        return hull(other, self)

    def __abs__(self):
        return abs(self)

    def __eq__(self, other):  # elementwise set equality, nan-aware for empties
        o = as_interval(other)
        both_empty = np.isnan(self.lo) & np.isnan(o.lo)
        return both_empty | ((self.lo == o.lo) & (self.hi == o.hi))

    __hash__ = None


def as_interval(value) -> IntervalArray:
    """An :class:`IntervalArray` from an interval array, or degenerate intervals from numbers."""
    if isinstance(value, IntervalArray):
        return value
    lo, hi = _bounds(value)
    return IntervalArray(lo, hi)


def interval(lo, hi=None) -> IntervalArray:
    """Shorthand for :class:`IntervalArray`."""
    return IntervalArray(lo, hi)


def empty(shape=()) -> IntervalArray:
    """An array of empty intervals."""
    return IntervalArray.wrap(np.full(shape, np.nan), np.full(shape, np.nan), check=False)


def entire(shape=()) -> IntervalArray:
    """An array of ``[-inf, inf]``."""
    return IntervalArray.wrap(np.full(shape, -np.inf), np.full(shape, np.inf), check=False)


def stack(arrays, axis=0) -> IntervalArray:
    """Stack interval arrays along a new axis, as ``numpy.stack``."""
    arrays = [as_interval(a) for a in arrays]
    return IntervalArray.wrap(
        np.stack([a.lo for a in arrays], axis=axis), np.stack([a.hi for a in arrays], axis=axis)
    , check=False)


def concatenate(arrays, axis=0) -> IntervalArray:
    """Join interval arrays along an existing axis, as ``numpy.concatenate``."""
    arrays = [as_interval(a) for a in arrays]
    return IntervalArray.wrap(
        np.concatenate([a.lo for a in arrays], axis=axis), np.concatenate([a.hi for a in arrays], axis=axis)
    , check=False)


def _binary(kernel, a, b):
    a, b = as_interval(a), as_interval(b)
    lo, hi = kernel(a.lo, a.hi, b.lo, b.hi)
    return IntervalArray.wrap(np.asarray(lo), np.asarray(hi), check=False)


def _unary(kernel, x):
    x = as_interval(x)
    lo, hi = kernel(x.lo, x.hi)
    return IntervalArray.wrap(np.asarray(lo), np.asarray(hi), check=False)


# ---------------------------------------------------------------- elementary functions


def sqr(x):
    """Enclosure of ``{x**2 : x in X}``."""
    return _unary(_K.sqr, x)


def sqrt(x):
    """Enclosure of ``{sqrt(x) : x in X, x >= 0}`` (empty if ``X < 0``)."""
    return _unary(_K.sqrt, x)


def exp(x):
    """Enclosure of ``{exp(x) : x in X}``."""
    return _unary(_K.exp, x)


def log(x):
    """Enclosure of ``{log(x) : x in X, x > 0}``."""
    return _unary(_K.log, x)


def sin(x):
    """Enclosure of ``{sin(x) : x in X}``."""
    return _unary(_K.sin, x)


def cos(x):
    """Enclosure of ``{cos(x) : x in X}``."""
    return _unary(_K.cos, x)


def tan(x):
    """Enclosure of ``{tan(x) : x in X, cos(x) != 0}`` (the line when a pole is inside)."""
    return _unary(_K.tan, x)


def asin(x):
    """Enclosure of ``{asin(x) : x in X, |x| <= 1}``."""
    return _unary(_K.asin, x)


def acos(x):
    """Enclosure of ``{acos(x) : x in X, |x| <= 1}``."""
    return _unary(_K.acos, x)


def atan2(y, x):
    """Enclosure of ``{atan2(y, x) : y in Y, x in X, (x, y) != (0, 0)}``, within ``[-pi, pi]``.

    The hull is ``[-pi, pi]`` when the box meets the origin or straddles the negative
    x half-axis (the branch cut).
    """
    return _binary(_K.atan2, y, x)


def abs(x):  # noqa: A001 - the interval extension of abs, as in numpy
    """``{|x| : x in X}`` (exact)."""
    x = as_interval(x)
    lo = np.where(x.lo >= 0, x.lo, np.where(x.hi <= 0, -x.hi, 0.0))
    hi = np.maximum(-x.lo, x.hi)
    lo = np.where(np.isnan(x.lo), np.nan, lo)
    return IntervalArray.wrap(lo, hi, check=False)


def minimum(a, b):
    """``{min(x, y) : x in A, y in B}`` (exact)."""
    a, b = as_interval(a), as_interval(b)
    return IntervalArray.wrap(np.minimum(a.lo, b.lo), np.minimum(a.hi, b.hi), check=False)


def maximum(a, b):
    """``{max(x, y) : x in A, y in B}`` (exact)."""
    a, b = as_interval(a), as_interval(b)
    return IntervalArray.wrap(np.maximum(a.lo, b.lo), np.maximum(a.hi, b.hi), check=False)


# ---------------------------------------------------------------- set operations


def intersect(a, b):
    """``A ∩ B`` (exact); empty where they are disjoint."""
    a, b = as_interval(a), as_interval(b)
    lo = np.maximum(a.lo, b.lo)  # nan (empty) propagates
    hi = np.minimum(a.hi, b.hi)
    with np.errstate(invalid="ignore"):
        disjoint = lo > hi
    if disjoint.any():
        lo = np.where(disjoint, np.nan, lo)
        hi = np.where(disjoint, np.nan, hi)
    return IntervalArray.wrap(lo, hi, check=False)


def hull(a, b):
    """The smallest interval containing ``A ∪ B`` (exact); empties are ignored."""
    a, b = as_interval(a), as_interval(b)
    return IntervalArray.wrap(np.fmin(a.lo, b.lo), np.fmax(a.hi, b.hi), check=False)


def width(x):
    """``hi - lo`` rounded up (exact when representable); nan for empty, inf for unbounded."""
    x = as_interval(x)
    with np.errstate(invalid="ignore", over="ignore"):
        a, b = x.hi, -x.lo
        s = a + b
        # Knuth's TwoSum: the exact rounding error of s, to round up only when needed.
        bb = s - a
        err = (a - (s - bb)) + (b - bb)
        return np.where(err > 0, np.nextafter(s, np.inf), s)


def midpoint(x):
    """A point of each interval: ``(lo + hi) / 2`` rounded to nearest (IEEE 1788 ``mid``), 0 for
    the line, ±max float for half-lines.

    nan for empty intervals.
    """
    x = as_interval(x)
    big = np.finfo(np.float64).max
    with np.errstate(invalid="ignore", over="ignore"):
        # lo + hi rounded, then halved: exact when the sum is normal, and a subnormal sum is
        # exact, halved with one rounding; a sum past the largest double is halved first.
        s = x.lo + x.hi
        m = np.where(np.isfinite(s), 0.5 * s, 0.5 * x.lo + 0.5 * x.hi)
        m = np.minimum(np.maximum(m, x.lo), x.hi)
    m = np.where(np.isneginf(x.lo) & np.isposinf(x.hi), 0.0, m)
    m = np.where(np.isneginf(x.lo) & np.isfinite(x.hi), -big, m)
    m = np.where(np.isfinite(x.lo) & np.isposinf(x.hi), big, m)
    return m


def radius(x):
    """An upper bound of half the width, within one double of it (halving a subnormal width
    rounds: stepped up where it rounded down; a width past the largest double is halved first).

    Half the width, not the distance from :func:`midpoint` (rounded): ``[midpoint - radius,
    midpoint + radius]`` may miss an end by a rounding."""
    x = as_interval(x)
    w = width(x)
    with np.errstate(invalid="ignore", over="ignore"):
        h = 0.5 * w
        h = np.where(h + h < w, np.nextafter(h, np.inf), h)
        huge = np.isinf(w) & np.isfinite(x.lo) & np.isfinite(x.hi)
        if huge.any():
            h = np.where(huge, width(IntervalArray.wrap(0.5 * x.lo, 0.5 * x.hi, check=False)), h)
        return h


def magnitude(x):
    """``max |x|`` over each interval (exact)."""
    x = as_interval(x)
    return np.maximum(np.abs(x.lo), np.abs(x.hi))


def contains(x, value):
    """Whether each interval contains ``value`` (a number or array; False for empty)."""
    x = as_interval(x)
    below, above = _bounds(value)  # a number that is no double lies strictly between the two
    # An unbounded interval never contains an infinity (IEEE 1788 isMember).
    return (x.lo <= below) & (above <= x.hi) & np.isfinite(below) & np.isfinite(above)


def is_empty(x):
    """Whether each interval is empty."""
    return np.isnan(as_interval(x).lo)


def is_subset(a, b):
    """Whether ``A ⊆ B`` elementwise (the empty set is a subset of every set)."""
    a, b = as_interval(a), as_interval(b)
    return np.isnan(a.lo) | ((b.lo <= a.lo) & (a.hi <= b.hi))


PI = IntervalArray.wrap(np.asarray(PI_LO), np.asarray(PI_HI), check=False)
HALF_PI = IntervalArray.wrap(np.asarray(PI_LO / 2), np.asarray(PI_HI / 2), check=False)
TWO_PI = IntervalArray.wrap(np.asarray(2 * PI_LO), np.asarray(2 * PI_HI), check=False)

