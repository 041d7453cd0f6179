"""The optional ``"spans"`` of a motion file: what odometry says over a span of time as a whole.

::

    "spans": [{"robot": 0, "t0": 10.0, "t1": 15.0, "turn": {"trap": [-0.6, -0.1, 0.0, 0.5]},
               "sweep": {"trap": [-0.7, -0.2, 0.1, 0.6]}, "advance": {"trap": [0.3, 0.45, 0.46, 0.6]}}]

Over ``[t0, t1]`` robot ``robot``'s true trajectory has ``θ(t1) − θ(t0)`` in ``turn``; every heading
change from ``t0`` to an instant ``s`` of the span, ``θ(s) − θ(t0)``, and from it to ``t1``,
``θ(t1) − θ(s)``, in ``hull(0, sweep)``; and its displacement along those headings in ``advance``:
``x(t1) − x(t0) ∈ A cos Φ`` and ``y(t1) − y(t0) ∈ A sin Φ`` componentwise (``A`` the cut, ``Φ`` the
headings the sweep allows on the way), which a speed never below 0 and a path length ``∫ v`` in
``A`` imply. ``advance`` needs ``sweep``; any of the three may be left out, not all. Bounds of the
odometry's errors over seconds, which largely cancel (``docs/tracking.md``, "Spans"); the tracker
links the robot's nodes at ``t0`` and ``t1`` by them (:mod:`fuzzloc.track_spans`).

Errors name the entry (``spans[3].t1``, ``spans[0].advance``) as everywhere in motion files.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..entries import FuzzyEntries
from ..intervals import IntervalArray

__all__ = ["SPAN_KEYS", "SPAN_NUMBERS", "Spans", "parse_spans", "spans_json"]

SPAN_NUMBERS = ("turn", "sweep", "advance")
SPAN_KEYS = ("robot", "t0", "t1", *SPAN_NUMBERS)


@dataclass(frozen=True, eq=False)
class Spans:
    """Spans in memory: ``robot``, ``t0``, ``t1`` (S,) and, per kind of :data:`SPAN_NUMBERS`
    present, a 1-D sequence of fuzzy numbers whose rows are the spans that have it."""

    robot: np.ndarray
    t0: np.ndarray
    t1: np.ndarray
    numbers: dict

    def __len__(self):
        return len(self.robot)

    def cuts(self, kind, levels, cuts) -> tuple[np.ndarray, IntervalArray]:
        """The spans with ``kind`` (their rows, increasing) and its cuts ``(L, rows)``;
        ``cuts(entries, levels, name)`` is the motion module's cut function."""
        e = self.numbers.get(kind)
        if e is None:
            return np.zeros(0, np.int64), IntervalArray.wrap(np.zeros((len(np.atleast_1d(levels)), 0)),
                                                             np.zeros((len(np.atleast_1d(levels)), 0)))
        return e.i.astype(np.int64), cuts(e, levels, lambda k: (
            f"the {kind} of the span of robot {self.robot[k]} from t = {float(self.t0[k])!r} to {float(self.t1[k])!r}"))


def parse_spans(items, n, source, error, items_check, reals, robots, numbers) -> Spans:
    """Validate the ``spans`` list (the motion parser's helpers passed in: ``error`` the exception,
    ``items_check``, ``reals``, ``robots``, ``numbers``)."""
    items_check(items, "spans", SPAN_KEYS, ("robot", "t0", "t1"), source)
    t0 = reals([it["t0"] for it in items], lambda k: f"spans[{k}].t0", source)
    t1 = reals([it["t1"] for it in items], lambda k: f"spans[{k}].t1", source)
    robot = robots([it["robot"] for it in items], n, lambda k: f"spans[{k}].robot", source)
    back = np.flatnonzero(~(t1 > t0))
    if len(back):
        k = int(back[0])
        raise error(source, f"spans[{k}].t1", f"{items[k]['t1']!r} is not after t0 = {items[k]['t0']!r}")
    columns = {k: [it.get(k) for it in items] for k in SPAN_NUMBERS}
    rows = {k: [o for o, v in enumerate(c) if v is not None] for k, c in columns.items()}
    has = {k: np.zeros(len(items), bool) for k in SPAN_NUMBERS}
    for k, r in rows.items():
        has[k][r] = True
    none = np.flatnonzero(~(has["turn"] | has["sweep"] | has["advance"]))
    if len(none):
        raise error(source, f"spans[{int(none[0])}]", "has no bound: give at least one of turn, sweep, advance")
    alone = np.flatnonzero(has["advance"] & ~has["sweep"])
    if len(alone):
        raise error(source, f"spans[{int(alone[0])}].sweep", "is required with advance (the headings on the way)")
    nums = {k: numbers(columns[k], r, k, lambda o, k=k: f"spans[{o}].{k}", "keep", source) for k, r in rows.items() if r}
    return Spans(robot, t0, t1, nums)


def spans_json(spans: Spans, entries_json) -> list:
    """The ``spans`` list of a file (``entries_json``: the scenario module's writer of numbers)."""
    items = [{"robot": r, "t0": a, "t1": b} for r, a, b in zip(spans.robot.tolist(), spans.t0.tolist(), spans.t1.tolist())]
    for kind in SPAN_NUMBERS:
        e = spans.numbers.get(kind)
        if e is not None:
            for row, v in zip(e.i.tolist(), entries_json(e)):
                items[row][kind] = v
    return items


def empty_spans() -> Spans:
    z = np.zeros(0)
    return Spans(np.zeros(0, np.int64), z, z, {})


def check_spans(spans: Spans, n: int, entries_type=FuzzyEntries):
    """The invariants of in-memory spans (``ValueError``: a program's mistake)."""
    S = len(spans.robot)
    if len(spans.t0) != S or len(spans.t1) != S:
        raise ValueError("spans: robot, t0 and t1 must have matching lengths")
    if S and (spans.robot.min() < 0 or spans.robot.max() >= n or not np.all(spans.t1 > spans.t0)):
        raise ValueError("spans: robots in 0..n-1 and t1 > t0")
    for kind, e in spans.numbers.items():
        if kind not in SPAN_NUMBERS or not isinstance(e, entries_type) or (len(e) and (e.i[0] < 0 or e.i[-1] >= S)):
            raise ValueError(f"spans: {kind} rows outside the {S} spans")
