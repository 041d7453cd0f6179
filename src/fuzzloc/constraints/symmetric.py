"""C_sym (the paper's eq. 28): the minimal contractor of ``S = S^T``."""

from __future__ import annotations

from .. import intervals as I
from .matrix import MatrixContractor


class Symmetric(MatrixContractor):
    """``[S] ∩ [S]^T`` on the last two axes of the box entry ``variable``.

    Minimal: each entry's contracted cut is exactly ``{s_ij in [S_ij] : s_ij in [S_ji]}``
    (no rounding happens: intersection is exact). All levels and entries in one call.
    """

    def __init__(self, variable: str = "matrix", pairs=None):
        super().__init__(pairs)
        self.variable = variable
        self.variables = (variable,)

    def contract_pairs(self, box, pairs):
        s = box[self.variable]
        out = dict(box)
        out[self.variable] = I.intersect(s, pairs.transpose(s))
        return out

    def __repr__(self):
        return f"Symmetric({self.variable!r})"
