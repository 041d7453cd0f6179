"""The pair relations a paving's candidate boxes are tested by (:mod:`fuzzloc.regions`).

The pair relations, with ``dx = x_j - x_i`` and ``dy = y_j - y_i``:

* azimuth ``α``: ``(dx, dy) = d (sin α, cos α)`` for some ``α`` of the cut: the box of
  that sector (``d sin α``, ``d cos α``) and its cone, two half-planes ``n · (dx, dy) >= 0``
  whose normals are enclosed in intervals (for a cut narrower than :data:`CONE_MAX`);
* bearing ``β`` with the heading ``θ_i``: the cone of the directions ``β + θ_i``, its
  normals from ``sin`` and ``cos`` of the cut's and the heading's bounds by the addition
  formulas; on the first pass, the heading is met with the directions of ``(dx, dy)``
  minus ``β`` (modulo 2π);
* distance ``d``: ``dx² + dy² = d²``.

Every step is a forward-backward projection in outward-rounded interval arithmetic
(:mod:`fuzzloc.intervals`, :mod:`fuzzloc.reverse`): it never removes a solution, so a
dropped box never held one. Which relations are contracted (and how often) is a choice of
work only: skipping a relation never loses a point.
"""

from __future__ import annotations

import copy

import numpy as np

from . import intervals as I
from .angles import same_angle
from .intervals import IntervalArray
from .names import MEASUREMENT_KEYS, POSE_KEYS
from .pairs import Pairs
from .poses import PoseContractor, frame_matrices
from .region_batches import ball, stars
from .reverse import bwd_sqr, bwd_sub

__all__ = ["Relations", "CONE_MAX"]


#: widest angle cut (radians) whose cone is used, as two half-planes (below π, where the
#: two half-planes meet exactly in the cone)
CONE_MAX = 3.0
#: passes of the pose contractor over the result's box before any candidate is tested
_BASE_PASSES = 2
#: items contracted per interval operation: about the best size for the caches
_CHUNK = 1 << 14
#: pairs scanned at once when choosing the items of a pass
_SCAN = 1 << 20

_NONNEG = IntervalArray.wrap(np.asarray(0.0), np.asarray(np.inf), check=False)
_ONE = IntervalArray.wrap(np.asarray(1.0), np.asarray(1.0), check=False)


def _ia(lo, hi=None):
    return IntervalArray.wrap(lo, lo if hi is None else hi, check=False)


def _where(mask, a, b):
    return IntervalArray.wrap(np.where(mask, a.lo, b.lo), np.where(mask, a.hi, b.hi), check=False)


def _may_be_zero(v):
    return (v.lo <= 0.0) & (v.hi >= 0.0)


def _half_plane(nx, ny, valid):
    """The constants of the half-plane ``nx dx + ny dy >= 0`` (``nx``, ``ny``: enclosures of
    its normal): ``(nx, ny, 1/nx, 1/ny, [0, ∞))``. Where it is not ``valid``, or a component
    of the normal may be 0 (no reciprocal), the vacuous ``dx + dy >= -∞`` instead."""
    with np.errstate(invalid="ignore"):
        vacuous = ~valid | _may_be_zero(nx) | _may_be_zero(ny) | np.isnan(nx.lo) | np.isnan(ny.lo)
    rx, ry = _ONE / nx, _ONE / ny
    if not vacuous.any():
        return nx, ny, rx, ry, _NONNEG
    one = _ia(np.ones(vacuous.shape))
    bound = _ia(np.where(vacuous, -np.inf, 0.0), np.full(vacuous.shape, np.inf))
    return _where(vacuous, one, nx), _where(vacuous, one, ny), _where(vacuous, one, rx), _where(vacuous, one, ry), bound


def _cut_by_half_plane(dx, dy, plane):
    """Contract ``(dx, dy)`` to the half-plane ``n · (dx, dy) >= 0`` (forward-backward)."""
    nx, ny, rx, ry, bound = plane
    t1, t2 = dx * nx, dy * ny
    s = I.intersect(t1 + t2, bound)
    t1 = I.intersect(t1, s - t2)
    t2 = I.intersect(t2, s - t1)
    # dx = t1 / nx, and 1 / nx lies in the reciprocal of the (zero-free) enclosure of nx.
    return I.intersect(dx, t1 * rx), I.intersect(dy, t2 * ry)


def _direction(dx, dy):
    """An enclosure of the directions (counterclockwise from the x axis) of the points of the
    box, as one interval: the whole turn when the box holds the origin (no direction there)."""
    a = I.atan2(dy, dx)  # within [-π, π]: the whole turn when the box meets the cut (x < 0, y = 0)
    wide = ~(I.width(a) < np.pi)
    if wide.any():
        sub = np.flatnonzero(wide)
        b = I.atan2(-dy[sub], -dx[sub]) + I.PI  # the box turned by π: its cut is the half-axis x > 0
        better = I.width(b) < I.width(a[sub])
        a.lo[sub] = np.where(better, b.lo, a.lo[sub])
        a.hi[sub] = np.where(better, b.hi, a.hi[sub])
    origin = _may_be_zero(dx) & _may_be_zero(dy)
    if origin.any():
        a.lo[origin], a.hi[origin] = -I.PI.hi, I.PI.hi
    return a


class Relations:
    """The pair relations of a result, and the pose box every candidate starts from.

    Pairs that carry no information at any consistent level (no distance bound, angle cuts
    wider than :data:`CONE_MAX`) are left out: their relation contracts nothing.
    """

    def __init__(self, result):
        self.ok = result.ok_levels
        self.L, self.n = result.poses["x"].cuts.shape
        self.names = tuple(k for k in POSE_KEYS if k in result.poses)
        # The matrices whose relations hold in the result's frame: its poses may come from some of
        # them only (pose_matrices), and the others' relations would be wrong there.
        valid = frame_matrices(result.frame, "heading" in result.poses)
        mats = tuple(k for k in MEASUREMENT_KEYS if k in result.matrices and k in valid)
        pairs = getattr(result, "pairs", None)
        if pairs is None:  # full matrices (L, n, n)
            pairs = Pairs(self.n)
            box = {k: pairs.gather(result.matrices[k].cuts) for k in mats}
        else:  # a sparse result: its matrices in pair form (L, E) over its pairs
            box = {k: result.matrices[k].cuts for k in mats}
        box.update({k: result.poses[k].cuts for k in self.names})
        if mats and len(pairs):
            ctc = PoseContractor(mats, pairs)
            for _ in range(_BASE_PASSES):
                box = ctc.contract(box)
        self.base = {}
        # a level where some robot's box is empty holds no solution: every candidate there is
        # empty (whichever robots its copy holds: restricted)
        self.hollow = np.zeros(self.L, dtype=bool)
        for k in self.names:
            lo, hi = box[k].lo.copy(), box[k].hi.copy()
            lo[~self.ok], hi[~self.ok] = np.nan, np.nan
            self.base[k] = (lo, hi)
            self.hollow |= np.isnan(lo).any(axis=1) | np.isnan(hi).any(axis=1)
        self._constants(box, mats, pairs)

    def _constants(self, box, mats, pairs):
        info = np.zeros((self.L, len(pairs)), dtype=bool)
        with np.errstate(invalid="ignore"):
            if "distance" in mats:
                info |= (box["distance"].lo > 0) | np.isfinite(box["distance"].hi)
            for k in ("azimuth", "bearing"):
                if k in mats:
                    info |= I.width(box[k]) <= CONE_MAX
        keep = np.flatnonzero(info[self.ok].any(axis=0))
        self.ei, self.ej = pairs.ei[keep], pairs.ej[keep]
        self.P = P = len(keep)
        shape = (self.L * P,)

        def flat(v):  # (L, E) -> (L * P,) over the kept pairs: index level * P + pair
            return _ia(np.ascontiguousarray(v.lo[:, keep]).reshape(shape), np.ascontiguousarray(v.hi[:, keep]).reshape(shape))

        c, self.use = {}, set()
        if "distance" in mats:
            D = flat(box["distance"])
            c["D2"] = I.sqr(D)
            self.use.add("distance")
        else:
            D = _ia(np.zeros(shape), np.full(shape, np.inf))
        with np.errstate(invalid="ignore"):
            if "azimuth" in mats:
                A = flat(box["azimuth"])
                c["DS"], c["DC"] = D * I.sin(A), D * I.cos(A)
                valid = I.width(A) <= CONE_MAX
                # The cone's edges, as directions counterclockwise from the x axis: π/2 − α
                # at α's bounds; each half-plane's normal points into the cone.
                f1, f2 = I.HALF_PI - _ia(A.hi), I.HALF_PI - _ia(A.lo)
                c["cone1"] = _half_plane(-I.sin(f1), I.cos(f1), valid)
                c["cone2"] = _half_plane(I.sin(f2), -I.cos(f2), valid)
                self.use.add("azimuth")
            if "bearing" in mats and "heading" in self.names:
                B = flat(box["bearing"])
                c["B"], c["Bw"] = B, I.width(B)
                blo, bhi = _ia(B.lo), _ia(B.hi)
                c["sb1"], c["cb1"], c["sb2"], c["cb2"] = I.sin(blo), I.cos(blo), I.sin(bhi), I.cos(bhi)
                self.use.add("bearing")
        self.table, self.layout = _pack(c)
        self._stars()

    def _stars(self):
        """The pairs of each robot (as i or as j), for the first pass of its candidates."""
        ends = np.concatenate([self.ei, self.ej])
        order = np.argsort(ends, kind="stable")
        self.star_pairs = np.concatenate([np.arange(self.P), np.arange(self.P)])[order]
        self.star_ptr = np.concatenate([[0], np.cumsum(np.bincount(ends, minlength=self.n))])

    def reach(self, robots, passes: int) -> np.ndarray:
        """The robots that tests of ``passes`` passes of candidates of ``robots`` read or write
        (:func:`fuzzloc.region_batches.ball`), ascending."""
        return ball(self.star_ptr, self.star_pairs, self.ei, self.ej, np.asarray(robots, dtype=np.intp), passes)

    def restricted(self, robots):
        """The relations among ``robots`` (ascending) alone, on columns ``0 .. len(robots) - 1``,
        and the column of each robot (-1 outside): for candidates whose tests reach no other
        robot (:meth:`reach`), the same bounds to the last bit (the pairs left out are never
        contracted, and the meets are exact)."""
        col = np.full(self.n, -1, dtype=np.intp)
        col[robots] = np.arange(len(robots))
        if len(robots) == self.n:
            return self, col
        sub = copy.copy(self)
        keep = np.flatnonzero((col[self.ei] >= 0) & (col[self.ej] >= 0))
        sub.n, sub.P = len(robots), len(keep)
        sub.ei, sub.ej = col[self.ei[keep]], col[self.ej[keep]]
        sub.base = {k: (lo[:, robots], hi[:, robots]) for k, (lo, hi) in self.base.items()}
        columns = (np.arange(self.L)[:, None] * self.P + keep).reshape(-1)  # level * P + pair
        sub.table = self.table[:, columns] if len(self.table) else np.zeros((0, len(columns)))
        sub._stars()
        return sub, col

    def start(self, cl, cr, bx, by, state=None):
        """The pose copies of the candidates (level ``cl``, robot ``cr``, box ``bx × by``): the
        base box (or ``state``, one row per candidate), the robot's position met with the box."""
        if state is None:
            state = {k: [lo[cl], hi[cl]] for k, (lo, hi) in self.base.items()}
        rows = np.arange(len(cl))
        for k, b in (("x", bx), ("y", by)):
            lo, hi = state[k]
            nl, nh = np.maximum(lo[rows, cr], b.lo), np.minimum(hi[rows, cr], b.hi)
            with np.errstate(invalid="ignore"):
                bad = ~(nl <= nh) | self.hollow[cl]
            nl[bad], nh[bad] = np.nan, np.nan
            lo[rows, cr], hi[rows, cr] = nl, nh
        return state

    # ------------------------------------------------------------------ one pass

    def contract(self, state, cl, cr, moved=None):
        """One pass of the pair relations over the candidates' copies ``state`` (dict of
        ``[lo, hi]``, ``(M, n)`` each): over the pairs of each candidate's robot, or, given
        ``moved`` (bool ``(M, n)``), over the pairs with a moved end. Returns the new state."""
        M, P = len(cl), self.P
        out = {k: [v[0].copy(), v[1].copy()] for k, v in state.items()}
        if M == 0 or P == 0:
            return out
        # the items are made twice (for the sines, then contracted), never held all at once
        trig = self._heading_trig(state, self._items(cr, moved)) if "bearing" in self.use else None
        star = moved is None
        for cand, pair in self._items(cr, moved):
            self._contract_items(state, out, cand, pair, cl, trig, star)
        for lo, hi in out.values():
            with np.errstate(invalid="ignore"):
                bad = ~(lo <= hi)  # the contributions of two pairs may be disjoint
            lo[bad], hi[bad] = np.nan, np.nan
        return out

    def _items(self, cr, moved):
        """The items ``(candidate, pair)`` of a pass, in chunks of about :data:`_CHUNK`."""
        M = len(cr)
        if moved is None:
            count = self.star_ptr[cr + 1] - self.star_ptr[cr]
            step = max(1, _CHUNK // max(int(count.max()), 1))
            for a in range(0, M, step):
                b = min(a + step, M)
                if count[a:b].any():
                    yield np.repeat(np.arange(a, b), count[a:b]), stars(self.star_ptr, self.star_pairs, cr[a:b])[0]
            return
        step = max(1, _SCAN // self.P)
        for a in range(0, M, step):
            b = min(a + step, M)
            mark = moved[a:b][:, self.ei] | moved[a:b][:, self.ej]
            cand, pair = np.nonzero(mark)
            for s in range(0, len(cand), _CHUNK):
                yield cand[s:s + _CHUNK] + a, pair[s:s + _CHUNK]

    def _heading_trig(self, state, items):
        """sin and cos of the headings' bounds (as points) at the first ends of the ``items``
        of a pass, once per (candidate, robot): ``(at, sin lo, cos lo, sin hi, cos hi)``, the
        entry of flat (candidate, robot) ``k`` at ``at[k]``."""
        lo, hi = state["heading"]
        need = np.zeros(lo.size, dtype=bool)
        for cand, pair in items:
            need[cand * self.n + self.ei[pair]] = True
        k = np.flatnonzero(need)
        at = np.zeros(lo.size, dtype=np.intp)
        at[k] = np.arange(len(k))
        t1, t2 = _ia(lo.reshape(-1)[k]), _ia(hi.reshape(-1)[k])
        return at, I.sin(t1), I.cos(t1), I.sin(t2), I.cos(t2)

    def _contract_items(self, state, out, cand, pair, cl, trig, star):
        """Contract the items ``(cand, pair)`` on ``state``, and meet their results into ``out``."""
        ia = cand * self.n + self.ei[pair]  # flat (candidate, robot) of the pair's two ends
        ib = cand * self.n + self.ej[pair]
        c = _unpack(self.layout, np.take(self.table, cl[cand] * self.P + pair, axis=1))

        def ends(k, idx):
            lo, hi = state[k]
            return _ia(lo.reshape(-1)[idx], hi.reshape(-1)[idx])

        xa, xb, ya, yb = ends("x", ia), ends("x", ib), ends("y", ia), ends("y", ib)
        dx, dy = xb - xa, yb - ya
        if "azimuth" in self.use:
            dx, dy = I.intersect(dx, c["DS"]), I.intersect(dy, c["DC"])
            dx, dy = _cut_by_half_plane(dx, dy, c["cone1"])
            dx, dy = _cut_by_half_plane(dx, dy, c["cone2"])
        if "bearing" in self.use:
            th = ends("heading", ia)
            s1, c1, s2, c2 = (t[trig[0][ia]] for t in trig[1:])
            # sin and cos of the cone's edges β_lo + θ_lo and β_hi + θ_hi (addition formulas).
            sf1, cf1 = c["sb1"] * c1 + c["cb1"] * s1, c["cb1"] * c1 - c["sb1"] * s1
            sf2, cf2 = c["sb2"] * c2 + c["cb2"] * s2, c["cb2"] * c2 - c["sb2"] * s2
            with np.errstate(invalid="ignore"):
                valid = (c["Bw"] + I.width(th)) <= CONE_MAX
            dx, dy = _cut_by_half_plane(dx, dy, _half_plane(-sf1, cf1, valid))
            dx, dy = _cut_by_half_plane(dx, dy, _half_plane(sf2, -cf2, valid))
        if "distance" in self.use:
            sx, sy = I.sqr(dx), I.sqr(dy)
            t = I.intersect(sx + sy, c["D2"])
            sx = I.intersect(sx, t - sy)
            sy = I.intersect(sy, t - sx)
            dx, dy = bwd_sqr(sx, dx), bwd_sqr(sy, dy)
        xb, xa = bwd_sub(dx, xb, xa)
        yb, ya = bwd_sub(dy, yb, ya)
        _meet_at(out["x"], ia, xa)
        _meet_at(out["x"], ib, xb)
        _meet_at(out["y"], ia, ya)
        _meet_at(out["y"], ib, yb)
        if "bearing" in self.use and star:
            # The heading: the directions of (dx, dy) minus the bearing, modulo 2π (on the
            # first pass, where the candidate turns its robot and its neighbours).
            _meet_at(out["heading"], ia, same_angle(th, _direction(dx, dy) - c["B"]))


def _pack(c):
    """The per-(level, pair) constants ``c`` (name -> array, IntervalArray or tuple of them) as
    the rows of one table, gathered in one call per chunk of items; and the layout that
    :func:`_unpack` rebuilds them by (a 0-d IntervalArray, the same for all, is kept as it is)."""
    rows, layout = [], []
    for name, v in c.items():
        parts, kinds = (v if isinstance(v, tuple) else (v,)), []
        for w in parts:
            if isinstance(w, IntervalArray) and w.ndim == 0:
                kinds.append(w)
            elif isinstance(w, IntervalArray):
                rows += [w.lo, w.hi]
                kinds.append(2)
            else:
                rows.append(w)
                kinds.append(1)
        layout.append((name, isinstance(v, tuple), kinds))
    return (np.stack(rows) if rows else np.zeros((0, 0))), layout


def _unpack(layout, rows):
    """The constants of :func:`_pack`'s ``layout`` from the gathered ``rows``."""
    out, r = {}, 0
    for name, is_tuple, kinds in layout:
        parts = []
        for kind in kinds:
            if isinstance(kind, IntervalArray):
                parts.append(kind)
            else:
                parts.append(_ia(rows[r], rows[r + 1]) if kind == 2 else rows[r])
                r += kind
        out[name] = tuple(parts) if is_tuple else parts[0]
    return out


def _meet_at(target, idx, v):
    """Intersect the flat entries ``idx`` of ``target = [lo, hi]`` with ``v`` (an index
    repeated: with all its values)."""
    with np.errstate(invalid="ignore"):
        np.maximum.at(target[0].reshape(-1), idx, v.lo)  # nan (empty) propagates
        np.minimum.at(target[1].reshape(-1), idx, v.hi)
