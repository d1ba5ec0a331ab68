"""The table of a study's finished settings: ``results.parquet``, one row per setting.

Written with pyarrow, not with dask's parquet support: dask.dataframe writes a folder of part files per
partition and needs pandas, while a study adds rows one task at a time to one table. A Parquet file
keeps its schema and row-group index in a footer at its end, so it cannot be appended to in place and
stay readable if the writer is killed mid-write; the table is therefore rewritten whole into a
temporary file and renamed over the old one (atomic on POSIX), at most once per ``flush_every_s`` and at
the end. A study killed at any moment leaves a readable table; the rows of its last second may be
missing and are computed again by the rerun, never twice (a rerun skips every setting id in the table).

Columns (SI, names carry the unit; the same schema for every model, absent values null):

* inputs: ``setting_id``, ``model``, ``sweep_deg``, ``tilt_deg``, ``depth_m``, ``speed_m_s``, ``soil``,
  ``rpm_rule``, ``options`` (the model's options as JSON);
* outputs: ``draught_N``, ``vertical_N``, ``side_N``, ``resultant_N``, ``torque_Nm``, ``rpm``,
  ``draught_sd_N``, ``vertical_sd_N``, ``side_sd_N``, ``window_samples``, ``run_dir``;
* bookkeeping: ``status`` ("ok" or "error"), ``error`` (the message), ``discforce_version``, ``engine``
  (the model and engine that computed the row, with its version), ``worker``, ``elapsed_s``,
  ``finished_at`` (UTC, ISO 8601).
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, Iterable

import pyarrow as pa
import pyarrow.parquet as pq

__all__ = ["SCHEMA", "RESULTS_NAME", "ResultsTable", "read_results"]

RESULTS_NAME = "results.parquet"
_F, _S, _I = pa.float64(), pa.string(), pa.int64()
SCHEMA = pa.schema([
    ("setting_id", _S), ("model", _S), ("sweep_deg", _F), ("tilt_deg", _F), ("depth_m", _F),
    ("speed_m_s", _F), ("soil", _S), ("rpm_rule", _S), ("options", _S),
    ("draught_N", _F), ("vertical_N", _F), ("side_N", _F), ("resultant_N", _F), ("torque_Nm", _F),
    ("rpm", _F), ("draught_sd_N", _F), ("vertical_sd_N", _F), ("side_sd_N", _F), ("window_samples", _I),
    ("run_dir", _S),
    ("status", _S), ("error", _S), ("discforce_version", _S), ("engine", _S), ("worker", _S),
    ("elapsed_s", _F), ("finished_at", _S),
])


def read_results(path: str | Path) -> pa.Table:
    """The table at ``path`` (a results.parquet, or the study folder holding one)."""
    p = Path(path)
    if p.is_dir():
        p = p / RESULTS_NAME
    return pq.read_table(p)


class ResultsTable:
    """The rows of one study on disk, with the rows added since the last write held in memory.

    ``retry_errors``: rows of failed settings are dropped on opening, so those settings run again."""

    def __init__(self, path: str | Path, *, retry_errors: bool = False, flush_every_s: float = 1.0):
        self.path = Path(path)
        self.flush_every_s = flush_every_s
        self._tables: list[pa.Table] = []
        self._pending: list[dict[str, Any]] = []
        self._last = time.monotonic()
        if self.path.is_file():
            t = pq.read_table(self.path).cast(SCHEMA)
            if retry_errors:
                keep = [s == "ok" for s in t.column("status").to_pylist()]
                t = t.filter(pa.array(keep))
            self._tables.append(t)
        self._ids = set()
        for t in self._tables:
            self._ids.update(t.column("setting_id").to_pylist())

    def __contains__(self, setting_id: str) -> bool:
        return setting_id in self._ids

    def __len__(self) -> int:
        return len(self._ids)

    def add(self, rows: Iterable[dict[str, Any]]) -> int:
        """Queue rows (a row of an id already present is ignored); write if the interval has passed.
        Returns the number of rows taken."""
        n = 0
        for row in rows:
            sid = row["setting_id"]
            if sid in self._ids:
                continue
            self._ids.add(sid)
            self._pending.append(row)
            n += 1
        if self._pending and time.monotonic() - self._last >= self.flush_every_s:
            self.flush()
        return n

    def flush(self) -> None:
        """Write every row to the table: a temporary file renamed over the old one."""
        if self._pending:
            cols = {name: [r.get(name) for r in self._pending] for name in SCHEMA.names}
            self._tables.append(pa.Table.from_pydict(cols, schema=SCHEMA))
            self._pending = []
        if len(self._tables) > 1:
            self._tables = [pa.concat_tables(self._tables).combine_chunks()]
        if not self._tables:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        pq.write_table(self._tables[0], tmp)
        os.replace(tmp, self.path)
        self._last = time.monotonic()

    def table(self) -> pa.Table:
        self.flush()
        return self._tables[0] if self._tables else SCHEMA.empty_table()
