"""C_azdist and C_brdist (the paper's eqs. 37 and 40, corrected): the signed law of sines.

Printed:   sin(α_ik − α_ij) d_ij =  sin(α_ki − α_kj) d_kj   (false: a sign error)
Used:      sin(α_ik − α_ij) d_ij =  sin(α_kj − α_ki) d_kj   (both sides are 2S / d_ik)

with ``S`` the signed area of the triangle ``(i, j, k)``. Bearing differences within one
robot are minus the azimuth differences, so the same corrected form holds for bearings
(eq. 40). Derivation and counter-examples: ``docs/paper-notes.md``.
"""

from __future__ import annotations

from .. import intervals as I
from ..reverse import bwd_mul, bwd_sin, bwd_sub, bwd_where_narrowed
from .triples import DEFAULT_BUDGET, TripleContractor


def law_of_sines_chunk(angle: str):
    """The forward-backward contractor of the corrected law of sines on one chunk of triples.

    Contracts each of ``α_ik, α_ij, d_ij, α_kj, α_ki, d_kj`` to the hull of its values
    consistent with ``sin(α_ik − α_ij) d_ij = sin(α_kj − α_ki) d_kj`` and the other
    five intervals (through the expression tree; exact for each single occurrence).
    """

    entries = tuple((angle, r) for r in ("ik", "ij", "kj", "ki")) + (("distance", "ij"), ("distance", "kj"))

    def chunk(get):
        a_ik, a_ij, a_kj, a_ki, d_ij, d_kj = (get(*k) for k in entries)
        s1, s2 = a_ik - a_ij, a_kj - a_ki
        f1, f2 = I.sin(s1), I.sin(s2)
        q = I.intersect(f1 * d_ij, f2 * d_kj)
        t1, d_ij = bwd_mul(q, f1, d_ij)
        t2, d_kj = bwd_mul(q, f2, d_kj)
        s1, s2 = bwd_where_narrowed(bwd_sin, t1, f1, s1), bwd_where_narrowed(bwd_sin, t2, f2, s2)
        a_ik, a_ij = bwd_sub(s1, a_ik, a_ij)
        a_kj, a_ki = bwd_sub(s2, a_kj, a_ki)
        return dict(zip(entries, (a_ik, a_ij, a_kj, a_ki, d_ij, d_kj)))

    return chunk


class LawOfSines(TripleContractor):
    """``azdist(A, D)`` (angle ``"azimuth"``) or ``brdist(B, D)`` (angle ``"bearing"``).

    Triple ``(k, j, i)`` states minus the relation of ``(i, j, k)``: only ``i < k`` is contracted.
    """

    def __init__(self, angle: str = "azimuth", pairs=None, budget: int = DEFAULT_BUDGET):
        super().__init__((angle, "distance"), law_of_sines_chunk(angle), lambda i, j, k: i < k, pairs, budget)
        self.angle = angle

    def __repr__(self):
        return f"LawOfSines({self.angle!r})"
