"""Fuzzy numbers at some entries ``(i, j)`` of an ``n x n`` matrix, their parameters in arrays.

A sparse group measures a few of the ``n (n - 1)`` entries of each matrix: a scenario holds
each measurement matrix as a :class:`FuzzyEntries`, the measured entries only, sorted by
``(i, j)``, with the parameters of every number of a family (crisp, tfn, gfn, trap,
interval) in one float array. Their cuts are then computed in one vectorized call per
family, by the family's one cut method (:attr:`~fuzzloc.fuzzy.FuzzyNumber.family_cut`), as the
numbers' own :meth:`~fuzzloc.fuzzy.FuzzySet.cut`, hence bit for bit the same cuts. Other
fuzzy sets (``from_cuts``, intersections, ...) are kept as objects. No ``n x n`` array is
built unless :meth:`FuzzyEntries.dense` is asked for.
"""

from __future__ import annotations

import itertools

import numpy as np

from . import fuzzy
from .errors import ScenarioError
from .fuzzy.levels import short
from .intervals import IntervalArray

__all__ = ["FuzzyEntries", "family_cuts", "check_edited", "check_given", "bad_parameters", "CRISP", "TFN", "GFN", "TRAP", "INTERVAL", "OTHER", "FAMILIES"]

CRISP, TFN, GFN, TRAP, INTERVAL, OTHER = range(6)
#: family code -> (class, number of parameters); OTHER entries are objects
FAMILIES = {
    CRISP: (fuzzy.CrispFN, 1),
    TFN: (fuzzy.TriangularFN, 3),
    GFN: (fuzzy.GaussianFN, 3),
    TRAP: (fuzzy.TrapezoidalFN, 4),
    INTERVAL: (fuzzy.IntervalFN, 2),
}
_CODE = {cls: code for code, (cls, _) in FAMILIES.items()}
_EMPTY_I = np.zeros(0, dtype=np.intp)
_CHUNK = 8192  # entries per vectorized cut computation


class FuzzyEntries:
    """The fuzzy numbers at entries ``(i[k], j[k])`` of an ``n x n`` matrix, sorted by ``(i, j)``.

    Parameters
    ----------
    n : int
    i, j : array of int, shape (M,)
        Distinct entries (the diagonal is allowed: the generic matrix of ``sym`` has one).
    family : array of int8, shape (M,)
        A code of :data:`FAMILIES`, or :data:`OTHER`.
    params : float array, shape (M, 4)
        The family's parameters in the leading columns (the rest is unused).
    others : dict, optional
        Entry index -> fuzzy set, for the entries of family :data:`OTHER`.

    The entries are sorted here if they are not already; a repeated entry is a ``ValueError``.
    """

    __slots__ = ("n", "i", "j", "family", "params", "others")

    def __init__(self, n: int, i, j, family, params, others=None):
        self.n = int(n)
        i, j = np.asarray(i, dtype=np.intp).reshape(-1), np.asarray(j, dtype=np.intp).reshape(-1)
        family = np.asarray(family, dtype=np.int8).reshape(-1)
        params = np.asarray(params, dtype=np.float64).reshape(len(i), 4)
        others = dict(others or {})
        key = i * self.n + j
        if len(key) > 1 and not np.all(key[1:] > key[:-1]):
            order = np.argsort(key, kind="stable")
            key = key[order]
            if np.any(key[1:] == key[:-1]):
                k = int(np.flatnonzero(key[1:] == key[:-1])[0])
                raise ValueError(f"entry ({key[k] // self.n}, {key[k] % self.n}) is given twice")
            inverse = np.empty_like(order)
            inverse[order] = np.arange(len(order))
            others = {int(inverse[k]): v for k, v in others.items()}
            i, j, family, params = i[order], j[order], family[order], params[order]
        self.i, self.j, self.family, self.params, self.others = i, j, family, params, others

    # ------------------------------------------------------------ constructors
    @classmethod
    def empty(cls, n: int) -> "FuzzyEntries":
        return cls(n, _EMPTY_I, _EMPTY_I, np.zeros(0, np.int8), np.zeros((0, 4)))

    @classmethod
    def from_numbers(cls, n: int, i, j, numbers, name: str = "entry") -> "FuzzyEntries":
        """From fuzzy sets (objects), one per entry (``name``: the matrix, in a wrong entry's error)."""
        numbers = list(numbers)
        M = len(numbers)
        family = np.full(M, OTHER, dtype=np.int8)
        params = np.full((M, 4), np.nan)
        others = {}
        for k, f in enumerate(numbers):
            code = _CODE.get(type(f))
            if code is None:
                if not isinstance(f, fuzzy.FuzzySet):
                    raise TypeError(f"{name}[{i[k]}][{j[k]}] is {short(f)}, not a fuzzy number or None")
                others[k] = f
                continue
            family[k] = code
            params[k, : len(f.params)] = f.params
        return cls(n, i, j, family, params, others)

    @classmethod
    def from_dense(cls, numbers, name: str = "entry") -> "FuzzyEntries":
        """From an ``n x n`` object array of fuzzy sets and ``None`` (missing); ``name``: the matrix,
        in a wrong entry's error."""
        numbers = np.asarray(numbers, dtype=object)
        n = numbers.shape[0]
        flat = numbers.reshape(-1)
        present = np.flatnonzero(np.fromiter((x is not None for x in flat), dtype=bool, count=flat.size))
        return cls.from_numbers(n, present // n, present % n, flat[present], name)

    @classmethod
    def concatenate(cls, n: int, parts) -> "FuzzyEntries":
        """The entries of several :class:`FuzzyEntries` of one matrix (distinct entries)."""
        parts = [p for p in parts if len(p)]
        if not parts:
            return cls.empty(n)
        others, offset = {}, 0
        for p in parts:
            others.update({k + offset: v for k, v in p.others.items()})
            offset += len(p)
        return cls(n, np.concatenate([p.i for p in parts]), np.concatenate([p.j for p in parts]),
                   np.concatenate([p.family for p in parts]), np.concatenate([p.params for p in parts]), others)

    # ------------------------------------------------------------ access
    def __len__(self):
        return len(self.i)

    def __repr__(self):
        return f"FuzzyEntries(n={self.n}, {len(self)} entries)"

    @property
    def key(self) -> np.ndarray:
        """``i * n + j``, increasing."""
        return self.i * self.n + self.j

    def number(self, k: int):
        """The fuzzy number of entry ``k`` (an object)."""
        code = int(self.family[k])
        if code == OTHER:
            return self.others[int(k)]
        cls, arity = FAMILIES[code]
        return cls(*self.params[k, :arity].tolist())

    def numbers(self) -> list:
        return [self.number(k) for k in range(len(self))]

    def find(self, i, j) -> np.ndarray:
        """The index of entry ``(i, j)`` (``-1`` where absent)."""
        key = np.asarray(i, dtype=np.intp) * self.n + np.asarray(j, dtype=np.intp)
        own = self.key
        if len(own) == 0:
            return np.full(key.shape, -1, dtype=np.intp)
        pos = np.minimum(np.searchsorted(own, key), len(own) - 1)
        return np.where(own[pos] == key, pos, -1)

    def select(self, mask) -> "FuzzyEntries":
        """The entries where the boolean ``mask`` (M,) is True."""
        idx = np.flatnonzero(mask)
        remap = {int(k): self.others[int(k)] for k in idx if int(k) in self.others} if self.others else {}
        pos = {int(k): p for p, k in enumerate(idx)}
        return FuzzyEntries(self.n, self.i[idx], self.j[idx], self.family[idx], self.params[idx],
                            {pos[k]: v for k, v in remap.items()})

    def dense(self) -> np.ndarray:
        """The ``n x n`` object array (``None`` where missing)."""
        out = np.full((self.n, self.n), None, dtype=object)
        for k, (a, b) in enumerate(zip(self.i.tolist(), self.j.tolist())):
            out[a, b] = self.number(k)
        return out

    # ------------------------------------------------------------ vectorized properties
    def bounded(self) -> np.ndarray:
        """Per entry, whether its support is bounded (its 0-cut exists)."""
        p, f = self.params, self.family
        with np.errstate(invalid="ignore"):
            out = np.ones(len(self), dtype=bool)
            out[f == GFN] = (p[f == GFN, 1] == 0) & (p[f == GFN, 2] == 0)
            iv = f == INTERVAL
            out[iv] = np.isfinite(p[iv, 0]) & np.isfinite(p[iv, 1])
        for k, v in self.others.items():
            out[k] = v.bounded
        return out

    def peak_and_top(self):
        """Per entry, the peak (the core's midpoint, as the scenario checks read it) and the
        upper end of the support (``inf`` if unbounded)."""
        return self.peak_and_top_of(self.family, self.params, self.others)

    @staticmethod
    def peak_and_top_of(f, p, others):
        """:meth:`peak_and_top` of entries given by their family codes, parameters and objects."""
        peak = np.full(len(f), np.nan)
        top = np.full(len(f), np.nan)
        with np.errstate(invalid="ignore"):
            for code, pk, tp in (
                (CRISP, p[:, 0], p[:, 0]),
                (TFN, p[:, 1], p[:, 2]),
                (GFN, p[:, 0], np.where(p[:, 2] > 0, np.inf, p[:, 0])),
                # halves first: the sum of two bounds near the largest double would overflow
                (TRAP, 0.5 * p[:, 1] + 0.5 * p[:, 2], p[:, 3]),
                (INTERVAL, np.where(np.isfinite(p[:, 0]) & np.isfinite(p[:, 1]), 0.5 * p[:, 0] + 0.5 * p[:, 1], p[:, 1]),
                 p[:, 1]),
            ):
                sel = f == code
                peak[sel], top[sel] = pk[sel], tp[sel]
        for k, v in others.items():
            peak[k] = v.peak if isinstance(v, fuzzy.FuzzyNumber) else np.nan
            top[k] = float(v.support.hi) if v.bounded else np.inf
        return peak, top

    def cuts(self, levels) -> IntervalArray:
        """The cuts of every entry at ``levels``: an ``IntervalArray`` of shape ``(L, M)``.

        Raises :class:`~fuzzloc.fuzzy.FuzzyNumberError` for a level 0 and an entry of
        unbounded support.
        """
        lv = np.asarray(levels, dtype=np.float64).reshape(-1)
        self._check_bounded(lv)
        return family_cuts(self.family, self.params, self.others, lv)

    @staticmethod
    def cuts_of(parts, levels) -> list:
        """The cuts of several :class:`FuzzyEntries` (of different matrices) at ``levels``, in one
        computation per family for all of them: a list of ``(L, M_k)`` interval arrays (views of
        one array), the same doubles as each part's :meth:`cuts`."""
        c = FuzzyEntries.joint_cuts(parts, levels)
        ends = list(itertools.accumulate(len(p) for p in parts))
        return [IntervalArray.wrap(c.lo[:, e - len(p):e], c.hi[:, e - len(p):e], check=False) for p, e in zip(parts, ends)]

    @staticmethod
    def joint_cuts(parts, levels) -> IntervalArray:
        """The cuts of several :class:`FuzzyEntries` side by side: ``(L, M_1 + M_2 + ...)``, one
        computation per family for all of them, the same doubles as each part's :meth:`cuts`."""
        lv = np.asarray(levels, dtype=np.float64).reshape(-1)
        for p in parts:
            p._check_bounded(lv)
        if len(parts) == 1:
            p = parts[0]
            return family_cuts(p.family, p.params, p.others, lv)
        others = {}
        if any(p.others for p in parts):  # objects, by their index among all the entries
            ends = itertools.accumulate(len(p) for p in parts)
            others = {k + e - len(p): v for p, e in zip(parts, ends) for k, v in p.others.items()}
        family = np.concatenate([p.family for p in parts]) if parts else np.zeros(0, np.int8)
        params = np.concatenate([p.params for p in parts]) if parts else np.zeros((0, 4))
        return family_cuts(family, params, others, lv)

    def _check_bounded(self, lv):
        """The error of a level 0 with an entry of unbounded support, naming the entry."""
        if len(self) and lv.size and lv[0] <= 0:
            bad = ~self.bounded()
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                raise fuzzy.FuzzyNumberError(
                    f"entry ({self.i[k]}, {self.j[k]}) is {self.number(k)!r}, whose support is unbounded: "
                    f"levels must be > 0, got levels[0]={lv[0]:g}")


def family_cuts(family, params, others, lv) -> IntervalArray:
    """The cuts ``(L, M)`` at the levels ``lv`` of entries given by their family codes ``(M,)``,
    parameters ``(M, 4)`` and objects (entry -> fuzzy set, for :data:`OTHER`): one call of each
    present family's :attr:`~fuzzloc.fuzzy.FuzzyNumber.family_cut` per chunk of entries."""
    L, M = lv.size, len(family)
    first = int(family[0]) if M else OTHER
    if first != OTHER and M <= _CHUNK and not others and (family == first).all():  # one family (most groups): no gather
        return _table_cut(FAMILIES[first], params, lv)
    present = np.flatnonzero(np.bincount(family, minlength=len(FAMILIES) + 1)).tolist() if M else []
    lo, hi = np.empty((L, M)), np.empty((L, M))
    for code in present:
        if code == OTHER:
            continue
        sel = np.flatnonzero(family == code)
        for s in range(0, len(sel), _CHUNK):  # chunks bound the temporaries of the interval arithmetic
            part = sel[s:s + _CHUNK]
            c = _table_cut(FAMILIES[code], params[part], lv)
            lo[:, part], hi[:, part] = c.lo, c.hi
    for k, v in others.items():
        c = v.cut(lv)
        lo[:, k], hi[:, k] = c.lo, c.hi
    return IntervalArray.wrap(lo, hi, check=False)  # every column a family's (canonical) cut


def _table_cut(family, params, lv) -> IntervalArray:
    """The cuts ``(L, M)`` of the numbers of one family ``(class, arity)`` whose parameters are the
    rows of ``params`` ``(M, 4)``: its table cut where it has one, else its cut on the columns
    (the same doubles either way)."""
    cls, arity = family
    if cls.table_cut is not None:
        return cls.table_cut(params, lv)
    c = cls.family_cut(*params[:, :arity].T, lv[:, None])
    return IntervalArray.wrap(c.lo, c.hi, check=False)  # a family's (canonical) cut


def check_edited(kind, e, source):
    """Raise for the entries ``e`` of a matrix held as an array (edited in memory, perhaps) the
    ``ScenarioError`` a file's entry would give: a diagonal entry other than 0 (the solver would ignore
    it) or a distance below 0 (every level would be found empty). The other rules of files are the
    solver's own checks (angles, levels)."""
    bad = (e.i == e.j) & ~((e.family == CRISP) & (e.params[:, 0] == 0.0)) if kind != "matrix" else np.zeros(len(e.i), bool)
    reason = "a diagonal entry must be null or 0"
    if kind == "distance" and not bad.any():
        peak, top = e.peak_and_top()
        bad, reason = (peak < 0) | (top < 0), "a distance must not be below 0"
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ScenarioError(source, f"{kind}[{e.i[k]}][{e.j[k]}]", reason)


def bad_parameters(family, p):
    """Which rows of the parameters ``p`` ``(M, 4)`` the constructor of their ``family`` code would
    refuse: parameters not finite or not ordered (an interval may be unbounded), a negative spread."""
    with np.errstate(invalid="ignore"):
        finite = np.isfinite(p)
        bad = (family == CRISP) & ~finite[:, 0]
        bad |= (family == TFN) & ~(finite[:, :3].all(axis=1) & (p[:, 0] <= p[:, 1]) & (p[:, 1] <= p[:, 2]))
        bad |= (family == GFN) & ~(finite[:, :3].all(axis=1) & (p[:, 1] >= 0) & (p[:, 2] >= 0))
        bad |= (family == TRAP) & ~(finite.all(axis=1) & (p[:, 0] <= p[:, 1]) & (p[:, 1] <= p[:, 2]) & (p[:, 2] <= p[:, 3]))
        bad |= (family == INTERVAL) & ~((p[:, 0] <= p[:, 1]) & (p[:, 0] < np.inf) & (p[:, 1] > -np.inf))
    return bad


def check_given(kind, e, n, source):
    """Raise the ``ScenarioError`` a file would give for entries ``e`` handed to a scenario of ``n``
    robots in memory: entries of another group size or outside ``0..n-1`` (they would land on
    another pair), unknown family codes, parameters their family refuses, fuzzy sets that are not
    ones, and what :func:`check_edited` checks."""
    if not isinstance(e, FuzzyEntries):
        raise ScenarioError(source, kind, f"must be a FuzzyEntries, got {type(e).__name__}")
    if e.n != n:
        raise ScenarioError(source, kind, f"entries of a group of {e.n} robots, not {n}")
    out = (e.i < 0) | (e.i >= n) | (e.j < 0) | (e.j >= n)
    if out.any():
        k = int(np.flatnonzero(out)[0])
        raise ScenarioError(source, f"{kind}[{e.i[k]}][{e.j[k]}]", f"outside 0..{n - 1}")
    unknown = ~np.isin(e.family, list(FAMILIES) + [OTHER])
    unknown |= (e.family == OTHER) & ~np.isin(np.arange(len(e.i)), list(e.others))
    bad = bad_parameters(e.family, e.params)
    for k, v in e.others.items():
        unknown[k] |= not isinstance(v, fuzzy.FuzzySet) or e.family[k] != OTHER
    for what, rows in (("is not a fuzzy number of a known family", unknown), ("has parameters its family refuses "
                       "(not finite, not ordered, or a negative spread)", bad)):
        if rows.any():
            k = int(np.flatnonzero(rows)[0])
            raise ScenarioError(source, f"{kind}[{e.i[k]}][{e.j[k]}]", what)
    check_edited(kind, e, source)
