"""Scenario files (JSON ``fuzzloc-scenario/1``) read, and validated with clear errors.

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

The :class:`~fuzzloc.scenario.Scenario` built holds each matrix as a
:class:`~fuzzloc.entries.FuzzyEntries` (:mod:`fuzzloc.scenario`); :mod:`fuzzloc.scenario_write`
writes one back.
"""

from __future__ import annotations

import itertools
import json
import math
import operator
import os
from typing import Any

import numpy as np

from . import fuzzy
from .angles import angle_too_large, too_large_text
from .entries import CRISP, GFN, INTERVAL, OTHER, TFN, TRAP, FuzzyEntries, bad_parameters
from .errors import ScenarioError, given_text, kind_of, shown
from .names import MATRIX_KEYS, MAX_ROBOTS, POSE_KEYS
from .scenario import FORMAT, LIST_KEYS, Scenario, Truth, _check_truth_span

__all__ = ["load_scenario", "read_json", "parse_scenario", "parse_entry"]

KNOWN_KEYS = {"format", "name", "source", "n", "truth", "meta", "description", "measurements", *MATRIX_KEYS}
_ITEM_KEYS = ("from", "to", *LIST_KEYS)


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
        raise error(source, _where_twice(text) or exc.key, "given twice in one object (JSON would keep the last silently)") from None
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
        raise _DuplicateKey(_first_repeat(pairs))
    return d


def _first_repeat(pairs):
    """The first key of ``pairs`` given a second time."""
    seen = set()
    return next(k for k, _ in pairs if k in seen or seen.add(k))


class _Twice(dict):
    """A decoded JSON object that had a key given twice (``twice``: the first such key)."""

    twice = None


def _keep_twice(pairs):
    d = _Twice(pairs)
    if len(d) != len(pairs):
        d.twice = _first_repeat(pairs)
    return d


def _where_twice(text: str):
    """The entry of the first key given twice in the JSON ``text`` (``azimuth[0][1].gfn``), or None
    (decoded again, leniently: only once a key was found twice)."""

    def walk(v, at):
        if isinstance(v, _Twice) and v.twice is not None:
            return f"{at}.{v.twice}" if at else v.twice
        items = v.items() if isinstance(v, dict) else enumerate(v) if isinstance(v, list) else ()
        for k, sub in items:
            found = walk(sub, f"{at}[{k}]" if isinstance(v, list) else f"{at}.{k}" if at else k)
            if found:
                return found
        return None

    try:
        return walk(json.loads(text, object_pairs_hook=_keep_twice, parse_int=_json_int), "")
    except (ValueError, RecursionError):
        return None


def parse_scenario(data: Any, source: str = "<scenario>") -> Scenario:
    """Validate a decoded scenario (a dict) and build a :class:`Scenario`."""
    if not isinstance(data, dict):
        raise ScenarioError(source, None, f"the top level must be a JSON object, got {kind_of(data)}")
    fmt = data.get("format")
    if fmt != FORMAT:
        raise ScenarioError(source, "format", f"expected {FORMAT!r}, got {given_text(data, 'format')}")
    unknown = sorted(set(data) - KNOWN_KEYS)
    if unknown:
        raise ScenarioError(source, unknown[0], f"unknown key (known: {', '.join(sorted(KNOWN_KEYS))})")
    n = data.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_ROBOTS:
        raise ScenarioError(source, "n", f"must be a positive integer up to {MAX_ROBOTS}, got {shown(n)}")
    name = data.get("name", "")
    for key, kind in (("name", str), ("source", str), ("description", str), ("meta", dict)):
        if key in data and not isinstance(data[key], kind):  # kept and written back: never silently of another type
            raise ScenarioError(source, key, f"must be {'a string' if kind is str else 'an object'}, got {kind_of(data[key])}")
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
        raise ScenarioError(source, key, f"must be a list of {n} rows, got {kind_of(rows)}")
    if len(rows) != n:
        raise ScenarioError(source, key, f"has {len(rows)} rows, but n = {n}")
    col = _Collector(key, n, source, lambda o: (o // n, o % n),
                     lambda o: (rows[o // n][o % n], f"{key}[{o // n}][{o % n}]"))
    for i, row in enumerate(rows):
        if not isinstance(row, list):
            raise ScenarioError(source, f"{key}[{i}]", f"must be a list of {n} entries, got {kind_of(row)}")
        if len(row) != n:
            raise ScenarioError(source, f"{key}[{i}]", f"has {len(row)} entries, but n = {n}")
        for j, value in enumerate(row):
            if value is not None:
                col.add(value, i * n + j)
    return col.finish("keep" if key == "matrix" else "zero")


def _parse_list(items, n, source, given) -> dict:
    """The ``measurements`` list: ``{"from": i, "to": j, kind: entry, ...}`` per measured pair."""
    if not isinstance(items, list):
        raise ScenarioError(source, "measurements", f"must be a list of measured pairs, got {kind_of(items)}")
    frm, to = [], []

    def ij(origins):
        return np.asarray(frm, dtype=np.intp)[origins], np.asarray(to, dtype=np.intp)[origins]

    cols = {k: _Collector(k, n, source, ij, lambda o, k=k: (items[o][k], f"measurements[{o}].{k}")) for k in LIST_KEYS}
    known = set(_ITEM_KEYS)
    add = {k: cols[k].add for k in LIST_KEYS}
    for o, item in enumerate(items):
        if type(item) is not dict:
            raise ScenarioError(source, f"measurements[{o}]",
                                f'must be an object {{"from": i, "to": j, "azimuth": ..., ...}}, got {kind_of(item)}')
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
            what = "is required" if v is None else f"must be a robot index in 0..{n - 1}, got {shown(v)}"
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
            raise ScenarioError(source, where, f"{family} needs a list of {arity} numbers, got {shown(params)}")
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
        raise ScenarioError(source, where, f"expected a number, got {shown(p)}")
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
        raise ScenarioError(source, "truth", f"must be an object with x, y (and heading), got {kind_of(t)}")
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
        elif (huge := angle_too_large(vals[k])).any():
            i = int(np.argmax(huge))
            raise ScenarioError(source, f"truth.heading[{i}]", too_large_text(vals[k][i]))
    return Truth(vals["x"], vals["y"], vals.get("heading"))
