"""Motion scenario files (JSON ``fuzzloc-motion/1``): a moving group over time, in memory and written.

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

Files are read by :mod:`fuzzloc.io.motion_read` (:func:`~fuzzloc.io.motion_read.load_motion`,
:func:`~fuzzloc.io.motion_read.parse_motion`). In memory a :class:`Motion` holds the times and
indices in arrays and the fuzzy numbers as :class:`~fuzzloc.entries.FuzzyEntries` used as 1-D sequences (see
:func:`sequence`): their cuts at all levels come in one vectorized call per family.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from .. import fuzzy
from ..entries import GFN, FuzzyEntries
from ..intervals import IntervalArray
from ..names import POSE_KEYS
from ..fileio import dumps, write_text
from ..errors import ScenarioError
from ..scenario_write import _entries_json
from .motion_spans import Spans, check_spans, empty_spans, spans_json

__all__ = [
    "MOTION_FORMAT",
    "KINDS",
    "MotionError",
    "MotionTruth",
    "Motion",
    "sequence",
    "build_motion",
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
    :func:`~fuzzloc.io.motion_read.load_motion`. Odometry samples are sorted by ``(robot, t)``,
    measurements by ``t`` (stable). ``meas_to[k]`` is a robot index ``0..n-1``, or ``n + k`` for landmark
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


def motion_to_dict(motion: Motion) -> dict:
    """The ``fuzzloc-motion/1`` JSON object of a motion (read back by
    :func:`~fuzzloc.io.motion_read.parse_motion` to the same arrays, numbers and ``meta``)."""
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
