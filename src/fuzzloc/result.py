"""Result of a contraction: levels, contracted matrices (and poses), status per level."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from fractions import Fraction

import numpy as np

from .angles import in_arc
from .arguments import check_index, not_numbers
from .contractors import empty_out_levels
from .fuzzy import FuzzyArray
from .intervals import IntervalArray
from .measurements import MISSING, dense_cuts
from .names import POSE_KEYS, STATUS_EMPTY, STATUS_OK
from .pairs import Pairs
from .poses import gauge_robots
from .regions import point_membership

__all__ = ["Result", "RESULT_FORMAT"]

RESULT_FORMAT = "fuzzloc-result/1"


def _bounds_to_json(a: np.ndarray):
    """Nested lists with ``None`` for unbounded (and empty) endpoints."""
    return np.where(np.isfinite(a), a, None).tolist()


@dataclass
class Result:
    """The outcome of :func:`fuzzloc.contract`.

    Attributes
    ----------
    levels : ndarray (L,)
    constraints : tuple of str
    matrices : dict of name -> FuzzyArray
        Contracted matrices, cuts of shape ``(L, n, n)``; for a sparse group (``pairs`` set)
        in pair form, ``(L, E)`` over ``pairs`` (the entries not stored are missing: see
        :meth:`dense`, :meth:`entry`).
    initial : dict of name -> FuzzyArray
        The measurement matrices before contraction (same form as ``matrices``).
    status : list of str
        Per level, ``"ok"`` or ``"empty"`` (the measurements are inconsistent there).
    sweeps : int
    seconds : float
    pairs : Pairs or None
        The stored pairs of a sparse group (:class:`~fuzzloc.pairs.Pairs`), ``None`` for
        full matrices.
    """

    levels: np.ndarray
    constraints: tuple
    matrices: dict
    initial: dict = field(default_factory=dict)
    status: list = field(default_factory=list)
    sweeps: int = 0
    seconds: float = 0.0
    converged: bool | None = True
    poses: dict = field(default_factory=dict)
    reference: int | None = None
    frame: str | None = None
    truth: object = None
    pairs: object = None
    #: per level, whether the run that wrote a result file found the truth inside (the file's
    #: ``truth_kept``; ``None`` otherwise): what :meth:`truth_kept` answers without a truth
    recorded_truth_kept: tuple | None = None

    @property
    def n(self) -> int | None:
        """The number of robots (``None`` for a result with no matrix and no pose)."""
        if self.pairs is not None:
            return self.pairs.n
        for f in list(self.matrices.values()) + list(self.poses.values()):
            return f.cuts.shape[-1]
        return None

    def _matrix_named(self, name):
        if name not in self.matrices:
            raise ValueError(f"no matrix {name!r} in the result (it has {', '.join(self.matrices) or 'none'})")

    def dense(self, name: str, initial: bool = False) -> FuzzyArray:
        """Matrix ``name`` (of ``initial`` with ``initial=True``) as a full ``(L, n, n)`` fuzzy
        array: the stored entries, the others missing (any angle, any distance >= 0), the
        diagonal 0, every entry empty on a level reported ``"empty"``. O(L n²) memory."""
        self._matrix_named(name)
        if initial and name not in self.initial:  # a result read back: its file holds no initial cuts
            raise ValueError(f"dense({name!r}, initial=True): the result holds no initial cuts (a result file records "
                             "only the contracted ones: contract its scenario again, or cut its measurements)")
        f = (self.initial if initial else self.matrices)[name]
        if self.pairs is None:
            return f
        full = dense_cuts(name, f.cuts, self.pairs)
        if not initial and self.any_empty:
            full = empty_out_levels({name: full}, ~self.ok_levels)[name]
        return FuzzyArray(self.levels, full)

    def entry(self, name: str, i: int, j: int) -> IntervalArray:
        """The cuts ``(L,)`` of entry ``(i, j)`` of matrix ``name``, in either form."""
        self._matrix_named(name)
        check_index(i, self.n, "robot")
        check_index(j, self.n, "robot")
        c = self.matrices[name].cuts
        if self.pairs is None:
            return c[:, i, j]
        e = int(self.pairs.find(i, j))
        if e >= 0:
            return c[:, e]
        if not (0 <= i < self.pairs.n and 0 <= j < self.pairs.n):
            raise IndexError(f"entry ({i}, {j}) is outside 0..{self.pairs.n - 1}")
        m = MISSING[name] if i != j or name == "matrix" else IntervalArray(0.0, 0.0)
        lo, hi = np.full(len(self.levels), float(m.lo)), np.full(len(self.levels), float(m.hi))
        empty = ~self.ok_levels
        lo[empty], hi[empty] = np.nan, np.nan
        return IntervalArray.wrap(lo, hi, check=False)

    def dense_view(self) -> "Result":
        """This result with full ``(L, n, n)`` matrices (itself if they are already):
        for code written for small groups. O(L n²) memory."""
        if self.pairs is None:
            return self
        return replace(self, matrices={k: self.dense(k) for k in self.matrices},
                       initial={k: self.dense(k, initial=True) for k in self.initial}, pairs=None)

    def truth_in_frame(self):
        """The true poses in the result's relative frame (``None`` without a truth, or in the frame of
        the reference robot's heading when the truth has no headings: its rotation is then unknown)."""
        t = self.truth
        if t is None or self.reference is None or (self.frame not in ("world", "distances") and t.heading is None):
            return None
        r = self.reference
        dx, dy = np.asarray(t.x) - t.x[r], np.asarray(t.y) - t.y[r]
        if self.frame == "world":
            return {"x": dx, "y": dy, "heading": None if t.heading is None else np.asarray(t.heading)}
        if self.frame == "distances":
            a, b = gauge_robots(len(dx), r)
            th = np.arctan2(dy[a], dx[a]) if a is not None else 0.0
            c, s = np.cos(th), np.sin(th)
            px, py = c * dx + s * dy, -s * dx + c * dy
            # the mirror image where the frame keeps the third robot on the y >= 0 side (decided
            # exactly: a robot within rounding of the axis had its rounded y of the other sign); with
            # the axis robot at the reference's place the rotation is free (none is made), and b's
            # own offset decides (the sign of a difference of doubles is exact)
            axis_free = a is not None and dx[a] == 0.0 and dy[a] == 0.0
            if b is not None and (dy[b] < 0.0 if axis_free else _exact_cross(t.x, t.y, r, a, b) < 0):
                py = -py
            if a is not None:
                py[a] = 0.0  # on the axis by definition (the rotation above rounds)
            return {"x": px, "y": py, "heading": None}
        th = t.heading[r]
        c, s = np.cos(th), np.sin(th)
        head = None if t.heading is None else np.asarray(t.heading) - th
        return {"x": c * dx + s * dy, "y": -s * dx + c * dy, "heading": head}

    def truth_kept(self):
        """Per level, whether every true pose lies in its box (``None`` without a truth or poses).

        ``x`` and ``y`` must lie in their intervals, within the rounding of the frame's
        transform (:meth:`_frame_slack`), a heading in its arc modulo 2π (:func:`~fuzzloc.angles.in_arc`).
        An empty level keeps nothing: ``False`` there. A result read from a file without its
        truth answers what the file records (``recorded_truth_kept``).
        """
        if self.truth is None:  # read from a file without its scenario: the file's record, if any
            kept = self.recorded_truth_kept if "x" in self.poses else None
            return None if kept is None else np.array(kept, dtype=bool)
        t = self.truth_in_frame()
        if t is None or "x" not in self.poses:
            return None
        slack = self._frame_slack(t)
        kept = np.ones(len(self.levels), dtype=bool)
        for k in POSE_KEYS:
            if k not in self.poses or t.get(k) is None:
                continue
            c, v = self.poses[k].cuts, np.asarray(t[k], float)[None, :]
            with np.errstate(invalid="ignore"):
                if k == "heading":
                    inside = in_arc(v, c.lo, c.hi)
                else:
                    inside = (c.lo - slack <= v) & (v <= c.hi + slack)
            kept &= inside.all(axis=1)
        return kept

    @staticmethod
    def _frame_slack(t):
        """Per robot, how far the computed true position in the frame may lie from the exact one.

        The offsets, the rotation (``atan2``, ``cos``, ``sin``, two products and a sum) round:
        a few ulps of the distance to the reference. Without it a box contracted exactly onto
        the truth (crisp distances of collinear robots: ``y = [0, 0]``) read as lost.
        """
        e = 16.0 * np.finfo(float).eps * np.hypot(t["x"], t["y"])
        # An offset that overflowed (a truth edited in memory) is no slack: it reads as outside.
        return np.where(np.isfinite(e), e, 0.0)

    def robots_outside(self, level: int) -> np.ndarray:
        """The robots whose true position is outside its box at level index ``level``."""
        check_index(level, len(self.levels), "level index")
        if not self.poses:
            raise ValueError("robots_outside: the result has no poses (make it with fuzzloc.localize)")
        t = self.truth_in_frame()
        if t is None:
            raise ValueError("robots_outside: the result has no truth in its frame ("
                             + ("no truth was given: its scenario has none, or a result file, which records only "
                                "truth_kept per level, was read without its scenario" if self.truth is None else
                                "the frame turns with the reference robot's heading, which the truth lacks") + ")")
        X, Y = self.poses["x"].cuts[level], self.poses["y"].cuts[level]
        e = self._frame_slack(t)  # as truth_kept
        with np.errstate(invalid="ignore"):
            inside = (X.lo - e <= t["x"]) & (t["x"] <= X.hi + e) & (Y.lo - e <= t["y"]) & (t["y"] <= Y.hi + e)
        return np.flatnonzero(~inside)

    def membership(self, robot: int, x, y, refine: bool = True):
        """The membership of points ``(x, y)`` in the fuzzy region of ``robot``.

        The highest computed level at which the point may be the robot's position (0 if
        none): it lies in the robot's position box and, with ``refine``, passes the pair
        relations with every other robot (the paper's ``sup r chi`` over the computed
        levels). Only impossible positions are excluded, so it is never below the exact
        membership read at the same levels. The exact membership itself may lie between
        two computed levels: it is at most the next computed level above this value (1
        above the highest level).
        """
        if "x" not in self.poses:
            raise ValueError("this result has no poses: use fuzzloc.localize")
        check_index(robot, self.poses["x"].cuts.shape[1], "robot")
        for name, v in (("x", x), ("y", y)):
            if not_numbers(np.asarray(v)):
                raise ValueError(f"membership: {name} must be numbers, got {v!r}")
        try:
            fx, fy = np.asarray(x, float), np.asarray(y, float)
        except (ValueError, TypeError):  # a complex number, a ragged list, ...
            raise ValueError(f"membership: x and y must be real numbers, got {x!r} and {y!r}"[:300]) from None
        try:
            x, y = np.broadcast_arrays(fx, fy)
        except ValueError:
            raise ValueError(f"membership: x and y must have shapes that broadcast together, got {np.shape(x)} and "
                             f"{np.shape(y)}") from None
        for name, v in (("x", x), ("y", y)):
            bad = ~np.isfinite(v)  # None reads as nan: a membership of 0 would say "impossible"
            if bad.any():
                got = float(v[bad].flat[0])
                raise ValueError(f"membership: {name} must be finite numbers, got {got!r}{' (or None)' if got != got else ''}")
        if refine:
            return np.minimum(point_membership(self, robot, x, y), self.membership(robot, x, y, refine=False))
        X, Y = self.poses["x"].cuts[:, robot], self.poses["y"].cuts[:, robot]
        inside = (X.lo.reshape((-1,) + (1,) * x.ndim) <= x) & (x <= X.hi.reshape((-1,) + (1,) * x.ndim))
        inside &= (Y.lo.reshape((-1,) + (1,) * y.ndim) <= y) & (y <= Y.hi.reshape((-1,) + (1,) * y.ndim))
        lv = self.levels.reshape((-1,) + (1,) * x.ndim)
        return np.max(np.where(inside, lv, 0.0), axis=0)

    @property
    def ok_levels(self) -> np.ndarray:
        """Per level, whether its status is ``"ok"`` (bool ``(L,)``; the others are ``"empty"``)."""
        return np.asarray(self.status, dtype=str) == STATUS_OK

    @property
    def consistency(self) -> float | None:
        """The highest level whose cuts are consistent (``None`` if none is)."""
        ok = np.asarray(self.levels, dtype=float)[self.ok_levels]
        return float(ok.max()) if ok.size else None

    @property
    def any_empty(self) -> bool:
        """Whether some level is reported ``"empty"``."""
        return STATUS_EMPTY in self.status

    def to_dict(self) -> dict:
        """The ``fuzzloc-result/1`` JSON form: matrices indexed ``[level][i][j]``, or for a
        sparse group ``{"n": n, "pairs": [[i, j], ...], "lo": [level][pair], "hi": ...}``."""
        if self.pairs is None:
            matrices = {k: {"lo": _bounds_to_json(f.cuts.lo), "hi": _bounds_to_json(f.cuts.hi)}
                        for k, f in self.matrices.items()}
        else:
            pairs = np.stack([self.pairs.ei, self.pairs.ej], axis=1).tolist()
            matrices = {k: {"n": int(self.pairs.n), "pairs": pairs, "lo": _bounds_to_json(f.cuts.lo),
                            "hi": _bounds_to_json(f.cuts.hi)} for k, f in self.matrices.items()}
        return {
            "format": RESULT_FORMAT,
            "levels": [float(r) for r in self.levels],
            "constraints": list(self.constraints),
            "status": list(self.status),
            "sweeps": int(self.sweeps),
            **({} if self.converged is None else {"converged": bool(self.converged)}),
            "seconds": float(self.seconds),
            "matrices": matrices,
            **({"poses": self._poses_dict()} if self.poses else {}),
            **({"truth_kept": [bool(k) for k in kept]} if (kept := self.truth_kept()) is not None else {}),
        }

    def _poses_dict(self):
        d = {"reference": self.reference, "frame": self.frame}
        for k in POSE_KEYS:
            if k in self.poses:
                c = self.poses[k].cuts
                d[k] = {"lo": _bounds_to_json(c.lo), "hi": _bounds_to_json(c.hi)}
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Result":
        """The result of a ``fuzzloc-result/1`` object already validated (files are read and validated
        by :func:`fuzzloc.load_result`, which names the entry of any problem)."""
        levels = np.asarray(d["levels"], dtype=float)
        status = list(d["status"])
        mats, poses = {}, {}
        items = list(d["matrices"].items())
        items += [(k, v) for k, v in d.get("poses", {}).items() if k in POSE_KEYS]
        pairs, forms = None, set()
        for k, m in items:
            lo = np.array(m["lo"], dtype=float)  # None -> nan
            hi = np.array(m["hi"], dtype=float)
            if lo.shape != hi.shape or lo.ndim < 1 or lo.shape[0] != len(levels):
                raise ValueError(f"{k}: lo and hi must have one row per level")
            # null is an unbounded endpoint, except on a level reported empty.
            ok = (np.asarray(status, dtype=str) == STATUS_OK).reshape((-1,) + (1,) * (lo.ndim - 1))
            lo = np.where(np.isnan(lo) & ok, -math.inf, lo)
            hi = np.where(np.isnan(hi) & ok, math.inf, hi)
            if k not in POSE_KEYS:
                forms.add("pairs" in m)
                if "pairs" in m:
                    p, lo, hi = _pair_form(k, m, lo, hi, pairs)
                    pairs = p if pairs is None else pairs
            (poses if k in POSE_KEYS else mats)[k] = FuzzyArray(levels, IntervalArray(lo, hi))
        if len(forms) > 1:
            raise ValueError("matrices: some in pair form, some full")
        return cls(
            levels=levels,
            constraints=tuple(d["constraints"]),
            matrices=mats,
            status=status,
            sweeps=int(d.get("sweeps", 0)),
            seconds=float(d.get("seconds", 0.0)),
            converged=None if d.get("converged") is None else bool(d["converged"]),  # None: a file that does not say
            recorded_truth_kept=None if d.get("truth_kept") is None else tuple(bool(k) for k in d["truth_kept"]),
            poses=poses,
            reference=d.get("poses", {}).get("reference"),
            frame=d.get("poses", {}).get("frame"),
            pairs=pairs,
        )


def _pair_form(name, m, lo, hi, pairs):
    """A pair-form matrix of a result file: its Pairs set and cuts in that set's order."""
    n = m.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"{name}: a matrix in pair form needs n, a positive integer")
    ij = np.array(m["pairs"], dtype=np.int64).reshape(-1, 2)
    if lo.ndim != 2 or lo.shape[1] != len(ij):
        raise ValueError(f"{name}: lo and hi must have one column per pair")
    if len(ij) and (ij.min() < 0 or ij.max() >= n or (ij[:, 0] == ij[:, 1]).any()):
        raise ValueError(f"{name}: pairs must be distinct robots in 0..{n - 1}")
    p = Pairs(n, ij[:, 0], ij[:, 1])
    if len(p) != len(ij) or len(np.unique(ij[:, 0] * n + ij[:, 1])) != len(ij):
        raise ValueError(f"{name}: pairs must each be given once, with their reverse")
    if pairs is not None and not (pairs.n == p.n and np.array_equal(pairs.flat, p.flat)):
        raise ValueError(f"{name}: the matrices are not on the same pairs")
    order = p.find(ij[:, 0], ij[:, 1])
    slo, shi = np.empty_like(lo), np.empty_like(hi)
    slo[:, order], shi[:, order] = lo, hi
    return (p if pairs is None else pairs), slo, shi


def _exact_cross(x, y, r, a, b):
    """The sign-exact cross product of the offsets of robots ``a`` and ``b`` from ``r`` (rationals:
    its sign is the side of the axis through ``a`` that ``b`` lies on)."""
    if a is None:
        return Fraction(0)
    dxa, dya = Fraction(float(x[a])) - Fraction(float(x[r])), Fraction(float(y[a])) - Fraction(float(y[r]))
    dxb, dyb = Fraction(float(x[b])) - Fraction(float(x[r])), Fraction(float(y[b])) - Fraction(float(y[r]))
    return dxa * dyb - dya * dxb
