"""The rows of a campaign: a Parquet dataset ``DIR/results.parquet/``, one file per batch of finished tasks.

A batch is written to a hidden temporary file (readers skip names starting with ``.``) and
renamed into place, so a reader, or a campaign stopped at any moment, sees whole batches only.
Each task's rows are in one batch; a task is written once per campaign directory (the runner
never submits a task the dataset already holds), so no row is ever there twice.
"""

from __future__ import annotations

import os
import time
import uuid
from pathlib import Path

import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from .errors import CampaignError

__all__ = ["SCHEMA", "Store", "StoreError"]

SCHEMA = pa.schema([
    ("task", pa.string()),
    ("robots", pa.int32()),
    ("measure", pa.string()),
    ("noise", pa.string()),
    ("drop", pa.float64()),
    ("seed", pa.int64()),
    ("method", pa.string()),
    ("level", pa.float64()),
    ("status", pa.string()),
    ("truth_kept", pa.bool_()),
    ("robots_inside", pa.float64()),
    ("mean_box_side", pa.float64()),
    ("seconds", pa.float64()),
    ("sweeps", pa.int64()),
    ("error", pa.string()),
])


class StoreError(CampaignError):
    """A campaign directory that cannot be read or written (one line naming the file)."""


class Store:
    """The dataset ``out/results.parquet`` of a campaign directory ``out``."""

    def __init__(self, out):
        self.path = Path(out) / "results.parquet"

    def parts(self) -> list[Path]:
        try:
            if not self.path.is_dir():
                return []
            return sorted(p for p in self.path.iterdir() if p.suffix == ".parquet" and not p.name.startswith((".", "_")))
        except OSError as exc:
            raise StoreError(f"{self.path}: cannot be read ({exc.strerror})") from None

    def read(self, columns=None) -> pa.Table:
        """Every row written so far (an empty table of :data:`SCHEMA` if none)."""
        parts = self.parts()
        if not parts:
            return SCHEMA.empty_table() if columns is None else SCHEMA.empty_table().select(columns)
        try:
            return ds.dataset([str(p) for p in parts], schema=SCHEMA, format="parquet").to_table(columns=columns)
        except (pa.ArrowException, OSError) as exc:
            raise StoreError(f"{self.path}: cannot be read as a campaign's rows ({' '.join(str(exc).split())})") from None

    def done_tasks(self) -> set[str]:
        """The tasks whose rows are in the dataset."""
        return set(self.read(["task"]).column("task").to_pylist())

    def write(self, rows: list[dict]) -> Path | None:
        """One batch of rows as a new file of the dataset (atomically: written, then renamed)."""
        if not rows:
            return None
        self.path.mkdir(parents=True, exist_ok=True)
        name = f"part-{time.time_ns()}-{uuid.uuid4().hex[:8]}.parquet"  # in the order written, unique
        tmp, final = self.path / f".{name}.tmp", self.path / name
        table = pa.Table.from_pylist(rows, schema=SCHEMA)
        try:
            with open(tmp, "wb") as fh:
                pq.write_table(table, fh)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, final)
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise StoreError(f"{final}: cannot be written ({exc.strerror})") from None
        return final
