"""C_sym (the paper's eq. 28): the minimal contractor of ``S = S^T``."""

from __future__ import annotations

from .. import intervals as I
from ..contractors import Contractor


class Symmetric(Contractor):
    """``[S] ∩ [S]^T`` on the last two axes of the box entry ``variable``.

    Minimal: each entry's contracted cut is exactly ``{s_ij in [S_ij] : s_ij in [S_ji]}``
    (no rounding happens: intersection is exact). All levels and entries in one call.
    """

    def __init__(self, variable: str = "matrix"):
        self.variable = variable
        self.variables = (variable,)

    def contract(self, box):
        s = box[self.variable]
        out = dict(box)
        out[self.variable] = I.intersect(s, s.swapaxes(-1, -2))
        return out

    def __repr__(self):
        return f"Symmetric({self.variable!r})"
