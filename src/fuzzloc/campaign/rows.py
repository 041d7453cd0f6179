"""A task's rows as they travel from a worker to the client: plain tuples, cheap for Dask to handle.

The columns of a campaign's rows are named once here (:data:`COLUMNS`; their Arrow types are
:data:`fuzzloc.campaign.store.SCHEMA`'s). A finished task hands back a :class:`Rows`, one
tuple of plain values per row in the order of :data:`COLUMNS`, not a list of dicts: Dask
measures the size of every result it keeps and sends (``dask.sizeof``), and on a list of dicts
that walks every key and value, about 0.15 ms a time, several times per task; a ``Rows``
tells its size at once. Pickled, it is the tuples only (a few hundred bytes).
"""

from __future__ import annotations

__all__ = ["COLUMNS", "Rows"]

COLUMNS = ("task", "robots", "measure", "noise", "drop", "seed", "method", "level", "status", "truth_kept",
           "robots_inside", "mean_box_side", "seconds", "sweeps", "error")
_STATUS = COLUMNS.index("status")
_METHOD = COLUMNS.index("method")
_ERROR = COLUMNS.index("error")


class Rows:
    """The rows of one task: ``values``, a tuple of row tuples in the order of :data:`COLUMNS`."""

    __slots__ = ("values",)

    def __init__(self, values):
        self.values = tuple(values)

    @classmethod
    def of(cls, rows) -> Rows:
        """From rows as dicts (every column of :data:`COLUMNS`)."""
        return cls(tuple(r[c] for c in COLUMNS) for r in rows)

    def dicts(self) -> list[dict]:
        return [dict(zip(COLUMNS, v)) for v in self.values]

    def failed(self) -> bool:
        """Whether a method of the task failed (a row with status ``error``)."""
        return any(v[_STATUS] == "error" for v in self.values)

    def skipped(self) -> list[tuple[str, str]]:
        """``(method, reason)`` of the rows skipped (gtsam absent, a measure it does not take)."""
        return [(v[_METHOD], v[_ERROR]) for v in self.values if v[_STATUS] == "skipped"]

    def __len__(self) -> int:
        return len(self.values)

    def __sizeof__(self) -> int:
        # What Dask's sizeof sees (sys.getsizeof): an estimate of the pickled rows, without walking them.
        return 64 + 160 * len(self.values)

    def __reduce__(self):
        return Rows, (self.values,)

    def __repr__(self) -> str:
        return f"Rows({len(self.values)} rows)"
