"""The rows of a campaign: a Parquet dataset ``DIR/results.parquet/``, one file per batch of finished tasks.

A batch is written to a hidden temporary file (readers skip names starting with ``.``) and
renamed into place, so a reader, or a campaign stopped at any moment, sees whole batches only.
Each task's rows are in one batch; a task is written once per campaign directory (the runner
never submits a task the dataset already holds, and removes the rows of a failed task before
it computes that task again), so no row is ever there twice.
"""

from __future__ import annotations

import os
import time
import uuid
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from .errors import CampaignError
from .rows import COLUMNS

__all__ = ["SCHEMA", "Store", "StoreError"]

_TYPES = {"task": pa.string(), "robots": pa.int32(), "measure": pa.string(), "noise": pa.string(), "drop": pa.float64(),
          "seed": pa.int64(), "method": pa.string(), "level": pa.float64(), "status": pa.string(), "truth_kept": pa.bool_(),
          "robots_inside": pa.float64(), "mean_box_side": pa.float64(), "seconds": pa.float64(), "sweeps": pa.int64(),
          "error": pa.string()}
#: the rows' columns (named in :data:`fuzzloc.campaign.rows.COLUMNS`) and their types
SCHEMA = pa.schema([(c, _TYPES[c]) for c in COLUMNS])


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

    def read_tasks(self, tasks) -> pa.Table:
        """The rows of ``tasks`` alone (a resumed spec may name fewer tasks than the directory holds)."""
        table = self.read()
        return table.filter(pc.is_in(table.column("task"), value_set=pa.array(sorted(tasks), pa.string())))

    def done_tasks(self) -> set[str]:
        """The tasks whose rows are in the dataset."""
        return set(self.read(["task"]).column("task").to_pylist())

    def failed_tasks(self) -> set[str]:
        """The tasks of the dataset with a row of status ``error`` (a method, or the whole task, failed)."""
        t = self.read(["task", "status"])
        return set(t.filter(pc.equal(t.column("status"), "error")).column("task").to_pylist())

    def drop_tasks(self, tasks) -> int:
        """Remove every row of ``tasks`` from the dataset: each file holding some is rewritten
        without them, atomically in place (or removed when nothing is left), so a campaign stopped
        at any moment finds each task's rows whole or gone. Returns the rows removed."""
        if not tasks:
            return 0
        wanted, removed = pa.array(sorted(tasks), pa.string()), 0
        for part in self.parts():
            table = self._read_part(part)
            gone = pc.is_in(table.column("task"), value_set=wanted)
            n = pc.sum(gone).as_py() or 0
            if not n:
                continue
            removed += n
            if n == table.num_rows:
                try:
                    part.unlink()
                except OSError as exc:
                    raise StoreError(f"{part}: cannot be removed ({exc.strerror})") from None
            else:
                self._write_table(table.filter(pc.invert(gone)), part)
        return removed

    def _read_part(self, part: Path) -> pa.Table:
        try:
            return pq.read_table(part, schema=SCHEMA)
        except (pa.ArrowException, OSError) as exc:
            raise StoreError(f"{part}: cannot be read as a campaign's rows ({' '.join(str(exc).split())})") from None

    def write(self, rows: list[dict]) -> Path | None:
        """One batch of rows given as dicts (see :meth:`write_values`)."""
        return self.write_values([tuple(r[c] for c in COLUMNS) for r in rows])

    def write_values(self, values: list[tuple]) -> Path | None:
        """One batch of rows, tuples in the order of :data:`SCHEMA`, as a new file of the dataset
        (atomically: written, then renamed)."""
        if not values:
            return None
        self.path.mkdir(parents=True, exist_ok=True)
        name = f"part-{time.time_ns()}-{uuid.uuid4().hex[:8]}.parquet"  # in the order written, unique
        table = pa.Table.from_arrays([pa.array(col, type=t) for col, t in zip(zip(*values), SCHEMA.types)], schema=SCHEMA)
        return self._write_table(table, self.path / name)

    def _write_table(self, table: pa.Table, final: Path) -> Path:
        """``table`` as the file ``final``: written to a hidden name, then renamed over it."""
        tmp = final.with_name(f".{final.name}.tmp")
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
