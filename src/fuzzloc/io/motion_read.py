"""Motion scenario files (JSON ``fuzzloc-motion/1``) read, and validated with clear errors.

The format is described in :mod:`fuzzloc.io.motion`; every problem is one
:class:`~fuzzloc.io.motion.MotionError` line naming the file, the entry (``odometry[12].v``,
``measurements[3].to``, ``truth.t[7]``) and the reason.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..angles import angle_too_large, too_large_text
from ..entries import FuzzyEntries
from ..errors import ScenarioError, given_text, kind_of, shown
from ..names import MAX_ROBOTS, POSE_KEYS
from ..scenario import _check_truth_span
from ..scenario_read import _Collector, read_json
from .motion import (_LANDMARK, _MEAS_KEYS, _ODO_KEYS, _REQUIRED, _TOP_KEYS, KINDS, MOTION_FORMAT, Motion, MotionError,
                     MotionTruth, build_motion)
from .motion_spans import parse_spans

__all__ = ["load_motion", "parse_motion"]


def load_motion(path) -> Motion:
    """Read and validate a ``fuzzloc-motion/1`` file; raises :class:`MotionError` on any problem."""
    data, source = read_json(path, "a motion file", MotionError)
    return parse_motion(data, source)


def parse_motion(data: Any, source: str = "<motion>") -> Motion:
    """Validate a decoded motion file (a dict) and build a :class:`Motion`.

    Checks run section by section (format, keys, ``n``, ``name``, ``meta``, ``landmarks``,
    ``initial``, ``odometry``, ``measurements``, ``spans``, ``truth``); within a list, the items'
    structure and indices first, then the fuzzy numbers' parameters.
    """
    try:
        return _parse(data, source)
    except MotionError:
        raise
    except ScenarioError as exc:  # from the scenario parser's pieces (fuzzy numbers): the same line, our type
        raise MotionError(exc.source, exc.entry, exc.reason) from None


def _parse(data, source) -> Motion:
    if not isinstance(data, dict):
        raise MotionError(source, None, f"the top level must be a JSON object, got {kind_of(data)}")
    fmt = data.get("format")
    if fmt != MOTION_FORMAT:
        raise MotionError(source, "format", f"expected {MOTION_FORMAT!r}, got {given_text(data, 'format')}")
    unknown = [k for k in data if k not in _TOP_KEYS]
    if unknown:
        raise MotionError(source, unknown[0], f"unknown key (known: {', '.join(_TOP_KEYS)})")
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise MotionError(source, missing[0], "is required")
    n = data["n"]
    if type(n) is not int or not 1 <= n <= MAX_ROBOTS:
        raise MotionError(source, "n", f"must be a positive integer up to {MAX_ROBOTS}, got {shown(n)}")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise MotionError(source, "name", f"must be a string, got {kind_of(name)}")
    meta = _parse_meta(data.get("meta"), source)
    landmarks = _parse_landmarks(data.get("landmarks"), source)
    count = 0 if landmarks is None else len(landmarks[0])
    initial = _parse_initial(data.get("initial"), n, source)
    odometry = _parse_odometry(data["odometry"], n, source)
    measurements = _parse_measurements(data["measurements"], n, count, source)
    if not len(odometry[0]) and not len(measurements[0]):
        raise MotionError(source, "odometry", "the file has neither odometry nor measurements: nothing happens over time")
    spans = None
    if data.get("spans") is not None:
        spans = parse_spans(data["spans"], n, source, MotionError, _items, _reals, _robots, _numbers)
    truth = _parse_truth(data["truth"], n, source) if data.get("truth") is not None else None
    return build_motion(n, odometry, measurements, name=name, landmarks=landmarks, initial=initial, truth=truth,
                        meta=meta, spans=spans, source=source)


def _seq_ij(origins):
    # A sequence has no diagonal: column -1 keeps the collector's diagonal checks off.
    return np.asarray(origins, dtype=np.intp), np.full(len(origins), -1, dtype=np.intp)


def _collector(kind, source, locate):
    """A bulk parser of one column of fuzzy numbers (origin = row), see ``scenario_read._Collector``."""
    return _Collector(kind, 1, source, _seq_ij, locate)


def _finish(col, checks) -> FuzzyEntries:
    """The column's numbers as a sequence; ``checks``: ``"zero"`` for measurements (a distance
    not below 0, an angle's core at most pi wide), ``"keep"`` for any number."""
    e = col.finish(checks)
    return FuzzyEntries(1, e.i, np.zeros(len(e), dtype=np.intp), e.family, e.params, e.others)


def _reals(values, where, source) -> np.ndarray:
    """Finite floats from a list of JSON values; ``where(k)`` names value ``k``."""
    if not set(map(type, values)) <= {float, int}:
        k = next(k for k, v in enumerate(values) if type(v) is not float and type(v) is not int)
        raise MotionError(source, where(k), f"must be a finite number, got {shown(values[k])}")
    try:
        a = np.array(values, dtype=np.float64)
    except OverflowError:  # an integer beyond the doubles
        k = next(k for k, v in enumerate(values) if not _fits_double(v))
        raise MotionError(source, where(k), f"{shown(values[k])} is not a finite number") from None
    bad = np.flatnonzero(~np.isfinite(a))
    if len(bad):
        k = int(bad[0])
        raise MotionError(source, where(k), f"{values[k]} is not a finite number")
    return a.reshape(-1)


def _fits_double(v) -> bool:
    try:
        float(v)
    except OverflowError:
        return False
    return True


def _robots(values, n, where, source) -> np.ndarray:
    """Robot indices ``0..n-1`` from a list of JSON values."""
    if set(map(type, values)) <= {int}:
        a = np.array([v if -2**62 < v < 2**62 else -1 for v in values] if values else [], dtype=np.int64)
        bad = np.flatnonzero((a < 0) | (a >= n))
        if not len(bad):
            return a
        k = int(bad[0])
    else:
        k = next(k for k, v in enumerate(values) if type(v) is not int or not 0 <= v < n)
    raise MotionError(source, where(k), f"must be a robot index in 0..{n - 1}, got {shown(values[k])}")


def _targets(values, n, landmarks, source) -> np.ndarray:
    """Measurement targets: a robot index, or ``"L<k>"`` for landmark k (stored as ``n + k``)."""
    out = np.empty(len(values), dtype=np.int64)
    named = {}
    for o, v in enumerate(values):
        if type(v) is int and 0 <= v < n:
            out[o] = v
            continue
        code = named.get(v) if type(v) is str else None
        if code is None:
            code = named[v] = _target_code(v, o, n, landmarks, source)
        out[o] = code
    return out


def _target_code(v, o, n, landmarks, source) -> int:
    where = f"measurements[{o}].to"
    match = _LANDMARK.match(v) if type(v) is str else None
    if match is None:
        raise MotionError(source, where, f'must be a robot index in 0..{n - 1} or "L<k>" for landmark k, got {shown(v)}')
    k = int(match.group(1))
    if k >= landmarks:
        have = ("no landmarks" if not landmarks else "1 landmark (L0)" if landmarks == 1
                else f"{landmarks} landmarks (L0..L{landmarks - 1})")
        raise MotionError(source, where, f"{v} is not a landmark: the file has {have}")
    return n + k


def _items(items, section, keys, required, source):
    """Check that ``items`` is a list of objects with keys among ``keys``, ``required`` present."""
    if type(items) is not list:
        raise MotionError(source, section, f"must be a list, got {kind_of(items)}")
    known, need = set(keys), set(required)
    # At C speed for a good list: objects, no unknown key, the required ones present.
    if (set(map(type, items)) <= {dict} and all(map(known.issuperset, items))
            and (all(map(need.issubset, items)) if known != need else set(map(len, items)) <= {len(need)})):
        return
    for o, item in enumerate(items):  # the first bad item, for its message
        if type(item) is not dict:
            raise MotionError(source, f"{section}[{o}]", f"must be an object with keys {', '.join(keys)}, got {kind_of(item)}")
        if not known.issuperset(item):
            key = next(k for k in item if k not in known)
            raise MotionError(source, f"{section}[{o}].{key}", f"unknown key (known: {', '.join(keys)})")
        if not need.issubset(item):
            key = next(k for k in required if k not in item)
            raise MotionError(source, f"{section}[{o}].{key}", "is required")


def _numbers(column, rows, kind, where, checks, source) -> FuzzyEntries:
    """The JSON fuzzy numbers ``column[r]`` at ``rows`` (none null) as a sequence, parsed in
    bulk per family; ``where(r)`` names ``column[r]``; ``kind`` and ``checks`` as in :func:`_finish`."""
    col = _collector(kind, source, lambda r: (column[r], where(r)))
    col.add_many(column if isinstance(rows, range) else [column[r] for r in rows], rows)
    return _finish(col, checks)


def _required_numbers(values, section, key, source):
    """A column of fuzzy numbers that must all be given (no null)."""
    missing = next((k for k, v in enumerate(values) if v is None), None)
    if missing is not None:
        raise MotionError(source, f"{section}[{missing}].{key}", "must be a number or a fuzzy number, got null")
    return _numbers(values, range(len(values)), key, lambda r: f"{section}[{r}].{key}", "keep", source)


def _parse_meta(meta, source) -> dict:
    if meta is None:
        return {}
    if type(meta) is not dict:
        raise MotionError(source, "meta", f"must be an object, got {kind_of(meta)}")
    if "dt" in meta:  # the tracker's default step
        dt = meta["dt"]
        if type(dt) not in (int, float) or not _fits_double(dt) or not (math.isfinite(dt) and dt > 0):
            raise MotionError(source, "meta.dt", f"must be a positive number of seconds, got {shown(dt)}")
    return dict(meta)


def _parse_landmarks(items, source):
    if items is None:
        return None
    _items(items, "landmarks", ("x", "y"), ("x", "y"), source)
    coords = tuple(_required_numbers([it[k] for it in items], "landmarks", k, source) for k in ("x", "y"))
    for k, e in zip(("x", "y"), coords):
        core = e.cuts([1.0])
        bad = np.flatnonzero(~(np.isfinite(core.lo[0]) & np.isfinite(core.hi[0])))
        if len(bad):  # it would fix the world frame to nothing (and its sums would be nan)
            raise MotionError(source, f"landmarks[{int(e.i[bad[0]])}].{k}",
                              "a landmark's position must be known within a bounded core (an unbounded one is no landmark)")
    return coords


def _parse_initial(init, n, source):
    if init is None:
        return None
    if type(init) is not dict:
        raise MotionError(source, "initial", f'must be an object {{"t": time, "x": [...], "y": [...], "heading": [...]}}, got {kind_of(init)}')
    unknown = [k for k in init if k not in ("t", *POSE_KEYS)]
    if unknown:
        raise MotionError(source, f"initial.{unknown[0]}", "unknown key (known: t, x, y, heading)")
    if "t" not in init:
        raise MotionError(source, "initial.t", "is required")
    t = float(_reals([init["t"]], lambda k: "initial.t", source)[0])
    known = {}
    for key in POSE_KEYS:
        values = init.get(key)
        if values is None:  # every robot unknown
            continue
        if type(values) is not list or len(values) != n:
            got = f"{len(values)} entries" if type(values) is list else kind_of(values)
            raise MotionError(source, f"initial.{key}", f"must be a list of n = {n} entries (a fuzzy number or null per robot), got {got}")
        known[key] = _numbers(values, [i for i, v in enumerate(values) if v is not None], key,
                              lambda i, key=key: f"initial.{key}[{i}]", "keep", source)
    if "heading" in known:  # as a measured angle: an arc of more than half a turn is refused
        e = known["heading"]
        core = e.cuts([1.0])
        wide = np.flatnonzero(~(core.hi[0] - core.lo[0] <= np.pi))
        if len(wide):
            k = int(e.i[wide[0]])
            raise MotionError(source, f"initial.heading[{k}]", f"an angle wider than pi at its core (width "
                              f"{float(core.hi[0][wide[0]] - core.lo[0][wide[0]]):.3g}; null: unknown)")
    return t, known


def _parse_odometry(items, n, source):
    _items(items, "odometry", _ODO_KEYS, _ODO_KEYS, source)
    t = _reals([it["t"] for it in items], lambda k: f"odometry[{k}].t", source)
    robot = _robots([it["robot"] for it in items], n, lambda k: f"odometry[{k}].robot", source)
    order = np.lexsort((t, robot))
    same = np.flatnonzero((robot[order][1:] == robot[order][:-1]) & (t[order][1:] == t[order][:-1]))
    if len(same):  # lexsort is stable: order[same] < order[same + 1], report the earliest repeat
        k = int(np.argmin(order[same + 1]))
        first, second = int(order[same[k]]), int(order[same[k] + 1])
        raise MotionError(source, f"odometry[{second}]",
                          f"repeats the sample of robot {int(robot[second])} at t = {float(t[second])!r} of odometry[{first}]")
    v, w = (_required_numbers([it[k] for it in items], "odometry", k, source) for k in ("v", "omega"))
    return t, robot, v, w


def _parse_measurements(items, n, landmarks, source):
    _items(items, "measurements", _MEAS_KEYS, ("t", "from", "to"), source)
    t = _reals([it["t"] for it in items], lambda k: f"measurements[{k}].t", source)
    frm = _robots([it["from"] for it in items], n, lambda k: f"measurements[{k}].from", source)
    to = _targets([it["to"] for it in items], n, landmarks, source)
    same = np.flatnonzero(frm == to)
    if len(same):
        o = int(same[0])
        raise MotionError(source, f"measurements[{o}]", f"from and to are both {int(frm[o])}: a robot does not measure itself")
    columns = {k: [it.get(k) for it in items] for k in KINDS}
    rows = {k: [o for o, v in enumerate(c) if v is not None] for k, c in columns.items()}
    given = np.zeros(len(items), dtype=bool)
    for r in rows.values():
        given[r] = True
    if not given.all():
        o = int(np.flatnonzero(~given)[0])
        raise MotionError(source, f"measurements[{o}]", f"has no measurement: give at least one of {', '.join(KINDS)}")
    return t, frm, to, {k: _numbers(columns[k], r, k, lambda o, k=k: f"measurements[{o}].{k}", "zero", source)
                        for k, r in rows.items() if r}


def _parse_truth(tr, n, source) -> MotionTruth:
    if type(tr) is not dict:
        raise MotionError(source, "truth", f'must be an object {{"t": [...], "x": [...], "y": [...], "heading": [...]}}, got {kind_of(tr)}')
    keys = ("t", *POSE_KEYS)
    unknown = [k for k in tr if k not in keys]
    if unknown:
        raise MotionError(source, f"truth.{unknown[0]}", "unknown key (known: t, x, y, heading)")
    missing = [k for k in keys if tr.get(k) is None]
    if missing:
        raise MotionError(source, f"truth.{missing[0]}", "is required")
    times = tr["t"]
    if type(times) is not list or not times:
        raise MotionError(source, "truth.t", "must be a non-empty list of times")
    t = _reals(times, lambda k: f"truth.t[{k}]", source)
    back = np.flatnonzero(~(t[1:] > t[:-1]))
    if len(back):
        k = int(back[0]) + 1
        raise MotionError(source, f"truth.t[{k}]", f"{times[k]!r} is not after truth.t[{k - 1}] = {times[k - 1]!r}: truth times must increase")
    T, poses = len(t), {}
    for key in POSE_KEYS:
        rows = tr[key]
        if type(rows) is not list or len(rows) != T:
            got = f"{len(rows)} rows" if type(rows) is list else kind_of(rows)
            raise MotionError(source, f"truth.{key}", f"must be a list of one row per time ({T}, as truth.t), got {got}")
        k = next((k for k, r in enumerate(rows) if type(r) is not list or len(r) != n), None)
        if k is not None:
            got = f"{len(rows[k])} numbers" if type(rows[k]) is list else kind_of(rows[k])
            raise MotionError(source, f"truth.{key}[{k}]", f"must be a list of n = {n} numbers, got {got}")
        flat = [v for r in rows for v in r]
        poses[key] = _reals(flat, lambda k, key=key: f"truth.{key}[{k // n}][{k % n}]", source).reshape(T, n)
        if key != "heading":
            _check_truth_span(poses[key], f"truth.{key}", source, MotionError)
        elif (huge := angle_too_large(poses[key])).any():
            k, r = np.argwhere(huge)[0]
            raise MotionError(source, f"truth.heading[{k}][{r}]", too_large_text(poses[key][k, r]))
    return MotionTruth(t, poses["x"], poses["y"], poses["heading"])


# ---------------------------------------------------------------- writing
