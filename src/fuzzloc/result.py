"""Result of a contraction: levels, contracted matrices (and poses), status per level."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .fuzzy import FuzzyArray
from .intervals import IntervalArray

__all__ = ["Result", "RESULT_FORMAT"]

RESULT_FORMAT = "fuzzloc-result/1"


def _bounds_to_json(a: np.ndarray):
    """Nested lists with ``None`` for unbounded (and empty) endpoints."""
    return np.where(np.isfinite(a), a, None).tolist()


@dataclass
class Result:
    """The outcome of :func:`fuzzloc.contract`.

    Attributes
    ----------
    levels : ndarray (L,)
    constraints : tuple of str
    matrices : dict of name -> FuzzyArray
        Contracted matrices, cuts of shape ``(L, n, n)``.
    initial : dict of name -> FuzzyArray
        The measurement matrices before contraction.
    status : list of str
        Per level, ``"ok"`` or ``"empty"`` (the measurements are inconsistent there).
    sweeps : int
    seconds : float
    """

    levels: np.ndarray
    constraints: tuple
    matrices: dict
    initial: dict = field(default_factory=dict)
    status: list = field(default_factory=list)
    sweeps: int = 0
    seconds: float = 0.0
    converged: bool = True

    @property
    def consistency(self) -> float | None:
        """The highest level whose cuts are consistent (``None`` if none is)."""
        ok = [float(r) for r, s in zip(self.levels, self.status) if s == "ok"]
        return max(ok) if ok else None

    @property
    def any_empty(self) -> bool:
        return any(s == "empty" for s in self.status)

    def to_dict(self) -> dict:
        """The ``fuzzloc-result/1`` JSON form (arrays indexed ``[level][i][j]``)."""
        return {
            "format": RESULT_FORMAT,
            "levels": [float(r) for r in self.levels],
            "constraints": list(self.constraints),
            "status": list(self.status),
            "sweeps": int(self.sweeps),
            "seconds": float(self.seconds),
            "matrices": {
                k: {"lo": _bounds_to_json(f.cuts.lo), "hi": _bounds_to_json(f.cuts.hi)} for k, f in self.matrices.items()
            },
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Result":
        levels = np.asarray(d["levels"], dtype=float)
        status = list(d["status"])
        mats = {}
        for k, m in d["matrices"].items():
            lo = np.array(m["lo"], dtype=float)  # None -> nan
            hi = np.array(m["hi"], dtype=float)
            # null is an unbounded endpoint, except on a level reported empty.
            ok = np.array([s == "ok" for s in status]).reshape((-1,) + (1,) * (lo.ndim - 1))
            lo = np.where(np.isnan(lo) & ok, -math.inf, lo)
            hi = np.where(np.isnan(hi) & ok, math.inf, hi)
            mats[k] = FuzzyArray(levels, IntervalArray(lo, hi))
        return cls(
            levels=levels,
            constraints=tuple(d["constraints"]),
            matrices=mats,
            status=status,
            sweeps=int(d.get("sweeps", 0)),
            seconds=float(d.get("seconds", 0.0)),
        )
