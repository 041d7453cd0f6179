"""Position and heading contractors linking robot poses to the measurement matrices.

Unknowns, with the level axis first: ``x``, ``y`` of shape ``(L, n)`` and, with bearings,
``heading`` (θ, counterclockwise from the x axis). The frame is relative to a reference
robot ``r``: ``x_r = y_r = 0``; with azimuths the axes are the world's (east, north);
with bearings only, the x axis is the reference robot's heading (``θ_r = 0``).

Pair relations, for every ordered pair ``(i, j)`` and every level at once, with
``dx = x_j − x_i`` and ``dy = y_j − y_i``:

* azimuth:   ``dx = d_ij sin α_ij``, ``dy = d_ij cos α_ij`` and ``α_ij ~ atan2(dx, dy)``;
* bearing:   ``dx = d_ij cos φ_ij``, ``dy = d_ij sin φ_ij``, ``φ_ij ~ atan2(dy, dx)`` with
  ``φ_ij = β_ij + θ_i``;
* distance:  ``dx² + dy² = d_ij²``;
* azimuth and bearing together: ``β_ij + θ_i ~ π/2 − α_ij``.

Each is contracted forward-backward; a variable shared by several pairs gets the
intersection of all its pairs' contractions. Positions and matrices tighten each other:
a distant robot is located through the near ones, and its matrix entries shrink to what
the located positions allow.
"""

from __future__ import annotations

import numpy as np

from . import intervals as I
from .angles import TURN, same_angle
from .constraints.matrix import MatrixContractor
from .contractors import DirtyTracker
from .intervals import PI_HI, IntervalArray
from .names import POSE_KEYS
from .pairs import Pairs
from .reverse import bwd_add, bwd_atan2, bwd_cos, bwd_mul, bwd_sin, bwd_sqr, bwd_sub, bwd_where_narrowed

__all__ = ["PoseContractor", "initial_poses", "pose_frame", "gauge_robots"]

def pose_frame(matrices) -> str:
    """The relative frame the measurements define.

    ``"world"``: azimuths fix the axes (east, north). ``"reference"``: bearings, the x axis
    is the reference robot's heading. ``"distances"``: distances only fix neither rotation
    nor reflection; the frame puts the next robot on the positive x axis and the one after
    it on the side ``y >= 0`` (a choice of frame, which removes no configuration).
    """
    if "azimuth" in matrices:
        return "world"
    return "reference" if "bearing" in matrices else "distances"


def frame_matrices(frame: str, with_heading: bool) -> tuple:
    """The measurement matrices whose pair relations hold in ``frame`` (:func:`pose_frame`): distances
    in any (a rigid motion keeps them); azimuths in the world's alone (a rotated frame turns its
    directions); bearings where the poses hold headings, but not in the ``"distances"`` frame (its
    mirror image reverses the turn of every angle)."""
    kept = ["distance"]
    if frame == "world":
        kept.append("azimuth")
    if with_heading and frame != "distances":
        kept.append("bearing")
    return tuple(k for k in ("azimuth", "bearing", "distance") if k in kept)


def gauge_robots(n: int, reference: int):
    """The robots that fix the ``"distances"`` frame: (on the x axis, on the y >= 0 side)."""
    others = [i for i in range(n) if i != reference]
    return others[0] if others else None, others[1] if len(others) > 1 else None


def initial_poses(n: int, L: int, reference: int, with_heading: bool, frame: str) -> dict:
    """Pose domains before contraction: the reference at the origin, the others anywhere."""
    x = np.full((L, n), -np.inf), np.full((L, n), np.inf)
    x[0][:, reference] = 0.0
    x[1][:, reference] = 0.0
    y = x[0].copy(), x[1].copy()
    if frame == "distances":
        on_axis, upper = gauge_robots(n, reference)
        if on_axis is not None:
            x[0][:, on_axis] = 0.0
            y[0][:, on_axis] = y[1][:, on_axis] = 0.0
        if upper is not None:
            y[0][:, upper] = 0.0
    poses = {"x": IntervalArray(*x), "y": IntervalArray(*y)}
    if with_heading:
        lo, hi = np.full((L, n), -PI_HI), np.full((L, n), PI_HI)
        if frame == "reference":
            lo[:, reference] = 0.0
            hi[:, reference] = 0.0
        poses["heading"] = IntervalArray(lo, hi)
    return poses


def _bwd_sincos(s, s0, c, c0, angle):
    """The angles whose sine lies in ``s`` and cosine in ``c`` (``s0``, ``c0``: their images before)."""
    return I.intersect(bwd_where_narrowed(bwd_sin, s, s0, angle), bwd_where_narrowed(bwd_cos, c, c0, angle))


def _polar(dx, dy, d, first, second):
    """Contract ``dx = d * first`` and ``dy = d * second`` (``first``, ``second``: sin / cos of the direction)."""
    dx = I.intersect(dx, d * first)
    dy = I.intersect(dy, d * second)
    d, first = bwd_mul(dx, d, first)
    d, second = bwd_mul(dy, d, second)
    return dx, dy, d, first, second


class PoseContractor(MatrixContractor):
    """The pair relations between poses ``x, y (, heading)`` and the measurement matrices.

    Parameters
    ----------
    matrices : iterable of str
        Which of ``"azimuth"``, ``"bearing"``, ``"distance"`` the box holds.
    pairs : Pairs, optional
        The pairs the relations act on, the matrices held in pair form on them (see
        :class:`~fuzzloc.constraints.matrix.MatrixContractor`); by default every pair.
    """

    def __init__(self, matrices, pairs: Pairs | None = None):
        super().__init__(pairs)
        matrices = tuple(matrices)
        self.matrices = matrices  # the relations' own: a box may hold other matrices, whose frame is not this one
        self.with_heading = "bearing" in matrices
        self.variables = matrices + POSE_KEYS[:2] + (POSE_KEYS[2:] if self.with_heading else ())
        self._tracker = DirtyTracker()

    def contract_pairs(self, box, pairs):
        # Only the pairs with a pose end or a matrix entry changed since they were last
        # contracted: the others would return what they returned then.
        names = [k for k in self.variables if k in box]
        out = self._changed_pairs(box, pairs, self._tracker.dirty({k: box[k] for k in names}))
        self._tracker.contracted({k: out[k] for k in names})
        return out

    def _changed_pairs(self, box, pairs, dirty):
        if dirty is None:
            return self._relations(box, pairs, None)
        robots = np.zeros(pairs.n, dtype=bool)
        active = np.zeros(len(pairs), dtype=bool)
        for k, d in dirty.items():
            if k in POSE_KEYS:
                robots |= d
            else:
                active |= d
        active |= robots[pairs.ei] | robots[pairs.ej]
        count = int(active.sum())
        if count == 0:
            return dict(box)
        return self._relations(box, pairs, None if count > 0.5 * len(active) else pairs.select(np.flatnonzero(active)))

    def _relations(self, box, pairs, part):
        """The pair relations on all ``pairs``, or on the selection ``part`` of them."""
        out = dict(box)
        on = pairs if part is None else part
        entry = (lambda M: M) if part is None else part.take
        xi, xj = on.ends(box["x"])
        yi, yj = on.ends(box["y"])
        dx = xj - xi
        dy = yj - yi
        uses = {k for k in self.matrices if k in box}
        D = entry(box["distance"]) if "distance" in uses else None
        d = D if D is not None else IntervalArray(0.0, np.inf)
        upd = {}

        if "azimuth" in uses:
            A = entry(box["azimuth"])
            # α ~ atan2(dx, dy): the direction cone (the azimuth's atan2 takes (east, north)).
            dx, dy, A = _cone(dx, dy, A, east_first=True, origin=d.lo <= 0)
            s0, c0 = I.sin(A), I.cos(A)
            dx, dy, d, s, c = _polar(dx, dy, d, s0, c0)
            A = _bwd_sincos(s, s0, c, c0, A)
            upd["azimuth"] = A
        if "bearing" in uses:
            B = entry(box["bearing"])
            th_i, _ = on.ends(box["heading"])
            phi = B + th_i
            dx, dy, phi = _cone(dx, dy, phi, east_first=False, origin=d.lo <= 0)
            s0, c0 = I.sin(phi), I.cos(phi)
            dx, dy, d, c, s = _polar(dx, dy, d, c0, s0)
            phi = _bwd_sincos(s, s0, c, c0, phi)
            if "azimuth" in uses:
                # β_ij + θ_i ~ π/2 − α_ij: the compass links headings to the azimuths.
                phi_az = I.HALF_PI - upd["azimuth"]
                phi = same_angle(phi, phi_az)
                # same_angle keeps each side in its own representative: safe to map back.
                upd["azimuth"] = I.intersect(upd["azimuth"], I.HALF_PI - same_angle(phi_az, phi))
            B2, th_pairs = bwd_add(phi, B, th_i)
            upd["bearing"] = B2
            out["heading"] = on.reduce(th_pairs, "i", box["heading"])
        if D is not None:
            # dx² + dy² = d²
            sx, sy, s2 = I.sqr(dx), I.sqr(dy), I.sqr(d)
            t = I.intersect(sx + sy, s2)
            sx, sy = bwd_add(t, sx, sy)
            d = bwd_sqr(t, d)
            dx, dy = bwd_sqr(sx, dx), bwd_sqr(sy, dy)
            upd["distance"] = d
        # Back to the positions: x_j - x_i = dx, y_j - y_i = dy.
        xj2, xi2 = bwd_sub(dx, xj, xi)
        yj2, yi2 = bwd_sub(dy, yj, yi)
        out["x"] = on.reduce(xj2, "j", on.reduce(xi2, "i", box["x"]))
        out["y"] = on.reduce(yj2, "j", on.reduce(yi2, "i", box["y"]))
        for name, M in upd.items():
            if name in box:
                out[name] = I.intersect(box[name], M) if part is None else part.meet(box[name], M)
        return out

    def restrict_levels(self, keep):
        self._tracker.restrict_levels(keep)

    def __repr__(self):
        return f"PoseContractor({', '.join(v for v in self.variables if v not in POSE_KEYS)})"


_THREE_TURNS = 9.42  # just below 3π: an arc within it meets at most three turns


def _cone(dx, dy, angle, east_first, origin):
    """Contract ``angle ~ atan2(dx, dy)`` (azimuth) or ``angle ~ atan2(dy, dx)`` (CCW angle); where
    ``origin`` (the pair's distance may be 0) and the box holds ``(0, 0)``, the robots may be at one
    place, which no direction binds: the hull of that point with every angle and of the other
    points' contraction (perhaps empty: their directions may all miss the angle), the angle as it is.

    ``bwd_atan2`` reads its angle within ``[-π, π]``: the arc is moved to the branch whose
    midpoint is nearest 0, cut into the three turns it may overlap, and the results are
    joined and moved back. An arc of width >= 2π constrains nothing; one the move leaves
    reaching beyond ``±3π`` (wider than about 4π: more turns than three) keeps the box and
    the angle as they are.
    """
    zero = origin & (dx.lo <= 0) & (0 <= dx.hi) & (dy.lo <= 0) & (0 <= dy.hi)
    first, second = (dx, dy) if east_first else (dy, dx)  # atan2(first, second)
    k = _branch_index(angle)
    shift = as_turns(k)
    near = angle - shift
    shape = np.broadcast_shapes(first.shape, second.shape, near.shape)
    first, second, near = first.broadcast_to(shape), second.broadcast_to(shape), near.broadcast_to(shape)
    f_out, s_out, ang_out = I.empty(shape), I.empty(shape), I.empty(shape)
    for turns in (0.0, 1.0, -1.0):
        z = I.intersect(near - turns * I.TWO_PI if turns else near, TURN)
        live = ~np.isnan(z.lo)  # the turns the arc overlaps: mostly one
        if not live.any():
            continue
        part = slice(None) if live.all() else live
        z = z[part]
        f2, s2 = bwd_atan2(z, first[part], second[part])
        f_out[part], s_out[part] = I.hull(f_out[part], f2), I.hull(s_out[part], s2)
        fwd = _directions_in(z, f2, s2)
        ang_out[part] = I.hull(ang_out[part], fwd + turns * I.TWO_PI if turns else fwd)
    ang_out = I.intersect(angle, ang_out + shift)
    beyond = (near.lo < -_THREE_TURNS) | (near.hi > _THREE_TURNS)
    if beyond.any():
        keep = lambda x, old: IntervalArray.wrap(np.where(beyond, old.lo, x.lo), np.where(beyond, old.hi, x.hi),  # noqa: E731
                                                 check=False)
        f_out, s_out, ang_out = keep(f_out, first), keep(s_out, second), keep(ang_out, angle.broadcast_to(shape))
    if zero.any():  # the robots may be at one place: (0, 0) kept, and every angle with it
        f_out, s_out = _with_zero(f_out, zero), _with_zero(s_out, zero)
        a = angle.broadcast_to(ang_out.shape)
        ang_out = IntervalArray.wrap(np.where(zero, a.lo, ang_out.lo), np.where(zero, a.hi, ang_out.hi), check=False)
    if east_first:
        return f_out, s_out, ang_out
    return s_out, f_out, ang_out


def _directions_in(z, first, second):
    """The hull of ``{α in Z : α ≡ atan2(first, second) mod 2π}`` over the box (``Z`` within ``[-π, π]``).

    A box across the cut of atan2 (``second < 0``, ``first`` of both signs) has every angle of
    ``[-π, π]`` as its hull, which would not narrow ``Z``: its directions are then read from the
    opposite box, ``atan2(f, s) ≡ atan2(-f, -s) + π``, whose directions lie around 0 (as the
    compiled engine's ``reverse._direction_in``).
    """
    g = I.atan2(first, second)
    direct = I.intersect(z, g)
    across = (g.lo == -PI_HI) & (g.hi == PI_HI)
    if not across.any():
        return direct
    via = same_angle(z, I.atan2(-first, -second) + I.PI)
    return IntervalArray.wrap(np.where(across, via.lo, direct.lo), np.where(across, via.hi, direct.hi), check=False)


def _with_zero(x, where):
    """``x`` joined with the point 0 where ``where`` (an empty ``x`` becomes ``[0, 0]``)."""
    return IntervalArray.wrap(np.where(where, np.fmin(x.lo, 0.0), x.lo), np.where(where, np.fmax(x.hi, 0.0), x.hi),
                              check=False)


def _branch_index(angle):
    with np.errstate(invalid="ignore", over="ignore"):
        k = np.round(I.midpoint(angle) / (2 * np.pi))
    return np.where(np.isfinite(k), k, 0.0)


def as_turns(k):
    """``2πk`` as an enclosing interval array."""
    return I.as_interval(k) * I.TWO_PI
