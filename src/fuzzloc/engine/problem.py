"""The tables the compiled engine runs on: variables, relation instances and their incidence.

A problem numbers every variable of a box once (each matrix in pair form ``(L, E)``, each
pose variable ``(L, n)``), lists every instance of every relation as a row of variable
indices (blocks of rows, one block per relation kind, see :mod:`fuzzloc.engine.kernels`),
and inverts that into the incidence of each variable (the instances to contract again when
it narrows). The instances are those of the numpy reference engine, with the same
symmetry savings (one triple per class of triples stating the same relation).

The tables depend on the structure of a problem only (the stored pairs, the relations, the
variables' names and sizes, the pose relations), never on the bounds: tracking and campaigns
contract many groups of one shape, so :func:`build_problem` keeps the tables of the last
few structures (least recently used first out, bounded in number and bytes).
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from ..jit_internal import njit_entry
from ..names import POSE_KEYS
from ..pairs import Pairs
from . import kernels as K
from . import triangles as T3
from .locality import instance_order, robot_order, variable_order

__all__ = ["Problem", "build_problem", "RELATIONS", "POSE_KEYS"]

#: constraint name -> the matrices it reads
RELATIONS = {
    "sym": ("matrix",),
    "az": ("azimuth",),
    "dist": ("distance",),
    "azdist": ("azimuth", "distance"),
    "br": ("bearing",),
    "brdist": ("bearing", "distance"),
    "azloop": ("azimuth", "distance"),
    "brcos": ("bearing", "distance"),
}


@dataclass
class Problem:
    """Variables, instances and incidence of one box (see the module docstring)."""

    names: tuple  # variable names, in the order of the flat bounds
    offsets: dict  # name -> (start, size) in the flat variable axis
    block_kind: np.ndarray  # int64 (B,): relation kind of each block
    block_start: np.ndarray  # int64 (B + 1,): first instance of each block
    block_arity: np.ndarray  # int64 (B,)
    block_argbase: np.ndarray  # int64 (B,): first argument of the block in ``args``
    args: np.ndarray  # int32: the instances' variable indices, block after block (-1: absent)
    inc_ptr: np.ndarray  # int64 (V + 1,): CSR of the instances of each variable
    inc_inst: np.ndarray  # int32
    #: int64 (V,): the layout's variable at each flat position (``None``: the layout of ``offsets``)
    order: np.ndarray | None = None
    #: int64 (V, 2): where each variable's instances that its lower bound alone can narrow end and
    #: those that its upper bound alone can narrow start (see :func:`_incidence_by_side`)
    inc_sides: np.ndarray | None = None
    _starts: dict = field(default_factory=dict, init=False, repr=False, compare=False)  # L -> start templates
    _still: tuple | None = field(default=None, init=False, repr=False, compare=False)  # see still_tables

    @property
    def instances(self) -> int:
        return int(self.block_start[-1])

    def start(self, L: int):
        """The start of a propagation over ``L`` levels, new arrays: the queue ``(L, N)`` (every instance,
        in order), its in-queue flags (all set) and the state ``(L, 4)``: head 0, count ``N``, no
        contraction, status 0. Copies of templates remembered per ``L`` for small problems (a campaign
        or a track contracts many groups of one structure)."""
        t = self._starts.get(L)
        if t is None:
            N = self.instances
            queue = np.empty((L, N), dtype=np.int32)
            queue[...] = np.arange(N, dtype=np.int32)
            state = np.zeros((L, 4), dtype=np.int64)
            state[:, 1] = N
            t = (queue, np.ones((L, N), dtype=np.uint8), state)
            if L * N > _START_CACHED:
                return t
            self._starts[L] = t
        return tuple(a.copy() for a in t)

    def still_tables(self):
        """What a still group's propagation reads and never writes: every instance's step (0) and the
        incidence's side runs (:attr:`inc_sides`; for tables built without sides, every instance woken
        by either bound). Remembered for small problems, made anew for large ones."""
        if self._still is not None:
            return self._still
        sides = self.inc_sides if self.inc_sides is not None else np.stack((self.inc_ptr[:-1], self.inc_ptr[1:]), axis=1)
        t = (np.zeros(self.instances, dtype=np.int32), sides)
        if self.instances <= _START_CACHED:
            self._still = t
        return t

    @property
    def size(self) -> int:
        return sum(s for _, s in self.offsets.values())

    def flatten(self, box: dict):
        """The box as flat bounds ``(L, V)`` (new arrays), in the tables' variable order."""
        if not self.names:
            L = next(iter(box.values())).shape[0] if box else 0
            return np.empty((L, 0)), np.empty((L, 0))
        lo = np.concatenate([box[name].lo for name in self.names], axis=1, dtype=np.float64)
        hi = np.concatenate([box[name].hi for name in self.names], axis=1, dtype=np.float64)
        if self.order is not None:
            lo, hi = lo.take(self.order, axis=1), hi.take(self.order, axis=1)
        return lo, hi

    def unflatten(self, lo, hi) -> dict:
        """name -> (lo, hi): views of the flat bounds, or with a locality layout (``order``) of
        their copy in the layout of ``offsets``."""
        if self.order is not None:
            ulo, uhi = np.empty_like(lo), np.empty_like(hi)
            ulo[:, self.order], uhi[:, self.order] = lo, hi
            lo, hi = ulo, uhi
        return {name: (lo[:, s:s + n], hi[:, s:s + n]) for name, (s, n) in self.offsets.items()}


def _triple_block(pairs, keep, roles_by_matrix, var):
    """Argument columns of the triples of ``pairs`` that ``keep`` (a code of :mod:`.triangles`) keeps."""
    eid = T3.triple_roles(pairs, keep)
    return np.stack([var(m, eid[:, T3.ROLES.index(r)]) for m, r in roles_by_matrix], axis=1) if len(eid) else None


#: the largest start (levels times instances) whose templates a Problem keeps
_START_CACHED = 1 << 16
#: instances from which a sparse group's tables are laid out for locality (``engine/locality.py``):
#: below, tables and bounds fit the caches whatever their order, and the layout is left as built
LOCALITY_MIN_INSTANCES = 20_000
#: the tables kept: at most this many structures ...
CACHE_ENTRIES = 32
#: ... and this many bytes of tables and keys in all (larger tables are built each time:
#: their propagation costs far more than building them)
CACHE_BYTES = 64 << 20
_CACHE: OrderedDict = OrderedDict()  # structure key -> (Problem, bytes)
_CACHE_LOCK = threading.Lock()


def build_problem(constraints, pairs: Pairs, box: dict, pose_matrices=()) -> Problem:
    """The tables of ``constraints`` (names of :data:`RELATIONS`) and, with ``pose_matrices``,
    the pose relations of every stored pair, over the variables of ``box``.

    Remembered by structure (see the module docstring): the Problem returned may be shared
    with other calls of the same structure, and is never to be modified.
    """
    pose_rows = _pose_rows(constraints, pairs, box, pose_matrices)
    key = _structure_key(constraints, pairs, box, pose_matrices) + (pose_rows.tobytes(),)
    with _CACHE_LOCK:
        hit = _CACHE.get(key)
        if hit is not None:
            _CACHE.move_to_end(key)
            return hit[0]
    problem = _build_problem(constraints, pairs, box, pose_matrices, pose_rows)
    _remember(key, problem)
    return problem


def _structure_key(constraints, pairs, box, pose_matrices) -> tuple:
    """Everything the tables depend on: the relations in the order they are listed, the pairs
    (``n`` and the bytes of their sorted keys ``i n + j``), the variables' names and sizes in the
    box's order, and the matrices the pose relations use."""
    variables = tuple((k, int(v.shape[-1])) for k, v in box.items())
    poses = tuple(sorted(set(pose_matrices))) if pose_matrices else ()
    return (tuple(dict.fromkeys(constraints)), int(pairs.n), pairs.flat.dtype.str, pairs.flat.tobytes(), variables, poses)


def _remember(key, problem: Problem) -> None:
    size = len(key[3]) + sum(a.nbytes for a in (problem.block_kind, problem.block_start, problem.block_arity,
                                                problem.block_argbase, problem.args, problem.inc_ptr, problem.inc_inst))
    size += sum(a.nbytes for a in (problem.order, problem.inc_sides) if a is not None)
    if size > CACHE_BYTES // 4:
        return
    with _CACHE_LOCK:
        _CACHE[key] = (problem, size)
        total = sum(s for _, s in _CACHE.values())
        while len(_CACHE) > CACHE_ENTRIES or total > CACHE_BYTES:
            _, (_, s) = _CACHE.popitem(last=False)
            total -= s


def _pose_rows(constraints, pairs: Pairs, box: dict, pose_matrices) -> np.ndarray:
    """The stored pairs whose pose relations are contracted: every pair, or with
    :func:`_one_way_poses` one direction of each unordered pair, the one whose azimuth is the
    narrower (at its widest level; ``(i, j)`` with ``i < j`` on a tie), and both where neither
    azimuth is measured. The antipodal relation
    cannot carry a measured ``α_ji`` to an unmeasured ``α_ij`` (``[-π, π]``) when ``α_ji + π``
    crosses ±π (two arcs, whose hull is the whole turn): the pose relation of ``(i, j)`` would
    then see no direction, where that of ``(j, i)`` does."""
    E = len(pairs)
    if not (pose_matrices and E):
        return np.zeros(0, np.int64)
    if not _one_way_poses(constraints, pose_matrices):
        return np.arange(E)
    half = np.flatnonzero(np.arange(E) < pairs.rev)
    if "azimuth" not in pose_matrices or "azimuth" not in box:
        return half
    az = box["azimuth"]
    width = np.max(np.asarray(az.hi, dtype=float) - np.asarray(az.lo, dtype=float), axis=0) if az.lo.shape[0] else \
        np.zeros(E)
    width = np.where(np.isnan(width), np.inf, width)
    rev = pairs.rev[half]
    rows = np.where(width[half] > width[rev], rev, half)
    # Neither azimuth measured: the positions give the direction, and only the direction whose arc
    # does not cross ±π can hold it (which one depends on the geometry): both relations.
    both = np.minimum(width[half], width[rev]) >= 2 * np.pi
    return np.sort(np.concatenate((rows, rev[both])))


def _build_problem(constraints, pairs: Pairs, box: dict, pose_matrices=(), pose_rows=None) -> Problem:
    """The tables of :func:`build_problem`, built (the pose relations of the stored pairs
    ``pose_rows``: :func:`_pose_rows` by default)."""
    names = tuple(k for k in box)
    offsets, start = {}, 0
    for k in names:
        size = box[k].shape[-1]
        offsets[k] = (start, size)
        start += size

    def var(name, idx):
        return (offsets[name][0] + np.asarray(idx)).astype(np.int32)

    E = len(pairs)
    half = np.flatnonzero(np.arange(E) < pairs.rev)  # each unordered pair once
    blocks = []  # (kind, (count, arity) int32)

    def pair_block(kind, m):
        if len(half):
            blocks.append((kind, np.stack([var(m, half), var(m, pairs.rev[half])], axis=1)))

    def triple_block(kind, keep, roles):
        cols = _triple_block(pairs, keep, roles, var)
        if cols is not None:
            blocks.append((kind, cols))

    for name in dict.fromkeys(constraints):
        if name == "sym":
            pair_block(K.SYM, "matrix")
        elif name == "az":
            pair_block(K.AZ, "azimuth")
        elif name == "dist":
            pair_block(K.DSYM, "distance")
            triple_block(K.TRI, T3.I_LT_J, [("distance", r) for r in ("ij", "ik", "kj")])
        elif name in ("azdist", "brdist"):
            angle = "azimuth" if name == "azdist" else "bearing"
            roles = [(angle, r) for r in ("ik", "ij", "kj", "ki")] + [("distance", "ij"), ("distance", "kj")]
            triple_block(K.LOS, T3.I_LT_K, roles)
        elif name == "br":
            triple_block(K.BR, T3.I_LT_J_LT_K, [("bearing", r) for r in ("ij", "ik", "jk", "ji", "ki", "kj")])
        elif name == "azloop":
            roles = [("azimuth", r) for r in ("ij", "jk", "ki")] + [("distance", r) for r in ("ij", "jk", "ki")]
            triple_block(K.LOOP, T3.I_LT_J_AND_K, roles)
        elif name == "brcos":
            roles = [("distance", r) for r in ("ij", "ik", "jk")] + [("bearing", "ik"), ("bearing", "ij")]
            triple_block(K.COS, T3.ALL, roles)
        else:
            raise ValueError(f"unknown constraint {name!r} (known: {', '.join(RELATIONS)})")
    if pose_matrices and E:
        rows = _pose_rows(constraints, pairs, box, pose_matrices) if pose_rows is None else pose_rows
        ei, ej, none = pairs.ei[rows], pairs.ej[rows], np.full(len(rows), -1, np.int32)
        cols = [var("x", ei), var("x", ej), var("y", ei), var("y", ej)]
        cols.append(var("heading", ei) if "bearing" in pose_matrices else none)
        for m in ("azimuth", "bearing", "distance"):
            cols.append(var(m, rows) if m in pose_matrices else none)
        blocks.append((K.POSE, np.stack(cols, axis=1)))
    order = None
    if not pairs.complete and sum(len(b) for _, b in blocks) >= LOCALITY_MIN_INSTANCES:
        order = variable_order(offsets, POSE_KEYS, pairs, robot_order(pairs))
    return _assemble(names, offsets, blocks, order, sides=True)


#: the pair relation that ties each pose matrix's two directions of a pair together (az: α_ji ~ α_ij + π,
#: dist: d_ji = d_ij); bearings have none (β_ji is measured from robot j's heading)
_PAIR_RELATION = {"azimuth": "az", "distance": "dist"}


def _one_way_poses(constraints, pose_matrices) -> bool:
    """Whether one pose relation per unordered pair suffices: when every matrix the pose relations
    use has its pair relation among ``constraints``, the relation of ``(j, i)`` states what that of
    ``(i, j)`` does (``x_i - x_j = -(x_j - x_i)``, ``u(α + π) = -u(α)``, the same distance), and
    contracting both adds only rounding (half the pose contractions, the costliest relation)."""
    return all(_PAIR_RELATION.get(m) in constraints for m in pose_matrices)


def _assemble(names, offsets, blocks, order=None, sides=False) -> Problem:
    """The tables of ``blocks`` (kind, argument rows); with ``order`` (new position -> variable),
    the variables renumbered so and each block's instances sorted by their first variable; with
    ``sides``, each variable's instances grouped by the bound whose narrowing can narrow them."""
    kinds = np.array([k for k, _ in blocks], dtype=np.int64)
    counts = np.array([len(b) for _, b in blocks], dtype=np.int64)
    arity = np.array([b.shape[1] for _, b in blocks], dtype=np.int64)
    block_start = np.concatenate(([0], np.cumsum(counts))).astype(np.int64)
    argbase = np.concatenate(([0], np.cumsum(counts * arity)[:-1])).astype(np.int64) if len(blocks) else np.zeros(0, np.int64)
    args = np.concatenate([b.ravel() for _, b in blocks]).astype(np.int32) if blocks else np.zeros(0, np.int32)
    V = sum(s for _, s in offsets.values())
    if order is not None:
        new = np.empty(V, np.int32)
        new[order] = np.arange(V, dtype=np.int32)
        args = instance_order(block_start, arity, argbase, np.where(args >= 0, new[np.maximum(args, 0)], args))
    ptr, inst, by_side = _incidence_by_side(V, kinds, block_start, arity, argbase, args, K.TRI if sides else -1)
    by_side = by_side if sides else None
    return Problem(tuple(names), offsets, kinds, block_start, arity, argbase, args, ptr, inst, order, by_side)


def _incidence(V, block_start, arity, argbase, args):
    """CSR ``variable -> instances``, each variable's instances in instance order (no side is told
    apart: :func:`_incidence_by_side` with every instance in its middle run)."""
    ptr, inst, _ = _incidence_by_side(V, np.zeros(len(arity), np.int64), block_start, arity, argbase, args, -1)
    return ptr, inst


@njit_entry(error_model="numpy")
def _incidence_by_side(V, kinds, block_start, arity, argbase, args, tri):
    """CSR ``variable -> instances`` (counting sort, one pass to count and one to fill), each
    variable's instances in three runs: those that only a rise of its lower bound can narrow, those
    that either bound can, those that only a fall of its upper bound can (each run in instance
    order); and ``(V, 2)``: where the first run ends and the last begins. ``tri``: the kind of the
    triangles (``-1``: none told apart, every instance in the middle run).

    Only the triangle ``d_ij <= d_ik + d_kj`` is one-sided: it reads ``lo(d_ij)``, ``hi(d_ik)``,
    ``hi(d_kj)`` and nothing else (and is idempotent), so a change of any other bound of its
    entries cannot narrow it, and waking it then is a contraction that moves nothing."""
    count = np.zeros(3 * V + 1, np.int64)  # bucket 3 v + side: 0 lower bound only, 1 both, 2 upper only
    for b in range(len(arity)):
        for t in range(block_start[b], block_start[b + 1]):
            base = argbase[b] + (t - block_start[b]) * arity[b]
            for r in range(arity[b]):
                v = args[base + r]
                if v >= 0:
                    side = (0 if r == 0 else 2) if kinds[b] == tri else 1
                    count[3 * v + side + 1] += 1
    for k in range(3 * V):
        count[k + 1] += count[k]
    fill = count[:-1].copy()
    inst = np.empty(count[3 * V], np.int32)
    for b in range(len(arity)):
        for t in range(block_start[b], block_start[b + 1]):
            base = argbase[b] + (t - block_start[b]) * arity[b]
            for r in range(arity[b]):
                v = args[base + r]
                if v >= 0:
                    k = 3 * v + ((0 if r == 0 else 2) if kinds[b] == tri else 1)
                    inst[fill[k]] = t
                    fill[k] += 1
    ptr = np.empty(V + 1, np.int64)
    sides = np.empty((V, 2), np.int64)
    for v in range(V):
        ptr[v] = count[3 * v]
        sides[v, 0] = count[3 * v + 1]
        sides[v, 1] = count[3 * v + 2]
    ptr[V] = count[3 * V]
    return ptr, inst, sides
