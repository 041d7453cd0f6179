"""The base of every contractor of measurement matrices: entries held in pair form."""

from __future__ import annotations

import abc

from ..contractors import Contractor
from ..names import POSE_KEYS
from ..pairs import Pairs, all_pairs

__all__ = ["MatrixContractor", "all_pairs"]


class MatrixContractor(Contractor):
    """A contractor of matrices (its :attr:`variables` but the poses), written on their pair form.

    Built with a :class:`~fuzzloc.pairs.Pairs` set, it reads and returns those entries in
    pair form ``(..., E)``, as :func:`fuzzloc.contract` holds them. Built without, it takes
    full ``(..., n, n)`` matrices and moves them to pair form over all pairs and back at
    each call (the diagonal is left as it is). Subclasses implement :meth:`contract_pairs`.
    """

    def __init__(self, pairs: Pairs | None = None):
        self.pairs = pairs

    @abc.abstractmethod
    def contract_pairs(self, box, pairs: Pairs) -> dict:
        """The contracted box, its matrices in pair form over ``pairs``."""

    def contract(self, box):
        if self.pairs is not None:
            return self.contract_pairs(box, self.pairs)
        matrices = [v for v in self.variables if v not in POSE_KEYS]
        present = [m for m in matrices if m in box]
        if not present:
            raise KeyError(f"{self!r} contracts {', '.join(matrices)}: the box has none of them")
        pairs = all_pairs(box[present[0]].shape[-1])
        inner = dict(box)
        for m in present:
            inner[m] = pairs.gather(box[m])
        out = self.contract_pairs(inner, pairs)
        for m in present:
            out[m] = pairs.scatter(box[m], out[m])
        return out
