"""The MRCLAM error model: from a measured value (or a hull of them) to a trapezoidal fuzzy number.

Every quantity ``q`` (commanded speed, commanded turn rate, range, bearing, to robots or to
landmarks) has a :class:`Spread`. For measured values whose hull is ``[lo, hi]`` (one value:
``lo = hi``) the fuzzy number is ``trap(a, b, c, d)`` with the support

    ``a = lo - (below_abs + below_rel |lo|)``,   ``d = hi + (above_abs + above_rel |hi|)``

and the core ``[b, c] = [core(lo'), core(hi')]``, ``core(m) = m (1 + core_rel) + core_abs``
(a support that does not reach its core is widened to it), where ``[lo', hi']`` is the hull of the values the core stands
for (for odometry: the sample's own commands, without the response lag). Both ends are
monotone in the measured value, so the number of a hull contains the number of every value in it
at every level. Bounds are rounded outward to 1e-6 (the files stay small; nothing is lost).

The defaults are calibrated on Datasets 6 and 7 against the ground truth
(``tools/calibrate_mrclam.py``, ``docs/tracking.md``, "The MRCLAM error model").
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Spread", "SpanSpread", "RangeBand", "MrclamErrorModel", "trap_params", "range_params", "merge_odometry",
           "SPREADS", "CALIBRATED_SPANS", "DEFAULT_SPAN_LENGTHS", "calibrated_spans"]

_QUANTUM = 1e-6


@dataclass(frozen=True)
class Spread:
    """The support and core of one quantity around its measured value (see the module).

    Parameters
    ----------
    below_abs, below_rel, above_abs, above_rel : float
        The support reaches ``below_abs + below_rel |m|`` under the measured value ``m`` and
        ``above_abs + above_rel |m|`` over it (``>= 0``; the relative terms below 1).
    core_abs, core_rel : float
        The core, ``m (1 + core_rel) + core_abs``: about the median error (``core_rel > -1``).
    """

    below_abs: float
    below_rel: float
    above_abs: float
    above_rel: float
    core_abs: float = 0.0
    core_rel: float = 0.0

    def __post_init__(self):
        for name in ("below_abs", "below_rel", "above_abs", "above_rel", "core_abs", "core_rel"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not np.isfinite(v):
                raise ValueError(f"{name}: expected a finite number, got {v!r}")
        if min(self.below_abs, self.below_rel, self.above_abs, self.above_rel) < 0:
            raise ValueError("the support terms must be >= 0")
        if self.below_rel >= 1 or self.core_rel <= -1:
            raise ValueError("below_rel must be < 1 and core_rel > -1 (the ends stay monotone in the value)")

    def widened(self, factor: float) -> "Spread":
        """The same core with every support term multiplied by ``factor`` (``below_rel`` capped under 1)."""
        return dataclasses.replace(self, below_abs=self.below_abs * factor, below_rel=min(self.below_rel * factor, 0.999),
                                   above_abs=self.above_abs * factor, above_rel=self.above_rel * factor)


@dataclass(frozen=True)
class SpanSpread:
    """The supports of what the commands say over spans of ``length`` s (``fuzzloc.io.mrclam_spans``):
    the true ``turn`` (heading change), ``sweep`` (heading changes from the span's start to any
    instant and from it to the end) and ``advance`` (the displacement along the headings on the way)
    around the commanded ones (the advance around the commanded distance)."""

    length: float
    turn: Spread
    sweep: Spread
    advance: Spread

    def __post_init__(self):
        if isinstance(self.length, bool) or not isinstance(self.length, (int, float)) or not (np.isfinite(self.length) and self.length > 0):
            raise ValueError(f"span length: expected a number of seconds > 0, got {self.length!r}")
        for name in ("turn", "sweep", "advance"):
            if not isinstance(getattr(self, name), Spread):
                raise ValueError(f"span {name}: expected a Spread")

    def widened(self, factor: float) -> "SpanSpread":
        return dataclasses.replace(self, turn=self.turn.widened(factor), sweep=self.sweep.widened(factor),
                                   advance=self.advance.widened(factor))


@dataclass(frozen=True)
class RangeBand:
    """A range's support as a function of the bearing ``β`` it was read at: a range read as ``m``
    has its truth in ``[m (1 + lo0 + lo2 β²) − abs, m (1 + hi0 + hi2 β²) + abs]`` (at least 0) and its
    core at ``m (1 + core0 + core2 β²)`` (clipped into the support). The camera reads a subject near
    the edge of its image as nearer: the relative error rises with ``β²``. Calibrated for
    ``|β| <= beta_max`` only (the camera's field of view); beyond, the plain spread holds. The
    importer meets it with the plain spread's support (:func:`range_params`)."""

    lo0: float
    lo2: float
    hi0: float
    hi2: float
    core0: float = 0.0
    core2: float = 0.0
    abs: float = 0.0
    beta_max: float = 0.6

    def __post_init__(self):
        for name in ("lo0", "lo2", "hi0", "hi2", "core0", "core2", "abs", "beta_max"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not np.isfinite(v):
                raise ValueError(f"{name}: expected a finite number, got {v!r}")
        if self.abs < 0 or self.hi0 < self.lo0 or self.lo0 <= -1:
            raise ValueError("a range band needs abs >= 0, hi0 >= lo0 and lo0 > -1")

    def widened(self, factor: float) -> "RangeBand":
        """The band widened by ``factor`` around its centre (and ``abs`` times ``factor``)."""
        c0, c2 = 0.5 * (self.lo0 + self.hi0), 0.5 * (self.lo2 + self.hi2)
        return dataclasses.replace(self, lo0=c0 - factor * (c0 - self.lo0), lo2=c2 - factor * (c2 - self.lo2),
                                   hi0=c0 + factor * (self.hi0 - c0), hi2=c2 + factor * (self.hi2 - c2),
                                   abs=self.abs * factor)


# The defaults: the smallest terms holding every calibration sample of Datasets 6 and 7 (gross
# outliers excluded), times MARGIN; cores at the median error. Regenerate with
# tools/calibrate_mrclam.py (it prints these lines).
MARGIN = 1.25


def _default(*args):
    return field(default_factory=lambda: Spread(*args))


#: ``(lo0, lo2, hi0, hi2, core0, core2, abs)`` of the default range bands (tools/calibrate_mrclam.py --range-by-bearing)
DEFAULT_BANDS = {"range": (-0.1669, 0.5550, 0.0280, 0.5050, -0.0491, 0.4694, 0.0013, 0.6),
                 "landmark_range": (-0.1091, 0.4293, 0.0294, 0.5857, -0.0338, 0.4873, 0.0013, 0.6)}

def _band(name):
    terms = DEFAULT_BANDS[name]
    return None if terms is None else RangeBand(*terms)


#: ``(length s, turn, sweep, advance)`` spread terms of the calibrated spans (tools/calibrate_mrclam.py --spans)
CALIBRATED_SPANS = (
    (2, (0.3372, 0.1938, 0.3885, 0.1063, -0.0025, 0.0000), (0.2050, 0.2313, 0.1737, 0.1750, 0.0000, 0.0000), (0.1239, 0.0000, 0.0447, 0.0000, 0.0000, -0.0398)),
    (5, (0.6159, 0.0000, 0.4016, 0.2750, -0.0070, 0.0000), (0.3440, 0.5875, 0.1865, 0.3875, 0.0000, 0.0000), (0.1491, 0.0063, 0.1079, 0.0000, 0.0000, -0.0568)),
    (10, (0.9167, 0.0000, 0.4610, 0.3563, -0.0177, 0.0000), (0.3766, 0.6000, 0.3796, 0.0000, 0.0000, 0.0000), (0.1411, 0.0125, 0.1859, 0.0000, 0.0000, -0.0723)),
)


#: the lengths of the default spans: 10 s only (on the whole of Dataset 7, 2, 5 and 10 s narrow the r = 0
#: boxes 1.9 % more for 50 % more contractions: docs/tracking.md, "Box sides")
DEFAULT_SPAN_LENGTHS = (10,)


def calibrated_spans(lengths=DEFAULT_SPAN_LENGTHS) -> tuple:
    """The :class:`SpanSpread` of each of ``lengths`` (seconds, among those of :data:`CALIBRATED_SPANS`)."""
    known = {L: SpanSpread(L, Spread(*t), Spread(*w), Spread(*d)) for L, t, w, d in CALIBRATED_SPANS}
    calibrated = f"calibrated: {', '.join(f'{L:g}' for L in known)} s"
    bad = [L for L in lengths if L not in known]
    if bad:
        raise ValueError(f"no calibrated span of {bad[0]:g} s ({calibrated})")
    twice = [L for k, L in enumerate(lengths) if L in lengths[:k]]
    if twice:  # the same spans written twice would be one relation counted twice
        raise ValueError(f"the span of {twice[0]:g} s is given twice ({calibrated})")
    return tuple(known[L] for L in lengths)


def _default_spans():
    return field(default_factory=calibrated_spans)


@dataclass(frozen=True)
class MrclamErrorModel:
    """Fuzzy numbers for the MRCLAM recordings (documented in ``docs/tracking.md``).

    Parameters
    ----------
    merge : float
        Odometry samples are merged over periods of this many seconds (0: only samples at the
        same time); the merged sample's number is that of the hull of its commands.
    lag : float
        The robots follow their commands with a delay: a sample's support also holds the commands
        of the ``lag`` seconds before it (before a robot's first command it stands still).
    v, omega : Spread
        True speed (m/s) and turn rate (rad/s) around the commanded ones, over each merged
        sample's interval.
    range, bearing : Spread
        Robot -> robot range (m, centre to centre) and bearing (rad).
    landmark_range, landmark_bearing : Spread
        Robot -> landmark range and bearing.
    landmark_sigmas : float
        A landmark's position is ``tfn(p - k σ, p, p + k σ)`` with its listed std-dev σ and this k
        (0: crisp).
    spans : tuple of SpanSpread
        The spans written for each robot, one of each length starting every merge period
        (``fuzzloc.io.mrclam_spans``; empty: none). Default: the calibrated 10 s one
        (:func:`calibrated_spans` gives those of 2 and 5 s too).
    span_lag : float
        The lag of the commands integrated over a span (s).
    range_band, landmark_range_band : RangeBand or None
        The supports of robot -> robot and robot -> landmark ranges by the bearing they were read at
        (default: calibrated); ``None``: the plain ``range`` / ``landmark_range`` spread.
    """

    merge: float = 1.0
    lag: float = 0.3
    v: Spread = _default(0.0115, 0.6188, 0.0230, 0.0, 0.0, 0.0316)
    omega: Spread = _default(0.1586, 0.0, 0.0902, 0.1875, 0.0, -0.3232)
    range: Spread = _default(0.1763, 0.0563, 0.0532, 0.1500, 0.0, -0.0162)
    bearing: Spread = _default(0.1113, 0.0, 0.1011, 0.0, 0.0023, 0.0)
    landmark_range: Spread = _default(0.0083, 0.1125, 0.0120, 0.2125, 0.0, -0.0034)
    landmark_bearing: Spread = _default(0.1116, 0.0, 0.1413, 0.0, 0.0014, 0.0)
    landmark_sigmas: float = 5.0
    spans: tuple = _default_spans()
    span_lag: float = 0.2
    range_band: RangeBand | None = field(default_factory=lambda: _band("range"))
    landmark_range_band: RangeBand | None = field(default_factory=lambda: _band("landmark_range"))

    def __post_init__(self):
        object.__setattr__(self, "spans", tuple(self.spans))
        if not all(isinstance(s, SpanSpread) for s in self.spans):
            raise ValueError("spans: expected SpanSpread items")
        for name in ("merge", "lag", "landmark_sigmas", "span_lag"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: expected a finite number >= 0, got {v!r}")
        for name in SPREADS:
            if not isinstance(getattr(self, name), Spread):
                raise ValueError(f"{name}: expected a Spread")
        for name in ("range_band", "landmark_range_band"):
            if not (getattr(self, name) is None or isinstance(getattr(self, name), RangeBand)):
                raise ValueError(f"{name}: expected a RangeBand or None")

    def widened(self, factor: float) -> "MrclamErrorModel":
        """Every support widened by ``factor`` (cores kept)."""
        if not (np.isfinite(factor) and factor > 0):
            raise ValueError(f"widen: expected a factor > 0, got {factor!r}")
        bands = {k: None if getattr(self, k) is None else getattr(self, k).widened(factor)
                 for k in ("range_band", "landmark_range_band")}
        return dataclasses.replace(self, spans=tuple(s.widened(factor) for s in self.spans), **bands,
                                   **{k: getattr(self, k).widened(factor) for k in SPREADS})

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


SPREADS = ("v", "omega", "range", "bearing", "landmark_range", "landmark_bearing")


def trap_params(spread: Spread, lo, hi, core_lo=None, core_hi=None, floor=None) -> np.ndarray:
    """``(N, 4)`` trapezoid parameters for the hulls ``[lo, hi]`` (and core hulls, default the same).

    ``floor`` (e.g. 0 for a range) clips the support from below where the quantity cannot be lower.
    """
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    core_lo = lo if core_lo is None else np.asarray(core_lo, dtype=np.float64)
    core_hi = hi if core_hi is None else np.asarray(core_hi, dtype=np.float64)
    a = _outward(lo - (spread.below_abs + spread.below_rel * np.abs(lo)), -1)
    d = _outward(hi + (spread.above_abs + spread.above_rel * np.abs(hi)), +1)
    b = np.round(core_lo * (1.0 + spread.core_rel) + spread.core_abs, 6)
    c = np.round(core_hi * (1.0 + spread.core_rel) + spread.core_abs, 6)
    if floor is not None:
        a, b, c = np.maximum(a, floor), np.maximum(b, floor), np.maximum(c, floor)
    # A support that does not reach its core (a large value with a relative core) is widened to it,
    # rather than the core moved: each end stays increasing in the values, so the number of a hull
    # still holds the number of every value in it at every level.
    return np.column_stack([np.minimum(a, b), b, c, np.maximum(d, c)])


def range_params(model: "MrclamErrorModel", prefix: str, m, beta) -> np.ndarray:
    """``(N, 4)`` trapezoids of ranges ``m`` read at bearings ``beta``: ``prefix`` ``""`` (robot ->
    robot) or ``"landmark_"``; the support of the model's band met with that of its plain spread where
    it has a band, else the plain spread's."""
    band = getattr(model, prefix + "range_band")
    plain = trap_params(getattr(model, prefix + "range"), m, m, floor=0.0)
    if band is None:
        return plain
    m, beta = np.asarray(m, dtype=np.float64), np.asarray(beta, dtype=np.float64)
    b2 = beta ** 2
    # both supports hold every calibration sample: so does their intersection
    a = np.maximum(_outward(m * (1.0 + band.lo0 + band.lo2 * b2) - band.abs, -1), plain[:, 0])
    d = np.minimum(_outward(m * (1.0 + band.hi0 + band.hi2 * b2) + band.abs, +1), plain[:, 3])
    core = np.clip(np.round(m * (1.0 + band.core0 + band.core2 * b2), 6), a, d)
    # beyond the calibrated bearings, or where the two do not meet (a misread): the plain spread
    use = ((np.abs(beta) <= band.beta_max) & (a <= d))[:, None]
    return np.where(use, np.column_stack([a, core, core, d]), plain)


def _outward(x, side):
    """``x`` rounded to a multiple of 1e-6 away from the value (down for ``side < 0``)."""
    q = (np.floor if side < 0 else np.ceil)(x / _QUANTUM) * _QUANTUM
    bad = q > x if side < 0 else q < x  # the division or product rounded the wrong way
    return np.where(bad, q + side * _QUANTUM, q)


def _range_extrema(a, i, k):
    """``min`` and ``max`` of ``a[i[g]..k[g]]`` (inclusive) for every g, by a sparse table."""
    n = len(a)
    lo_t, hi_t = [a], [a]
    span = 1
    while 2 * span <= n:  # O(log n) whole-array levels
        lo_t.append(np.minimum(lo_t[-1][:-span], lo_t[-1][span:]))
        hi_t.append(np.maximum(hi_t[-1][:-span], hi_t[-1][span:]))
        span *= 2
    length = k - i + 1
    level = np.floor(np.log2(length)).astype(np.int64)
    lo, hi = np.empty(len(i)), np.empty(len(i))
    for lv in np.unique(level):
        s = level == lv
        j = k[s] - (1 << int(lv)) + 1
        lo[s] = np.minimum(lo_t[lv][i[s]], lo_t[lv][j])
        hi[s] = np.maximum(hi_t[lv][i[s]], hi_t[lv][j])
    return lo, hi


def merge_odometry(odo, start: float, end: float, merge: float, lag: float):
    """One robot's odometry over ``[start, end)``, merged over periods, with the lagged hulls.

    Parameters
    ----------
    odo : ndarray
        ``(K, 3)`` rows ``t, v, omega`` sorted by time (the whole file: the lag looks back).
    start, end : float
        The window. The sample active at ``start`` is kept, its time moved to ``start``.
    merge, lag : float
        See :class:`MrclamErrorModel`.

    Returns
    -------
    dict
        ``t`` (merged sample times) and, for ``"v"`` and ``"omega"``, ``(lo, hi, core_lo, core_hi)``:
        the hull of the commands of the ``lag`` s before the sample and of its own (support), and
        the hull of its own commands (core). Empty arrays when the robot has no command then.
    """
    t_raw = odo[:, 0]
    first = max(int(np.searchsorted(t_raw, start, side="right")) - 1, 0)
    last = int(np.searchsorted(t_raw, end, side="left"))  # samples at t < end
    if last <= first:
        return {"t": np.empty(0), "v": (np.empty(0),) * 4, "omega": (np.empty(0),) * 4}
    tt = np.maximum(t_raw[first:last], start)
    if merge > 0:
        b = np.floor((tt - start) / merge)
        starts = np.flatnonzero(np.r_[True, b[1:] != b[:-1]])
        # A group opened late in its period (after a hole in the odometry) would be short: it
        # takes the next period's samples too (the one after is then over `merge` away).
        short = np.r_[False, np.diff(tt[starts]) < 0.5 * merge]
        short[1:] &= ~short[:-1]
        starts = starts[~short]
    else:
        starts = np.flatnonzero(np.r_[True, tt[1:] != tt[:-1]])
    ends = np.r_[starts[1:], len(tt)] - 1 + first  # absolute raw index of each group's last sample
    t = tt[starts]
    back = np.searchsorted(t_raw, t - lag, side="right") - 1  # the command active lag s earlier
    at_rest = back < 0  # before the robot's first command: standing still
    back = np.minimum(np.maximum(back, 0), starts + first)
    out = {"t": t}
    for col, name in ((1, "v"), (2, "omega")):
        a = odo[:, col]
        lo, hi = _range_extrema(a, back, ends)
        lo, hi = np.where(at_rest, np.minimum(lo, 0.0), lo), np.where(at_rest, np.maximum(hi, 0.0), hi)
        own = a[first:last]
        clo, chi = np.minimum.reduceat(own, starts), np.maximum.reduceat(own, starts)
        out[name] = (lo, hi, clo, chi)
    return out
