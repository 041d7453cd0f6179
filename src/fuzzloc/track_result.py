"""The result of tracking a moving group: a box per level, time step and robot, and the truth report."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .angles import in_arc
from .intervals import IntervalArray
from .names import POSE_KEYS, STATUS_EMPTY, STATUS_OK

__all__ = ["TrackResult", "TRACK_FORMAT", "TrackTruth"]

TRACK_FORMAT = "fuzzloc-track/1"


@dataclass(frozen=True)
class TrackTruth:
    """True poses at the step times, in the result's frame: ``x``, ``y``, ``heading`` of shape ``(S, n)``.

    ``slack`` (``(S, n)``, or ``None``: 0) is how far the computed ``x``, ``y`` may lie from the
    exact ones: at a step between the truth's own times, the distance from the chord to the arc
    the robot drove (:meth:`fuzzloc.io.motion.MotionTruth.judged_at`); in a robot's frame, also the
    rounding of the move from world coordinates that are themselves rounded (see
    :func:`fuzzloc.track_assemble._truth_in_frame`). NaN poses are not judged.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray | None = None
    slack: np.ndarray | None = None


def _json_bounds(a):
    return np.where(np.isfinite(a), a, None).tolist()


def _from_json_bounds(v, fill):
    a = np.array(v, dtype=object)
    return np.where(a == None, fill, a).astype(float)  # noqa: E711 (elementwise)


@dataclass
class TrackResult:
    """Boxes of a tracked group.

    Attributes
    ----------
    times : ndarray (S,)
        Step times, in the motion's time base.
    levels : ndarray (L,)
    frame : str
        ``"world"``, or ``"robot r at t=T"`` (the reference robot at the origin at the first time,
        its heading the x axis when nothing fixes the north).
    poses : dict
        ``"x"``, ``"y"``, ``"heading"`` -> :class:`IntervalArray` of shape ``(L, S, n)``; ``±inf``
        is unbounded, NaN an empty level. Headings are arcs on the real line (any branch).
    status : ndarray of bool (L, S)
        True where the level is consistent at that step.
    truth : TrackTruth or None
        The true poses at the step times, in the result's frame.
    """

    times: np.ndarray
    levels: np.ndarray
    frame: str
    poses: dict
    status: np.ndarray
    truth: TrackTruth | None = None
    name: str = ""
    landmarks: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.poses["x"].lo.shape[2]

    def truth_inside(self) -> np.ndarray | None:
        """``(L, S, n)`` bool: the true position inside its box (within the truth's ``slack``) and
        the true heading in its arc modulo 2π (:func:`~fuzzloc.angles.in_arc`);
        ``None`` without a truth. An empty level keeps nothing. A robot-step the truth does not cover
        (nan: before or after its times) is False: count only those :meth:`truth_known` holds."""
        t = self.truth
        if t is None:
            return None
        X, Y = self.poses["x"], self.poses["y"]
        e = 0.0 if t.slack is None else t.slack
        with np.errstate(invalid="ignore"):
            inside = (X.lo - e <= t.x) & (t.x <= X.hi + e) & (Y.lo - e <= t.y) & (t.y <= Y.hi + e)
            if t.heading is not None and "heading" in self.poses:
                H = self.poses["heading"]
                inside &= in_arc(t.heading, H.lo, H.hi)
        return inside & self.status[:, :, None]

    def truth_known(self) -> np.ndarray | None:
        """``(S, n)`` bool: the truth covers the robot-step (its position is a number there);
        ``None`` without a truth."""
        t = self.truth
        return None if t is None else np.isfinite(t.x) & np.isfinite(t.y)

    def box_sides(self) -> np.ndarray:
        """``(L, S, n)``: the larger side of each position box (inf where unbounded)."""
        X, Y = self.poses["x"], self.poses["y"]
        return np.fmax(X.hi - X.lo, Y.hi - Y.lo)

    def to_dict(self) -> dict:
        """The ``fuzzloc-track/1`` JSON object."""
        d = {
            "format": TRACK_FORMAT,
            "name": self.name,
            "times": self.times.tolist(),
            "levels": self.levels.tolist(),
            "frame": self.frame,
            "poses": {k: {"lo": _json_bounds(v.lo), "hi": _json_bounds(v.hi)} for k, v in self.poses.items()},
            "status": np.where(self.status, STATUS_OK, STATUS_EMPTY).tolist(),
        }
        if self.landmarks is not None:
            d["landmarks"] = self.landmarks.tolist()
        if self.truth is not None:
            d["truth"] = {k: getattr(self.truth, k).tolist() for k in (*POSE_KEYS, "slack")
                          if getattr(self.truth, k) is not None}
            kept, known = self.truth_inside(), self.truth_known()
            # per level and step: every robot the truth covers inside its box (null: it covers none)
            held = (kept | ~known).all(axis=2).astype(object)  # Python bools, and None where no robot has a truth
            held[:, ~known.any(axis=1)] = None
            d["truth_inside"] = held.tolist()
        if self.info:
            d["info"] = self.info
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "TrackResult":
        """Read back :meth:`to_dict` (``null`` bounds are infinite)."""
        times = np.asarray(d["times"], float)
        status = np.asarray(d["status"]) == STATUS_OK
        poses = {}
        for k, v in d["poses"].items():
            lo, hi = _from_json_bounds(v["lo"], -np.inf), _from_json_bounds(v["hi"], np.inf)
            lo[~status], hi[~status] = np.nan, np.nan  # an empty level is NaN in memory, null in files
            poses[k] = IntervalArray(lo, hi)
        truth = None
        if "truth" in d:
            t = d["truth"]
            truth = TrackTruth(times, np.asarray(t["x"], float), np.asarray(t["y"], float),
                               np.asarray(t["heading"], float) if "heading" in t else None,
                               np.asarray(t["slack"], float) if "slack" in t else None)
        lm = np.asarray(d["landmarks"], float) if "landmarks" in d else None
        return cls(times, np.asarray(d["levels"], float), d["frame"], poses, status, truth, d.get("name", ""), lm,
                   d.get("info", {}))
