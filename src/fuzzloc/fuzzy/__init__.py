"""Fuzzy numbers and fuzzy arrays of r-cuts (the paper's Section 2, eqs. 2-18).

A fuzzy set ``A`` of the real line is given by its membership function
``mu_A : R -> [0, 1]`` (eq. 4). Its r-cut is the crisp set ``A_r = {x : mu_A(x) >= r}``
(eq. 10); for the fuzzy numbers below every cut is a closed interval. The 0-cut, which
eq. 10 would make the whole line, is taken here, as usual, to be the closure of the
support ``{x : mu_A(x) > 0}``.

Two worlds meet in this package:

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

The package, by concept: :mod:`~fuzzloc.fuzzy.numbers` (the families, frozen dataclasses
with one vectorized cut each), :mod:`~fuzzloc.fuzzy.ops` (fuzzy sets and their
operations), :mod:`~fuzzloc.fuzzy.array` (``FuzzyArray``) and :mod:`~fuzzloc.fuzzy.levels`
(the checks and their errors). Every public name is importable from ``fuzzloc.fuzzy``.
"""


from . import array, levels, numbers, ops
from .array import *  # noqa: F401,F403 (each submodule's __all__ is its public names)
from .levels import *  # noqa: F401,F403
from .numbers import *  # noqa: F401,F403
from .ops import *  # noqa: F401,F403

__all__ = [*levels.__all__, *ops.__all__, *numbers.__all__, *array.__all__]
