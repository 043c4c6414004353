"""A campaign's rows on disk: the Parquet dataset ``rows/`` (one part file per finished chunk,
written whole then renamed) and the keys of the points already done (what a resumed campaign
skips)."""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
import uuid
from pathlib import Path


def point_key(point: dict) -> str:
    """A stable id of a point (its axes' values): what a resumed campaign skips by."""
    return hashlib.sha1(json.dumps(point, sort_keys=True).encode()).hexdigest()[:16]


def done_keys(out: Path, setup: str | None = None):
    """The ``point_key`` of every row already in ``out/rows`` (with ``setup``: of the rows of
    that ``setup_key`` only; a row written without one matches none), as a sorted array of
    64-bit ints (:func:`key_int`): 8 bytes per done point, read one part file at a time."""
    import numpy as np

    rows = out / "rows"
    parts = [np.zeros(0, dtype=np.uint64)]
    if rows.is_dir():
        import pyarrow.parquet as pq

        for f in sorted(rows.glob("part-*.parquet")):
            cols = ["point_key"]
            if setup is not None:
                if "setup_key" not in pq.read_schema(f).names:
                    continue
                cols.append("setup_key")
            t = pq.read_table(f, columns=cols)
            keys = t.column(0).to_pylist()
            if setup is not None:
                keys = [k for k, s in zip(keys, t.column(1).to_pylist(), strict=True)
                        if s == setup]
            parts.append(np.array([key_int(k) for k in keys], dtype=np.uint64))
    return np.unique(np.concatenate(parts))


def key_int(key: str) -> int:
    """A ``point_key`` (16 hex digits) as the int it spells."""
    return int(key, 16)


def is_done(done, point: dict) -> bool:
    """Whether ``point`` is in ``done`` (:func:`done_keys`)."""
    import numpy as np

    k = np.uint64(key_int(point_key(point)))
    i = int(np.searchsorted(done, k))
    return i < done.shape[0] and done[i] == k


def append_rows(out: Path, rows: list[dict], columns: list[str]) -> Path:
    """Write one chunk's rows as a new part of the ``rows/`` dataset (whole, then renamed)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    d = out / "rows"
    d.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pylist([{c: _cell(r.get(c)) for c in columns} for r in rows],
                                 schema=_schema(columns))
    name = f"part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"
    tmp = d / f".{name}.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, d / name)
    return d / name


_STR = {"outcome", "verdict", "side", "ended_by", "message", "point_key", "setup_key", "plant",
        "scenario"}
_INT = {"replans", "obstacles_not_passed", "seed"}
_BOOL = {"oracles_agree"}


def _schema(columns: list[str]):
    import pyarrow as pa

    def typ(c):
        if c in _STR:
            return pa.string()
        if c in _INT:
            return pa.int64()
        if c in _BOOL:
            return pa.bool_()
        return pa.float64()

    return pa.schema([(c, typ(c)) for c in columns])


def _cell(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def read_rows(out: Path) -> list[dict]:
    """Every row of ``out/rows`` (a campaign's summary streams them instead:
    :func:`campaign_stats`)."""
    import pyarrow.dataset as ds

    if not (out / "rows").is_dir():
        return []
    return ds.dataset(out / "rows", format="parquet").to_table().to_pylist()


__all__ = ["append_rows", "done_keys", "is_done", "key_int", "point_key", "read_rows"]
