"""Motion scenario files (JSON ``fuzzloc-motion/1``): a moving group over time.

A file gives ``n`` robots' fuzzy odometry (speed ``v`` and turn rate ``omega``, each
sample holding until that robot's next one), fuzzy measurements taken at their own
times (azimuth, bearing, distance, towards a robot or a landmark ``"L<k>"``), optional
landmarks of known (fuzzy) position, optional initial poses and an optional ground
truth::

    {"format": "fuzzloc-motion/1", "n": 2, "name": "two",
     "meta": {"dt": 0.5},
     "landmarks": [{"x": 3.0, "y": {"tfn": [0.9, 1.0, 1.1]}}],
     "initial": {"t": 0.0, "x": [0.0, null], "y": [0.0, null], "heading": [null, null]},
     "odometry": [{"t": 0.0, "robot": 0, "v": {"gfn": [0.5, 0.02, 0.02]}, "omega": 0.1}, ...],
     "measurements": [{"t": 0.27, "from": 0, "to": 1, "bearing": {"gfn": [0.3, 0.05, 0.05]}},
                      {"t": 0.31, "from": 1, "to": "L0", "distance": {"tfn": [2.9, 3.0, 3.2]}}, ...],
     "truth": {"t": [0.0, 0.5], "x": [[0.0, 1.0], [0.2, 1.1]], "y": ..., "heading": ...}}

Fuzzy numbers are written as in scenario files (:func:`fuzzloc.scenario_read.parse_entry`:
a number, ``tfn``, ``gfn``, ``trap``, ``interval``, ``cuts``); ``null`` in ``initial``
means unknown. An optional ``"spans"`` list bounds the odometry over spans of time as a
whole (:mod:`fuzzloc.io.motion_spans`). Every problem is one :class:`MotionError` line naming the file, the
entry (``odometry[12].v``, ``measurements[3].to``, ``truth.t[7]``) and the reason.

In memory a :class:`Motion` holds the times and indices in arrays and the fuzzy
numbers as :class:`~fuzzloc.entries.FuzzyEntries` used as 1-D sequences (see
:func:`sequence`): their cuts at all levels come in one vectorized call per family.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import fuzzy
from ..entries import GFN, FuzzyEntries
from ..intervals import IntervalArray
from ..names import MAX_ROBOTS, POSE_KEYS
from ..fileio import dumps, write_text
from ..errors import ScenarioError, given_text, kind_of, shown
from ..scenario import _check_truth_span
from ..scenario_read import _Collector, read_json
from ..scenario_write import _entries_json
from .motion_spans import Spans, check_spans, empty_spans, parse_spans, spans_json

__all__ = [
    "MOTION_FORMAT",
    "KINDS",
    "MotionError",
    "MotionTruth",
    "Motion",
    "sequence",
    "build_motion",
    "load_motion",
    "parse_motion",
    "motion_to_dict",
    "save_motion",
]

MOTION_FORMAT = "fuzzloc-motion/1"
KINDS = ("azimuth", "bearing", "distance")
"""The measurement kinds, as keys of a ``measurements`` item."""
_TOP_KEYS = ("format", "n", "name", "meta", "landmarks", "initial", "odometry", "measurements", "spans", "truth")
_REQUIRED = ("n", "odometry", "measurements")
_ODO_KEYS = ("t", "robot", "v", "omega")
_MEAS_KEYS = ("t", "from", "to", *KINDS)
_LANDMARK = re.compile(r"L(0|[1-9][0-9]*)\Z")


class MotionError(ScenarioError):
    """A motion file that cannot be used: names the file, the entry and the reason."""


# ---------------------------------------------------------------- the in-memory form


@dataclass(frozen=True, eq=False)
class MotionTruth:
    """Ground-truth poses at increasing times ``t`` (T,): ``x``, ``y``, ``heading`` (T, n).

    Headings are radians counterclockwise from the x axis, in any branch.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.t, dtype=np.float64).reshape(-1)
        if len(t) == 0 or not np.all(np.isfinite(t)) or np.any(t[1:] <= t[:-1]):
            raise ValueError("truth times must be finite, increasing and at least one")
        object.__setattr__(self, "t", t)
        for key in POSE_KEYS:
            a = np.asarray(getattr(self, key), dtype=np.float64)
            if a.ndim != 2 or a.shape[0] != len(t) or a.shape != np.shape(self.x):
                raise ValueError(f"truth {key} has shape {a.shape}, expected (T, n) with T = {len(t)}")
            if not np.all(np.isfinite(a)):  # as a file's: a nan heading would spread through the unwrap of ``at``
                bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
                raise ValueError(f"truth {key}[{bad[0]}][{bad[1]}] is {float(a[bad])!r}: true poses must be finite")
            object.__setattr__(self, key, a)

    @property
    def n(self) -> int:
        return self.x.shape[1]

    def at(self, times) -> dict:
        """The poses at ``times``, linearly interpolated between the truth's times.

        Headings are unwrapped per robot first (no jump of 2 pi is interpolated across).

        Returns
        -------
        dict
            ``"x"``, ``"y"``, ``"heading"``: arrays ``(len(times), n)``, NaN at times outside
            ``[t[0], t[-1]]``. At a truth time the stored pose itself (heading unwrapped).
        """
        return self._interpolated(*self._bracket(times))

    def _interpolated(self, inside, k, k1, w) -> dict:
        """:meth:`at` on the bracketing of its times (:meth:`_bracket`)."""
        w = np.where(inside, w, 0.0)[:, None]
        out = {}
        for key, a in (("x", self.x), ("y", self.y), ("heading", np.unwrap(self.heading, axis=0))):
            v = (1.0 - w) * a[k] + w * a[k1]  # w = 0 and w = 1 give the stored values exactly
            v[~inside] = np.nan
            out[key] = v
        return out

    def _bracket(self, times):
        """For each of ``times``: whether it lies within the truth's times, the truth times ``k``
        and ``k1`` around it and its fraction ``w`` of the way (``k = k1``, ``w = 0`` for a truth
        of one time)."""
        q = np.asarray(times, dtype=np.float64).reshape(-1)
        t = self.t
        inside = (q >= t[0]) & (q <= t[-1])
        if len(t) == 1:
            k = np.zeros(len(q), dtype=np.intp)
            return inside, k, k, np.zeros(len(q))
        k = np.clip(np.searchsorted(t, q, side="right") - 1, 0, len(t) - 2)
        with np.errstate(invalid="ignore"):
            w = (q - t[k]) / (t[k + 1] - t[k])
        return inside, k, k + 1, w

    def judged_at(self, times) -> dict:
        """The poses at ``times`` as a truth check takes them: :meth:`at`, with ``"slack"``
        ``(len(times), n)``, how far the true position may lie from the interpolated one.

        At a truth time the slack is 0. Between two truth times the robot is taken to drive
        the arc of constant speed and turn rate joining their poses (the simulator's model
        between its steps; the real robots' over a tenth of a second): at any time between,
        its position lies within the arc's sagitta ``L tan(|φ| / 4) / 2`` of the chord's point
        (``L`` the chord, ``φ`` the heading change, at most π; plus the rounding of the
        interpolation), and its heading is the linear one. Between two truth poses whose
        headings differ by more than π (a turn beyond half a turn, or headings written modulo
        2π: they cannot be told apart) the pose is NaN: not judged.
        """
        inside, k, k1, w = self._bracket(times)
        out = self._interpolated(inside, k, k1, w)
        between = ((w > 0) & (w < 1))[:, None]  # strictly between two truth times (none for one time)
        chord = np.hypot(self.x[k1] - self.x[k], self.y[k1] - self.y[k])
        turn = np.abs(self.heading[k1] - self.heading[k])
        sagitta = 0.5 * chord * np.tan(np.minimum(turn, np.pi) / 4) * (1 + 1e-9)
        rounding = 4 * np.finfo(float).eps * np.maximum(np.abs(self.x[k]) + np.abs(self.x[k1]),
                                                        np.abs(self.y[k]) + np.abs(self.y[k1]))
        slack = np.where(between, sagitta + rounding, 0.0)
        unknown = between & ~(turn <= np.pi)
        for key in ("x", "y", "heading"):
            out[key] = np.where(unknown, np.nan, out[key])
        out["slack"] = np.where(unknown, 0.0, slack)
        return out


@dataclass(frozen=True, eq=False)
class Motion:
    """A moving group: odometry and measurements over time (see the module's docstring).

    Build one with :func:`build_motion` (which sorts and checks) or read one with
    :func:`load_motion`. Odometry samples are sorted by ``(robot, t)``, measurements by
    ``t`` (stable). ``meas_to[k]`` is a robot index ``0..n-1``, or ``n + k`` for landmark
    ``k`` (``"L<k>"`` in files). An odometry sample holds from its time until the robot's
    next sample (the last one until :attr:`t_end`); before a robot's first sample its
    inputs are unknown.
    """

    n: int
    name: str
    odo_t: np.ndarray
    odo_robot: np.ndarray
    meas_t: np.ndarray
    meas_from: np.ndarray
    meas_to: np.ndarray
    landmarks: int = 0
    initial_t: float | None = None
    truth: MotionTruth | None = None
    meta: dict = field(default_factory=dict)
    #: bounds over spans of time (``fuzzloc.io.motion_spans``; none by default)
    spans: Spans = field(default_factory=empty_spans)
    #: where it comes from (the file read, named in warnings about its data)
    source: str = "<motion>"
    # The fuzzy numbers, as 1-D sequences (see `sequence`): "v", "omega" (rows = odometry
    # rows), the kinds present (rows = the measurements that have it), "landmark_x",
    # "landmark_y", and "initial_x", "initial_y", "initial_heading" (rows = robots known).
    _numbers: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        for key, dtype in (("odo_t", np.float64), ("odo_robot", np.int64), ("meas_t", np.float64),
                           ("meas_from", np.int64), ("meas_to", np.int64)):
            object.__setattr__(self, key, np.asarray(getattr(self, key), dtype=dtype).reshape(-1))
        object.__setattr__(self, "meta", dict(self.meta or {}))
        if self.initial_t is not None:
            object.__setattr__(self, "initial_t", float(self.initial_t))
        _check_motion(self)
        check_spans(self.spans, self.n)

    def __repr__(self):
        return (f"Motion(n={self.n}, name={self.name!r}, {len(self.odo_t)} odometry samples, "
                f"{len(self.meas_t)} measurements, {self.landmarks} landmarks"
                f"{', truth' if self.truth is not None else ''})")

    @property
    def kinds(self) -> tuple:
        """The measurement kinds present, in the order of :data:`KINDS`."""
        return tuple(k for k in KINDS if k in self._numbers)

    def has_gaussian_numbers(self) -> bool:
        """Whether some number of the run is a ``gfn`` (whose cuts a compiled table routine computes)."""
        return any(bool(np.any(e.family == GFN)) for e in self._numbers.values())

    def odometry_cuts(self, levels) -> tuple[IntervalArray, IntervalArray]:
        """The cuts of every sample's speed and turn rate: two ``(L, K)`` interval arrays."""
        return (_cuts(self._numbers["v"], levels, lambda k: f"the speed v of {self._odometry_name(k)}"),
                _cuts(self._numbers["omega"], levels, lambda k: f"the turn rate omega of {self._odometry_name(k)}"))

    def _odometry_name(self, k):
        return f"the odometry sample of robot {self.odo_robot[k]} at t = {float(self.odo_t[k])!r}"

    def _target_name(self, j):
        return f"robot {j}" if j < self.n else f"landmark L{j - self.n}"

    def measurement_cuts(self, kind, levels) -> tuple[np.ndarray, IntervalArray]:
        """The measurements of ``kind``: their rows into ``meas_*`` (increasing) and their cuts ``(L, rows)``."""
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
        e = self._numbers.get(kind, _EMPTY)
        return e.i.astype(np.int64), _cuts(e, levels, lambda k: (
            f"the {kind} from robot {self.meas_from[k]} to {self._target_name(self.meas_to[k])} at t = {float(self.meas_t[k])!r}"))

    def span_cuts(self, kind, levels) -> tuple[np.ndarray, IntervalArray]:
        """The spans with ``kind`` (``"turn"``, ``"sweep"``, ``"distance"``): their rows and cuts ``(L, rows)``."""
        return self.spans.cuts(kind, levels, _cuts)

    def landmark_cuts(self, levels) -> tuple[IntervalArray, IntervalArray]:
        """The cuts of the landmarks' positions: ``x``, ``y``, each ``(L, landmarks)``."""
        return tuple(_cuts(self._numbers.get("landmark_" + c, _EMPTY), levels, lambda k, c=c: f"the {c} of landmark L{k}")
                     for c in ("x", "y"))

    def initial_cuts(self, levels) -> dict:
        """The cuts of the initial poses: ``"x"``, ``"y"``, ``"heading"`` -> ``(L, n)``, unbounded where unknown."""
        L = np.asarray(levels, dtype=np.float64).reshape(-1).size
        out = {}
        for key in POSE_KEYS:
            lo, hi = np.full((L, self.n), -np.inf), np.full((L, self.n), np.inf)
            e = self._numbers.get("initial_" + key, _EMPTY)
            if len(e):
                c = _cuts(e, levels, lambda i, key=key: f"the initial {key} of robot {i}")
                lo[:, e.i], hi[:, e.i] = c.lo, c.hi
            out[key] = IntervalArray.wrap(lo, hi)
        return out

    @property
    def t_start(self) -> float:
        """The earliest of the initial time, the first odometry sample and the first measurement."""
        times = [self.initial_t] if self.initial_t is not None else []
        times += [float(self.odo_t.min())] if len(self.odo_t) else []
        times += [float(self.meas_t[0])] if len(self.meas_t) else []
        return min(times) if times else math.nan

    @property
    def t_end(self) -> float:
        """The latest of the last odometry sample and the last measurement (the initial time without either)."""
        times = [float(self.odo_t.max())] if len(self.odo_t) else []
        times += [float(self.meas_t[-1])] if len(self.meas_t) else []
        if not times:
            return self.initial_t if self.initial_t is not None else math.nan
        return max(times)


_EMPTY = FuzzyEntries.empty(1)


def _cuts(e: FuzzyEntries, levels, name) -> IntervalArray:
    """The cuts of a sequence; a level 0 on an unbounded number is an error naming it by
    ``name(row)`` (what it is, not its place in a file: the lists are sorted in memory)."""
    lv = np.asarray(levels, dtype=np.float64).reshape(-1)
    if len(e) and lv.size and lv[0] <= 0:
        bad = np.flatnonzero(~e.bounded())
        if len(bad):
            k = int(bad[0])
            raise fuzzy.FuzzyNumberError(
                f"{name(int(e.i[k]))} is {e.number(k)!r}, whose support is unbounded: "
                f"levels must be > 0, got levels[0]={lv[0]:g}")
    return e.cuts(lv)


def _check_motion(m: Motion):
    """The invariants of a :class:`Motion` (``ValueError``: a program's mistake, not a file's)."""
    n, K, M = m.n, len(m.odo_t), len(m.meas_t)
    if len(m.odo_robot) != K or len(m.meas_from) != M or len(m.meas_to) != M:
        raise ValueError("odo_t and odo_robot, meas_t, meas_from and meas_to must have matching lengths")
    r, t = m.odo_robot, m.odo_t
    if K and (r.min() < 0 or r.max() >= n or not np.all(np.isfinite(t))):
        raise ValueError("odometry robots must be in 0..n-1 and times finite")
    if K > 1 and not np.all((r[1:] > r[:-1]) | ((r[1:] == r[:-1]) & (t[1:] > t[:-1]))):
        raise ValueError("odometry must be sorted by (robot, t), one sample per robot and time")
    if M and (not np.all(np.isfinite(m.meas_t)) or np.any(m.meas_t[1:] < m.meas_t[:-1])):
        raise ValueError("measurement times must be finite and sorted")
    if M and (m.meas_from.min() < 0 or m.meas_from.max() >= n or m.meas_to.min() < 0
              or m.meas_to.max() >= n + m.landmarks or np.any(m.meas_from == m.meas_to)):
        raise ValueError("measurements go from a robot to another robot or to a landmark n + k")
    sizes = {"v": K, "omega": K, "landmark_x": m.landmarks, "landmark_y": m.landmarks}
    for key, size in sizes.items():
        e = m._numbers.get(key, _EMPTY)
        if len(e) != size or not np.array_equal(e.i, np.arange(size)):
            raise ValueError(f"{key}: expected {size} numbers, one per row, got {len(e)}")
    covered = np.zeros(M, dtype=bool)
    for kind in KINDS:
        e = m._numbers.get(kind, _EMPTY)
        if len(e) and (e.i[0] < 0 or e.i[-1] >= M):
            raise ValueError(f"{kind}: rows outside the {M} measurements")
        covered[e.i] = True
    if not covered.all():
        raise ValueError(f"measurement {int(np.flatnonzero(~covered)[0])} has no kind")
    for key in POSE_KEYS:
        e = m._numbers.get("initial_" + key, _EMPTY)
        if len(e) and (m.initial_t is None or e.i[0] < 0 or e.i[-1] >= n):
            raise ValueError(f"initial {key}: rows must be robots, and initial_t given")
    if m.truth is not None and m.truth.n != n:
        raise ValueError(f"the truth has {m.truth.n} robots, but n = {n}")


def sequence(family, params, rows=None, others=None) -> FuzzyEntries:
    """Fuzzy numbers as a 1-D sequence: a :class:`~fuzzloc.entries.FuzzyEntries` of
    ``n = 1`` whose number ``k`` sits at entry ``(rows[k], 0)`` (default ``rows = 0..K-1``).

    Parameters
    ----------
    family : int or array of int
        Family codes of :data:`fuzzloc.entries.FAMILIES` (one for all, or one per number).
    params : float array (K, 4)
        The parameters, in the leading columns.
    rows : array of int, optional
        Distinct rows (the numbers are sorted by them).
    others : dict, optional
        Index -> fuzzy set, for numbers of family ``OTHER``.
    """
    params = np.asarray(params, dtype=np.float64).reshape(-1, 4)
    K = len(params)
    family = np.broadcast_to(np.asarray(family, dtype=np.int8), (K,))
    rows = np.arange(K) if rows is None else np.asarray(rows, dtype=np.intp).reshape(-1)
    return FuzzyEntries(1, rows, np.zeros(K, dtype=np.intp), family, params, others)


def _reindex(e: FuzzyEntries, new_row) -> FuzzyEntries:
    """The numbers of ``e`` at rows ``new_row[e.i]`` (a permutation applied)."""
    return FuzzyEntries(1, np.asarray(new_row)[e.i], np.zeros(len(e), dtype=np.intp), e.family, e.params, e.others)


def build_motion(n, odometry, measurements, name="", landmarks=None, initial=None, truth=None, meta=None,
                 spans=None, source="<motion>") -> Motion:
    """A :class:`Motion` from arrays in any order (sorted here).

    Parameters
    ----------
    n : int
    odometry : tuple ``(t, robot, v, omega)``
        Arrays (K,) and two sequences (:func:`sequence`) whose row ``k`` is sample ``k``.
    measurements : tuple ``(t, from, to, numbers)``
        Arrays (M,) (``to``: a robot, or ``n + k`` for landmark ``k``) and a dict kind ->
        sequence whose rows are the measurements that have that kind.
    landmarks : tuple ``(x, y)`` of sequences, optional
    initial : tuple ``(t, numbers)``, optional
        ``numbers``: dict ``"x" | "y" | "heading"`` -> sequence whose rows are the robots known.
    truth : MotionTruth, optional
    meta : dict, optional
    spans : Spans, optional
    source : str, optional
        Where it comes from (a file's path), named in warnings about its data.

    Raises
    ------
    ValueError
        If the pieces do not fit together.
    """
    ot, orob, v, omega = odometry
    ot, orob = np.asarray(ot, dtype=np.float64).reshape(-1), np.asarray(orob, dtype=np.int64).reshape(-1)
    order = np.lexsort((ot, orob))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    mt, mfrom, mto, numbers = measurements
    mt = np.asarray(mt, dtype=np.float64).reshape(-1)
    morder = np.argsort(mt, kind="stable")
    mrank = np.empty_like(morder)
    mrank[morder] = np.arange(len(morder))
    nums = {"v": _reindex(v, rank), "omega": _reindex(omega, rank)}
    for kind, e in numbers.items():
        if kind not in KINDS:
            raise ValueError(f"unknown measurement kind {kind!r} (known: {', '.join(KINDS)})")
        if len(e):
            nums[kind] = _reindex(e, mrank)
    count = 0
    if landmarks is not None:
        nums["landmark_x"], nums["landmark_y"] = landmarks
        count = len(landmarks[0])
    initial_t = None
    if initial is not None:
        initial_t, known = initial
        nums.update({"initial_" + k: e for k, e in known.items() if len(e)})
    return Motion(n=int(n), name=name, odo_t=ot[order], odo_robot=orob[order], meas_t=mt[morder],
                  meas_from=np.asarray(mfrom, dtype=np.int64).reshape(-1)[morder],
                  meas_to=np.asarray(mto, dtype=np.int64).reshape(-1)[morder], landmarks=count,
                  initial_t=initial_t, truth=truth, meta=dict(meta or {}), _numbers=nums,
                  spans=empty_spans() if spans is None else spans, source=str(source))


# ---------------------------------------------------------------- reading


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
    return MotionTruth(t, poses["x"], poses["y"], poses["heading"])


# ---------------------------------------------------------------- writing


def motion_to_dict(motion: Motion) -> dict:
    """The ``fuzzloc-motion/1`` JSON object of a motion (read back by :func:`parse_motion`
    to the same arrays, numbers and ``meta``)."""
    m, nums = motion, motion._numbers
    out: dict = {"format": MOTION_FORMAT, "name": m.name, "n": m.n}
    if m.meta:
        out["meta"] = m.meta
    if m.landmarks:
        out["landmarks"] = [{"x": a, "y": b} for a, b in zip(_entries_json(nums["landmark_x"]), _entries_json(nums["landmark_y"]))]
    if m.initial_t is not None:
        out["initial"] = {"t": m.initial_t}
        for key in POSE_KEYS:
            values = [None] * m.n
            e = nums.get("initial_" + key, _EMPTY)
            for i, v in zip(e.i.tolist(), _entries_json(e)):
                values[i] = v
            out["initial"][key] = values
    out["odometry"] = [{"t": t, "robot": r, "v": v, "omega": w} for t, r, v, w in zip(
        m.odo_t.tolist(), m.odo_robot.tolist(), _entries_json(nums["v"]), _entries_json(nums["omega"]))]
    to = [j if j < m.n else f"L{j - m.n}" for j in m.meas_to.tolist()]
    items = [{"t": t, "from": i, "to": j} for t, i, j in zip(m.meas_t.tolist(), m.meas_from.tolist(), to)]
    for kind in m.kinds:
        e = nums[kind]
        for row, v in zip(e.i.tolist(), _entries_json(e)):
            items[row][kind] = v
    out["measurements"] = items
    if len(m.spans):
        out["spans"] = spans_json(m.spans, _entries_json)
    if m.truth is not None:
        out["truth"] = {"t": m.truth.t.tolist(), **{k: getattr(m.truth, k).tolist() for k in POSE_KEYS}}
    return out


def save_motion(motion: Motion, path) -> None:
    """Write a motion as a ``fuzzloc-motion/1`` file: one sample, measurement or truth row per line
    (the text made whole before the file is opened)."""
    d = motion_to_dict(motion)
    parts = ["{"]
    for k, (key, value) in enumerate(d.items()):
        parts.append(("," if k else "") + f"\n {dumps(key)}: ")
        if type(value) is list and value:
            # One encoder call for the whole list (several times faster than one per item),
            # then a line per item: "}, {" occurs only between items (their values are
            # numbers, "L<k>" and fuzzy numbers, whose objects never follow one another).
            parts.append("[\n  " + dumps(value)[1:-1].replace("}, {", "},\n  {") + "\n ]")
        elif key == "truth":
            # A row of numbers per line ("], [" occurs only between rows).
            parts.append("{" + ",".join(f"\n  {dumps(a)}: " + (dumps(v) if a == "t" else
                                        "[\n   " + dumps(v)[1:-1].replace("], [", "],\n   [") + "\n  ]")
                                        for a, v in value.items()) + "\n }")
        else:
            parts.append(dumps(value))
    write_text(path, "".join(parts) + "\n}\n")
