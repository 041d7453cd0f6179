"""A group's scenario in memory: ``n`` robots, their measurement matrices of fuzzy numbers, and
an optional ground truth.

A :class:`Scenario` holds up to four matrices (``azimuth``, ``distance``, ``bearing`` and a
generic ``matrix``), each as a :class:`~fuzzloc.entries.FuzzyEntries`: the measured entries only,
their parameters in arrays, so that a sparse group never becomes an ``n x n`` array on the way to
the solver. Files of the format ``fuzzloc-scenario/1`` are read by
:mod:`fuzzloc.scenario_read` (:func:`~fuzzloc.scenario_read.load_scenario`,
:func:`~fuzzloc.scenario_read.parse_scenario`) and written by :mod:`fuzzloc.scenario_write`
(:func:`~fuzzloc.scenario_write.save_scenario`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .arguments import not_numbers
from .entries import FuzzyEntries, check_given
from .errors import ScenarioError, one_line
from .names import MATRIX_KEYS, MAX_ROBOTS, MEASUREMENT_KEYS, POSE_KEYS
from .pairs import SPARSE_MIN_ROBOTS, sparse_pairs

__all__ = ["ScenarioError", "Scenario", "Truth"]

FORMAT = "fuzzloc-scenario/1"
LIST_KEYS = MEASUREMENT_KEYS
"""The kinds the ``measurements`` list can give (the generic ``matrix`` is a matrix only)."""


@dataclass
class Truth:
    """Ground-truth poses: positions ``x``, ``y`` and headings ``theta`` (radians, CCW from x)."""

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray | None = None


def _matrix_property(kind):
    def get(self):
        d = self._dense.get(kind)
        if d is None and kind in self._entries:
            # Asked for as a matrix: from now on the object array is the scenario's (it may be edited).
            d = self._dense[kind] = self._entries.pop(kind).dense()
        return d

    def set(self, value):
        self._entries.pop(kind, None)
        if value is None:
            self._dense.pop(kind, None)
        else:
            self._dense[kind] = _square(kind, value, self.n)

    return property(get, set, doc=f"The {kind} matrix as an ``n x n`` object array (``None`` = missing), or None.\n\n"
                                  "Built on first access from the measured entries (O(n^2): for small groups and "
                                  "editing; the solver reads :meth:`Scenario.entries`). Edits to it are seen by the solver.")


def _reals(v, n) -> bool:
    """Whether ``v`` is ``n`` real numbers (an array of them, or a sequence without a bool in it:
    numpy reads ``[0.0, True]`` as floats)."""
    if np.shape(v) != (n,) or np.asarray(v).dtype.kind not in "iuf":
        return False
    return isinstance(v, np.ndarray) or not not_numbers(np.asarray(v, dtype=object))


def _checked_truth(truth, n):
    """``truth`` with float arrays (lists and integers accepted), or ``ValueError`` naming the entry:
    ``n`` finite reals per pose, as a file's truth (a nan would read as the truth lost)."""
    poses = (truth.x, truth.y) + (() if truth.heading is None else (truth.heading,)) if isinstance(truth, Truth) else ()
    if not poses or not all(_reals(v, n) for v in poses):
        raise ValueError(f"truth must be a Truth of {n} real positions (and headings), got {truth!r}")
    arrays = [np.array(v, dtype=float) for v in poses]
    for key, v in zip(POSE_KEYS, arrays):
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise ValueError(f"truth.{key}[{bad[0]}]: {v[bad[0]]} is not a finite number")
        if key != "heading":
            _check_truth_span(v, f"truth.{key}", None, lambda _, entry, why: ValueError(f"{entry}: {why}"))
    if all(isinstance(v, np.ndarray) and v.dtype == float for v in poses):
        return truth  # the caller's own object, as given
    return Truth(*arrays) if len(arrays) == 3 else Truth(arrays[0], arrays[1])


def _square(kind, value, n):
    """``value`` as the ``n x n`` object array of matrix ``kind`` (the same array if it is one already, so
    that edits to it are seen), or ``ValueError`` naming the matrix and the shape it has."""
    a = value if isinstance(value, np.ndarray) and value.dtype == object else np.array(value, dtype=object)
    if a.shape != (n, n):
        raise ValueError(f"{kind}: expected a matrix of {n} x {n} fuzzy numbers (None: missing), got shape {a.shape}")
    return a


class Scenario:
    """A validated scenario: ``n`` robots, their fuzzy measurements and an optional truth.

    Parameters
    ----------
    n : int
    name : str
    azimuth, distance, bearing, matrix : object array (n, n), optional
        Fuzzy numbers (``None`` = missing, the diagonal too), as matrices. A plain number is
        refused (``TypeError``): a file's ``1.5`` is ``fuzzloc.crisp(1.5)`` here.
    truth : Truth, optional
    source : str
        Where it comes from (named in error messages).
    meta : dict, optional
        The file's own keys ``source``, ``description`` and ``meta`` (a dict of anything JSON
        holds); a file has no place for any other, and :func:`~fuzzloc.scenario_write.save_scenario` refuses them.
    entries : dict of str -> FuzzyEntries, optional
        The matrices given by their measured entries instead (the form files are read to).

    Each matrix is available as its measured entries, :meth:`entries` (what the solver
    uses: arrays over the measured pairs), and as the attribute of its name, an ``n x n``
    object array built on first access (for small groups, and to edit entries).
    """

    def __init__(self, n: int, name: str = "", azimuth=None, distance=None, bearing=None, matrix=None,
                 truth: Truth | None = None, source: str = "<scenario>", meta: dict | None = None,
                 entries: dict | None = None):
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_ROBOTS:
            raise ValueError(f"n must be a number of robots, an integer in 1..{MAX_ROBOTS}, got {n!r}")
        if not isinstance(name, str) or not isinstance(source, str):
            raise ValueError(f"name and source must be strings, got {name!r} and {source!r}")
        n = int(n)
        self._n, self.name, self.source = n, name, source
        self.truth = truth
        if meta is not None and not isinstance(meta, dict):
            raise ValueError(f"meta must be a dict, got {type(meta).__name__}")
        self.meta = dict(meta or {})
        self._dense: dict = {}
        self._entries: dict = {}
        for k, e in (entries or {}).items():
            if k not in MATRIX_KEYS:
                raise ValueError(f"unknown matrix {k!r} (known: {', '.join(MATRIX_KEYS)})")
            check_given(k, e, n, source)
            self._entries[k] = e
        for k, v in zip(MATRIX_KEYS, (azimuth, distance, bearing, matrix)):
            if v is not None:
                self._entries.pop(k, None)
                self._dense[k] = _square(k, v, n)

    @property
    def truth(self) -> "Truth | None":
        """The ground truth, or None; set it to a :class:`Truth` of ``n`` real positions (and headings)."""
        return self._truth

    @truth.setter
    def truth(self, truth):
        self._truth = None if truth is None else _checked_truth(truth, self._n)

    @property
    def n(self) -> int:
        """The number of robots (fixed: every matrix and the truth are sized by it)."""
        return self._n

    azimuth = _matrix_property("azimuth")
    distance = _matrix_property("distance")
    bearing = _matrix_property("bearing")
    matrix = _matrix_property("matrix")

    def has(self, kind: str) -> bool:
        """Whether the scenario has the matrix ``kind`` (without building it)."""
        return kind in self._entries or kind in self._dense

    @property
    def kinds(self) -> tuple:
        """The matrices present, in the order of :data:`MATRIX_KEYS`."""
        return tuple(k for k in MATRIX_KEYS if self.has(k))

    def entries(self, kind: str) -> FuzzyEntries | None:
        """The measured entries of matrix ``kind`` (``None`` if the scenario lacks it)."""
        if kind in self._dense:
            # read afresh: the array may have been edited
            return FuzzyEntries.from_dense(self._dense[kind], f"{one_line(self.source)}: {kind}")
        return self._entries.get(kind)

    def held_as_array(self, kind: str) -> bool:
        """Whether matrix ``kind`` is held as its ``n x n`` array (built on access, to edit it): its
        entries may then be ones no file check has seen (:func:`fuzzloc.entries.check_edited`)."""
        return kind in self._dense

    def snapshot(self) -> "Scenario":
        """This scenario with each matrix held as an array read into its entries once, and those
        checked as a file's would be (:func:`fuzzloc.entries.check_edited`); itself if none is. A
        solver reads the entries several times: each read of an array is a pass over its n² objects."""
        if not self._dense:
            return self
        entries = dict(self._entries)
        for k in self._dense:
            entries[k] = self.entries(k)
        # the constructor checks them (entries.check_given, check_edited among its rules)
        return Scenario(self.n, self.name, truth=self.truth, source=self.source, meta=self.meta, entries=entries)

    def matrices(self) -> dict[str, np.ndarray]:
        """The matrices present, by name, as ``n x n`` object arrays (built: O(n^2))."""
        return {k: getattr(self, k) for k in self.kinds}

    def measured_pairs(self, kinds=None):
        """``(i, j)`` arrays of the entries measured in any of ``kinds`` (default: the
        measurements azimuth, distance, bearing), sorted, without repeats."""
        kinds = LIST_KEYS if kinds is None else kinds
        keys = [e.key for e in (self.entries(k) for k in kinds if self.has(k)) if e is not None]
        key = np.unique(np.concatenate(keys)) if keys else np.zeros(0, dtype=np.intp)
        return key // self.n, key % self.n

    @property
    def sparse(self) -> bool:
        """Whether the group is sparse: at least :data:`SPARSE_MIN_ROBOTS` robots, fewer than
        :data:`SPARSE_MAX_FRACTION` of the ordered pairs measured in either direction."""
        return self.n >= SPARSE_MIN_ROBOTS and sparse_pairs(self.n, *self.measured_pairs()) is not None

    def __repr__(self):
        parts = ", ".join(f"{k}: {len(self.entries(k))} entries" for k in self.kinds)
        return f"Scenario(n={self.n}, name={self.name!r}{', ' + parts if parts else ''})"


def _check_truth_span(v, entry, source, error=ScenarioError):
    """Refuse true coordinates ``v`` whose differences overflow: the truth is checked in a robot's
    frame, from the offsets between robots, which would then be infinite (and read as anywhere)."""
    v = np.asarray(v, float)
    if v.size:
        with np.errstate(over="ignore", invalid="ignore"):
            span = float(np.max(v)) - float(np.min(v))
        if not math.isfinite(span):
            raise error(source, entry, f"spans {float(np.min(v)):g} to {float(np.max(v)):g}: the offsets between "
                                       "robots overflow a double")
