"""Relations the planar geometry implies but the paper lacks (``docs/paper-notes.md``, S4 and S13).

``azloop``: the triangle closes, ``d_ij u(α_ij) + d_jk u(α_jk) + d_ki u(α_ki) = 0`` with
``u(α) = (sin α, cos α)`` (complete for a triangle: it implies the law of sines).
``brcos``: the law of cosines in robot i's frame, ``d_jk² = d_ij² + d_ik² − 2 d_ij d_ik cos(β_ik − β_ij)``.
Both contracted forward-backward over all ordered triples, chunked like the paper's.
"""

from __future__ import annotations

from .. import intervals as I
from ..reverse import bwd_add, bwd_cos, bwd_mul, bwd_sin, bwd_sqr, bwd_sub
from .triples import DEFAULT_BUDGET, TripleContractor


def _sum_zero(a, b, c):
    """Contract ``a + b + c = 0``: each term to the hull of minus the sum of the other two."""
    a = I.intersect(a, -(b + c))
    b = I.intersect(b, -(a + c))
    c = I.intersect(c, -(a + b))
    return a, b, c


def loop_chunk(get):
    """Forward-backward contraction of the closure of triangle (i, j, k), east and north."""
    roles = ("ij", "jk", "ki")
    a = [get("azimuth", r) for r in roles]
    d = [get("distance", r) for r in roles]
    s = [I.sin(x) for x in a]
    c = [I.cos(x) for x in a]
    ex = list(_sum_zero(*(di * si for di, si in zip(d, s))))
    ny = list(_sum_zero(*(di * ci for di, ci in zip(d, c))))
    out = {}
    for t in range(3):
        dd, ss = bwd_mul(ex[t], d[t], s[t])
        dd, cc = bwd_mul(ny[t], dd, c[t])
        aa = I.intersect(bwd_sin(ss, a[t]), bwd_cos(cc, a[t]))
        out[("azimuth", roles[t])] = aa
        out[("distance", roles[t])] = dd
    return out


#: the entries of the law of cosines at robot i, by (matrix, role)
_COSINE_ENTRIES = (("distance", "ij"), ("distance", "ik"), ("distance", "jk"), ("bearing", "ik"), ("bearing", "ij"))


def cosines_chunk(get):
    """Forward-backward contraction of the law of cosines at robot i."""
    d_ij, d_ik, d_jk, b_ik, b_ij = (get(*k) for k in _COSINE_ENTRIES)
    delta = b_ik - b_ij
    cs = I.cos(delta)
    A, B, P = I.sqr(d_ij), I.sqr(d_ik), d_ij * d_ik
    Q = 2.0 * P * cs
    R = I.intersect(A + B - Q, I.sqr(d_jk))
    d_jk = bwd_sqr(R, d_jk)
    AB, Q = bwd_sub(R, A + B, Q)
    A, B = bwd_add(AB, A, B)
    P2, cs = bwd_mul(Q, 2.0 * P, cs)
    P = I.intersect(P, P2 / 2.0)
    d_ij, d_ik = bwd_mul(P, d_ij, d_ik)
    d_ij, d_ik = bwd_sqr(A, d_ij), bwd_sqr(B, d_ik)  # bwd_sqr keeps within its argument: no intersect needed
    delta = bwd_cos(cs, delta)
    b_ik, b_ij = bwd_sub(delta, b_ik, b_ij)
    return dict(zip(_COSINE_ENTRIES, (d_ij, d_ik, d_jk, b_ik, b_ij)))


class AzimuthLoop(TripleContractor):
    """``azloop(A, D)``: every triangle of robots closes (not in the paper).

    A cyclic shift of ``(i, j, k)`` reorders the same three terms: only triples starting at
    their smallest robot are contracted.
    """

    def __init__(self, pairs=None, budget: int = DEFAULT_BUDGET):
        super().__init__(("azimuth", "distance"), loop_chunk, lambda i, j, k: (i < j) & (i < k), pairs, budget)


class BearingCosines(TripleContractor):
    """``brcos(B, D)``: the law of cosines with the bearings' angle at each robot (not in the paper)."""

    def __init__(self, pairs=None, budget: int = DEFAULT_BUDGET):
        super().__init__(("bearing", "distance"), cosines_chunk, None, pairs, budget)
