from datetime import UTC, datetime

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from arena.store import SCHEMA, load_leaderboard, new_run_id, write_run


def _row(**over):
    row = {name: None for name in SCHEMA.names}
    row.update(run_id="r1", started_at=datetime(2026, 1, 2, tzinfo=UTC), entrant="e",
               kind="joint", privileged=False, mover_algo="ppo", shooter_algo="ppo",
               mover_file="p.onnx", shooter_file="p.onnx", mover_sha256="ab",
               shooter_sha256="ab", scenario="basic", frame_skip=4, action_mode="greedy",
               base_seed=0, game=0, seed=123, reward=80.0, steps=5, tics=20, shots=1,
               ammo_left=49, killed=True, timed_out=False, wall_s=0.01, arena_version="0",
               vizdoom_version="1", onnxruntime_version="1")
    row.update(over)
    return row


def test_roundtrip_with_dtypes(tmp_path):
    path = write_run([_row(game=0), _row(game=1, reward=-300.0, killed=False)], tmp_path, "r1")
    assert path.name == "run-r1.parquet"
    assert [p.name for p in tmp_path.iterdir()] == ["run-r1.parquet"], "no temporary left"
    df = load_leaderboard(tmp_path)
    assert len(df) == 2
    assert df["reward"].dtype == "float64"
    assert df["killed"].dtype == bool
    assert df["game"].dtype == "int32"
    assert isinstance(df["started_at"].dtype, pd.DatetimeTZDtype)
    assert df["entrant"].dtype == pd.StringDtype()
    assert df["reward"].tolist() == [80.0, -300.0]


def test_filters_and_many_runs(tmp_path):
    write_run([_row(run_id="20260101-aa", entrant="x")], tmp_path, "20260101-aa")
    write_run([_row(run_id="20260202-bb", entrant="y", scenario="other")], tmp_path,
              "20260202-bb")
    assert len(load_leaderboard(tmp_path)) == 2
    assert load_leaderboard(tmp_path, run="20260202")["entrant"].tolist() == ["y"]
    assert load_leaderboard(tmp_path, scenario="basic")["entrant"].tolist() == ["x"]
    assert load_leaderboard(tmp_path, entrant="y")["scenario"].tolist() == ["other"]


def test_files_with_added_columns_are_read(tmp_path):
    table = pa.Table.from_pylist([_row()], schema=SCHEMA)
    table = table.append_column("coach", pa.array(["bob"]))
    pq.write_table(table, tmp_path / "run-new.parquet")
    write_run([_row(run_id="r2")], tmp_path, "r2")
    df = load_leaderboard(tmp_path)
    assert len(df) == 2 and "coach" in df.columns


def test_damaged_and_foreign_files_are_skipped_with_a_warning(tmp_path, capsys):
    write_run([_row()], tmp_path, "good")
    good = (tmp_path / "run-good.parquet").read_bytes()
    (tmp_path / "run-truncated.parquet").write_bytes(good[: len(good) // 2])
    pq.write_table(pa.table({"x": [1, 2]}), tmp_path / "foreign.parquet")
    df = load_leaderboard(tmp_path)
    assert len(df) == 1
    warnings = capsys.readouterr().err.strip().splitlines()
    assert len(warnings) == 2
    assert any("run-truncated.parquet" in w for w in warnings)
    assert any("foreign.parquet" in w and "not a leaderboard file" in w for w in warnings)


def test_empty_store_has_the_schema(tmp_path):
    df = load_leaderboard(tmp_path)
    assert df.empty and list(df.columns) == SCHEMA.names


def test_run_ids_sort_by_time_and_are_unique():
    a = new_run_id(datetime(2026, 1, 1, tzinfo=UTC))
    b = new_run_id(datetime(2026, 1, 2, tzinfo=UTC))
    assert a < b and new_run_id() != new_run_id()


def test_write_refuses_rows_missing_columns(tmp_path):
    bad = _row()
    bad["reward"] = "lots"
    with pytest.raises((pa.ArrowInvalid, pa.ArrowTypeError)):
        write_run([bad], tmp_path, "bad")
    assert not list(tmp_path.glob("run-*.parquet"))
