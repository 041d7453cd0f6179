"""Which robots a paving's test reaches, and batches of regions that stay among them.

A candidate box of robot ``r`` is tested (:func:`fuzzloc.regions._test`) by ``passes`` passes
of the pair relations: the first over the pairs of ``r``, each next one over the pairs with an
end that the pass before moved. A pass can move only the ends of the pairs it contracts, so
after ``p`` passes no robot farther than ``p`` pairs from ``r`` has moved, and no pair with such
an end was contracted: the test of ``r`` reads and writes the robots of its ball of radius
``passes`` in the measurement graph (:func:`ball`), and nothing else. In a sparse group that
ball is small (a group of 1000 robots of about 20 neighbours each: 59 robots within 2 pairs, on
average), so the copies of a batch of candidates hold those columns only
(:meth:`fuzzloc.region_relations.Relations.restricted`), with the same bounds to the last bit, and the
batches gather the regions of nearby robots (:func:`spatial_order`), whose balls overlap.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ball", "spatial_order", "neighbours", "stars"]


def stars(star_ptr, star_pairs, robots):
    """The pairs of each of ``robots`` (robot ``r``'s being ``star_pairs[star_ptr[r]:star_ptr[r + 1]]``),
    one after another: ``(pairs, count)``, ``count[k]`` of them ``robots[k]``'s."""
    count = star_ptr[robots + 1] - star_ptr[robots]
    first = np.cumsum(count) - count
    return star_pairs[np.repeat(star_ptr[robots] - first, count) + np.arange(int(count.sum()))], count


def neighbours(star_ptr, star_pairs, ei, ej, robots) -> np.ndarray:
    """The other ends of the pairs of ``robots`` (:func:`stars`; pair ``p`` joining ``ei[p]`` and
    ``ej[p]``), with repeats."""
    p, count = stars(star_ptr, star_pairs, robots)
    return ei[p] + ej[p] - np.repeat(robots, count)


def ball(star_ptr, star_pairs, ei, ej, robots, radius: int) -> np.ndarray:
    """The robots within ``radius`` pairs of some of ``robots`` (the graph of :func:`neighbours`),
    ascending; ``robots`` themselves included."""
    seen = np.zeros(len(star_ptr) - 1, dtype=bool)
    seen[robots] = True
    frontier = np.flatnonzero(seen)
    for _ in range(radius):  # rounds of a breadth-first search: a few, however large the group
        reached = neighbours(star_ptr, star_pairs, ei, ej, frontier)
        reached = np.unique(reached[~seen[reached]])
        if len(reached) == 0:
            break
        seen[reached] = True
        frontier = reached
    return np.flatnonzero(seen)


def _spread(v):
    """The 16 low bits of ``v`` (uint64) moved to the even bits: one half of a Morton code."""
    v = v & 0xFFFF
    for shift, mask in ((8, 0x00FF00FF), (4, 0x0F0F0F0F), (2, 0x33333333), (1, 0x55555555)):
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


def spatial_order(cx, cy) -> np.ndarray:
    """An order of the points ``(cx, cy)`` along a Z-order (Morton) curve over their bounding
    box, so that points close in the order are mostly close in the plane; points with a
    coordinate not finite last, in their order."""
    cx, cy = np.asarray(cx, dtype=np.float64), np.asarray(cy, dtype=np.float64)
    finite = np.isfinite(cx) & np.isfinite(cy)
    code = np.full(len(cx), np.iinfo(np.uint64).max, dtype=np.uint64)
    if finite.any():
        cells = []
        for c in (cx[finite], cy[finite]):
            lo, span = c.min(), c.max() - c.min()
            q = (c - lo) / span * 65535.0 if span > 0 and np.isfinite(span) else np.zeros(len(c))
            cells.append(_spread(np.clip(q, 0, 65535).astype(np.uint64)))
        code[finite] = cells[0] | (cells[1] << np.uint64(1))
    return np.argsort(code, kind="stable")
