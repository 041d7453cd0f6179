"""Result of a contraction: levels, contracted matrices (and poses), status per level."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .fuzzy import FuzzyArray
from .intervals import IntervalArray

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
        Contracted matrices, cuts of shape ``(L, n, n)``.
    initial : dict of name -> FuzzyArray
        The measurement matrices before contraction.
    status : list of str
        Per level, ``"ok"`` or ``"empty"`` (the measurements are inconsistent there).
    sweeps : int
    seconds : float
    """

    levels: np.ndarray
    constraints: tuple
    matrices: dict
    initial: dict = field(default_factory=dict)
    status: list = field(default_factory=list)
    sweeps: int = 0
    seconds: float = 0.0
    converged: bool = True
    poses: dict = field(default_factory=dict)
    reference: int | None = None
    frame: str | None = None
    truth: object = None

    def truth_in_frame(self):
        """The true poses in the result's relative frame (``None`` without a truth)."""
        t = self.truth
        if t is None or self.reference is None:
            return None
        r = self.reference
        dx, dy = np.asarray(t.x) - t.x[r], np.asarray(t.y) - t.y[r]
        if self.frame == "world":
            return {"x": dx, "y": dy, "heading": None if t.heading is None else np.asarray(t.heading)}
        if self.frame == "distances":
            from .poses import gauge_robots

            a, b = gauge_robots(len(dx), r)
            th = np.arctan2(dy[a], dx[a]) if a is not None else 0.0
            c, s = np.cos(th), np.sin(th)
            px, py = c * dx + s * dy, -s * dx + c * dy
            if b is not None and py[b] < 0:
                py = -py  # the mirror image: the frame keeps the third robot on the y >= 0 side
            if a is not None:
                py[a] = 0.0  # on the axis by definition (the rotation above rounds)
            return {"x": px, "y": py, "heading": None}
        th = t.heading[r]
        c, s = np.cos(th), np.sin(th)
        head = None if t.heading is None else np.asarray(t.heading) - th
        return {"x": c * dx + s * dy, "y": -s * dx + c * dy, "heading": head}

    def membership(self, robot: int, x, y, refine: bool = True):
        """The membership of points ``(x, y)`` in the fuzzy region of ``robot``.

        The highest level at which the point may be the robot's position (0 if none): it
        lies in the robot's position box and, with ``refine``, passes the pair relations
        with every other robot. It is never below the exact membership (only impossible
        positions are excluded).
        """
        if "x" not in self.poses:
            raise ValueError("this result has no poses: use fuzzloc.localize")
        if refine:
            from .regions import point_membership  # one layer up; regions depend on results

            return np.minimum(point_membership(self, robot, x, y), self.membership(robot, x, y, refine=False))
        X, Y = self.poses["x"].cuts[:, robot], self.poses["y"].cuts[:, robot]
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        inside = (X.lo.reshape((-1,) + (1,) * x.ndim) <= x) & (x <= X.hi.reshape((-1,) + (1,) * x.ndim))
        inside &= (Y.lo.reshape((-1,) + (1,) * y.ndim) <= y) & (y <= Y.hi.reshape((-1,) + (1,) * y.ndim))
        lv = self.levels.reshape((-1,) + (1,) * x.ndim)
        return np.max(np.where(inside, lv, 0.0), axis=0)

    @property
    def consistency(self) -> float | None:
        """The highest level whose cuts are consistent (``None`` if none is)."""
        ok = [float(r) for r, s in zip(self.levels, self.status) if s == "ok"]
        return max(ok) if ok else None

    @property
    def any_empty(self) -> bool:
        return any(s == "empty" for s in self.status)

    def to_dict(self) -> dict:
        """The ``fuzzloc-result/1`` JSON form (arrays indexed ``[level][i][j]``)."""
        return {
            "format": RESULT_FORMAT,
            "levels": [float(r) for r in self.levels],
            "constraints": list(self.constraints),
            "status": list(self.status),
            "sweeps": int(self.sweeps),
            "seconds": float(self.seconds),
            "matrices": {
                k: {"lo": _bounds_to_json(f.cuts.lo), "hi": _bounds_to_json(f.cuts.hi)} for k, f in self.matrices.items()
            },
            **({"poses": self._poses_dict()} if self.poses else {}),
        }

    def _poses_dict(self):
        d = {"reference": self.reference, "frame": self.frame}
        for k in ("x", "y", "heading"):
            if k in self.poses:
                c = self.poses[k].cuts
                d[k] = {"lo": _bounds_to_json(c.lo), "hi": _bounds_to_json(c.hi)}
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Result":
        levels = np.asarray(d["levels"], dtype=float)
        status = list(d["status"])
        mats, poses = {}, {}
        items = list(d["matrices"].items())
        items += [(k, v) for k, v in d.get("poses", {}).items() if k in ("x", "y", "heading")]
        for k, m in items:
            lo = np.array(m["lo"], dtype=float)  # None -> nan
            hi = np.array(m["hi"], dtype=float)
            # null is an unbounded endpoint, except on a level reported empty.
            ok = np.array([s == "ok" for s in status]).reshape((-1,) + (1,) * (lo.ndim - 1))
            lo = np.where(np.isnan(lo) & ok, -math.inf, lo)
            hi = np.where(np.isnan(hi) & ok, math.inf, hi)
            (poses if k in ("x", "y", "heading") else mats)[k] = FuzzyArray(levels, IntervalArray(lo, hi))
        return cls(
            levels=levels,
            constraints=tuple(d["constraints"]),
            matrices=mats,
            status=status,
            sweeps=int(d.get("sweeps", 0)),
            seconds=float(d.get("seconds", 0.0)),
            poses=poses,
            reference=d.get("poses", {}).get("reference"),
            frame=d.get("poses", {}).get("frame"),
        )
