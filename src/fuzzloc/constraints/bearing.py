"""C_br (the paper's eq. 39, corrected): bearing matrices.

Line 1, ``(β_ij − β_ik) + (β_jk − β_ji) + (β_ki − β_kj) ~ π``, holds: within one robot
the heading cancels, and the three differences are the triangle's signed interior angles.
Line 2 is false for bearings (it is eq. 31's line 3 copied; with bearings its two sides differ
by ``θ_k − θ_i``, so it holds only when ``θ_i ~ θ_k``): it is dropped. See ``docs/paper-notes.md``
(D3).
"""

from __future__ import annotations

from .. import intervals as I
from ..angles import same_angle
from ..reverse import bwd_add, bwd_sub
from .triples import DEFAULT_BUDGET, TripleContractor


#: the entries of eq. 39's first line, by (matrix, role)
_ENTRIES = tuple(("bearing", r) for r in ("ij", "ik", "jk", "ji", "ki", "kj"))


def angle_sum_chunk(get):
    """Forward-backward contraction of eq. 39's first line on one chunk of triples."""
    b_ij, b_ik, b_jk, b_ji, b_ki, b_kj = (get(*k) for k in _ENTRIES)
    e1, e2, e3 = b_ij - b_ik, b_jk - b_ji, b_ki - b_kj
    e12 = e1 + e2
    s = same_angle(e12 + e3, I.PI)
    e12, e3 = bwd_add(s, e12, e3)
    e1, e2 = bwd_add(e12, e1, e2)
    b_ij, b_ik = bwd_sub(e1, b_ij, b_ik)
    b_jk, b_ji = bwd_sub(e2, b_jk, b_ji)
    b_ki, b_kj = bwd_sub(e3, b_ki, b_kj)
    return dict(zip(_ENTRIES, (b_ij, b_ik, b_jk, b_ji, b_ki, b_kj)))


class Bearing(TripleContractor):
    """``br(B)``: the signed interior angles of every triangle of robots sum to π (mod 2π).

    A cyclic shift of ``(i, j, k)`` reorders the sum; reversing it negates the sum, and
    ``−π ≡ π``: one order per triangle (``i < j < k``) states them all.
    """

    def __init__(self, pairs=None, budget: int = DEFAULT_BUDGET):
        super().__init__(("bearing",), angle_sum_chunk, lambda i, j, k: (i < j) & (j < k), pairs, budget)
