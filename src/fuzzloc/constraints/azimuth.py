"""C_az (the paper's eq. 31): azimuth matrices.

For real planar configurations eq. 31 reduces to its first line: ``α_ji ~ α_ij + π``.
Lines 2 and 3 are sums of copies of line 1 (``docs/paper-notes.md``), so they hold for
every matrix that satisfies it and remove nothing more. The solution set of eq. 31 is
thus a product over unordered pairs, and the pairwise contractor below is its minimal
contractor (for arcs of width at most π).
"""

from __future__ import annotations

import numpy as np

from .. import intervals as I
from ..angles import same_angle
from ..contractors import Contractor
from ..intervals import IntervalArray


def antipodal(A: IntervalArray) -> IntervalArray:
    """Contract ``α_ij ~ α_ji + π`` for every off-diagonal entry of ``A`` (..., n, n) at once.

    Returns the hull of ``{α_ij in [α_ij] : ∃α_ji in [α_ji], α_ij ≡ α_ji + π (mod 2π)}``.
    One pass is minimal for each pair: the contracted ``α_ji`` computed from the
    uncontracted ``α_ij`` is the same arc as from the contracted one.
    """
    out = same_angle(A, A.swapaxes(-1, -2) + I.PI)
    n = A.shape[-1]
    diag = np.eye(n, dtype=bool)
    return IntervalArray._make(np.where(diag, A.lo, out.lo), np.where(diag, A.hi, out.hi))


class Azimuth(Contractor):
    """``az(A)``: ``A`` is an azimuth matrix (eq. 31, its valid content ``α_ji ~ α_ij + π``)."""

    variables = ("azimuth",)

    def contract(self, box):
        out = dict(box)
        out["azimuth"] = antipodal(box["azimuth"])
        return out

    def __repr__(self):
        return "Azimuth()"
