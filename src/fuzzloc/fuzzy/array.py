"""Arrays of fuzzy numbers stored as their r-cuts at a common grid of levels.

:class:`FuzzyArray` holds the cuts of a whole array of fuzzy numbers as one
:class:`~fuzzloc.intervals.IntervalArray` of shape ``(L, *shape)``: the form in which the
contractors work (levels on the leading axis).
"""

from __future__ import annotations

import numpy as np

from .. import intervals as iv
from ..intervals import IntervalArray
from .levels import FuzzyNumberError, _real_array, check_levels, fmt, points, short
from .numbers import CutsFN, FuzzyNumber
from .ops import FuzzySet

__all__ = ["FuzzyArray"]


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
        lv = check_levels(levels)
        if not isinstance(cuts, IntervalArray):
            raise FuzzyNumberError(f"FuzzyArray: cuts must be an IntervalArray, got {type(cuts).__name__}")
        if cuts.ndim < 1 or cuts.shape[0] != lv.size:
            raise FuzzyNumberError(
                f"FuzzyArray: cuts must have shape (L, ...) with L = {lv.size} levels, got {cuts.shape}"
            )
        self._levels = lv
        self._cuts = cuts

    @classmethod
    def wrap(cls, levels: np.ndarray, cuts: IntervalArray) -> "FuzzyArray":
        """A fuzzy array on levels already checked, with no check and no copy.

        Parameters
        ----------
        levels : numpy.ndarray, shape (L,)
            As :func:`~fuzzloc.fuzzy.check_levels` returns them (checked once, at the
            boundary, by the code that builds many arrays on them).
        cuts : IntervalArray, shape (L, ...)
        """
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
        lv = check_levels(levels, "FuzzyArray.from_numbers")
        L = lv.size
        try:
            arr = np.array(numbers, dtype=object)
        except ValueError as e:  # ragged nesting
            raise FuzzyNumberError(f"FuzzyArray.from_numbers: numbers must be a regular nested list ({e})") from None
        shape, flat = arr.shape, arr.reshape(-1)
        m = iv.entire() if missing is None else iv.as_interval(missing)
        try:
            m = m.broadcast_to((L,))
        except ValueError:
            raise FuzzyNumberError(f"FuzzyArray.from_numbers: missing must broadcast to ({L},), got {m.shape}") from None
        lo, hi = np.empty((L, flat.size)), np.empty((L, flat.size))
        # Missing entries all at once (a sparse group's matrices are mostly missing).
        absent = np.fromiter((item is None for item in flat), dtype=bool, count=flat.size)
        lo[:, absent], hi[:, absent] = m.lo[:, None], m.hi[:, None]
        groups = {}
        for i in np.flatnonzero(~absent).tolist():
            item = _checked_entry(flat[i], i, shape, lv)
            if isinstance(item, FuzzyNumber) and item.family_cut is not None:
                groups.setdefault(type(item), []).append(i)
            else:
                c = item._cut(lv)
                lo[:, i], hi[:, i] = c.lo, c.hi
        # One vectorized call per family: parameters as columns against the levels as rows.
        for kind, idx in groups.items():
            c = kind.family_cut(*np.array([flat[i].params for i in idx], dtype=np.float64).T, lv[:, None])
            lo[:, idx], hi[:, idx] = c.lo, c.hi
        return cls.wrap(lv, IntervalArray.wrap(lo.reshape((L,) + shape), hi.reshape((L,) + shape)))

    @classmethod
    def crisp(cls, values, levels) -> "FuzzyArray":
        """Crisp entries: the cut ``[v, v]`` at every level.

        Parameters
        ----------
        values : array_like of finite floats
        levels : array_like, shape (L,)
        """
        lv = check_levels(levels, "FuzzyArray.crisp")
        v = _real_array(values, FuzzyNumberError, "FuzzyArray.crisp", "values")
        if not np.all(np.isfinite(v)):
            raise FuzzyNumberError("FuzzyArray.crisp needs finite values")
        b = np.broadcast_to(v, (lv.size,) + v.shape).copy()
        return cls.wrap(lv, IntervalArray(b, b))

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
        return FuzzyArray.wrap(self._levels, self._cuts[(slice(None),) + index])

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
        x = points(x, "FuzzyArray.membership")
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
        return FuzzyArray.wrap(self._levels, IntervalArray.wrap(lo, hi))  # lo > hi becomes empty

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
            raise FuzzyNumberError(f"FuzzyArray.number: entry {index!r} has an empty cut at level {fmt(lv[k])}")
        try:
            return CutsFN(lv, lo, hi)
        except FuzzyNumberError as e:
            raise FuzzyNumberError(f"FuzzyArray.number: entry {index!r}: {e}") from None


def _checked_entry(item, i, shape, lv):
    """Entry ``i`` of :meth:`FuzzyArray.from_numbers`, or the error naming it."""
    where = tuple(int(t) for t in np.unravel_index(i, shape)) if shape else ()
    if isinstance(item, (list, tuple, np.ndarray)):  # numpy keeps ragged nesting as objects
        raise FuzzyNumberError("FuzzyArray.from_numbers: numbers must be a regular nested list (ragged)")
    if not isinstance(item, FuzzySet):
        raise FuzzyNumberError(f"FuzzyArray.from_numbers: entry {where} is {short(item)}, not a fuzzy number or None")
    if item.min_level is None and lv[0] <= 0:
        raise FuzzyNumberError(
            f"FuzzyArray.from_numbers: entry {where} is {short(item)}, whose support is unbounded: "
            f"levels must be > 0, got levels[0]={fmt(lv[0])}"
        )
    return item
