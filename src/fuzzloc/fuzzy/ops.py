"""Fuzzy sets of the real line and their operations (the paper's eqs. 4-5, 14-18).

:class:`FuzzySet` is known through its membership and its r-cuts; the fuzzy numbers
(:mod:`fuzzloc.fuzzy.numbers`) are its main kind. The operations: :func:`intersection`
(eq. 14, also ``a & b``), :func:`union` (eq. 16, ``a | b``), :func:`is_included` /
:func:`includes` (eq. 18), :func:`hypograph` (eq. 5) and :func:`hypograph_polygon`.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import intervals as iv
from ..intervals import IntervalArray
from .levels import check_cut_levels, short

__all__ = [
    "FuzzySet",
    "FuzzyIntersection",
    "FuzzyUnion",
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


class FuzzySet(abc.ABC):
    """A fuzzy subset of the real line, known through its membership and its r-cuts.

    Subclasses provide :meth:`membership`, ``_cut`` (the enclosure for levels already
    checked, with ``r = 0`` meaning the closure of the support), :attr:`min_level` and
    :attr:`support`. Instances are immutable (frozen dataclasses).
    """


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
        """The cuts at levels ``r`` (an array) already checked."""

    def cut(self, r) -> IntervalArray:
        """The r-cut ``{x : mu(x) >= r}`` (eq. 10) for ``r > 0``, and the closure of the support at
        ``r = 0`` (eq. 11's ``[a, c]``, where eq. 10 would give the whole line), enclosed with
        outward rounding.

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
        return self._cut(check_cut_levels(r, self.min_level, f"{short(self)}.cut"))

    @property
    def min_level(self):
        """0.0 if :meth:`cut` accepts ``r = 0``; None if levels must be > 0.

        Levels must be > 0 exactly for sets whose 0-cut would be unbounded and carry no
        information (a gfn with a positive spread). Numbers whose cuts are constant
        (:func:`~fuzzloc.fuzzy.interval_fn`, :func:`~fuzzloc.fuzzy.from_cuts`) accept 0 even
        with infinite bounds.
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

    def __and__(self, other):
        if not isinstance(other, FuzzySet):
            return NotImplemented
        return intersection(self, other)

    def __or__(self, other):
        if not isinstance(other, FuzzySet):
            return NotImplemented
        return union(self, other)


@dataclass(frozen=True, repr=False, eq=False)
class _FuzzyPair(FuzzySet):
    """A set built from two operands ``a`` and ``b`` by one membership combiner (``_mu``) and
    one cut combiner (``_join``); its 0-cut is bounded as soon as ``_bounded`` of the two are."""

    a: FuzzySet
    b: FuzzySet
    _name: ClassVar[str] = ""
    _mu: ClassVar = None
    _join: ClassVar = None
    _bounded: ClassVar = None

    @property
    def operands(self):
        return (self.a, self.b)

    def membership(self, x):
        return self._mu(self.a.membership(x), self.b.membership(x))[()]

    def _cut(self, r):
        return self._join(self.a._cut(r), self.b._cut(r))

    @property
    def min_level(self):
        return 0.0 if self._bounded(m == 0.0 for m in (self.a.min_level, self.b.min_level)) else None

    @property
    def support(self):
        return self._join(self.a.support, self.b.support)

    def __repr__(self):
        return f"{self._name}({self.a!r}, {self.b!r})"

    def __reduce__(self):
        return (type(self), (self.a, self.b))


@dataclass(frozen=True, repr=False, eq=False)
class FuzzyIntersection(_FuzzyPair):
    """``A ∩ B`` (eq. 14): membership ``min(mu_A, mu_B)``; r-cut ``A_r ∩ B_r``.

    Generally not normal: high cuts may be empty. Its cuts are the intersections of the
    operands' enclosures, hence enclosures of the exact cuts (for ``r = 0``, of the closure
    of its support, bounded as soon as one operand's is).
    """

    _name: ClassVar[str] = "intersection"
    _mu: ClassVar = staticmethod(np.minimum)
    _join: ClassVar = staticmethod(iv.intersect)
    _bounded: ClassVar = staticmethod(any)


@dataclass(frozen=True, repr=False, eq=False)
class FuzzyUnion(_FuzzyPair):
    """``A ∪ B`` (eq. 16): membership ``max(mu_A, mu_B)``.

    Its r-cut ``A_r ∪ B_r`` is a union of two intervals, not always an interval:
    :meth:`cut` returns the hull, an outer approximation.
    """

    _name: ClassVar[str] = "union"
    _mu: ClassVar = staticmethod(np.maximum)
    _join: ClassVar = staticmethod(iv.hull)
    _bounded: ClassVar = staticmethod(all)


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
    lv = check_cut_levels(levels, a.min_level, f"{who}: {short(a)}")
    return check_cut_levels(lv, b.min_level, f"{who}: {short(b)}")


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
    y = np.asarray(y, dtype=np.float64)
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
    lv = np.unique(check_cut_levels(levels, a.min_level, f"hypograph_polygon: {short(a)}").ravel())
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
