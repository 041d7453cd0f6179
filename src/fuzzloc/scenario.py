"""Scenario files (JSON ``fuzzloc-scenario/1``): parse, validate with clear errors, write.

A scenario holds up to four matrices of fuzzy numbers over ``n`` robots (``azimuth``,
``distance``, ``bearing`` and a generic ``matrix``) and an optional ground truth. A file
gives each either as an ``n x n`` matrix (a list of ``n`` rows) or, for the three
measurements, as a list of measured pairs::

    "measurements": [{"from": 0, "to": 3, "azimuth": {"gfn": [0.5, 0.02, 0.03]}, "distance": 12.5}, ...]

(any subset of ``azimuth``, ``distance``, ``bearing`` per pair; a pair given twice, a pair
``from == to``, a robot out of range, or a kind given both as a matrix and in the list,
are errors). Each entry is ``null`` (missing, or the diagonal), a number (crisp),
``{"tfn": [a, b, c]}``, ``{"gfn": [a, s1, s2]}``, ``{"trap": [a, b, c, d]}``,
``{"interval": [lo, hi]}`` or ``{"cuts": {"levels": [...], "lo": [...], "hi": [...]}}``.

Every problem is reported as a :class:`ScenarioError` naming the file, the entry
(``distance[2][3]``, ``measurements[12].azimuth``) and the reason.

In memory a :class:`Scenario` holds each matrix as a
:class:`~fuzzloc.entries.FuzzyEntries`, the measured entries only, their parameters in
arrays: a sparse group never becomes an ``n x n`` array on the way to the solver.
"""

from __future__ import annotations

import itertools
import json
import math
import operator
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import fuzzy
from .arguments import not_numbers
from .entries import CRISP, GFN, INTERVAL, OTHER, TFN, TRAP, FuzzyEntries, bad_parameters, check_given
from .errors import ScenarioError, one_line
from .fileio import dumps, write_text
from .names import ANGLE_KEYS, MATRIX_KEYS, MAX_ROBOTS, MEASUREMENT_KEYS, POSE_KEYS
from .pairs import SPARSE_MAX_FRACTION, SPARSE_MIN_ROBOTS, sparse_pairs

__all__ = ["ScenarioError", "Scenario", "Truth", "load_scenario", "parse_scenario", "save_scenario", "entry_to_json"]

FORMAT = "fuzzloc-scenario/1"
LIST_KEYS = MEASUREMENT_KEYS
"""The kinds the ``measurements`` list can give (the generic ``matrix`` is a matrix only)."""
_META_KEYS = ("source", "description", "meta")  # what a file holds of Scenario.meta
KNOWN_KEYS = {"format", "name", "source", "n", "truth", "meta", "description", "measurements", *MATRIX_KEYS}
_ITEM_KEYS = ("from", "to", *LIST_KEYS)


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
        holds); a file has no place for any other, and :func:`save_scenario` refuses them.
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


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file; raises :class:`ScenarioError` on any problem."""
    data, source = read_json(path)
    return parse_scenario(data, source)


def read_json(path, what: str = "a scenario file", error=None):
    """The decoded JSON of a file and its name, or ``error(source, None, reason)`` raised
    (default :class:`ScenarioError`) naming why it cannot be read; ``what`` names the kind
    of file expected (for a directory given instead)."""
    error = error or ScenarioError
    source = os.fspath(path)
    if not isinstance(source, str):  # bytes: the messages name files as text
        source = os.fsdecode(source)
    try:
        with open(source, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise error(source, None, "no such file") from None
    except IsADirectoryError:
        raise error(source, None, f"is a directory, not {what}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(source, None, f"cannot be read ({exc.__class__.__name__}: {exc})") from None
    try:
        # NaN / Infinity (not JSON, but common) are read as floats, so that the validation
        # can reject them naming their entry.
        return json.loads(text, object_pairs_hook=_object_once, parse_int=_json_int), source
    except _DuplicateKey as exc:
        raise error(source, exc.key, "given twice in one object (JSON would keep the last silently)") from None
    except json.JSONDecodeError as exc:
        raise error(source, None, f"not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") from None
    except RecursionError:
        raise error(source, None, "not valid JSON (nested too deeply)") from None


def _json_int(digits: str):
    """An integer literal: a Python int, or beyond the digits Python converts (4300) a float
    (then inf), which the validation refuses naming its entry instead of failing in the parser."""
    return int(digits) if len(digits) <= 4000 else float(digits)


class _DuplicateKey(Exception):
    def __init__(self, key):
        self.key = key


def _object_once(pairs):
    """A JSON object as a dict, refusing a key given twice (``json`` keeps the last one)."""
    d = dict(pairs)
    if len(d) != len(pairs):
        seen = set()
        raise _DuplicateKey(next(k for k, _ in pairs if k in seen or seen.add(k)))
    return d


def parse_scenario(data: Any, source: str = "<scenario>") -> Scenario:
    """Validate a decoded scenario (a dict) and build a :class:`Scenario`."""
    if not isinstance(data, dict):
        raise ScenarioError(source, None, f"the top level must be a JSON object, got {_kind(data)}")
    fmt = data.get("format")
    if fmt != FORMAT:
        raise ScenarioError(source, "format", f"expected {FORMAT!r}, got {_given(data, 'format')}")
    unknown = sorted(set(data) - KNOWN_KEYS)
    if unknown:
        raise ScenarioError(source, unknown[0], f"unknown key (known: {', '.join(sorted(KNOWN_KEYS))})")
    n = data.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_ROBOTS:
        raise ScenarioError(source, "n", f"must be a positive integer up to {MAX_ROBOTS}, got {_show(n)}")
    name = data.get("name", "")
    for key, kind in (("name", str), ("source", str), ("description", str), ("meta", dict)):
        if key in data and not isinstance(data[key], kind):  # kept and written back: never silently of another type
            raise ScenarioError(source, key, f"must be {'a string' if kind is str else 'an object'}, got {_kind(data[key])}")
    entries = {}
    for key in MATRIX_KEYS:
        if data.get(key) is not None:
            entries[key] = _parse_matrix(data[key], key, n, source)
    if data.get("measurements") is not None:
        entries.update(_parse_list(data["measurements"], n, source, given=set(entries)))
    sc = Scenario(n=n, name=name, source=source, entries=entries)
    if data.get("truth") is not None:
        sc.truth = _parse_truth(data["truth"], n, source)
    sc.meta = {k: data[k] for k in ("source", "description", "meta") if k in data}
    return sc


def _given(data: dict, key: str) -> str:
    """What a file wrote for ``key``, as it wrote it (:func:`_show`), or "nothing"."""
    return _show(data[key]) if key in data else "nothing"


def _show(v, limit=60) -> str:
    """A value as its JSON, shortened (its repr if it is not JSON: a dict built in Python; its kind if
    it is nested too deeply to write)."""
    try:
        text = json.dumps(v)
    except (TypeError, ValueError):
        text = repr(v)
    except RecursionError:
        text = f"{_kind(v)} nested too deeply to show"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _kind(v) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null"}.get(
        type(v), type(v).__name__
    )


_FAST = {"tfn": (TFN, 3), "gfn": (GFN, 3), "trap": (TRAP, 4), "interval": (INTERVAL, 2)}
_CLASS_CODE = {fuzzy.CrispFN: CRISP, fuzzy.TriangularFN: TFN, fuzzy.GaussianFN: GFN, fuzzy.TrapezoidalFN: TRAP,
               fuzzy.IntervalFN: INTERVAL}
_ARITY = {CRISP: 1, TFN: 3, GFN: 3, TRAP: 4, INTERVAL: 2}
_FLOAT_MAX_INT = 2**1023  # Python ints beyond this do not convert to a double


def _family_key(v):
    """A JSON value's family, to group values: its type, a one-key object's key, None for other objects."""
    t = type(v)
    if t is dict:
        return next(iter(v)) if len(v) == 1 else None
    return t


def _plain(group, key, fast):
    """The flat parameters of values of one family (``fast``: its code and arity), or None if
    any of them is not plain (each is then parsed on its own, for its message)."""
    if fast is None:
        return None
    if fast[0] == CRISP:
        flat = group
    else:
        params = list(map(operator.itemgetter(key), group))
        if set(map(type, params)) != {list} or set(map(len, params)) != {fast[1]}:
            return None
        flat = list(itertools.chain.from_iterable(params))
    types = set(map(type, flat))
    if not types <= {float, int}:
        return None
    if int in types and not all(-_FLOAT_MAX_INT < p < _FLOAT_MAX_INT for p in flat if type(p) is int):
        return None
    return flat


class _Collector:
    """The entries of one matrix as they are read: per family the entries' origins and their
    parameters in flat lists, checked at the end in arrays.

    An entry is known by its *origin*, an int: ``i * n + j`` in a matrix, the item's index
    in the ``measurements`` list. ``ij(origins)`` gives their ``(i, j)`` arrays and
    ``locate(origin) -> (value, where)`` an entry's JSON value and name, to report a
    problem found by the checks in arrays with the message of the per-entry parser.
    """

    def __init__(self, kind, n, source, ij, locate):
        self.kind, self.n, self.source, self.ij, self.locate = kind, n, source, ij, locate
        self.origins = {code: [] for code in _ARITY}
        self.flat = {code: [] for code in _ARITY}
        self.others = []  # (origin, fuzzy set)

    def __len__(self):
        return sum(len(v) for v in self.origins.values()) + len(self.others)

    def add(self, value, origin):
        """One JSON value (not None)."""
        t = type(value)
        if t is float or (t is int and -_FLOAT_MAX_INT < value < _FLOAT_MAX_INT):
            self.origins[CRISP].append(origin)
            self.flat[CRISP].append(value)  # finiteness checked in arrays
            return
        if t is dict and len(value) == 1:
            for family, params in value.items():
                fast = _FAST.get(family)
                if fast is not None and type(params) is list and len(params) == fast[1]:
                    for p in params:
                        tp = type(p)
                        if not (tp is float or (tp is int and -_FLOAT_MAX_INT < p < _FLOAT_MAX_INT)):
                            break
                    else:
                        self.origins[fast[0]].append(origin)
                        self.flat[fast[0]].extend(params)
                        return
        # Anything else through the per-entry parser (its errors name the entry).
        _, where = self.locate(origin)
        number = parse_entry(value, where, self.source)
        code = _CLASS_CODE.get(type(number))
        if code is None:
            self.others.append((origin, number))
        else:
            self.origins[code].append(origin)
            self.flat[code].extend(number.params)

    def add_many(self, values, origins):
        """Many JSON values (none None) of the given origins: each family's plain numbers
        (a number, ``{"tfn" | "gfn" | "trap" | "interval": [numbers]}``) in bulk, the rest
        one by one through :meth:`add` (its errors name the entry)."""
        types = set(map(type, values))
        if types == {dict} and set(map(len, values)) == {1}:  # the common case at C speed
            keys = list(map(next, map(iter, values)))
        elif types <= {float, int}:
            keys = list(map(type, values))
        else:
            keys = [_family_key(v) for v in values]
        distinct = set(keys)
        for key in distinct:
            at = range(len(values)) if len(distinct) == 1 else [k for k, x in enumerate(keys) if x == key]
            fast = (CRISP, 1) if key is float or key is int else _FAST.get(key) if type(key) is str else None
            flat = _plain([values[k] for k in at], key, fast)
            if flat is None:
                for k in at:
                    self.add(values[k], origins[k])
            else:
                self.origins[fast[0]].extend(origins if len(distinct) == 1 else [origins[k] for k in at])
                self.flat[fast[0]].extend(flat)

    def _fail_first(self, origins, check):
        """Run ``check(origin, value, where)`` on ``origins`` in file order (it raises for a bad one)."""
        for o in np.sort(np.asarray(origins, dtype=np.int64)).tolist():
            value, where = self.locate(o)
            check(o, value, where)

    def finish(self, diagonal: str) -> FuzzyEntries:
        """Validate in arrays and build the entries; ``diagonal``: ``"zero"`` (a measurement
        matrix: a diagonal entry must be 0), ``"keep"`` (the generic matrix: any number)."""
        origin, family, params = [], [], []
        for code, arity in _ARITY.items():
            o = np.asarray(self.origins[code], dtype=np.int64)
            p = np.full((len(o), 4), np.nan)
            if len(o):
                p[:, :arity] = np.asarray(self.flat[code], dtype=np.float64).reshape(-1, arity)
            origin.append(o)
            family.append(np.full(len(o), code, dtype=np.int8))
            params.append(p)
        others = self.others
        origin.append(np.asarray([o for o, _ in others], dtype=np.int64))
        family.append(np.full(len(others), OTHER, dtype=np.int8))
        params.append(np.full((len(others), 4), np.nan))
        origin, fam, p = np.concatenate(origin), np.concatenate(family), np.concatenate(params)
        objects = {len(origin) - len(others) + k: v for k, (_, v) in enumerate(others)}
        # What the families' constructors check (finite parameters, ordered; an interval may
        # be unbounded), and an entry failing it parsed on its own for the message.
        bad = bad_parameters(fam, p)
        self._fail_first(origin[bad], lambda o, value, where: parse_entry(value, where, self.source))
        i, j = self.ij(origin)
        if diagonal == "zero" and len(origin):
            # The measurement checks (as _check_measurement), in arrays; the first failing
            # entry is then checked on its own for the message.
            diag = i == j
            bad = diag & ~((fam == CRISP) & (p[:, 0] == 0.0))
            with np.errstate(invalid="ignore"):
                if self.kind == "distance":
                    peak, top = FuzzyEntries.peak_and_top_of(fam, p, objects)
                    bad |= ~diag & ((peak < 0) | (top < 0))
                else:  # angles: only a number without a point core can be too wide there
                    wide = (fam == TRAP) & ~(p[:, 2] - p[:, 1] <= math.pi)
                    wide |= (fam == INTERVAL) & ~(p[:, 1] - p[:, 0] <= math.pi)
                    bad |= ~diag & (wide | (fam == OTHER))
            index = {int(o): k for k, o in enumerate(origin[bad].tolist())}
            bad_at = np.flatnonzero(bad)

            def check(o, value, where):
                k = int(bad_at[index[o]])
                number = objects[k] if k in objects else FuzzyEntries(
                    self.n, i[k:k + 1], j[k:k + 1], fam[k:k + 1], p[k:k + 1]).number(0)
                _check_measurement(number, self.kind, int(i[k]), int(j[k]), where, self.source)

            self._fail_first(origin[bad], check)
        return FuzzyEntries(self.n, i, j, fam, p, objects)  # a diagonal 0 is kept (written back as given)


def _parse_matrix(rows, key, n, source) -> FuzzyEntries:
    if not isinstance(rows, list):
        raise ScenarioError(source, key, f"must be a list of {n} rows, got {_kind(rows)}")
    if len(rows) != n:
        raise ScenarioError(source, key, f"has {len(rows)} rows, but n = {n}")
    col = _Collector(key, n, source, lambda o: (o // n, o % n),
                     lambda o: (rows[o // n][o % n], f"{key}[{o // n}][{o % n}]"))
    for i, row in enumerate(rows):
        if not isinstance(row, list):
            raise ScenarioError(source, f"{key}[{i}]", f"must be a list of {n} entries, got {_kind(row)}")
        if len(row) != n:
            raise ScenarioError(source, f"{key}[{i}]", f"has {len(row)} entries, but n = {n}")
        for j, value in enumerate(row):
            if value is not None:
                col.add(value, i * n + j)
    return col.finish("keep" if key == "matrix" else "zero")


def _parse_list(items, n, source, given) -> dict:
    """The ``measurements`` list: ``{"from": i, "to": j, kind: entry, ...}`` per measured pair."""
    if not isinstance(items, list):
        raise ScenarioError(source, "measurements", f"must be a list of measured pairs, got {_kind(items)}")
    frm, to = [], []

    def ij(origins):
        return np.asarray(frm, dtype=np.intp)[origins], np.asarray(to, dtype=np.intp)[origins]

    cols = {k: _Collector(k, n, source, ij, lambda o, k=k: (items[o][k], f"measurements[{o}].{k}")) for k in LIST_KEYS}
    known = set(_ITEM_KEYS)
    add = {k: cols[k].add for k in LIST_KEYS}
    for o, item in enumerate(items):
        if type(item) is not dict:
            raise ScenarioError(source, f"measurements[{o}]",
                                f'must be an object {{"from": i, "to": j, "azimuth": ..., ...}}, got {_kind(item)}')
        if not known.issuperset(item):
            key = next(k for k in item if k not in known)
            raise ScenarioError(source, f"measurements[{o}].{key}", f"unknown key (known: {', '.join(_ITEM_KEYS)})")
        i, j = item.get("from"), item.get("to")
        if type(i) is not int or type(j) is not int or not (0 <= i < n and 0 <= j < n) or i == j:
            _bad_ends(item, o, n, source)
        frm.append(i)
        to.append(j)
        measured = False
        for kind in LIST_KEYS:
            value = item.get(kind)
            if value is not None:
                measured = True
                if kind in given:
                    raise ScenarioError(source, f"measurements[{o}].{kind}",
                                        f"the file also has the {kind} matrix: give each kind in one form only")
                add[kind](value, o)
        if not measured:  # as motion files: most likely a slip
            raise ScenarioError(source, f"measurements[{o}]", f"has no measurement: give at least one of {', '.join(LIST_KEYS)}")
    if len(items) > 1:
        key = np.asarray(frm, dtype=np.intp) * n + np.asarray(to, dtype=np.intp)
        order = np.argsort(key, kind="stable")
        rep = np.flatnonzero(key[order][1:] == key[order][:-1])
        if len(rep):
            later = order[rep + 1]
            k = int(np.argmin(later))
            first, second = int(order[rep[k]]), int(later[k])
            raise ScenarioError(source, f"measurements[{second}]",
                                f"repeats the pair from {frm[second]} to {to[second]} of measurements[{first}]")
    return {k: c.finish("zero") for k, c in cols.items() if len(c)}


def _bad_ends(item, o, n, source):
    for end in ("from", "to"):
        v = item.get(end)
        if type(v) is not int or not 0 <= v < n:
            what = "is required" if v is None else f"must be a robot index in 0..{n - 1}, got {_show(v)}"
            raise ScenarioError(source, f"measurements[{o}].{end}", what)
    raise ScenarioError(source, f"measurements[{o}]", f"from and to are both {item['from']}: a robot does not measure itself")


def parse_entry(value, where: str, source: str):
    """One matrix entry as a :class:`~fuzzloc.fuzzy.FuzzyNumber`, or ``None`` for ``null``."""
    if value is None:
        return None
    try:
        if isinstance(value, bool):
            raise ScenarioError(source, where, "a boolean is not a measurement")
        if isinstance(value, (int, float)):
            return fuzzy.crisp(_finite(value, where, source))
        if not isinstance(value, dict) or len(value) != 1:
            raise ScenarioError(
                source, where, "must be null, a number, or an object with one key of tfn, gfn, trap, interval, cuts"
            )
        (family, params), = value.items()
        if family == "cuts":
            return _parse_cuts(params, where, source)
        arity = {"tfn": 3, "gfn": 3, "trap": 4, "interval": 2}.get(family)
        if arity is None:
            raise ScenarioError(source, where, f"unknown fuzzy number {family!r} (known: tfn, gfn, trap, interval, cuts)")
        if not isinstance(params, list) or len(params) != arity:
            raise ScenarioError(source, where, f"{family} needs a list of {arity} numbers, got {_show(params)}")
        if family == "interval":  # null: an unbounded endpoint
            nums = [_number(p, where, source, allow_inf=True, unbounded=end) for p, end in zip(params, (-math.inf, math.inf))]
        else:
            nums = [_number(p, where, source) for p in params]
        maker = {"tfn": fuzzy.tfn, "gfn": fuzzy.gfn, "trap": fuzzy.trap, "interval": fuzzy.interval_fn}[family]
        return maker(*nums)
    except fuzzy.FuzzyNumberError as exc:
        raise ScenarioError(source, where, str(exc)) from None


def _number(p, where, source, allow_inf=False, unbounded=None):
    """A finite number; with ``allow_inf`` an infinite one too, and with ``unbounded`` (the
    infinity it stands for) ``null``, the files' one way to write an unbounded endpoint."""
    if p is None and unbounded is not None:
        return unbounded
    if isinstance(p, bool) or not isinstance(p, (int, float)):
        raise ScenarioError(source, where, f"expected a number, got {_show(p)}")
    if allow_inf and p in (math.inf, -math.inf):
        return float(p)
    return _finite(p, where, source)


def _finite(p, where, source):
    try:
        p = float(p)
    except OverflowError:  # an integer beyond the largest float
        raise ScenarioError(source, where, "an integer beyond the largest float (1.8e308) is not a finite number") from None
    if not math.isfinite(p):
        raise ScenarioError(source, where, f"{p} is not a finite number")
    return p


def _parse_cuts(params, where, source):
    if not isinstance(params, dict) or set(params) != {"levels", "lo", "hi"}:
        raise ScenarioError(source, where, 'cuts needs an object {"levels": [...], "lo": [...], "hi": [...]}')
    arrays = {}
    for k in ("levels", "lo", "hi"):
        v = params[k]
        if not isinstance(v, list) or not v:
            raise ScenarioError(source, f"{where}.cuts.{k}", "must be a non-empty list of numbers")
        end = {"lo": -math.inf, "hi": math.inf}.get(k)  # null: an unbounded endpoint
        arrays[k] = [_number(p, f"{where}.cuts.{k}", source, allow_inf=end is not None, unbounded=end) for p in v]
    if not (len(arrays["levels"]) == len(arrays["lo"]) == len(arrays["hi"])):
        raise ScenarioError(source, f"{where}.cuts", "levels, lo and hi must have the same length")
    return fuzzy.from_cuts(arrays["levels"], arrays["lo"], arrays["hi"])


def _check_measurement(number, key, i, j, where, source):
    if number is None:
        return
    if i == j:
        if not (isinstance(number, fuzzy.CrispFN) and number.params[0] == 0.0):
            raise ScenarioError(source, where, "a diagonal entry must be null or 0")
        return
    if key == "distance":
        peak, top = _peak_and_top(number)
        if peak < 0:
            raise ScenarioError(source, where, f"a distance must not be below 0 (peak at {peak:g})")
        if top < 0:
            raise ScenarioError(source, where, "a distance must not be below 0")
    elif not isinstance(number, (fuzzy.GaussianFN, fuzzy.TriangularFN, fuzzy.CrispFN)):  # those have a point core
        core = number.cut(1.0)
        if float(core.hi) - float(core.lo) > math.pi:
            raise ScenarioError(source, where, f"an angle entry wider than pi (core of width {float(core.hi - core.lo):.3g})")


def _peak_and_top(number):
    """The peak and the upper end of the support, from the parameters where it is cheap."""
    p = number.params
    if isinstance(number, fuzzy.GaussianFN):
        return p[0], (np.inf if p[2] > 0 else p[0])
    if isinstance(number, fuzzy.TriangularFN):
        return p[1], p[2]
    if isinstance(number, fuzzy.TrapezoidalFN):
        return 0.5 * (p[1] + p[2]), p[3]
    if isinstance(number, fuzzy.CrispFN):
        return p[0], p[0]
    if isinstance(number, fuzzy.IntervalFN):
        return 0.5 * (p[0] + p[1]) if np.isfinite(p[0] + p[1]) else p[1], p[1]
    return number.peak, (float(number.support.hi) if number.bounded else np.inf)


def _parse_truth(t, n, source):
    if not isinstance(t, dict):
        raise ScenarioError(source, "truth", f"must be an object with x, y (and heading), got {_kind(t)}")
    unknown = sorted(set(t) - set(POSE_KEYS))
    if unknown:
        raise ScenarioError(source, f"truth.{unknown[0]}", "unknown key (known: x, y, heading)")
    vals = {}
    for k in POSE_KEYS:
        if k not in t or t[k] is None:
            if k == "heading":
                continue
            raise ScenarioError(source, f"truth.{k}", "is required")
        v = t[k]
        if not isinstance(v, list) or len(v) != n:
            raise ScenarioError(source, f"truth.{k}", f"must be a list of n = {n} numbers")
        vals[k] = np.array([_finite(_number(p, f"truth.{k}[{i}]", source), f"truth.{k}[{i}]", source) for i, p in enumerate(v)])
        if k != "heading":
            _check_truth_span(vals[k], f"truth.{k}", source)
    return Truth(vals["x"], vals["y"], vals.get("heading"))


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


# ---------------------------------------------------------------- writing


def entry_to_json(number):
    """The JSON form of one fuzzy number (or ``None``)."""
    if number is None:
        return None
    if isinstance(number, fuzzy.CrispFN):
        return float(number.params[0])
    if isinstance(number, fuzzy.CutsFN):
        return {"cuts": {"levels": number.levels.tolist(), "lo": _json_bounds(number.lo), "hi": _json_bounds(number.hi)}}
    family = {fuzzy.TriangularFN: "tfn", fuzzy.GaussianFN: "gfn", fuzzy.TrapezoidalFN: "trap", fuzzy.IntervalFN: "interval"}
    for cls, key in family.items():
        if isinstance(number, cls):
            return {key: _json_bounds(number.params)}
    raise TypeError(f"cannot write {number!r} to a scenario file")


_JSON_FAMILY = {TFN: ("tfn", 3), GFN: ("gfn", 3), TRAP: ("trap", 4), INTERVAL: ("interval", 2)}


def _entries_json(e: FuzzyEntries) -> list:
    """The JSON form of every entry (from the parameter arrays, one family at a time; objects
    only for OTHER)."""
    out = [None] * len(e)
    for code in np.unique(e.family).tolist():
        at = np.flatnonzero(e.family == code)
        if code == CRISP:
            values = e.params[at, 0].tolist()
        elif code == OTHER:
            values = [entry_to_json(e.others[k]) for k in at.tolist()]
        else:
            name, arity = _JSON_FAMILY[code]
            rows = e.params[at, :arity].tolist()
            values = [{name: _json_bounds(r)} for r in rows] if code == INTERVAL else [{name: r} for r in rows]
        if len(at) == len(e):  # one family: its list as it is
            return values
        for k, v in zip(at.tolist(), values):
            out[k] = v
    return out


def _json_bounds(a):
    """Endpoints for JSON, which has no infinity: ``null`` for an unbounded one (as in result files)."""
    return [float(v) if math.isfinite(v) else None for v in np.asarray(a, float).tolist()]


def _matrix_json(e: FuzzyEntries, n: int) -> list:
    rows = [[None] * n for _ in range(n)]
    for a, b, v in zip(e.i.tolist(), e.j.tolist(), _entries_json(e)):
        rows[a][b] = v
    return rows


def _list_json(sc: Scenario, kinds) -> list:
    """The ``measurements`` list: one object per measured pair, sorted by (from, to)."""
    n = sc.n
    ents = {k: sc.entries(k) for k in kinds}
    keys = np.unique(np.concatenate([e.key for e in ents.values()])) if ents else np.zeros(0, np.intp)
    items = [{"from": int(k // n), "to": int(k % n)} for k in keys.tolist()]
    for kind, e in ents.items():
        pos = np.searchsorted(keys, e.key).tolist()
        for p, v in zip(pos, _entries_json(e)):
            items[p][kind] = v
    return items


def _listable(e: FuzzyEntries) -> bool:
    """Whether the list form holds these entries as they are: it names a matrix only through its
    measured pairs (a matrix without any would be lost) and has no pair of a robot with itself (a
    diagonal entry, such as a distance 0, would not be read back)."""
    return len(e) > 0 and not bool((e.i == e.j).any())


def scenario_to_dict(sc: Scenario, form: str = "auto") -> dict:
    """The JSON form of a scenario; ``form``: ``"matrix"``, ``"list"`` (the measurements as
    a list of measured pairs; the generic matrix stays a matrix, and so does a matrix with no
    measured entry or with an entry on its diagonal, which the list cannot hold) or ``"auto"``
    (the list for a :attr:`~Scenario.sparse` group)."""
    if form not in ("auto", "matrix", "list"):
        raise ValueError(f"form must be 'auto', 'matrix' or 'list', got {form!r}")
    if form == "auto":
        form = "list" if sc.sparse else "matrix"
    out: dict = {"format": FORMAT, "name": sc.name, "n": sc.n}
    other = sorted(str(k) for k in sc.meta if k not in _META_KEYS)
    if other:  # never dropped without a word
        raise ValueError(f"meta: {_show(other)} has no place in a scenario file (it holds {', '.join(_META_KEYS)}): "
                         "put it in meta['meta']")
    out.update({k: v for k, v in sc.meta.items() if k in _META_KEYS})
    listed = [k for k in LIST_KEYS if sc.has(k) and _listable(sc.entries(k))] if form == "list" else []
    for key in sc.kinds:
        if key not in listed:
            out[key] = _matrix_json(sc.entries(key), sc.n)
    if listed:
        out["measurements"] = _list_json(sc, listed)
    if sc.truth is not None:
        out["truth"] = {"x": sc.truth.x.tolist(), "y": sc.truth.y.tolist()}
        if sc.truth.heading is not None:
            out["truth"]["heading"] = sc.truth.heading.tolist()
    return out


def save_scenario(sc: Scenario, path, form: str = "auto") -> None:
    """Write a scenario as a ``fuzzloc-scenario/1`` JSON file (readable by :func:`load_scenario`).

    ``form``: ``"matrix"`` (``n x n`` matrices), ``"list"`` (the measured pairs, one per
    line) or ``"auto"`` (the list for a sparse group, see :attr:`Scenario.sparse`). Even as a
    list, a matrix that the list cannot hold stays a matrix: the generic ``matrix`` of ``sym``,
    a matrix with no measured entry, and one with an entry on its diagonal (such as a distance
    ``0`` written there). The text is made whole before the file is opened: a value JSON cannot
    hold leaves an existing file as it was.
    """
    d = scenario_to_dict(sc, form)
    items = d.pop("measurements", None)
    if items is None:
        text = dumps(d, indent=1)
    else:
        # One measured pair per line, the truth one array per line: large groups stay readable.
        truth = d.pop("truth", None)
        parts = ["{\n"]
        parts += [f" {dumps(k)}: {dumps(v, indent=1) if isinstance(v, list) else dumps(v)},\n" for k, v in d.items()]
        # One encoder call for the whole list (a third faster than one per pair at 5000 robots), then a
        # line per pair: "}, {" occurs only between pairs (their values are numbers and fuzzy numbers,
        # whose objects never follow one another).
        listed = dumps(items)[1:-1].replace("}, {", "},\n  {")
        parts += [' "measurements": [', "\n  " + listed if items else "", "\n ]"]
        if truth is not None:
            parts.append(',\n "truth": {' + ",".join(f"\n  {dumps(k)}: {dumps(v)}" for k, v in truth.items()) + "\n }")
        text = "".join(parts) + "\n}"
    write_text(path, text + "\n")


