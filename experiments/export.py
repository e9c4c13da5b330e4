"""An experiment's episodes as CSV or Parquet, one row per episode in index order.

The columns are the episode table's (``experiments.store.EPISODE_COLUMNS``), ``task`` as
its JSON text, so that a row replays as a trial. CSV streams in pages of ``PAGE`` rows;
Parquet (pyarrow) is written in one table.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from experiments.store import EPISODE_COLUMNS, ExperimentStore

PAGE = 500
COLUMNS = [c.strip() for c in EPISODE_COLUMNS.split(",")]


def _pages(store: ExperimentStore, experiment_id: int) -> Iterator[list[dict[str, Any]]]:
    offset = 0
    while True:
        rows, _ = store.episodes(experiment_id, limit=PAGE, offset=offset)
        if not rows:
            return
        yield [{**r, "task": json.dumps(r["task"])} for r in rows]
        offset += len(rows)


def csv_chunks(store: ExperimentStore, experiment_id: int) -> Iterator[str]:
    """The CSV text in chunks: a header line, then a chunk per page of episodes."""
    store.get(experiment_id)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, COLUMNS, lineterminator="\n")
    writer.writeheader()
    for page in _pages(store, experiment_id):
        writer.writerows(page)
        yield buffer.getvalue()
        buffer.seek(0)
        buffer.truncate()
    yield buffer.getvalue()


def write_parquet(store: ExperimentStore, experiment_id: int, path: Path) -> int:
    """Write every episode to ``path``; return the number of rows."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    store.get(experiment_id)
    rows = [r for page in _pages(store, experiment_id) for r in page]
    table = pa.Table.from_pylist(rows) if rows else pa.table({c: [] for c in COLUMNS})
    pq.write_table(table, path)
    return len(rows)
