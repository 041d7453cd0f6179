"""Scenario files (JSON ``fuzzloc-scenario/1``) written: as ``n x n`` matrices, or as the list
of measured pairs (a sparse group), readable again by :func:`~fuzzloc.scenario_read.load_scenario`.
"""

from __future__ import annotations

import math

import numpy as np

from . import fuzzy
from .entries import CRISP, GFN, INTERVAL, OTHER, TFN, TRAP, FuzzyEntries
from .errors import shown
from .fileio import dumps, write_text
from .scenario import FORMAT, LIST_KEYS, Scenario

__all__ = ["save_scenario", "scenario_to_dict", "entry_to_json"]

_META_KEYS = ("source", "description", "meta")  # what a file holds of Scenario.meta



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
        raise ValueError(f"meta: {shown(other)} has no place in a scenario file (it holds {', '.join(_META_KEYS)}): "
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
    """Write a scenario as a ``fuzzloc-scenario/1`` JSON file (readable by :func:`~fuzzloc.scenario_read.load_scenario`).

    ``form``: ``"matrix"`` (``n x n`` matrices), ``"list"`` (the measured pairs, one per
    line) or ``"auto"`` (the list for a sparse group, see :attr:`Scenario.sparse`). Even as a
    list, a matrix that the list cannot hold stays a matrix: the generic ``matrix`` of ``sym``,
    a matrix with no measured entry, and one with an entry on its diagonal (such as a distance
    ``0`` written there). The text is made whole before the file is opened: a value JSON cannot
    hold leaves an existing file as it was.

    Raises
    ------
    OSError
        Python's own, naming the path, where the file cannot be written (``IsADirectoryError``
        for a folder, ``PermissionError``, a full disk): as ``open(path, "w")`` would.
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
