"""A layout of a sparse group's tables in which neighbouring robots' entries lie close in memory.

The pairs of a group are stored in the order of the robots' indices, and a simulated or recorded
group numbers its robots without regard to where they stand: the entries an instance touches (a
triple's six azimuths and distances, a pair's poses) and those of the instances it wakes lie far
apart in the bounds, and the instances a change wakes lie far apart in the tables. On a sparse
group too large for the caches (n = 1000: 6.5 MB of tables and bounds per level against 2 MB of
L2) that cost a third of the propagation's time.

Here the robots are numbered in breadth-first order of the measurement graph (neighbours get
near numbers: robots a few hops apart are a few rings of the search apart), every variable is
placed by the robots it belongs to (a pair's entries of both directions and of every matrix side
by side, after its first robot's poses), and the instances of each relation are sorted by the
first variable they touch. Nothing is computed differently: the same instances over the same
variables, contracted in another order (``docs/engine.md``, Locality).
"""

from __future__ import annotations

import numpy as np

from ..jit_internal import njit_entry, njit_internal

__all__ = ["robot_order", "variable_order", "instance_order"]


@njit_entry(error_model="numpy")
def _bfs(n, ptr, nbr):
    """The rank of every robot in breadth-first order over the CSR adjacency ``ptr``, ``nbr``
    (each component from its lowest robot, neighbours in index order)."""
    rank = np.full(n, -1, np.int64)
    order = np.empty(n, np.int64)
    head, tail = 0, 0
    for s in range(n):
        if rank[s] >= 0:
            continue
        rank[s] = tail
        order[tail] = s
        tail += 1
        while head < tail:
            u = order[head]
            head += 1
            for p in range(ptr[u], ptr[u + 1]):
                v = nbr[p]
                if rank[v] < 0:
                    rank[v] = tail
                    order[tail] = v
                    tail += 1
    return rank


def robot_order(pairs) -> np.ndarray:
    """The rank ``(n,)`` of each robot in breadth-first order of the stored pairs (both directions
    are stored, sorted by their first robot: the pairs are their own adjacency lists)."""
    ptr = np.searchsorted(pairs.ei, np.arange(pairs.n + 1)).astype(np.int64)
    return _bfs(int(pairs.n), ptr, np.asarray(pairs.ej, np.int64))


def variable_order(offsets: dict, pose_names, pairs, rank) -> np.ndarray:
    """The flat variables ``(V,)`` in their new order (new position -> position in ``offsets``'
    layout): by the lower rank of a pair's two robots (a pose: its robot's rank), then the higher
    one (poses first), then the direction, then the variable's name in ``offsets``' order."""
    ri, rj = rank[pairs.ei], rank[pairs.ej]
    first, second, back = [], [], []
    names = []
    for k, (name, (_, size)) in enumerate(offsets.items()):
        if name in pose_names:
            first.append(rank[:size])
            second.append(np.full(size, -1))
            back.append(np.zeros(size, np.int64))
        else:
            first.append(np.minimum(ri, rj))
            second.append(np.maximum(ri, rj))
            back.append((ri > rj).astype(np.int64))
        names.append(np.full(size, k))
    keys = [np.concatenate(c) for c in (names, back, second, first)]
    return np.lexsort(keys)


def instance_order(block_start, arity, argbase, args) -> np.ndarray:
    """The instances of each block sorted by the lowest variable they hold (stable); returns the
    arguments rearranged so, block after block (the blocks keep their place and size)."""
    out = np.empty_like(args)
    for b in range(len(arity)):  # a handful of relation kinds, each sorted whole by numpy
        count, ar, base = int(block_start[b + 1] - block_start[b]), int(arity[b]), int(argbase[b])
        rows = args[base:base + count * ar].reshape(count, ar)
        key = np.where(rows >= 0, rows, np.iinfo(rows.dtype).max).min(axis=1)
        out[base:base + count * ar] = rows[np.argsort(key, kind="stable")].ravel()
    return out
