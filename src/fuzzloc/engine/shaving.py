"""3B shaving of a pose node by its measurements, as a compiled kernel (:func:`shave`): its
heading cut into slices, each contracted by the node's pose relations
(:func:`fuzzloc.engine.kernels.pose_pair`), the hull of what the slices keep."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..jit_internal import njit_internal
from . import arith as A
from . import reverse as R
from .headings import copy_inside
from .kernels import pose_pair, put
from .rounding import PI_HI, TWO_PI_HI, TWO_PI_LO

__all__ = ["shave", "SHAVE_ROWS", "SHAVE_HEAD", "SHAVE_SLICES", "SHAVE_LEVEL0", "SHAVE_LEVEL_MAX", "SHAVE_ROUNDS"]

INF = math.inf
_jit = njit_internal(error_model="numpy")
# Arrays are made by np.empty and filled in loops: np.zeros, np.full, np.arange and np.concatenate each
# compile numba's own implementation per type they are called with (docs/engine.md, Compile cost).

#: pose_pair rows a SHAVE instance holds at most (its arity is ``SHAVE_HEAD + 8 * rows``)
SHAVE_ROWS = 6
#: leading arguments of a SHAVE instance: the node's x, y, θ, their copies at its last shave, and
#: the variable holding the share of its width a pose must narrow by to be shaved again
SHAVE_HEAD = 7
#: heading slices of a SHAVE contraction at most (cells of a dyadic grid of the turn, see _cells)
SHAVE_SLICES = 16
#: the coarsest grid: 2**SHAVE_LEVEL0 cells per turn (a domain a turn wide or wider is cut into these)
SHAVE_LEVEL0 = 4
#: the finest grid: 2**SHAVE_LEVEL_MAX cells per turn
SHAVE_LEVEL_MAX = 12
#: passes over the rows in each slice
SHAVE_ROUNDS = 2
_GRID_MAX = 2.0**40  # headings beyond: one slice (the grid's cell indices would lose their meaning)


@_jit
def _local_index(glob, count, v):
    """The local index of global variable ``v`` among ``glob[:count]`` (``count`` if new)."""
    for i in range(count):
        if glob[i] == v:
            return i
    return count


@_jit
def _shave_gather(a):
    """The distinct variables of a SHAVE instance's rows (``glob``, the node's x, y, θ first), the
    rows in local indices, and their number."""
    P = (a.shape[0] - SHAVE_HEAD) // 8
    glob = np.empty(a.shape[0], np.int64)
    for i in range(3):
        glob[i] = a[i]
    count = 3
    rows = np.empty((P, 8), np.int32)
    for p in range(P):
        for c in range(8):
            rows[p, c] = -1
    nrows = 0
    for p in range(P):
        base = SHAVE_HEAD + 8 * p
        if a[base] < 0:
            break
        nrows += 1
        for r in range(8):
            v = a[base + r]
            if v < 0:
                continue
            i = _local_index(glob, count, v)
            if i == count:
                glob[count] = v
                count += 1
            rows[p, r] = i
    return glob[:count], rows, nrows


@_jit
def _narrowed_since(lo, hi, a):
    """Whether the node's x, y or θ (``a[0:3]``) is narrower than its last shave found it (``a[3:6]``)
    by more than the share ``lo[a[6]]`` of its width (a bounded variable whose copy is unbounded is)."""
    again = 1.0 - lo[a[6]]
    for i in range(3):
        if hi[a[i]] - lo[a[i]] < again * (hi[a[3 + i]] - lo[a[3 + i]]):
            return True
    return False


@_jit
def _cells(cl, ch):
    """The dyadic grid cutting ``[cl, ch]``: ``(w, k0, n)``, ``n`` cells from ``[k0 w, (k0 + 1) w]``
    on, ``w = 2π / 2**j`` (``TWO_PI_LO`` scaled exactly) for the finest level ``j`` giving at most
    :data:`SHAVE_SLICES` cells (at least the coarsest level). Cells of a level are unions of cells
    of the finer ones: a narrower domain is cut into cells inside the cells of a wider one (the
    shave is then monotone). Bounds too large for a reliable grid: one cell."""
    w = TWO_PI_LO / 2.0**SHAVE_LEVEL0
    if not (abs(cl) <= _GRID_MAX and abs(ch) <= _GRID_MAX):
        return w, 0.0, 1
    k0, k1 = np.floor(cl / w), np.floor(ch / w)
    for _ in range(SHAVE_LEVEL0, SHAVE_LEVEL_MAX):
        f0, f1 = np.floor(cl / (0.5 * w)), np.floor(ch / (0.5 * w))
        if f1 - f0 + 1 > SHAVE_SLICES:
            break
        w, k0, k1 = 0.5 * w, f0, f1
    return w, k0, int(k1 - k0) + 1


@_jit
def _split(cl, ch, w, k0, n, s):
    """Split point ``s`` (``0 .. n``) of ``[cl, ch]`` cut by the grid: ``cl`` and ``ch`` exactly at
    the ends, ``(k0 + s) w`` clamped into the domain between (nondecreasing in ``s``, since rounding
    is monotone): the ``n`` slices between consecutive points cover the domain, whatever the
    rounding of the grid."""
    if s <= 0:
        return cl
    if s >= n:
        return ch
    return min(ch, max(cl, (k0 + s) * w))


# inlined into its caller by numba (one layer fewer compiling pose_pair again: docs/engine.md, Compile cost)
@njit(cache=True, error_model="numpy", inline="always")
def _shave_slice(wlo, whi, rows, nrows):
    """Contract local copies by the rows' pose_pair relations, :data:`SHAVE_ROUNDS` passes (a fixed
    number: the shave stays monotone); False if empty."""
    for _ in range(SHAVE_ROUNDS):
        for p in range(nrows):
            if not pose_pair(wlo, whi, rows[p]):
                return False
    return True


@_jit
def _turn_heading(tl, th, rl, rh):
    """The heading of a node whose domain ``[tl, th]`` is a turn or wider, from the slices' results
    ``rl, rh`` (in order around ``[-π, π]``, nan: empty): their smallest enclosing arc (the
    circle minus the largest gap between them), moved inside the domain (:func:`copy_inside`);
    else the hull of the domain's members congruent to a result."""
    first, last, gap, al, ah = -1, -1, -INF, math.nan, math.nan
    for s in range(rl.shape[0]):
        if rl[s] != rl[s]:
            continue
        if first < 0:
            first = s
        elif rl[s] - rh[last] > gap:
            gap, al, ah = rl[s] - rh[last], rl[s], rh[last]
        last = s
    if first < 0:
        return math.nan, math.nan
    if (rl[first] + TWO_PI_LO) - rh[last] > gap:  # the largest gap is across ±π
        al, ah = rl[first], rh[last]
    else:
        ah = A.add(ah, ah, TWO_PI_LO, TWO_PI_HI)[1]  # the arc runs through ±π
    cl, ch = copy_inside(tl, th, al, ah)
    if cl == cl:
        return cl, ch
    ol, oh = math.nan, math.nan
    for s in range(rl.shape[0]):
        if rl[s] == rl[s]:
            pl, ph = R.hull_in_periodic(tl, th, rl[s], rh[s])
            ol, oh = A.join(ol, oh, pl, ph)
    return ol, oh


# inlined into its caller by numba (one layer fewer compiling pose_pair again: docs/engine.md, Compile cost)
@njit(cache=True, error_model="numpy", inline="always")
def _shave_slices(llo, lhi, rows, nrows, cl, ch, acc_lo, acc_hi):
    """Contract a copy of ``llo, lhi`` per cell of ``[cl, ch]`` (:func:`_cells`); the hull of the
    non-empty cells' results into ``acc_lo, acc_hi``. Returns each cell's heading ``(rl, rh)`` in
    order (nan: empty) and whether some cell is non-empty."""
    m = llo.shape[0]
    w, k0, n = _cells(cl, ch)
    rl, rh = np.empty(n), np.empty(n)
    for s in range(n):
        rl[s], rh[s] = math.nan, math.nan
    wlo, whi = np.empty(m), np.empty(m)
    any_ok = False
    for s in range(n):
        for i in range(m):  # not wlo[:] = llo: an array's slice assignment compiles numba's string formatting
            wlo[i], whi[i] = llo[i], lhi[i]
        wlo[2], whi[2] = _split(cl, ch, w, k0, n, s), _split(cl, ch, w, k0, n, s + 1)
        if not _shave_slice(wlo, whi, rows, nrows):
            continue
        any_ok = True
        rl[s], rh[s] = wlo[2], whi[2]
        for i in range(m):
            acc_lo[i] = min(acc_lo[i], wlo[i])
            acc_hi[i] = max(acc_hi[i], whi[i])
    return rl, rh, any_ok


@njit_internal(error_model="numpy")
def shave(lo, hi, a):
    """3B shaving of a pose node by its measurements. ``a``: the node's ``x, y, θ``, their copies
    as its last shave found them (the relation copy = pose: the kernel contracts them to it), a
    tolerance (a variable of one value, read only), then up to :data:`SHAVE_ROWS` pose_pair rows,
    padded with -1.

    The heading domain is cut into at most :data:`SHAVE_SLICES` slices covering it exactly: the
    cells of a dyadic grid of the turn (:func:`_cells`), the domain's own endpoints at its ends.
    Each slice contracts local copies of every variable by the rows' pose_pair relations, and the
    result is the hull over the non-empty slices, intersected with the domains. A heading a turn
    wide or wider (every relation sees it modulo 2π) is sliced over one turn, ``[-π, π]`` outward,
    and set by :func:`_turn_heading`. A node whose x, y and θ narrowed by less than the tolerance
    (a share of their widths) since its last shave is left as it is: no contraction is always
    sound, and shaving is the costly relation. False if every slice is empty.
    """
    if not _narrowed_since(lo, hi, a):
        return True
    glob, rows, nrows = _shave_gather(a)
    m = glob.shape[0]
    llo, lhi = np.empty(m), np.empty(m)
    for i in range(m):
        llo[i], lhi[i] = lo[glob[i]], hi[glob[i]]
    tl, th = llo[2], lhi[2]
    if tl != tl:
        return False
    turn = not (th - tl < TWO_PI_LO)  # (an unbounded heading too)
    cl, ch = (-PI_HI, PI_HI) if turn else (tl, th)
    acc_lo, acc_hi = np.empty(m), np.empty(m)
    for i in range(m):
        acc_lo[i], acc_hi[i] = INF, -INF
    rl, rh, any_ok = _shave_slices(llo, lhi, rows, nrows, cl, ch, acc_lo, acc_hi)
    if not any_ok:
        return False
    if turn:
        acc_lo[2], acc_hi[2] = _turn_heading(tl, th, rl, rh)
    for i in range(3):  # the pose shaved (a shave that narrows it much is done again on the result)
        if not put(lo, hi, a[3 + i], llo[i], lhi[i]):
            return False
    for i in range(m):
        if not put(lo, hi, glob[i], acc_lo[i], acc_hi[i]):
            return False
    return True
