"""The leaderboard: a Parquet dataset, one file per run, one row per game.

Only the run's single writer (the driver process) writes, and it writes each file under a
temporary name, fsyncs it and renames it into place, so a reader never sees half a file.
Appending is adding a file. While a run goes, its finished games reach disk as part files
(``run-ID.part-NNNNN.parquet``, one per finished chunk of games) beside a plan
(``run-ID.plan.json``: what the run plays, to resume it) that the running process holds
locked; at the end the parts become one ``run-ID.parquet`` and the plan goes. A reader
ignores the parts of a run whose whole file exists, so it never counts a game twice. Readers
accept files with added columns and skip, with one warning each, files that are not
leaderboard files.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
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
        ("forfeit", pa.string()),
    ]
)
# Columns added after the first files were written: an older file without one reads as null.
OPTIONAL = frozenset({"forfeit"})
REQUIRED = frozenset(SCHEMA.names) - OPTIONAL
# Columns whose values vary from run to run on the same games (when, how fast, which build).
VOLATILE = ("run_id", "started_at", "wall_s", "arena_version", "vizdoom_version",
            "onnxruntime_version")


def new_run_id(now: datetime | None = None) -> str:
    """A sortable, unique run id: UTC time plus random hex."""
    now = now or datetime.now(UTC)
    return f"{now:%Y%m%dT%H%M%SZ}-{secrets.token_hex(3)}"


def _write_atomic(table: pa.Table, final: Path) -> Path:
    tmp = final.with_name(f".{final.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, final)
    _fsync_dir(final.parent)
    return final


def _fsync_dir(directory: Path) -> None:
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_run(rows: Iterable[dict], directory: Path | str, run_id: str) -> Path:
    """Write one run's rows atomically as ``DIR/run-RUN_ID.parquet``; returns the path."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pylist(list(rows), schema=SCHEMA)
    return _write_atomic(table, directory / f"run-{run_id}.parquet")


PART = re.compile(r"^run-(?P<run>.+)\.part-(?P<n>\d+)\.parquet$")


class RunWriter:
    """The files of one run in progress: its plan, locked while this process lives, and a
    part file per finished chunk; ``finish()`` turns the parts into the run's one file.

    The lock (``flock`` on the plan) goes with the process however it ends, ``kill -9``
    included, so an unlocked plan without a run file is a run that was interrupted.
    """

    def __init__(self, directory: Path | str, run_id: str, plan: dict) -> None:
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.run_id = run_id
        self.plan_path = self.directory / f"run-{run_id}.plan.json"
        if not self.plan_path.exists():
            tmp = self.plan_path.with_name(f".{self.plan_path.name}.{os.getpid()}.tmp")
            tmp.write_text(json.dumps({**plan, "run_id": run_id}, sort_keys=True))
            os.replace(tmp, self.plan_path)
        self._lock = open(self.plan_path)  # noqa: SIM115 - held for the writer's lifetime
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            raise RunBusy(f"run {run_id} is being played by another process") from None
        self.parts = sorted(p for p in self.directory.glob(f"run-{run_id}.part-*.parquet"))
        self._next = max((int(PART.match(p.name)["n"]) for p in self.parts), default=0) + 1

    def recorded(self) -> pd.DataFrame:
        """The rows already on disk for this run (from an interrupted earlier attempt)."""
        return load_leaderboard(self.directory, run=self.run_id, exact=True)

    def add(self, rows: list[dict]) -> None:
        """Put finished games on disk now, as one more part file."""
        if not rows:
            return
        table = pa.Table.from_pylist(rows, schema=SCHEMA)
        path = self.directory / f"run-{self.run_id}.part-{self._next:05d}.parquet"
        self.parts.append(_write_atomic(table, path))
        self._next += 1

    def finish(self) -> Path:
        """The run's whole file from its parts; the parts and the plan go."""
        # A damaged part (warned about) was not counted as recorded, so its games were played
        # again: leave it out.
        tables = [t.select(SCHEMA.names) for t in map(_read_run, self.parts) if t is not None]
        table = pa.concat_tables(tables) if tables else SCHEMA.empty_table()
        table = table.sort_by([("entrant", "ascending"), ("game", "ascending")])
        final = _write_atomic(table, self.directory / f"run-{self.run_id}.parquet")
        for p in self.parts:
            p.unlink(missing_ok=True)
        self.plan_path.unlink(missing_ok=True)
        self.close()
        return final

    def close(self) -> None:
        if not self._lock.closed:
            self._lock.close()


class RunBusy(Exception):
    """The run's plan is locked by a live process."""


def interrupted_runs(directory: Path | str) -> list[dict]:
    """Plans of runs that were interrupted: no run file, and no live process holds them."""
    directory = Path(directory)
    plans = []
    for path in sorted(directory.glob("run-*.plan.json")):
        run_id = path.name[len("run-"):-len(".plan.json")]
        if (directory / f"run-{run_id}.parquet").exists():
            continue
        try:
            with open(path) as f:
                try:
                    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    continue  # being played now
                plan = json.load(f)
        except (OSError, ValueError):
            warn(f"skipping {path}: not a readable run plan")
            continue
        if isinstance(plan, dict) and plan.get("run_id") == run_id:
            plans.append(plan)
    return plans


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
    for name in sorted(OPTIONAL - set(table.column_names)):
        table = table.append_column(name, pa.nulls(len(table), SCHEMA.field(name).type))
    try:
        known = table.select(SCHEMA.names).cast(SCHEMA)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError) as e:
        warn(f"skipping {path}: columns of the wrong type ({str(e).splitlines()[0][:120]})")
        return None
    extra = [c for c in table.column_names if c not in SCHEMA.names]
    for name in extra:
        known = known.append_column(name, table.column(name))
    return known


def run_files(path: Path | str) -> list[Path]:
    """The run files under ``path`` (a directory) or ``path`` itself (a file): whole runs,
    and the parts of runs still going or interrupted (not those of a run whose whole file
    exists: a finishing run writes its file before it removes its parts)."""
    path = Path(path)
    if path.is_file():
        return [path]
    files = sorted(path.glob("*.parquet"))
    whole = {p.name for p in files}
    return [p for p in files
            if not ((m := PART.match(p.name)) and f"run-{m['run']}.parquet" in whole)]


def load_leaderboard(
    path: Path | str = "leaderboard",
    scenario: str | None = None,
    run: str | None = None,
    entrant: str | None = None,
    exact: bool = False,
) -> pd.DataFrame:
    """Every game row stored under ``path`` as a DataFrame, optionally filtered.

    ``run`` matches a run id or its prefix (only the id with ``exact``); ``scenario`` and
    ``entrant`` match exactly.
    """
    files = run_files(path)
    if run is not None and exact:
        files = [p for p in files if p.name == f"run-{run}.parquet"
                 or p.name.startswith(f"run-{run}.part-")]
    tables = [t for t in (_read_run(p) for p in files) if t is not None]
    if tables:
        table = pa.concat_tables(tables, promote_options="permissive")
    else:
        table = SCHEMA.empty_table()
    df = table.to_pandas(types_mapper=_dtype)
    if scenario is not None:
        df = df[df["scenario"] == scenario]
    if run is not None:
        df = df[df["run_id"] == run] if exact else df[df["run_id"].str.startswith(run)]
    if entrant is not None:
        df = df[df["entrant"] == entrant]
    return df.sort_values(["started_at", "run_id", "entrant", "game"]).reset_index(drop=True)


def _dtype(t: pa.DataType):
    if pa.types.is_string(t):
        return pd.StringDtype()
    return None
