"""The leaderboard: a Parquet dataset, one file per run, one row per game.

Only the run's single writer (the driver process) writes, and it writes each file under a
temporary name and renames it into place, so a reader never sees half a file. Appending is
adding a file. Readers accept files with added columns and skip, with one warning each, files
that are not leaderboard files.
"""

from __future__ import annotations

import os
import secrets
import sys
from collections.abc import Iterable
from datetime import UTC, datetime
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

SCHEMA = pa.schema(
    [
        ("run_id", pa.string()),
        ("started_at", pa.timestamp("us", tz="UTC")),
        ("entrant", pa.string()),
        ("kind", pa.string()),
        ("privileged", pa.bool_()),
        ("mover_algo", pa.string()),
        ("shooter_algo", pa.string()),
        ("mover_file", pa.string()),
        ("shooter_file", pa.string()),
        ("mover_sha256", pa.string()),
        ("shooter_sha256", pa.string()),
        ("scenario", pa.string()),
        ("frame_skip", pa.int32()),
        ("action_mode", pa.string()),
        ("base_seed", pa.int64()),
        ("game", pa.int32()),
        ("seed", pa.int64()),
        ("reward", pa.float64()),
        ("steps", pa.int32()),
        ("tics", pa.int32()),
        ("shots", pa.int32()),
        ("ammo_left", pa.int32()),
        ("killed", pa.bool_()),
        ("timed_out", pa.bool_()),
        ("wall_s", pa.float64()),
        ("arena_version", pa.string()),
        ("vizdoom_version", pa.string()),
        ("onnxruntime_version", pa.string()),
    ]
)
REQUIRED = frozenset(SCHEMA.names)
# Columns whose values vary from run to run on the same games (when, how fast, which build).
VOLATILE = ("run_id", "started_at", "wall_s", "arena_version", "vizdoom_version",
            "onnxruntime_version")


def new_run_id(now: datetime | None = None) -> str:
    """A sortable, unique run id: UTC time plus random hex."""
    now = now or datetime.now(UTC)
    return f"{now:%Y%m%dT%H%M%SZ}-{secrets.token_hex(3)}"


def write_run(rows: Iterable[dict], directory: Path | str, run_id: str) -> Path:
    """Write one run's rows atomically as ``DIR/run-RUN_ID.parquet``; returns the path."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pylist(list(rows), schema=SCHEMA)
    final = directory / f"run-{run_id}.parquet"
    tmp = directory / f".run-{run_id}.{os.getpid()}.tmp"
    pq.write_table(table, tmp)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, final)
    return final


def warn(message: str) -> None:
    print(f"warning: {message}", file=sys.stderr)


def _read_run(path: Path) -> pa.Table | None:
    try:
        table = pq.read_table(path)
    except Exception as e:  # pyarrow raises several types for a damaged file
        warn(f"skipping {path}: not a readable Parquet file ({str(e).splitlines()[0][:120]})")
        return None
    missing = REQUIRED - set(table.column_names)
    if missing:
        warn(f"skipping {path}: not a leaderboard file (missing {', '.join(sorted(missing))})")
        return None
    try:
        known = table.select(SCHEMA.names).cast(SCHEMA)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError) as e:
        warn(f"skipping {path}: columns of the wrong type ({str(e).splitlines()[0][:120]})")
        return None
    extra = [c for c in table.column_names if c not in REQUIRED]
    for name in extra:
        known = known.append_column(name, table.column(name))
    return known


def run_files(path: Path | str) -> list[Path]:
    """The run files under ``path`` (a directory) or ``path`` itself (a file)."""
    path = Path(path)
    if path.is_file():
        return [path]
    return sorted(path.glob("*.parquet"))


def load_leaderboard(
    path: Path | str = "leaderboard",
    scenario: str | None = None,
    run: str | None = None,
    entrant: str | None = None,
) -> pd.DataFrame:
    """Every game row stored under ``path`` as a DataFrame, optionally filtered.

    ``run`` matches a run id or its prefix; ``scenario`` and ``entrant`` match exactly.
    """
    tables = [t for t in (_read_run(p) for p in run_files(path)) if t is not None]
    if tables:
        table = pa.concat_tables(tables, promote_options="permissive")
    else:
        table = SCHEMA.empty_table()
    df = table.to_pandas(types_mapper=_dtype)
    if scenario is not None:
        df = df[df["scenario"] == scenario]
    if run is not None:
        df = df[df["run_id"].str.startswith(run)]
    if entrant is not None:
        df = df[df["entrant"] == entrant]
    return df.sort_values(["started_at", "run_id", "entrant", "game"]).reset_index(drop=True)


def _dtype(t: pa.DataType):
    if pa.types.is_string(t):
        return pd.StringDtype()
    return None
