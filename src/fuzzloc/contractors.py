"""Contractors: the protocol, their composition ``&``, the fixed point, and lifting to fuzzy domains.

A *box* is a mapping from variable names to :class:`~fuzzloc.intervals.IntervalArray`
(for instance ``{"azimuth": A, "distance": D}``, each of shape ``(L, n, n)``: one r-cut
per level on the leading axis). A *contractor* maps a box to a sub-box and never removes
a point of the box that satisfies its constraint (contraction and completeness, the
paper's eqs. 20a-20b). Contractors here are vectorized: one call contracts every level
and every entry at once.

``C1 & C2`` contracts with ``C1`` then ``C2``: the composition ``C2 ∘ C1`` (eq. 24), an
enclosure of the intersection of both constraints, tighter than intersecting the two
results. :func:`fixpoint` iterates to a fixed point (eqs. 25-26), stopping on
per-component width changes, not on volume (a degenerate component makes the volume zero
and would stop it at once).
"""

from __future__ import annotations

import abc
import time
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from . import intervals as I
from .arguments import check_callback, check_positive, check_tolerance
from .fuzzy import FuzzyArray
from .intervals import IntervalArray

__all__ = [
    "Box",
    "Contractor",
    "FunctionContractor",
    "Composition",
    "FixpointInfo",
    "DEFAULT_RTOL",
    "fixpoint",
    "empty_levels",
    "empty_out_levels",
    "widths_changed",
    "FuzzyContractor",
    "lift",
]

Box = Mapping[str, IntervalArray]

#: the default relative tolerance of a fixed point (:func:`fixpoint`, :func:`fuzzloc.contract`):
#: a sweep that moves no bound by more than this fraction of its width ends it
DEFAULT_RTOL = 1e-4


class Contractor(abc.ABC):
    """A map ``box -> sub-box`` that keeps every solution of its constraint.

    Subclasses implement :meth:`contract`, which must return a new mapping (it may
    share unchanged arrays with the input, and must not modify the input in place).
    """

    #: names of the box entries the contractor reads and narrows
    variables: tuple[str, ...] = ()

    @abc.abstractmethod
    def contract(self, box: Box) -> dict[str, IntervalArray]:
        """Contract ``box``; return the contracted box."""

    def __call__(self, box: Box) -> dict[str, IntervalArray]:
        return self.contract(box)

    def restrict_levels(self, keep: np.ndarray) -> None:
        """Forget the levels where ``keep`` (bool over the leading axis) is False.

        :func:`fixpoint` calls it when it stops contracting some levels (empty, or at their
        fixed point), so that a contractor with memory (change tracking) keeps its own.
        """

    def __and__(self, other: "Contractor") -> "Composition":
        return Composition(self, other)

    def __repr__(self):
        return f"{type(self).__name__}()"


class FunctionContractor(Contractor):
    """A contractor from a function ``box -> dict of contracted entries``.

    ``fn`` receives the box and returns only the entries it narrowed; they are
    intersected with the box, so a sloppy ``fn`` can never enlarge a domain.
    """

    def __init__(self, fn: Callable[[Box], Mapping[str, IntervalArray]], variables=(), name=None):
        self.fn = fn
        self.variables = tuple(variables)
        self.name = name or getattr(fn, "__name__", "contractor")

    def contract(self, box):
        out = dict(box)
        for key, value in self.fn(box).items():
            out[key] = I.intersect(box[key], value)
        return out

    def __repr__(self):
        return f"FunctionContractor({self.name})"


class Composition(Contractor):
    """``C1 & C2 & ...``: contract with each in turn, in the order written (eq. 24)."""

    def __init__(self, *contractors: Contractor):
        flat = []
        for c in contractors:
            flat.extend(c.contractors if isinstance(c, Composition) else [c])
        self.contractors = tuple(flat)
        self.variables = tuple(dict.fromkeys(v for c in flat for v in c.variables))

    def contract(self, box):
        for c in self.contractors:
            box = c.contract(box)
        return dict(box)

    def restrict_levels(self, keep):
        for c in {id(c): c for c in self.contractors}.values():  # a contractor used twice is told once
            c.restrict_levels(keep)

    def __repr__(self):
        return " & ".join(repr(c) for c in self.contractors)


@dataclass
class FixpointInfo:
    """What a fixed-point iteration did."""

    sweeps: int = 0
    converged: bool = False
    seconds: float = 0.0


def bounds_moved(lo0, hi0, lo1, hi1, rtol: float, atol: float = 0.0) -> np.ndarray:
    """Where an interval ``[lo0, hi0]`` shrank to ``[lo1, hi1]`` by more than the tolerance.

    A bound counts as moved by more than ``atol + rtol * old width`` (plus about 4 ulps of
    the bound, as outward rounding may creep by ulps for ever); an unbounded end that became
    finite, and an interval that became empty, count as moved. Plain float arithmetic: this
    decides when to stop or what to recompute, never what to keep.
    """
    with np.errstate(invalid="ignore", over="ignore"):
        w = hi0 - lo0
        mag = np.fmax(np.abs(lo0), np.abs(hi0))
        # 1e-15 |x| exceeds 4 ulps of x (an ulp is at most 2.2e-16 |x|).
        tol = atol + rtol * np.where(w < np.inf, w, 0.0) + 1e-15 * np.where(mag < np.inf, mag, 0.0)
        # inf - inf is nan: an end unbounded before and after does not count.
        moved = ((lo1 - lo0) > tol) | ((hi0 - hi1) > tol)
        return moved | (np.isnan(lo1) & ~np.isnan(lo0))


#: an entry whose bounds moved by less than this fraction of its width (since it was last
#: contracted) is not contracted again: skipping a contraction never loses a solution
DIRTY_RTOL = 1e-9


class DirtyTracker:
    """Which entries of a contractor's input moved since the last time they were contracted.

    Arrays have the level axis first; an entry is one index of the other axes, over all
    levels. The tracker also keeps the contractor's last output (:meth:`contracted`): an
    input that is not inside it (another box, or the same one again) is not the next step
    of a fixed point, and every entry counts as moved.
    """

    def __init__(self):
        self._base = None
        self._out = None

    def dirty(self, mats: dict):
        """name -> bool ``shape[1:]`` of the moved entries (None: all of them)."""
        if self._base is None or set(self._base) != set(mats) or any(self._base[k][0].shape != m.shape for k, m in mats.items()) \
                or not self._inside_last_output(mats):
            self._base = {k: (m.lo.copy(), m.hi.copy()) for k, m in mats.items()}
            return None
        out = {}
        for k, m in mats.items():
            lo0, hi0 = self._base[k]
            moved = bounds_moved(lo0, hi0, m.lo, m.hi, DIRTY_RTOL).any(axis=0)
            # The baseline moves only where the entry is contracted again: small moves add up.
            lo0[:, moved] = m.lo[:, moved]
            hi0[:, moved] = m.hi[:, moved]
            out[k] = moved
        return out

    def contracted(self, outputs: dict):
        """Record the contractor's output (references: arrays are never modified in place)."""
        self._out = dict(outputs)

    def _inside_last_output(self, mats):
        if self._out is None:
            return True
        for k, m in mats.items():
            last = self._out.get(k)
            if last is None or last.shape != m.shape:
                return False
            with np.errstate(invalid="ignore"):
                # An empty entry is inside anything; a non-empty one inside an empty one is not.
                ok = np.isnan(m.lo) | ((m.lo >= last.lo) & (m.hi <= last.hi))
            if not ok.all():
                return False
        return True

    def restrict_levels(self, keep):
        """Keep the levels where ``keep`` is True only (see :meth:`Contractor.restrict_levels`)."""
        if self._base is None or any(lo.shape[0] != len(keep) for lo, _ in self._base.values()):
            self._base = self._out = None  # not the levels it knows (e.g. restricted twice): start afresh
            return
        self._base = {k: (lo[keep], hi[keep]) for k, (lo, hi) in self._base.items()}
        if self._out is not None:
            self._out = {k: v[keep] for k, v in self._out.items()}


#: a level that this many sweeps in a row changed by less than the tolerance is at its
#: fixed point (two, not one: a quiet sweep may follow a change that needs one more pass)
QUIET_SWEEPS = 2


def levels_changed(old: Box, new: Box, rtol: float, atol: float) -> np.ndarray:
    """Per level (leading axis): whether some bound there moved by more than the tolerance."""
    out = None
    for key, a in old.items():
        b = new[key]
        m = bounds_moved(a.lo, a.hi, b.lo, b.hi, rtol, atol).reshape(a.shape[0], -1).any(axis=1)
        out = m if out is None else out | m
    return out


def widths_changed(old: Box, new: Box, rtol: float, atol: float) -> bool:
    """Whether any component's bound moved by more than ``atol + rtol * its width`` (:func:`bounds_moved`).

    Per component, not per volume: a degenerate component does not stop the iteration.
    """
    for key, a in old.items():
        b = new[key]
        if a is not b and bounds_moved(a.lo, a.hi, b.lo, b.hi, rtol, atol).any():
            return True
    return False


def empty_levels(box: Box) -> np.ndarray:
    """A boolean per level (leading axis): True where some component is empty there.

    A 0-d component has no level axis: its emptiness counts for every level.
    """
    per = [np.isnan(v.lo).reshape(v.shape[0], -1).any(axis=1) if v.ndim else np.isnan(v.lo).reshape(1) for v in box.values()]
    size = max(len(p) for p in per)
    mask = np.zeros(size, dtype=bool)
    for p in per:
        mask |= p if len(p) == size else p.any()
    return mask


def empty_out_levels(box: Box, mask: np.ndarray) -> dict[str, IntervalArray]:
    """Make every component empty at the levels where ``mask`` is True.

    A constraint system with one empty variable has no solution at that level: the
    whole level's box is then the empty set.
    """
    if not mask.any():
        return dict(box)
    out = {}
    for k, v in box.items():
        m = mask.reshape((-1,) + (1,) * (v.ndim - 1)) if v.ndim and v.shape[0] == len(mask) else mask.any()
        out[k] = IntervalArray.wrap(np.where(m, np.nan, v.lo), np.where(m, np.nan, v.hi), check=False)
    return out


def fixpoint(
    contractor: Contractor,
    box: Box,
    rtol: float = DEFAULT_RTOL,
    atol: float = 0.0,
    max_sweeps: int = 1000,
    per_level_empty: bool = True,
    progress: Callable[[int, Box], None] | None = None,
    freeze_levels: bool = False,
) -> tuple[dict[str, IntervalArray], FixpointInfo]:
    """Apply ``contractor`` until no component's width changes by more than the tolerance.

    Parameters
    ----------
    contractor : Contractor
    box : mapping of name -> IntervalArray
        With ``per_level_empty``, every array has the level axis first.
    rtol, atol : float
        A sweep that moves no bound by more than ``atol + rtol * width`` ends the
        iteration (eq. 26's decreasing sequence has then reached its limit within the
        tolerance).
    max_sweeps : int
        Upper bound on the number of sweeps.
    per_level_empty : bool
        Empty every component of a level (leading axis) as soon as one is empty there.
    progress : callable, optional
        Called as ``progress(sweep, box)`` after each sweep (with ``freeze_levels``,
        ``box`` holds only the levels still contracted).
    freeze_levels : bool
        The leading axis holds independent problems (levels: no contractor mixes them):
        a level found empty, or that ``QUIET_SWEEPS`` sweeps in a row no longer change, is
        set aside and no longer contracted (each level then stops on the rule above).

    Returns
    -------
    box, FixpointInfo
    """
    check_tolerance(rtol, "rtol")
    check_tolerance(atol, "atol")
    check_positive(max_sweeps, "max_sweeps")
    check_callback(progress, "progress", "progress(sweep, box)")
    t0 = time.perf_counter()
    info = FixpointInfo()
    shapes = [v.shape for v in box.values()]
    frozen = _FrozenLevels(box) if freeze_levels and all(sh and sh[0] == shapes[0][0] for sh in shapes) else None
    current = dict(box)
    for sweep in range(1, max_sweeps + 1):
        new = contractor.contract(current)
        dead = empty_levels(new) if (per_level_empty or frozen is not None) else None
        if dead is not None:
            new = empty_out_levels(new, dead)
        info.sweeps = sweep
        if progress is not None:
            progress(sweep, new)
        if frozen is None:
            info.converged = not widths_changed(current, new, rtol, atol)
            current = new
        else:
            current = frozen.advance(contractor, current, new, dead, rtol, atol)
            info.converged = current is None
        if info.converged:
            break
    info.seconds = time.perf_counter() - t0
    return (current if frozen is None else frozen.result(current)), info


class _FrozenLevels:
    """The levels of a :func:`fixpoint` with ``freeze_levels``: the final box of the levels
    set aside, and which levels are still contracted (and for how many quiet sweeps)."""

    def __init__(self, box):
        self.final = {k: IntervalArray.wrap(np.full(v.shape, np.nan), np.full(v.shape, np.nan), check=False)
                      for k, v in box.items()}
        L = next(iter(box.values())).shape[0] if box else 0
        self.alive = np.arange(L)
        self.quiet = np.zeros(L, dtype=int)  # consecutive sweeps that changed the level by less than the tolerance

    def advance(self, contractor, current, new, dead, rtol, atol):
        """Set aside the levels now empty or at their fixed point; the box of the others (None if none is left)."""
        self.quiet = np.where(levels_changed(current, new, rtol, atol), 0, self.quiet + 1)
        finished = dead | (self.quiet >= QUIET_SWEEPS)
        if not finished.any():
            return new
        for k, v in new.items():
            self.final[k][self.alive[finished]] = v[finished]
        if finished.all():
            return None
        keep = ~finished
        contractor.restrict_levels(keep)
        self.alive, self.quiet = self.alive[keep], self.quiet[keep]
        return {k: v[keep] for k, v in new.items()}

    def result(self, current):
        """The final box; ``current``: the levels still contracted when ``max_sweeps`` ran out (or None)."""
        if current is not None:
            for k, v in current.items():
                self.final[k][self.alive] = v
        return self.final


class FuzzyContractor:
    """An r-cut contractor lifted to fuzzy domains (eqs. 21-23).

    It takes a mapping of :class:`~fuzzloc.fuzzy.FuzzyArray` sharing one vector of
    levels, contracts the stacked cuts of all levels in one call of the r-cut contractor
    (to a fixed point if ``fixpoint_kwargs`` is given), then empties each inconsistent
    level and restores nestedness by intersecting every cut with the cuts below it, which
    keeps any value that lies in the contracted cuts at its own level and all lower ones.
    """

    def __init__(self, contractor: Contractor, **fixpoint_kwargs):
        self.contractor = contractor
        self.fixpoint_kwargs = fixpoint_kwargs
        self.info = FixpointInfo()

    def contract(self, fuzzy_box):
        levels = None
        for f in fuzzy_box.values():
            if levels is None:
                levels = np.asarray(f.levels)
            elif not np.array_equal(levels, f.levels):
                raise ValueError("all fuzzy arrays of a fuzzy contractor need the same levels")
        box = {k: f.cuts for k, f in fuzzy_box.items()}
        if self.fixpoint_kwargs:
            box, self.info = fixpoint(self.contractor, box, **{"freeze_levels": True, **self.fixpoint_kwargs})
        else:
            box = self.contractor.contract(box)
            box = empty_out_levels(box, empty_levels(box))
        return {k: FuzzyArray(levels, v).repair_nested() for k, v in box.items()}

    __call__ = contract


def lift(contractor: Contractor, **fixpoint_kwargs) -> FuzzyContractor:
    """The fuzzy contractor of an r-cut contractor (see :class:`FuzzyContractor`)."""
    return FuzzyContractor(contractor, **fixpoint_kwargs)
