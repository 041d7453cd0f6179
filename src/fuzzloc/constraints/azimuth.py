"""C_az (the paper's eq. 31): azimuth matrices.

For real planar configurations eq. 31 reduces to its first line: ``α_ji ~ α_ij + π``.
Lines 2 and 3 are sums of copies of line 1 (``docs/paper-notes.md``), so they hold for
every matrix that satisfies it and remove nothing more. The solution set of eq. 31 is
thus a product over unordered pairs, and the pairwise contractor below is its minimal
contractor (for arcs of width at most π).
"""

from __future__ import annotations

from .. import intervals as I
from ..angles import same_angle
from ..intervals import IntervalArray
from ..pairs import Pairs
from .matrix import MatrixContractor


def antipodal(A: IntervalArray, pairs: Pairs) -> IntervalArray:
    """Contract ``α_ij ~ α_ji + π`` for every pair of the pair-form ``A`` (..., E) at once.

    Returns the hull of ``{α_ij in [α_ij] : ∃α_ji in [α_ji], α_ij ≡ α_ji + π (mod 2π)}``.
    One pass is minimal for each pair: the contracted ``α_ji`` computed from the
    uncontracted ``α_ij`` is the same arc as from the contracted one.
    """
    return same_angle(A, pairs.transpose(A) + I.PI)


class Azimuth(MatrixContractor):
    """``az(A)``: ``A`` is an azimuth matrix (eq. 31, its valid content ``α_ji ~ α_ij + π``)."""

    variables = ("azimuth",)

    def contract_pairs(self, box, pairs):
        out = dict(box)
        out["azimuth"] = antipodal(box["azimuth"], pairs)
        return out
