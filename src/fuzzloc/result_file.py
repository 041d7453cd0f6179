"""Result files (``fuzzloc-result/1``, what ``fuzzloc contract`` and ``localize`` write with ``--out``),
read back and validated to the standard of scenario files: every problem names the file, the entry
and the reason (:class:`ResultError`).

What a valid file holds (as :meth:`fuzzloc.Result.to_dict` writes it):

* ``format``: ``"fuzzloc-result/1"``;
* ``levels``: distinct numbers in [0, 1], ascending; ``status``: ``"ok"`` or ``"empty"`` per level;
* ``constraints``: a list of distinct constraint names (``sym``, ``az``, ..., and ``outliers=K``); ``sweeps`` (an integer >= 0), ``converged`` (a boolean:
  ``false`` for a run stopped by its sweep limit; where absent the result's ``converged`` is
  ``None``, not known), ``seconds`` (a number >= 0) and ``truth_kept`` (a boolean per level, with
  poses) optional;
* ``matrices``: each of ``azimuth``, ``distance``, ``bearing``, ``matrix`` it holds as ``{"lo": [level][i][j],
  "hi": ...}``, or in pair form ``{"n": n, "pairs": [[i, j], ...], "lo": [level][pair], "hi": ...}``
  (all matrices of a file in one form, on the same pairs);
* ``poses`` (optional): ``reference`` (a robot), ``frame`` (``world``, ``reference`` or ``distances``)
  and ``x``, ``y``, ``heading`` as ``{"lo": [level][robot], "hi": ...}``.

A bound is a number or ``null`` (unbounded; every bound of an empty level is ``null``); on a level
reported ``ok`` no lower bound may exceed its upper bound, and the cuts of the positions and the
distances are nested (each inside the one of the ok level below it); a distance is never negative,
and a robot's distance to itself is 0 (or ``null``).
"""

from __future__ import annotations

import math
import re
from numbers import Real

import numpy as np

from .errors import ScenarioError, kind_of, shown
from .names import CONSTRAINT_NAMES, MATRIX_KEYS, POSE_KEYS, STATUS_EMPTY, STATUS_OK
from .result import RESULT_FORMAT, Result
from .scenario_read import read_json

__all__ = ["ResultError", "load_result", "parse_result"]

#: the frames a localization result may be given in (``fuzzloc.poses.pose_frame``)
FRAMES = ("world", "reference", "distances")
_TOP = {"format", "levels", "constraints", "status", "sweeps", "converged", "seconds", "matrices", "poses", "truth_kept"}


class ResultError(ScenarioError):
    """A result file that cannot be used: names the file, the entry and the reason."""


def load_result(path) -> Result:
    """Read and validate a result file; raises :class:`ResultError` on any problem."""
    data, source = read_json(path, "a result file", ResultError)
    return parse_result(data, source)


def parse_result(data, source: str = "<result>") -> Result:
    """Validate a decoded result file (a dict) and build its :class:`~fuzzloc.Result`."""

    def fail(entry, reason):
        raise ResultError(source, entry, reason)

    if not isinstance(data, dict):
        fail(None, f"the top level must be a JSON object, got {kind_of(data)}")
    if data.get("format") != RESULT_FORMAT:  # a scenario given for its result, most likely: say so
        got = "missing" if "format" not in data else f"{shown(data['format'])} is not a result"
        if data.get("format") == "fuzzloc-track/1":  # a track's figures are drawn by the run itself
            fail("format", f"{got} of a still group: a track is drawn by 'fuzzloc track --plot FILE' or '--animate FILE'")
        fail("format", f"{got} ({RESULT_FORMAT}; 'fuzzloc localize --out' writes one)")
    unknown = sorted(set(data) - _TOP)
    if unknown:
        fail(unknown[0], f"unknown key (known: {', '.join(sorted(_TOP))})")
    for key in ("levels", "constraints", "status", "matrices"):
        if key not in data:
            fail(key, "missing")
    levels = _levels(data["levels"], fail)
    L = len(levels)
    status = _strings(data["status"], "status", fail)
    if len(status) != L or any(s not in (STATUS_OK, STATUS_EMPTY) for s in status):
        fail("status", f"expected {STATUS_OK!r} or {STATUS_EMPTY!r} for each of the {L} levels, got {shown(data['status'])}")
    constraints = _strings(data["constraints"], "constraints", fail)
    for k, name in enumerate(constraints):
        if name not in CONSTRAINT_NAMES and not re.fullmatch(r"outliers=[1-9][0-9]*", name):  # localize(outliers=K)
            fail(f"constraints[{k}]", f"unknown constraint {name!r} (known: {', '.join(CONSTRAINT_NAMES)}, outliers=K)")
        if name in constraints[:k]:
            fail(f"constraints[{k}]", f"{name!r} given twice")
    sweeps, seconds = data.get("sweeps", 0), data.get("seconds", 0.0)
    if isinstance(sweeps, bool) or not isinstance(sweeps, int) or sweeps < 0:
        fail("sweeps", f"expected an integer >= 0, got {shown(sweeps)}")
    if not _number(seconds) or not 0 <= seconds < math.inf or not _within_float(seconds):
        fail("seconds", f"expected a finite number >= 0, got {shown(seconds)}")
    kept = data.get("truth_kept")
    if kept is not None and (not isinstance(kept, list) or len(kept) != L or not all(isinstance(k, bool) for k in kept)):
        fail("truth_kept", f"expected a boolean for each of the {L} levels")
    if kept is not None and "poses" not in data:
        fail("truth_kept", "only with poses: a true pose is checked against its box")
    held_empty = None if kept is None else next((l for l, (k, s) in enumerate(zip(kept, status)) if k and s == STATUS_EMPTY), None)
    if held_empty is not None:
        fail(f"truth_kept[{held_empty}]", "true on a level reported empty, which holds nothing")
    converged = data.get("converged")
    if converged is not None and not isinstance(converged, bool):
        fail("converged", f"expected true or false, got {shown(converged)}")
    ok = np.array([s == STATUS_OK for s in status])
    d = {"levels": levels.tolist(), "status": status, "constraints": constraints, "sweeps": sweeps,
         "converged": converged, "seconds": float(seconds), "matrices": data["matrices"], "truth_kept": kept}
    n = _matrices(data["matrices"], L, ok, fail)
    if "poses" in data:
        d["poses"] = _poses(data["poses"], L, n, ok, fail)
    return Result.from_dict(d)


def _matrices(matrices, L, ok, fail):
    """Check the ``matrices`` object (all full, or all in pair form on the same pairs); returns their robots
    (``None`` without a matrix)."""
    if not isinstance(matrices, dict):
        fail("matrices", f"expected an object of matrices, got {kind_of(matrices)}")
    n, pairs = None, None
    for name, m in matrices.items():
        if name not in MATRIX_KEYS:
            fail(f"matrices.{name}", f"unknown matrix (known: {', '.join(MATRIX_KEYS)})")
        entry = f"matrices.{name}"
        if isinstance(m, dict) and "n" in m and "pairs" not in m:
            fail(f"{entry}.pairs", "missing (a matrix in pair form is n, pairs, lo and hi)")
        _keys(m, {"lo", "hi", "n", "pairs"} if isinstance(m, dict) and "pairs" in m else {"lo", "hi"}, entry, fail)
        if ("pairs" in m) != (pairs is not None) and n is not None:
            fail(entry, "the matrices must all be full or all in pair form")
        if "pairs" in m:
            size, keys = _pairs(m, entry, fail)
            if pairs is not None and size != pairs[0]:
                fail(f"{entry}.n", f"{size} robots, where the matrices before it have {pairs[0]}")
            if pairs is not None and not np.array_equal(np.sort(keys), np.sort(pairs[1])):
                fail(entry, "the matrices must all be in pair form on the same pairs")
            pairs, shape = (size, keys), (L, len(keys))
        else:
            size = _robots(m["lo"], f"{entry}.lo", fail)
            if n is not None and size != n:
                fail(entry, f"a matrix of {size} robots beside one of {n}")
            shape = (L, size, size)
        n = size
        lo, hi = _bounds(m, shape, ok, entry, fail)
        if name == "distance":
            _distances(lo, hi, ok, entry, fail)
    return n


def _distances(lo, hi, ok, entry, fail):
    """Distances: never negative, nested over the ok levels, and (full matrices) 0 on the diagonal."""
    with np.errstate(invalid="ignore"):
        negative = ok.reshape((-1,) + (1,) * (lo.ndim - 1)) & (lo < 0)
    if negative.any():
        where = np.argwhere(negative)[0].tolist()
        fail(f"{entry}.lo{_index(where)}", f"a negative distance ({float(lo[tuple(where)])!r})")
    if lo.ndim == 3:
        d = np.arange(lo.shape[1])
        dl, dh = lo[:, d, d], hi[:, d, d]
        with np.errstate(invalid="ignore"):
            bad = ~((dl == 0) & (dh == 0)) & ~(np.isnan(dl) & np.isnan(dh))
        if bad.any():
            l, i = np.argwhere(bad)[0].tolist()
            fail(f"{entry}[{l}][{i}][{i}]", f"a robot's distance to itself must be 0 (or null), got [{float(dl[l, i])!r}, {float(dh[l, i])!r}]")
    _nested(lo, hi, ok, entry, fail)


def _nested(lo, hi, ok, entry, fail):
    """Each ok level's cuts inside those of the ok level below it (nested cuts; unbounded: null)."""
    levels = np.flatnonzero(ok)
    below, above = levels[:-1], levels[1:]
    with np.errstate(invalid="ignore"):
        out = (lo[above] < lo[below]) | (hi[above] > hi[below])
    if out.any():
        k, *where = np.argwhere(out)[0].tolist()
        fail(f"{entry}{_index([above[k], *where])}", f"the cut at level index {above[k]} is not inside "
             f"the one at level index {below[k]} (cuts of a result are nested)")


def _index(where) -> str:
    """``[i][j]...`` of an element's indices, as an entry names it."""
    return "".join(f"[{int(k)}]" for k in where)


def _levels(value, fail):
    if not isinstance(value, list) or not value or not all(_number(r) for r in value):
        fail("levels", f"expected a non-empty list of numbers, got {shown(value)}")
    try:
        lv = np.array(value, dtype=float)
    except OverflowError:  # an integer beyond the largest double: name it
        fail(f"levels[{next(k for k, r in enumerate(value) if not _within_float(r))}]", "a number beyond the largest float")
    if not ((lv >= 0) & (lv <= 1)).all() or (np.diff(lv) <= 0).any():
        fail("levels", f"expected distinct numbers in [0, 1] in ascending order, got {shown(value)}")
    return lv


def _strings(value, entry, fail):
    if not isinstance(value, list) or not all(isinstance(s, str) for s in value):
        fail(entry, f"expected a list of strings, got {shown(value)}")
    return list(value)


def _number(x) -> bool:
    return isinstance(x, Real) and not isinstance(x, bool)


def _within_float(x) -> bool:
    """Whether a number converts to a double (a JSON integer may be beyond the largest)."""
    try:
        float(x)
    except OverflowError:
        return False
    return True


def _keys(m, known, entry, fail):
    if not isinstance(m, dict):
        fail(entry, f"expected an object with lo and hi, got {kind_of(m)}")
    for k in sorted(known - {"n", "pairs"}):
        if k not in m:
            fail(f"{entry}.{k}", "missing")
    unknown = sorted(set(m) - known)
    if unknown:
        fail(f"{entry}.{unknown[0]}", f"unknown key (known: {', '.join(sorted(known))})")


def _robots(lo, entry, fail):
    """The robots of bounds ``[level][i]...`` (their whole shape is checked by :func:`_bounds`)."""
    if not isinstance(lo, list) or not lo or not isinstance(lo[0], list):
        fail(entry, "expected a list of levels, each a list over the robots")
    return len(lo[0])


def _pairs(m, entry, fail):
    n, ij = m.get("n"), m.get("pairs")
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 2**31 - 1:
        fail(f"{entry}.n", f"expected the number of robots, a positive integer, got {shown(n)}")
    if not isinstance(ij, list) or not all(isinstance(p, list) and len(p) == 2 and all(
            isinstance(i, int) and not isinstance(i, bool) for i in p) for p in ij):
        fail(f"{entry}.pairs", "expected a list of [i, j] pairs of robot indices")
    try:
        a = np.array(ij, dtype=np.int64).reshape(-1, 2)
    except OverflowError:  # an index beyond int64: name its pair
        k = next(k for k, p in enumerate(ij) if not all(0 <= i < n for i in p))
        fail(f"{entry}.pairs[{k}]", f"expected two distinct robots in 0..{n - 1}, got {shown(ij[k])}")
    bad = (a < 0).any(axis=1) | (a >= n).any(axis=1) | (a[:, 0] == a[:, 1])
    if bad.any():
        k = int(np.argmax(bad))
        fail(f"{entry}.pairs[{k}]", f"expected two distinct robots in 0..{n - 1}, got {ij[k]}")
    keys = a[:, 0] * n + a[:, 1]  # below 2**62: n <= 2**31 - 1
    if len(np.unique(keys)) != len(keys):
        fail(f"{entry}.pairs", "a pair is given twice")
    if not np.array_equal(np.sort(keys), np.sort(a[:, 1] * n + a[:, 0])):
        fail(f"{entry}.pairs", "each pair must be given with its reverse")
    return n, keys


def _bounds(m, shape, ok, entry, fail):
    """``m``'s ``lo`` and ``hi``: of ``shape``, numbers or null, and on the ``ok`` levels ``lo <= hi``."""
    arrays = []
    for side in ("lo", "hi"):
        try:
            a = np.array(m[side], dtype=object)
        except ValueError:  # ragged rows numpy cannot even hold as objects
            a = None
        if a is None or a.shape != shape:
            fail(f"{entry}.{side}", f"expected {' x '.join(map(str, shape))} bounds (levels first)")
        # JSON gives floats and ints exactly (no bool, no str); type() is a fast test, isinstance against an ABC is not
        flat = a.ravel().tolist()
        odd = next((k for k, x in enumerate(flat) if type(x) is not float and type(x) is not int and x is not None), None)
        if odd is not None:
            fail(_element(entry, side, shape, odd), f"expected a number or null, got {shown(flat[odd])}")
        null = np.equal(a, None)
        try:
            v = np.where(null, np.nan, a).astype(float)
        except OverflowError:  # an integer beyond the largest double
            fail(f"{entry}.{side}", "a number beyond the largest float")
        nan = np.isnan(v) & ~null
        if nan.any():
            fail(_element(entry, side, shape, int(np.flatnonzero(nan)[0])), "expected a number or null, got nan")
        arrays.append(v)
    lo, hi = arrays
    ok = ok.reshape((-1,) + (1,) * (lo.ndim - 1))
    crossed = ok & ((lo > hi) | (lo == np.inf) | (hi == -np.inf))  # Infinity on the wrong side: empty too
    if crossed.any():
        where = np.argwhere(crossed)[0].tolist()
        fail(f"{entry}{_index(where)}", f"an empty interval (lower bound {float(lo[tuple(where)])!r}, "
             f"upper bound {float(hi[tuple(where)])!r}) on a level reported ok")
    given = ~ok & ~(np.isnan(lo) & np.isnan(hi))
    if given.any():
        where = np.argwhere(given)[0].tolist()
        fail(f"{entry}{_index(where)}", "a number on a level reported empty, which holds nothing (null)")
    return lo, hi


def _element(entry, side, shape, flat_index) -> str:
    """The name of one bound of a file, ``poses.x.lo[1][2]``, from its index in the flattened array."""
    return f"{entry}.{side}" + "".join(f"[{k}]" for k in np.unravel_index(flat_index, shape))


def _poses(p, L, n, ok, fail):
    if not isinstance(p, dict):
        fail("poses", f"expected an object, got {kind_of(p)}")
    known = {"reference", "frame", *POSE_KEYS}
    unknown = sorted(set(p) - known)
    if unknown:
        fail(f"poses.{unknown[0]}", f"unknown key (known: {', '.join(sorted(known))})")
    for k in ("reference", "frame", "x", "y"):
        if k not in p:
            fail(f"poses.{k}", "missing")
    _keys(p["x"], {"lo", "hi"}, "poses.x", fail)
    n = _robots(p["x"]["lo"], "poses.x.lo", fail) if n is None else n
    ref = p["reference"]
    if isinstance(ref, bool) or not isinstance(ref, int) or not 0 <= ref < n:
        fail("poses.reference", f"expected a robot in 0..{n - 1}, got {shown(ref)}")
    if p["frame"] not in FRAMES:
        fail("poses.frame", f"expected one of {', '.join(FRAMES)}, got {shown(p['frame'])}")
    if p["frame"] == "distances" and "heading" in p:  # no angle measured: no heading is known
        fail("poses.heading", "a frame of distances alone holds no headings")
    for k in POSE_KEYS:
        if k in p:
            _keys(p[k], {"lo", "hi"}, f"poses.{k}", fail)
            lo, hi = _bounds(p[k], (L, n), ok, f"poses.{k}", fail)
            if k != "heading":  # positions are plain reals (a heading's cuts may be on other branches)
                _nested(lo, hi, ok, f"poses.{k}", fail)
    return p
