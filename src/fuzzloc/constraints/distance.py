"""C_dist (the paper's eq. 35): symmetry and the triangle inequality, over all triples."""

from __future__ import annotations

import numpy as np

from .. import intervals as I
from ..intervals import IntervalArray
from .triples import DEFAULT_BUDGET, TripleContractor


def _below(bound):
    return IntervalArray.wrap(np.full_like(bound, -np.inf), bound, check=False)


def _above(bound):
    return IntervalArray.wrap(bound, np.full_like(bound, np.inf), check=False)


def triangle_chunk(get):
    """Contract ``d_ij <= d_ik + d_kj`` on one chunk of triples.

    Returns the hulls of ``{d_ij : d_ij <= d_ik + d_kj}`` (an upper bound),
    ``{d_ik : d_ik >= d_ij - d_kj}`` and ``{d_kj : d_kj >= d_ij - d_ik}`` (lower bounds),
    each over the other two in their intervals; sums and differences rounded outward.
    """
    d_ij, d_ik, d_kj = get("distance", "ij"), get("distance", "ik"), get("distance", "kj")
    return {
        ("distance", "ij"): _below((d_ik + d_kj).hi),
        ("distance", "ik"): _above((d_ij - d_kj).lo),
        ("distance", "kj"): _above((d_ij - d_ik).lo),
    }


def _symmetric(D, pairs):
    return I.intersect(D, pairs.transpose(D))


class Distance(TripleContractor):
    """``dist(D)``: ``d_ij = d_ji``, ``d_ij >= 0`` and ``d_ij <= d_ik + d_kj`` for all triples.

    With ``D`` symmetric, triples ``(i, j, k)`` and ``(j, i, k)`` state the same inequality:
    only ``i < j`` is contracted, and the result is made symmetric again.
    """

    def __init__(self, pairs=None, budget: int = DEFAULT_BUDGET):
        super().__init__(("distance",), triangle_chunk, lambda i, j, k: i < j, pairs, budget)

    def prepare(self, box, pairs):
        # The pair relations first (exact intersections), then the triples see them.
        return {"distance": I.intersect(_symmetric(box["distance"], pairs), IntervalArray(0.0, np.inf))}

    def finish(self, mats, pairs):
        return {"distance": _symmetric(mats["distance"], pairs)}
